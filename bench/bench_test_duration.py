"""How long some tests take: one pytest run of the given test files or node ids, as ``make test``
runs them (``-m "not slow"`` unless ``--marker`` says otherwise), timed from outside.

Records the run's wall time, the CPU time of pytest and everything it started (child processes:
the tests' own subprocesses included), each test's outcome and duration as pytest's JUnit XML
reports it (call plus setup and teardown), and the load average before and after: on a shared
machine the wall time is inflated by the other jobs, the CPU time much less.

    python bench/bench_test_duration.py tests/runtime/test_dds_node.py --out bench/results/test_duration_dds_node.json

Writes the result file with provenance (commit, time, load, arguments, the test files' hashes).
A failing test is recorded as such and makes the exit status 1.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import _common as bc

ROOT = bc.ROOT


def parse_junit(path: Path) -> list[dict]:
    """One row per test case of a JUnit XML file: id, outcome, seconds."""
    outcomes = {"failure": "failed", "error": "error", "skipped": "skipped"}
    return [
        {
            "test": f"{case.get('classname', '')}::{case.get('name', '')}",
            "outcome": next((o for t, o in outcomes.items() if case.find(t) is not None), "passed"),
            "seconds": round(float(case.get("time", 0.0)), 3),
        }
        for case in ET.parse(path).getroot().iter("testcase")
    ]


def run_tests(tests: list[str], marker: str | None) -> dict:
    """Run pytest once on ``tests``; wall and child CPU seconds, the per-test rows, exit code."""
    with tempfile.TemporaryDirectory(prefix="bench-tests-") as td:
        xml = Path(td) / "junit.xml"
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
        cmd += ["-m", marker] * bool(marker) + ["--junitxml", str(xml), *tests]
        load_before = bc.loadavg()
        c0 = bc.cpu_s(own=False)
        proc, wall = bc.timed(subprocess.run, cmd, cwd=ROOT, capture_output=True, text=True)
        cpu = bc.cpu_s(own=False) - c0
        rows = parse_junit(xml) if xml.is_file() else []
    return {
        "command": " ".join(["python", *cmd[1:]]).replace(str(xml), "JUNIT.xml"),
        "returncode": proc.returncode,
        "wall_s": round(wall, 2),
        "cpu_s": round(cpu, 2),
        "tests": rows,
        "passed": sum(r["outcome"] == "passed" for r in rows),
        "not_passed": [r["test"] for r in rows if r["outcome"] not in ("passed", "skipped")],
        "summary": (proc.stdout.strip().splitlines() or [""])[-1],
        "loadavg_before": load_before,
        "loadavg_after": bc.loadavg(),
        "nice": os.nice(0),
    }


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__)
    ap.add_argument("tests", nargs="+", help="test files or node ids (relative to the repo)")
    ap.add_argument("--marker", default="not slow", help="pytest -m (as make test; '' for all)")
    ap.add_argument("--out", required=True, help="bench/results/test_duration_<name>.json")
    args = ap.parse_args(argv)
    missing = [t for t in args.tests if not (ROOT / t.split("::")[0]).is_file()]
    if missing:
        return bc.error(f"no such test file: {', '.join(missing)}")

    res = run_tests(args.tests, args.marker or None)
    for r in res["tests"]:
        print(f"  {r['outcome']:<7} {r['seconds']:>8.2f} s  {r['test']}")
    bc.show(
        res["summary"], {k: res[k] for k in ("wall_s", "cpu_s", "loadavg_before", "loadavg_after")}
    )
    files = sorted({ROOT / t.split("::")[0] for t in args.tests})
    bc.write(args.out, res, args=args, data=files)
    return 0 if res["returncode"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
