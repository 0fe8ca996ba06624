"""Provenance of a figure: what code, machine, arguments and data produced a result file.

Every bench and sweep result records it, so a number in the README can be traced to the commit
(and whether the tree was dirty), the UTC time, the machine's cores and load, the seed, every
argument, the data it was computed on and the package versions. Usage::

    from vinet_lightning.provenance import write_result

    args = parser.parse_args()
    res = {"median_ms": 12.3}
    write_result(args.out, res, args=args, seed=args.seed, data=args.logs)
    # -> args.out holds {"median_ms": 12.3, "provenance": {"commit": ..., "dirty": ..., ...}}

``provenance(...)`` alone returns the dict (for results assembled elsewhere, e.g. a table);
``data`` is a fingerprint string, an object with a ``fingerprint`` (a ``CacheSet``), or files
and folders (hashed: a file by content, a folder by its file names and sizes).
``require_same_settings`` is the check that a table row's folds or seeds share their settings.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import hashlib
import os
import platform
import subprocess
import sys
from collections.abc import Iterable, Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

from vinet_lightning.atomic import atomic_write_json
from vinet_lightning.errors import UserError
from vinet_lightning.hashing import sha256_file

__all__ = [
    "data_fingerprint",
    "flatten",
    "git_state",
    "package_versions",
    "provenance",
    "require_same_settings",
    "write_result",
]

# distributions whose versions are recorded when installed (read from metadata, not imported)
PACKAGES = (
    "vinet_lightning",
    "torch",
    "torchvision",
    "lightning",
    "numpy",
    "scipy",
    "scikit-learn",
    "casadi",
    "mlflow",
    "optuna",
    "onnxruntime",
    "opencv-python-headless",
    "opencv-python",
    "mcap",
    "mcap-ros2-support",
    "jsonargparse",
)

REPO = Path(__file__).resolve().parents[2]  # src/vinet_lightning/provenance.py -> repository


def git_state(repo: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """``{"commit", "dirty", "dirty_paths"}`` of the repository holding this code; when git or
    the repository is absent, commit and dirty are None and ``git`` says why."""
    root = Path(repo) if repo is not None else REPO

    def git(*argv: str) -> str:
        return subprocess.run(
            ["git", "-C", str(root), *argv], capture_output=True, text=True, check=True, timeout=20
        ).stdout

    try:
        commit = git("rev-parse", "HEAD").strip()
        changed = [
            ln[3:] for ln in git("status", "--porcelain", "--untracked-files=no").splitlines()
        ]
    except FileNotFoundError:
        return {"commit": None, "dirty": None, "git": "git is not installed"}
    except subprocess.CalledProcessError as exc:
        why = (exc.stderr or "").strip().splitlines()
        return {
            "commit": None,
            "dirty": None,
            "git": f"not a git repository: {root} ({why[0] if why else exc})",
        }
    except subprocess.TimeoutExpired:
        return {"commit": None, "dirty": None, "git": "git timed out"}
    return {"commit": commit, "dirty": bool(changed), "dirty_paths": changed[:50]}


# the code a long run executes is the code at its start: the commit when this module was first
# imported (a bench imports it at the top), not whatever HEAD is when a result is written
_STARTED = git_state()


def package_versions(names: Iterable[str] = PACKAGES) -> dict[str, str]:
    """Installed versions of ``names`` (those not installed are left out)."""
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def data_fingerprint(data: Any) -> dict[str, Any] | None:
    """A fingerprint of the data a figure was computed on (None when ``data`` is None).

    A string that is not an existing path is taken as a fingerprint already (a cache's);
    an object with a ``fingerprint`` attribute (``CacheSet``) gives it, with its root; paths:
    a file by its sha256, a folder by the blake2b of its files' relative names and sizes
    (cheap on a large dataset, and changed by any added, removed or resized file).
    """
    if data is None:
        return None
    fp = getattr(data, "fingerprint", None)
    if fp is not None and not callable(fp):
        out: dict[str, Any] = {"fingerprint": str(fp), "method": type(data).__name__}
        if getattr(data, "root", None) is not None:
            out["root"] = str(data.root)
        return out
    if isinstance(data, Mapping):
        return {str(k): data_fingerprint(v) for k, v in data.items()}
    if isinstance(data, (str, os.PathLike)) and not Path(data).exists():
        return {"fingerprint": str(data), "method": "given"}
    items = [data] if isinstance(data, (str, os.PathLike)) else list(data)
    out_items = []
    for item in items:
        p = Path(item)
        if p.is_file():
            out_items.append({"path": str(p), "sha256": sha256_file(p)})
        elif p.is_dir():
            h = hashlib.blake2b(digest_size=16)
            n = 0
            for f in sorted(q for q in p.rglob("*") if q.is_file()):
                h.update(f"{f.relative_to(p).as_posix()}\0{f.stat().st_size}\n".encode())
                n += 1
            out_items.append({"path": str(p), "files": n, "names_sizes_blake2b": h.hexdigest()})
        else:
            out_items.append({"path": str(p), "missing": True})
    return out_items[0] if len(out_items) == 1 else {"items": out_items}


def _jsonable(value: Any) -> Any:
    """Arguments as JSON: paths and other objects as strings, containers recursively."""
    if isinstance(value, argparse.Namespace):
        value = vars(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [_jsonable(v) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if callable(value) and hasattr(value, "__name__"):
        return f"{getattr(value, '__module__', '')}.{value.__name__}"
    return str(value)


def provenance(
    *, args: Any = None, seed: int | None = None, data: Any = None, **extra: Any
) -> dict[str, Any]:
    """The provenance dict of a result made now, by this code, with ``args`` (an argparse
    Namespace, a dataclass or a dict), ``seed`` and ``data`` (see ``data_fingerprint``);
    ``extra`` keys are added as they are (JSON-converted). ``commit``/``dirty`` are the
    repository's when this module was first imported (the run's start); ``at_write`` holds the
    state at writing when it differs."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count()
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    now = git_state()
    out: dict[str, Any] = {
        **_STARTED,
        "time_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "host": platform.node(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cores": cores,
        "cpu_count": os.cpu_count(),
        "loadavg": load,
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "seed": seed,
        "args": _jsonable(args),
        "argv": list(sys.argv),
        "data": data_fingerprint(data),
        "packages": package_versions(),
    }
    if now.get("commit") != _STARTED.get("commit") or now.get("dirty") != _STARTED.get("dirty"):
        out["at_write"] = now  # HEAD moved (or the tree changed) while this process ran
    out.update({k: _jsonable(v) for k, v in extra.items()})
    return out


