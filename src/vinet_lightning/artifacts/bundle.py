"""The robot bundle's layout: one directory (and a tar.gz of it) described by ``manifest.json``.

Layout (:data:`~vinet_lightning.artifacts.manifest.SCHEMA` = ``vinet_bundle/2``)::

    manifest.json                 schema, the version it was built from, the model description
                                  (classes, channels, window, rates, pairing, normalisation,
                                  catalog, label map), navigation, scheduler, control rate,
                                  producer versions, min_torch, formats, parity figures, sha256
                                  of every other file (:mod:`.manifest`)
    perception/model.ts           TorchScript: (uint8 (B,3,P,P), float32 (B,D,C)) -> probabilities
    perception/model.onnx         ONNX of the same (``--formats ... onnx``)
    perception/model.pt2          torch.export of the same (``--formats ... pt2``)
    perception/model.engine       TensorRT FP16 engine (``--formats ... tensorrt``, on a GPU)
    perception/parity.npz         8 real validation inputs (uint8 patches, raw IMU windows) and
                                  the eager model's outputs (compressed)
    controllers/<terrain>/        per navigation class, what the runtime reads: gp.json + gp.npz
                                  (the GP, safe format), nmpc.casadi (Function.save), nmpc.json
                                  (settings), manifest.json; check.npz (a stored NMPC problem and
                                  GP inputs with their answers); gp.pt (TorchScript GP) only with
                                  ``--gp-torchscript``
    nmpc/nmpc_compiled.so         the NMPC solver compiled for the target (not its C source)

    SHA256SUMS                    sha256 of the canonical manifest and every other file
    SHA256SUMS.sig                optional Ed25519 signature of SHA256SUMS (``--sign KEY``)

Integrity (:mod:`.integrity`): any changed byte or manifest field, a removed or an added file is
refused naming the file; a signature is checked when a public key is given (:mod:`.signing`).
No pickle anywhere (:mod:`.pickle_check`): every array file is ``.npz`` read with
``allow_pickle=False``; every pickle stream of every zip is walked with ``pickletools`` and only
TorchScript's own globals pass. This module needs only the standard library and the base
modules (no torch, numpy or casadi), so the robot's runtime reads bundles without the training
stack and without deploy.
"""

from __future__ import annotations

import json
import os
import tarfile
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.artifacts.integrity import MANIFEST, SIGNATURE, SUMS, BundleError, check_tree
from vinet_lightning.artifacts.manifest import BundleManifest
from vinet_lightning.artifacts.pickle_check import check_no_pickle
from vinet_lightning.artifacts.signing import verify_signature
from vinet_lightning.atomic import atomic_path
from vinet_lightning.hashing import sha256_file

__all__ = [
    "MANIFEST",
    "SIGNATURE",
    "SUMS",
    "Bundle",
    "BundleError",
    "hash_tree",
    "load_bundle",
    "make_tarball",
    "version_tuple",
]


def hash_tree(root: Path) -> dict[str, str]:
    """``relative path -> sha256`` of every file under ``root`` except the manifest and the
    checksum and signature files."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        if p.is_file() and rel not in (MANIFEST, SUMS, SIGNATURE):
            out[rel] = sha256_file(p)
    return out


def version_tuple(v: str) -> tuple[int, ...]:
    """``"2.14.1+cu130"`` -> (2, 14, 1)."""
    parts = []
    for x in v.split("+")[0].split("."):
        digits = "".join(ch for ch in x if ch.isdigit())
        if not digits:
            break
        parts.append(int(digits))
    return tuple(parts)


@dataclass(frozen=True)
class Bundle:
    """A bundle whose hashes, schema and safety were checked (see :func:`load_bundle`)."""

    root: Path
    manifest: BundleManifest
    signed_by: str | None = None  # the key id whose signature was checked
    # the temporary folder a tarball was unpacked into (removed with this object, or close())
    _unpacked: Any = field(default=None, repr=False, compare=False)

    def path(self, rel: str) -> Path:
        """The file ``rel`` of the bundle (as listed in the manifest)."""
        return self.root / rel

    @property
    def class_names(self) -> list[str]:
        """The perception model's classes, in output order."""
        return self.manifest.class_names

    @property
    def controllers(self) -> dict[str, Path]:
        """Navigation class -> its controller directory."""
        return {t: self.root / d for t, d in self.manifest.controllers.items()}

    def close(self) -> None:
        """Remove the temporary folder of an unpacked tarball (nothing for a folder)."""
        if self._unpacked is not None:
            self._unpacked.cleanup()


