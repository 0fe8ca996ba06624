"""What the bench scripts share: the parser, the load average, CPU seconds, summaries of repeated
timings, an error line, and writing the result file with its provenance
(:func:`vinet_lightning.provenance.write_result`). Not a benchmark itself (no ``bench_`` prefix:
``make bench`` does not run it); a script imports it as ``import _common as bc`` (bench/ is the
script's directory, so on ``sys.path``)."""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.provenance import write_result

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"


def parser(doc: str | None, out: str | os.PathLike[str] | None = None) -> argparse.ArgumentParser:
    """The script's parser, its docstring as the help; with ``out``, ``--out`` defaults to it."""
    ap = argparse.ArgumentParser(
        description=doc, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    if out is not None:
        ap.add_argument("--out", default=str(out), help="the result file (JSON)")
    return ap


def loadavg() -> list[float]:
    """The 1, 5 and 15 minute load averages, rounded (empty where the OS has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def cpu_s(own: bool = True, children: bool = True) -> float:
    """User + system CPU seconds of this process and/or its waited-for child processes."""
    who = [resource.RUSAGE_SELF] * own + [resource.RUSAGE_CHILDREN] * children
    return sum(ru.ru_utime + ru.ru_stime for ru in map(resource.getrusage, who))


def timed(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, float]:
    """``fn(*args, **kwargs)`` and the wall seconds it took."""
    t0 = time.perf_counter()
    value = fn(*args, **kwargs)
    return value, time.perf_counter() - t0


def timed_cpu(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, float, float]:
    """``fn(*args, **kwargs)``, its wall seconds and the CPU seconds of this process and of the
    child processes it waited for meanwhile."""
    c0 = cpu_s()
    value, wall = timed(fn, *args, **kwargs)
    return value, wall, cpu_s() - c0


def repeat(fn: Callable[..., Any], n: int, *args: Any, warmup: int = 0) -> list[float]:
    """The wall seconds of each of ``n`` calls ``fn(*args)``, after ``warmup`` untimed ones."""
    for _ in range(warmup):
        fn(*args)
    return [timed(fn, *args)[1] for _ in range(n)]


def best_of(fn: Callable[..., Any], repeats: int, inner: int = 1, args: tuple = ()) -> float:
    """The best, over ``repeats``, of the mean seconds per call of ``inner`` calls of
    ``fn(*args)``."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn(*args)
        best = min(best, (time.perf_counter() - t0) / inner)
    return best


def ms(seconds: Iterable[float], keys: Iterable[str], digits: int = 4) -> dict[str, float]:
    """``{key_ms: milliseconds}`` of a timing list for ``keys`` among median, mean, max and
    ``p<q>`` (numpy's ``q``-th percentile); ``steps`` or ``n``: how many timings."""
    a = 1e3 * np.asarray(list(seconds), dtype=float)
    named = {"median": np.median, "mean": np.mean, "max": np.max}
    out: dict[str, float] = {}
    for key in keys:
        if key in ("steps", "n"):
            out[key] = len(a)
        else:
            v = named[key](a) if key in named else np.percentile(a, float(key[1:]))
            out[f"{key}_ms"] = round(float(v), digits)
    return out


def file_sizes(root: str | os.PathLike[str]) -> dict[str, int]:
    """``{path relative to root: bytes}`` of every file under ``root``, sorted by path."""
    root = Path(root)
    files = sorted(p for p in root.rglob("*") if p.is_file())
    return {p.relative_to(root).as_posix(): p.stat().st_size for p in files}


def command() -> str:
    """The command line that ran the script, as ``python bench/...``."""
    return " ".join(["python", *sys.argv])


def error(message: str) -> int:
    """Print ``error: message`` on stderr; the exit status of a refused input (2)."""
    print(f"error: {message}", file=sys.stderr)
    return 2


def show(label: str, figures: dict) -> None:
    """Print one line, ``label: key value, key value, ...`` (flushed: runs are long)."""
    print(f"{label}: " + ", ".join(f"{k} {v}" for k, v in figures.items()), flush=True)


def write(out: str | os.PathLike[str], result: dict, **provenance: Any) -> Path:
    """Write ``result`` with its provenance (``args``, ``seed``, ``data``) and say where."""
    path = write_result(out, result, **provenance)
    print(f"wrote {path}")
    return path