def write_result(
    path: str | os.PathLike[str],
    result: Mapping[str, Any],
    *,
    args: Any = None,
    seed: int | None = None,
    data: Any = None,
    **extra: Any,
) -> Path:
    """Write ``result`` with a ``"provenance"`` key (``provenance(...)``) as JSON, atomically."""
    body = dict(result)
    body["provenance"] = provenance(args=args, seed=seed, data=data, **extra)
    return atomic_write_json(path, body)


def require_same_settings(
    row: str,
    settings: Mapping[str, Mapping[str, Any]],
    *,
    ignore: Iterable[str] = (),
) -> None:
    """Refuse a table row whose members (folds, seeds: name -> their settings) disagree.

    Raises one UserError naming the row, the first differing setting and the values by member;
    keys in ``ignore`` (the ones that are meant to vary, e.g. ``seed`` or ``fold``) are skipped.
    """
    skip = set(ignore)
    flat = {name: flatten(s) for name, s in settings.items()}
    keys = sorted(
        {k for s in flat.values() for k in s if k.split(".")[-1] not in skip and k not in skip}
    )
    missing = object()
    for key in keys:
        values = {name: s.get(key, missing) for name, s in flat.items()}
        distinct = {repr(v) for v in values.values()}
        if len(distinct) > 1:
            shown = ", ".join(
                f"{n}: {'(absent)' if v is missing else v!r}" for n, v in list(values.items())[:6]
            )
            raise UserError(
                f"row {row!r}: its members disagree on setting {key!r} ({shown}); "
                "rerun the odd ones with the row's settings or give them a row of their own"
            )


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings as one level of dotted keys: ``{"a": {"b": 1}}`` -> ``{"a.b": 1}``."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out
