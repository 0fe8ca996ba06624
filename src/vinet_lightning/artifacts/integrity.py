"""A bundle's checksum file: the sha256 of the canonical manifest and of every other file.

``SHA256SUMS`` is in ``sha256sum`` format (``<hex>  <path>`` per line, sorted), so
``sha256sum -c SHA256SUMS`` works on the robot without Python. ``manifest.json`` is written in
one canonical form (sorted keys, fixed indentation), so editing any field, even to an equivalent
spelling, changes its hash; the checksum file names every file, so a removed or an added one is
caught as well. ``SHA256SUMS.sig`` (optional, :mod:`~vinet_lightning.artifacts.signing`) signs the
checksum file, and through it everything else.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from vinet_lightning.errors import UserError
from vinet_lightning.hashing import sha256_file

__all__ = [
    "MANIFEST",
    "SIGNATURE",
    "SUMS",
    "BundleError",
    "canonical_json",
    "check_tree",
    "write_manifest",
    "write_sums",
]

MANIFEST = "manifest.json"
SUMS = "SHA256SUMS"
SIGNATURE = "SHA256SUMS.sig"
_LINE = re.compile(r"^([0-9a-f]{64})  (\S(?:.*\S)?)$")


class BundleError(UserError):
    """A bundle that is damaged, incomplete, of an unknown schema, or unsafe (names the file)."""


IntegrityError = BundleError  # what this module raises: bytes that differ from the build's


def canonical_json(doc: Any) -> str:
    """The one spelling of a manifest: sorted keys, two-space indentation, a final newline."""
    return json.dumps(doc, indent=2, sort_keys=True, ensure_ascii=False, allow_nan=False) + "\n"


def write_manifest(root: Path, manifest: dict[str, Any]) -> Path:
    """``root/manifest.json`` in canonical form."""
    path = root / MANIFEST
    path.write_text(canonical_json(manifest), "utf-8")
    return path


def _tree(root: Path) -> list[str]:
    """Every regular file under ``root`` (relative, sorted); anything else is refused."""
    out = []
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        if p.is_symlink() or not (p.is_file() or p.is_dir()):
            raise IntegrityError(
                f"{root}: {rel} is a link or a special file; bundles hold only "
                "regular files (copy the bundle again)"
            )
        if p.is_file():
            out.append(rel)
    return out


def write_sums(root: Path) -> Path:
    """``root/SHA256SUMS`` over every file (the manifest included; not the signature)."""
    rels = sorted(rel for rel in _tree(root) if rel not in (SUMS, SIGNATURE))
    lines = [f"{sha256_file(root / rel)}  {rel}" for rel in rels]
    path = root / SUMS
    path.write_text("\n".join(lines) + "\n", "utf-8")
    return path


def read_sums(root: Path) -> dict[str, str]:
    """``path -> sha256`` of ``root/SHA256SUMS``; IntegrityError when missing or malformed."""
    path = root / SUMS
    if not path.is_file():
        raise IntegrityError(
            f"{root}: no {SUMS} (built before bundles carried checksums, or "
            f"removed); rebuild the bundle with `python -m "
            f"vinet_lightning.deploy`"
        )
    sums: dict[str, str] = {}
    try:
        text = path.read_text("utf-8")
    except UnicodeDecodeError:
        raise IntegrityError(f"{path}: not text; the checksum file is damaged") from None
    lines = text.split("\n")
    if lines[-1] != "":
        raise IntegrityError(f"{path}: does not end with a newline; the checksum file is damaged")
    for i, line in enumerate(lines[:-1], 1):
        m = _LINE.match(line)
        if (
            not m
            or m.group(2) in sums
            or m.group(2).startswith("/")
            or ".." in m.group(2).split("/")
        ):
            raise IntegrityError(
                f"{path}: line {i} is not `<sha256>  <relative path>` (or "
                "repeats a path); the checksum file is damaged"
            )
        sums[m.group(2)] = m.group(1)
    if "".join(f"{h}  {r}\n" for r, h in sums.items()) != text or list(sums) != sorted(sums):
        raise IntegrityError(f"{path}: not in the form the build writes; it is damaged")
    if MANIFEST not in sums:
        raise IntegrityError(f"{path}: does not cover {MANIFEST}; rebuild the bundle")
    return sums


def check_tree(root: Path, on_extra=None) -> dict[str, Any]:
    """Check ``root`` against its ``SHA256SUMS``: every listed file present with its sha256, no
    other file (``on_extra(path, rel)`` is called first, e.g. to name a pickle), the manifest
    in canonical form and its ``files`` equal to the checksums. Returns the manifest."""
    sums = read_sums(root)
    on_disk = [r for r in _tree(root) if r not in (SUMS, SIGNATURE)]
    for rel in sorted(set(on_disk) - set(sums)):
        if on_extra is not None:
            on_extra(root / rel, f"{root}: {rel}")
        raise IntegrityError(
            f"{root}: {rel} is not listed in {SUMS}; remove it (a bundle holds "
            "exactly the files it was built with)"
        )
    for rel, want in sums.items():
        p = root / rel
        if not p.is_file():
            raise IntegrityError(f"{root}: {rel} is missing (listed in {SUMS})")
        if sha256_file(p) != want:
            raise IntegrityError(
                f"{root}: {rel}: sha256 differs from {SUMS} (changed or damaged "
                "after the build); rebuild or copy the bundle again"
            )
    man = root / MANIFEST
    raw = man.read_text("utf-8")
    try:
        manifest = json.loads(raw)
    except ValueError as exc:
        raise IntegrityError(f"{man}: not valid JSON ({exc})") from None
    if not isinstance(manifest, dict) or canonical_json(manifest) != raw:
        raise IntegrityError(f"{man}: not in the canonical form the build writes; rebuild it")
    files = manifest.get("files")
    if files != {r: h for r, h in sums.items() if r != MANIFEST}:
        raise IntegrityError(f"{man}: `files` disagrees with {SUMS}; rebuild the bundle")
    return manifest
