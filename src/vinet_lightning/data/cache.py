"""The sample cache: one entry per (log content hash, preprocessing fingerprint), built in parallel.

Layout: ``<cache_dir>/<config fingerprint>/<log hash>/{images,imu,index}.npy + meta.json``.
An entry is written into a temporary directory and renamed into place when complete (meta.json
last), so an interrupted prepare leaves nothing a rerun would trust. Nothing is fsync'd (one
fsync cost ~0.1 s per entry, a third of a log's preprocessing): instead meta.json records the
byte size of each array file, and an entry is trusted only when its meta.json parses and every
size matches, so files a power loss left empty or short are rebuilt. Content hashes are memoised
by (size, mtime, inode) in ``<cache_dir>/hashes.json``, so a rerun with nothing changed only
stats files.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import sys
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.atomic import atomic_path, atomic_write_json
from vinet_lightning.errors import LogError, UserError
from vinet_lightning.logs.reader import find_logs, log_files
from vinet_lightning.preprocess.settings import PrepConfig

__all__ = ["CacheEntry", "CacheSet", "build_cache", "log_hash"]


@dataclass
class CacheEntry:
    """One log's cached samples (arrays opened memory-mapped on demand)."""

    log: Path
    digest: str
    dir: Path
    meta: dict[str, Any]

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(images, imu, index) memory-mapped read-only."""
        return tuple(
            np.load(self.dir / f"{k}.npy", mmap_mode="r") for k in ("images", "imu", "index")
        )


@dataclass
class CacheSet:
    """The entries of a set of logs under one preprocessing config."""

    entries: list[CacheEntry]
    config_fingerprint: str
    root: Path
    built: int = 0  # entries (re)built by this call
    # log -> the warnings (lost byte ranges, ...) of the entries built by this call that have any
    new_warnings: dict[str, list[str]] = dataclasses.field(default_factory=dict)

    def damage_summary(self, first: int = 3) -> str | None:
        """One message: how many entries built now hold warnings, the first ``first`` of them,
        and the file with the full list; None when nothing built now has any."""
        if not self.new_warnings:
            return None
        ws = [w for log in sorted(self.new_warnings) for w in self.new_warnings[log]]
        shown = "".join(f"\n  {w}" for w in ws[:first])
        more = f"\n  ... {len(ws) - first} more" if len(ws) > first else ""
        return (
            f"{len(self.new_warnings)} of the {self.built} cache entries built now come from "
            f"damaged or incomplete logs ({len(ws)} warnings: lost data is left out of the "
            f"samples):{shown}{more}\n  full list: {self.root / WARNINGS_FILE}"
        )

    @property
    def fingerprint(self) -> str:
        """Hash of the config and every log's content: names this exact set of samples."""
        h = hashlib.blake2b(self.config_fingerprint.encode(), digest_size=8)
        for e in sorted(self.entries, key=lambda e: e.digest):
            h.update(e.digest.encode())
        return h.hexdigest()


ARRAYS = ("images", "imu", "index")  # the array files of an entry, <name>.npy
WARNINGS_FILE = "warnings.json"  # log -> its entry's warnings, for every entry that has any


def _hash_file(path: Path) -> str:
    h = hashlib.blake2b(digest_size=16)
    with path.open("rb") as fh:
        while block := fh.read(1 << 22):
            h.update(block)
    return h.hexdigest()


def log_hash(log: Path, memo: dict[str, Any], compute: bool = True) -> str | None:
    """Content hash of a log (all its files), using ``memo`` to skip unchanged files (adding
    the files it hashes); with ``compute=False`` None instead of hashing a file."""
    h = hashlib.blake2b(digest_size=12)
    for f in log_files(log):
        st = f.stat()
        key = str(f.resolve())
        stamp = [st.st_size, st.st_mtime_ns, st.st_ino]
        hit = memo.get(key)
        if not hit or hit[0] != stamp:
            if not compute:
                return None
            memo[key] = hit = [stamp, _hash_file(f)]
        h.update(f.name.encode() + b"\0" + hit[1].encode())
    return h.hexdigest()


