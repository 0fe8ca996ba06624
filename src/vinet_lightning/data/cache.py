"""The sample cache: one entry per (log content hash, preprocessing fingerprint), built in parallel.

Layout: ``<cache_dir>/<config fingerprint>/<log hash>/{images,imu,index}.npy + meta.json``.
An entry is written into a temporary directory and renamed into place when complete (meta.json
last), so an interrupted prepare leaves nothing a rerun would trust. Content hashes are memoised
by (size, mtime, inode) in ``<cache_dir>/hashes.json``, so a rerun with nothing changed only
stats files.
"""

from __future__ import annotations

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
from vinet_lightning.data.reader import find_logs, log_files
from vinet_lightning.data.settings import PrepConfig
from vinet_lightning.errors import LogError, UserError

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

    @property
    def fingerprint(self) -> str:
        """Hash of the config and every log's content: names this exact set of samples."""
        h = hashlib.blake2b(self.config_fingerprint.encode(), digest_size=8)
        for e in sorted(self.entries, key=lambda e: e.digest):
            h.update(e.digest.encode())
        return h.hexdigest()


def _hash_file(path: Path) -> str:
    h = hashlib.blake2b(digest_size=16)
    with path.open("rb") as fh:
        while block := fh.read(1 << 22):
            h.update(block)
    return h.hexdigest()


def log_hash(log: Path, memo: dict[str, Any]) -> str:
    """Content hash of a log (all its files), using ``memo`` to skip unchanged files."""
    h = hashlib.blake2b(digest_size=12)
    for f in log_files(log):
        st = f.stat()
        key = str(f.resolve())
        stamp = [st.st_size, st.st_mtime_ns, st.st_ino]
        hit = memo.get(key)
        if not hit or hit[0] != stamp:
            memo[key] = hit = [stamp, _hash_file(f)]
        h.update(f.name.encode() + b"\0" + hit[1].encode())
    return h.hexdigest()


def _write_entry(log: str, cfg: PrepConfig, final: str) -> dict[str, Any]:
    """Worker: preprocess one log and write its entry atomically; returns the meta (or error)."""
    import warnings

    import cv2

    from vinet_lightning.data.samples import process_log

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
        np.save(tmp / "images.npy", s.images)
        np.save(tmp / "imu.npy", s.imu)
        np.save(tmp / "index.npy", s.index)
        with (tmp / "meta.json").open("w", encoding="utf-8") as fh:
            json.dump(meta, fh, indent=1)
            fh.flush()
            os.fsync(fh.fileno())
    return meta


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
) -> CacheSet:
    """Make sure every log of ``sources`` has a cache entry under ``cfg``; build missing ones.

    Logs are preprocessed in parallel processes (``workers``, default ``cfg.workers``). A log that
    cannot be used raises LogError naming it (after the others finished), unless ``skip_bad``.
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
    # hashlib releases the GIL on large blocks: threads hash several logs at once (each log's
    # files are distinct memo keys, so the shared dict is only ever written per key)
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max(1, workers or cfg.workers)) as pool:
        digests = dict(zip(logs, pool.map(lambda lg: log_hash(lg, memo), logs)))
    if json.dumps(memo, sort_keys=True) != n_memo:
        atomic_write_json(memo_path, memo)
    todo = [log for log in logs if not (root / digests[log] / "meta.json").is_file()]
    errors: list[str] = []
    if todo:
        errors = _run(todo, cfg, root, digests, workers or cfg.workers, progress)
    entries = []
    for log in logs:
        d = root / digests[log]
        if (d / "meta.json").is_file():
            meta = json.loads((d / "meta.json").read_text())
            entries.append(CacheEntry(log, digests[log], d, meta))
    if errors and not skip_bad:
        raise LogError("; ".join(errors) + " (pass --skip-bad to prepare the other logs anyway)")
    for e in errors:
        print(f"warning: skipped: {e}", file=sys.stderr)
    return CacheSet(entries, cfg.fingerprint(), root, built=len(todo) - len(errors))


def _run(todo: list[Path], cfg: PrepConfig, root: Path, digests: dict, workers: int,
         progress: bool) -> list[str]:  # fmt: skip
    from tqdm import tqdm

    errors = []
    bar = tqdm(total=len(todo), desc="prepare", unit="log", disable=not progress, leave=False)
    jobs = [(str(log), cfg, str(root / digests[log])) for log in todo]
    if workers <= 1 or len(todo) == 1:
        for job in jobs:
            meta = _write_entry(*job)
            if "error" in meta:
                errors.append(meta["error"])
            bar.update()
    else:
        import multiprocessing as mp

        import vinet_lightning.data.samples  # noqa: F401  (imported once, inherited by the forks)

        # fork: works from any script (no __main__ guard needed); the workers only use numpy,
        # scipy and OpenCV (single-threaded), not the parent's torch thread pools
        ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
        with ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=ctx) as ex:
            futs = [ex.submit(_write_entry, *job) for job in jobs]
            for fut in as_completed(futs):
                meta = fut.result()
                if "error" in meta:
                    errors.append(meta["error"])
                bar.update()
    bar.close()
    return errors