def load_bundle(
    path: str | os.PathLike[str],
    check_hashes: bool = True,
    public_key: str | os.PathLike[str] | None = None,
) -> Bundle:
    """Open a bundle directory (or ``.tar.gz``, always unpacked into a fresh temporary folder)
    and check it: every file against ``SHA256SUMS`` (the canonical manifest included), no file
    missing or added, the signature when ``public_key`` is given, known schema, no pickle. One
    BundleError naming the file and what is wrong. ``check_hashes`` is kept for callers that
    only read settings; it does not skip the signature."""
    root = Path(path)
    unpacked = None
    if root.is_file() and root.name.endswith((".tar.gz", ".tgz")):
        unpacked, root = _unpack(root)
    try:
        return _load(root, check_hashes, public_key, unpacked)
    except BaseException:
        if unpacked is not None:
            unpacked.cleanup()
        raise


def _load(root: Path, check_hashes: bool, public_key, unpacked) -> Bundle:
    man = root / MANIFEST
    if not man.is_file():
        raise BundleError(
            f"{root}: not a robot bundle (no {MANIFEST}); build one with "
            "`python -m vinet_lightning.deploy --model NAME@ALIAS`"
        )
    if check_hashes:
        doc = check_tree(root, on_extra=check_no_pickle)
    else:
        try:
            doc = json.loads(man.read_text("utf-8"))
        except ValueError as exc:
            raise BundleError(f"{man}: not valid JSON ({exc})") from None
    signed_by = None
    if public_key is not None:
        signed_by = verify_signature(root, public_key)
    manifest = BundleManifest.from_dict(doc, str(man))
    for rel in manifest.files:
        check_no_pickle(root / rel, f"{root}: {rel}")
    return Bundle(root, manifest, signed_by, unpacked)


def _safe_members(tarball: Path, tf: tarfile.TarFile) -> str:
    """The archive's one top folder, after refusing links, devices, absolute or ``..`` paths."""
    tops = set()
    for m in tf.getmembers():
        parts = m.name.split("/")
        if m.name.startswith("/") or ".." in parts or not (m.isfile() or m.isdir()):
            raise BundleError(
                f"{tarball}: member {m.name!r} is a link, a device or outside the "
                "bundle folder; refusing the archive"
            )
        tops.add(parts[0])
    if len(tops) != 1:
        raise BundleError(f"{tarball}: expected one top folder, found {sorted(tops)}")
    return tops.pop()


def _unpack(tarball: Path) -> tuple[tempfile.TemporaryDirectory, Path]:
    """Unpack ``X.tar.gz`` into a fresh temporary folder (never a folder found beside it)."""
    tmp = tempfile.TemporaryDirectory(prefix="vinet-bundle-")
    try:
        with tarfile.open(tarball, "r:gz") as tf:
            top = _safe_members(tarball, tf)
            if hasattr(tarfile, "data_filter"):
                tf.extractall(tmp.name, filter="data")
            else:  # Python < 3.10.12: the members were checked above
                tf.extractall(tmp.name)
    except (tarfile.TarError, OSError, EOFError) as exc:
        tmp.cleanup()
        raise BundleError(f"{tarball}: not a readable .tar.gz ({exc}); copy it again") from None
    except BaseException:
        tmp.cleanup()
        raise
    return tmp, Path(tmp.name) / top


def make_tarball(root: Path, out: Path) -> Path:
    """``out`` (.tar.gz) holding ``root`` as its one top folder; written atomically."""
    with atomic_path(out) as tmp:
        with tarfile.open(tmp, "w:gz") as tf:
            tf.add(root, arcname=root.name)
    return out