def _write_entry(log: str, cfg: PrepConfig, final: str) -> dict[str, Any]:
    """Worker: preprocess one log and write its entry atomically; returns the meta (or error)."""
    import warnings

    import cv2

    from vinet_lightning.preprocess.samples import process_log

    cv2.setNumThreads(1)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # recorded in meta["warnings"] instead
            s = process_log(Path(log), cfg)
    except UserError as exc:
        return {"error": str(exc)}
    meta = {
        "log": log,
        "samples": len(s.index),
        "frames": s.frames,
        "dropped": s.dropped,
        "examples": s.examples,
        "info": s.info,
        "warnings": s.warnings,
        "terrain_counts": {
            t: int(n) for t, n in zip(*np.unique(s.index["terrain"], return_counts=True))
        },
    }
    with atomic_path(final) as tmp:
        tmp.mkdir(parents=True)
        for name, arr in zip(ARRAYS, (s.images, s.imu, s.index)):
            np.save(tmp / f"{name}.npy", arr)
        meta["bytes"] = {name: (tmp / f"{name}.npy").stat().st_size for name in ARRAYS}
        with (tmp / "meta.json").open("w", encoding="utf-8") as fh:
            json.dump(meta, fh, indent=1)
    return meta


def _complete_meta(d: Path) -> dict[str, Any] | None:
    """The meta of a complete entry folder, None when it is missing or not to be trusted
    (unreadable meta.json, an array file missing or of another size than recorded)."""
    try:
        meta = json.loads((d / "meta.json").read_text(encoding="utf-8"))
        sizes = meta.get("bytes")
        if sizes is None:  # written (fsync'd) before sizes were recorded: trusted as it was
            return meta if all((d / f"{k}.npy").is_file() for k in ARRAYS) else None
        if all((d / f"{k}.npy").stat().st_size == sizes[k] for k in ARRAYS):
            return meta
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return None


def _clean_stale(root: Path) -> None:
    """Remove temporary entries left by a killed prepare (their process no longer exists)."""
    for tmp in root.glob(".*.tmp-*"):
        try:
            pid = int(tmp.name.rsplit("-", 1)[1])
            os.kill(pid, 0)
        except (ValueError, ProcessLookupError):
            shutil.rmtree(tmp, ignore_errors=True)
        except PermissionError:
            pass


