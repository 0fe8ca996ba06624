"""How long ``deploy build`` takes to make the compiled NMPC (``nmpc/nmpc_compiled.so``): casadi
generating the sqpmethod + DAQP solver's C, then the C compiler building the shared library.

The project's ``compile_solver`` on one controller's ``nmpc.json`` (or the conf/ defaults), each
repeat with an empty library cache (``$VINET_NMPC_CACHE`` in a temporary folder): wall time, CPU
of this process (generation) and of the compiler, source and library sizes; the library must
load. CPU seconds compare across machines; the load average is recorded.

    python bench/bench_nmpc_compile.py --controllers out/demo_final/controllers --terrain m_mulch

Writes bench/results/nmpc_compile.json (provenance: commit, time, load, arguments, settings file).
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from unittest import mock

import _common as bc

MEDIANS = ("wall_s", "generate_cpu_s", "compiler_cpu_s")


def compile_once(settings, cc: str | None = None) -> dict:
    """One uncached ``compile_solver`` run: times, sizes, compiler; the library is loaded once."""
    from vinet_lightning.control.nmpc_compiled import CompiledNMPCSolver, compile_solver

    with tempfile.TemporaryDirectory(prefix="bench-nmpc-") as td:
        cache, out = Path(td) / "cache", Path(td) / "out"
        with mock.patch.dict(os.environ, {"VINET_NMPC_CACHE": str(cache)}):
            p0, c0 = time.process_time(), bc.cpu_s(own=False)
            cs, wall = bc.timed(compile_solver, settings, out, cc)
            own, child = time.process_time() - p0, bc.cpu_s(own=False) - c0
        CompiledNMPCSolver(cs.library)  # it loads (a fresh instance: a temporary file)
        return {
            "wall_s": round(wall, 3),
            "generate_cpu_s": round(own, 3),
            "compiler_cpu_s": round(child, 3),
            "source_bytes": cs.source.stat().st_size,
            "library_bytes": cs.library.stat().st_size,
            "compiler": cs.compiler,
            "compiler_version": cs.version,
            "flags": list(cs.flags),
        }


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, "bench/results/nmpc_compile.json")
    ap.add_argument("--controllers", help="a nav fit folder (else the conf/ defaults)")
    ap.add_argument("--terrain", help="with --controllers: whose nmpc.json")
    ap.add_argument("--cc", help="the C compiler (default $CC or cc)")
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args(argv)
    if bool(args.controllers) != bool(args.terrain):
        ap.error("give --controllers DIR with --terrain NAME, or neither (the defaults)")
    if args.repeats < 1:
        ap.error("--repeats: at least 1")

    from vinet_lightning.config import from_dict
    from vinet_lightning.control.nmpc import NMPCSettings
    from vinet_lightning.errors import UserError

    try:
        if args.controllers:
            path = Path(args.controllers) / args.terrain / "nmpc.json"
            if not path.is_file():
                raise UserError(f"{path}: missing; is {args.controllers} a nav fit folder?")
            settings = from_dict(NMPCSettings, json.loads(path.read_text("utf-8")), str(path))
            data = path
        else:
            settings, data = NMPCSettings(), None
        load_before = bc.loadavg()
        runs = []
        for i in range(args.repeats):
            runs.append(compile_once(settings, args.cc))
            bc.show(f"repeat {i + 1}", runs[-1])
    except UserError as exc:
        return bc.error(str(exc))
    res = {
        "settings": {"structure": list(settings.structure_key()), "qpsol": "daqp"},
        "runs": runs,
        "median": {k: statistics.median(r[k] for r in runs) for k in MEDIANS},
        "loadavg_before": load_before,
        "loadavg_after": bc.loadavg(),
        "nice": os.nice(0),
    }
    bc.write(args.out, res, args=args, data=data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
