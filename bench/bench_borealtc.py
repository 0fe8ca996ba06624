"""Time the BorealTC import (both layouts) and the cache build of its 5 s partitions.

Writes ``bench/results/borealtc_import.json`` (with provenance). The protocol itself (training,
the nested model selection, the report) runs through LightningCLI and sweep specs:
sweeps/borealtc_nested_inner.yaml, sweeps/borealtc_nested.yaml, sweeps/borealtc_svm.yaml and
``python -m vinet_lightning.sweep.analysis borealtc`` (``make borealtc``).

    python bench/bench_borealtc.py [import] [--src ../shared/data/borealtc] [--workers 2]
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import _common as bc
from vinet_lightning.data.cache import build_cache
from vinet_lightning.logs.importers.borealtc import import_borealtc
from vinet_lightning.preprocess.settings import load_prep_config

ROOT = bc.ROOT
PREP = ROOT / "conf" / "data" / "borealtc.yaml"  # the published protocol's preprocessing
MOVED = {  # the script's former subcommands -> where they are now
    "run": "python -m vinet_lightning.sweep run borealtc (the fixed grid) or borealtc_svm",
    "nested": "python -m vinet_lightning.sweep run borealtc_nested_inner, then borealtc_nested",
    "report": "python -m vinet_lightning.sweep.analysis borealtc [--out DIR] [--export]",
}


def time_import(src: Path, workers: int) -> dict:
    """The import of whole runs and of 5 s partitions, and the partitions' cache build (s)."""
    out: dict = {"src": str(src)}
    with tempfile.TemporaryDirectory() as tmp:
        res = import_borealtc(src, Path(tmp) / "runs", progress=False)
        out["import_runs_s"] = round(res.seconds, 2)
        out["runs"] = res.runs
        res = import_borealtc(src, Path(tmp) / "parts", partition_s=5.0, progress=False)
        out["import_partitions_s"] = round(res.seconds, 2)
        out["partitions"] = len(res.written)
        cfg = load_prep_config(PREP, cache_dir=str(Path(tmp) / "cache"), workers=workers)
        cs, seconds = bc.timed(build_cache, [str(Path(tmp) / "parts")], cfg, progress=False)
        out["cache_partitions_s"] = round(seconds, 2)
        out["windows"] = int(sum(int(e.meta["samples"]) for e in cs.entries))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, bc.RESULTS / "borealtc_import.json")
    ap.add_argument("cmd", nargs="?", default="import", choices=["import", *MOVED])
    ap.add_argument("--src", type=Path, default=ROOT.parent / "shared" / "data" / "borealtc")
    ap.add_argument("--workers", type=int, default=2, help="cache-building processes")
    args, rest = ap.parse_known_args(argv)
    if args.cmd in MOVED:
        print(f"bench_borealtc.py {args.cmd}: moved; use {MOVED[args.cmd]}", file=sys.stderr)
        return 2
    if rest:
        ap.error(f"unrecognized arguments: {' '.join(rest)}")
    if not args.src.is_dir():
        print(f"bench_borealtc: no dataset at {args.src}; nothing to time")
        return 0
    out = time_import(args.src, args.workers)
    for k, v in out.items():
        print(f"{k:>22}: {v}")
    bc.write(args.out, out, args=args, data=args.src)
    return 0


if __name__ == "__main__":
    sys.exit(main())