def build_cache(
    sources: str | Path | Iterable[str | Path],
    cfg: PrepConfig,
    *,
    workers: int | None = None,
    progress: bool = True,
    skip_bad: bool = False,
    report: bool = True,
) -> CacheSet:
    """Make sure every log of ``sources`` has a cache entry under ``cfg``; build missing ones.

    Logs are preprocessed in parallel processes (``workers``, default ``cfg.workers``). A log that
    cannot be used raises LogError naming it (after the others finished), unless ``skip_bad``.
    With ``report``, the entries built now from damaged logs are printed to stderr (count, the
    first warnings, and ``<cache>/warnings.json``, the full list): ``prepare``, ``fit`` and
    ``test`` all build through here.
    """
    logs = find_logs(sources)
    base = Path(cfg.cache_dir)
    root = base / cfg.fingerprint()
    root.mkdir(parents=True, exist_ok=True)
    _clean_stale(root)
    cfg_file = root / "config.json"
    if not cfg_file.exists():
        import dataclasses

        atomic_write_json(cfg_file, dataclasses.asdict(cfg))
    memo_path = base / "hashes.json"
    try:
        memo = json.loads(memo_path.read_text()) if memo_path.exists() else {}
    except (OSError, json.JSONDecodeError):
        memo = {}
    n_memo = json.dumps(memo, sort_keys=True)
    nw = max(1, workers or cfg.workers)
    digests = {lg: d for lg in logs if (d := log_hash(lg, memo, compute=False)) is not None}
    unhashed = [lg for lg in logs if lg not in digests]
    if unhashed and nw == 1:
        digests.update((lg, log_hash(lg, memo)) for lg in unhashed)
        unhashed = []
    metas = {lg: _complete_meta(root / d) for lg, d in digests.items()}
    # logs never hashed go to the workers whole (hash, then build unless the entry exists), so
    # hashing overlaps preprocessing instead of holding the workers back
    jobs = [
        (_write_entry, (str(lg), cfg, str(root / digests[lg])))
        for lg in logs
        if lg in digests and metas[lg] is None
    ]
    jobs += [(_hash_and_write, (str(lg), cfg, str(root))) for lg in unhashed]
    results = _run(jobs, nw, progress) if jobs else []
    errors, built, new_warnings = [], 0, {}
    for res in results:
        if "digest" in res:  # a hash job: its digest and memo lines, then what it built
            digests[Path(res["log"])] = res["digest"]
            memo.update(res["memo"])
            res = res["result"]
        if res is None:
            continue
        if "error" in res:
            errors.append(res["error"])
        else:
            built += 1
            if res.get("warnings"):
                new_warnings[res["log"]] = list(res["warnings"])
    if new_warnings:
        _record_warnings(root, new_warnings)
    if json.dumps(memo, sort_keys=True) != n_memo:
        atomic_write_json(memo_path, memo)
    entries = []
    for log in logs:
        d = root / digests[log]
        meta = metas.get(log) or _complete_meta(d)
        if meta is not None:
            entries.append(CacheEntry(log, digests[log], d, meta))
    if errors and not skip_bad:
        raise LogError("; ".join(errors) + " (pass --skip-bad to prepare the other logs anyway)")
    for e in errors:
        print(f"warning: skipped: {e}", file=sys.stderr)
    cs = CacheSet(entries, cfg.fingerprint(), root, built=built, new_warnings=new_warnings)
    if report and (msg := cs.damage_summary()):
        print(f"warning: {msg}", file=sys.stderr)
    return cs


def _record_warnings(root: Path, new: dict[str, list[str]]) -> None:
    """Merge the warnings of entries built now into ``root/warnings.json`` (atomically)."""
    path = root / WARNINGS_FILE
    try:
        known = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
    except (OSError, ValueError):
        known = {}
    known.update(new)
    atomic_write_json(path, dict(sorted(known.items())))


def _hash_and_write(log: str, cfg: PrepConfig, root: str) -> dict[str, Any]:
    """Worker: hash a log not in the memo; build its entry unless one exists already."""
    memo: dict[str, Any] = {}
    digest = log_hash(Path(log), memo)
    final = Path(root) / digest
    done = _complete_meta(final) is not None
    return {
        "log": log,
        "digest": digest,
        "memo": memo,
        "result": None if done else _write_entry(log, cfg, str(final)),
    }


def _run(jobs: list[tuple[Any, tuple]], workers: int, progress: bool) -> list[dict[str, Any]]:
    """Run (function, args) jobs, in ``workers`` processes when more than one; their results."""
    from tqdm import tqdm

    out = []
    bar = tqdm(total=len(jobs), desc="prepare", unit="log", disable=not progress, leave=False)
    if workers <= 1 or len(jobs) == 1:
        for fn, args in jobs:
            out.append(fn(*args))
            bar.update()
    else:
        import multiprocessing as mp

        import vinet_lightning.preprocess.samples  # noqa: F401  (imported once, inherited by the forks)

        # fork: works from any script (no __main__ guard needed); the workers only use numpy,
        # scipy and OpenCV (single-threaded), not the parent's torch thread pools
        ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx) as ex:
            futs = [ex.submit(fn, *args) for fn, args in jobs]
            for fut in as_completed(futs):
                out.append(fut.result())
                bar.update()
    bar.close()
    return out
