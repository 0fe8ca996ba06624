"""Cost of validating the shipped sweep specs: a trial line parsed by the whole training CLI's
parser (``fit`` and its arguments, as sweep/validate.py did) against the ``fit`` subcommand's
parser alone (what it does now), line by line in turn, CPU seconds of this process.

    python bench/bench_spec_validation.py [--lines 4] [--specs smoke tune] [--out bench/results/bench_spec_validation.json]

For each sweeps/*.yaml (or each ``--specs`` name or path), its first ``--lines`` distinct trial
lines (all, with ``--lines 0``); both
parsers must give the same verdict on every line (None: it parses) and on a few broken lines
(unknown key, wrong type, missing --config file), or the bench stops. Load average recorded in
the provenance: on a shared machine the CPU times hold better than wall times, not perfectly.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "bench_spec_validation.json"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lines", type=int, default=4, help="lines per spec (0: all)")
    ap.add_argument("--specs", nargs="+", help="spec names or paths (default: every sweeps/*.yaml)")
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)

    from vinet_lightning.errors import UserError
    from vinet_lightning.lit.cli import build_parser, parse_check
    from vinet_lightning.provenance import write_result
    from vinet_lightning.sweep.spec import load_spec
    from vinet_lightning.sweep.validate import _parser, _trial_lines

    try:
        specs = {
            spec.path.stem: spec
            for spec in map(load_spec, args.specs or sorted((ROOT / "sweeps").glob("*.yaml")))
        }
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    whole, fit = build_parser(), _parser()
    per_spec: dict = {}
    t_whole, t_fit, total_lines = [], [], 0
    for name, spec in specs.items():
        lines = _trial_lines(spec, spec.profile)
        total_lines += len(lines)
        sample = lines if args.lines <= 0 else lines[: args.lines]
        if not sample:
            print(f"error: {spec.path}: no trial lines to time", file=sys.stderr)
            return 2
        a, b = [], []
        for _, line in sample:
            t = time.process_time()
            v_whole = parse_check(whole, ["fit", *line])
            a.append(time.process_time() - t)
            t = time.process_time()
            v_fit = parse_check(fit, line)
            b.append(time.process_time() - t)
            if v_whole != v_fit:
                raise SystemExit(f"{name}: the parsers disagree: {v_whole!r} vs {v_fit!r}")
        per_spec[name] = {
            "lines": len(lines),
            "timed": len(sample),
            "whole_cli_s_median": statistics.median(a),
            "fit_parser_s_median": statistics.median(b),
        }
        t_whole += a
        t_fit += b
        print(
            f"{name:18s} {len(lines):4d} lines; per line: whole CLI "
            f"{statistics.median(a):.3f} s, fit parser {statistics.median(b):.3f} s"
        )
    line = _trial_lines(next(iter(specs.values())), None)[0][1]
    broken = {
        "unknown key": [*line, "--model.net.shared_dimz", "3"],
        "wrong type": [*line, "--model.net.shared_dim", "wide"],
        "missing config": ["--config", "no_such_file.yaml", *line],
    }
    same_errors = {}
    for name, bad in broken.items():
        m_whole, m_fit = parse_check(whole, ["fit", *bad]), parse_check(fit, bad)
        if not m_whole or m_whole != m_fit:
            raise SystemExit(f"{name}: the parsers disagree: {m_whole!r} vs {m_fit!r}")
        same_errors[name] = m_fit
    res = {
        "what": "CPU s per trial-line parse, whole CLI parser vs fit parser (same verdicts)",
        "specs": per_spec,
        "lines_all_specs": total_lines,
        "whole_cli_s_median": statistics.median(t_whole),
        "fit_parser_s_median": statistics.median(t_fit),
        "ratio_median": statistics.median(t_whole) / statistics.median(t_fit),
        "same_errors": same_errors,
    }
    print(
        f"all specs: {total_lines} lines; median per line {res['whole_cli_s_median']:.3f} s "
        f"-> {res['fit_parser_s_median']:.3f} s ({res['ratio_median']:.1f}x)"
    )
    write_result(args.out, res, args=args, data=[spec.path for spec in specs.values()])
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
