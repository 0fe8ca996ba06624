"""`make demo`'s wall time, per step and in total (the README's aim: under 10 minutes here).

Runs ``make demo DEMO=<dir>`` (the setup check included), stamps every output line with the time
it arrived, and writes bench/results/demo_time.json with provenance: each of the ten steps'
seconds (from its ``== k/10`` line to the next), the total, the load average before and after,
and the demo's headline figures as printed (known-terrain val/acc from the promotion check,
unknown-terrain test/acc, its majority baseline, balanced accuracy and navigation regret). Run it
on an otherwise idle machine: the figure is only meaningful alone.

    python bench/bench_demo.py --demo out/demo_bench
    python bench/bench_demo.py --from-log /tmp/demo.log   # a log of `make demo` with
                                                          # "HH:MM:SS " before each line
"""

from __future__ import annotations

import datetime as dt
import re
import subprocess
import sys
import time
from pathlib import Path

import _common as bc

ROOT = bc.ROOT
AIM_S = 600.0
_STEP = re.compile(r"== (\d+)/10 (.*)")
_FIGURES = {
    "val_acc": re.compile(r"\[ ok \] val/acc >= [0-9.]+: ([0-9.]+)"),
    "test_acc_unknown": re.compile(r"│\s+test/acc_unknown\s+│\s+([0-9.]+)"),
    "test_majority_baseline": re.compile(r"│\s+test/majority_baseline\s+│\s+([0-9.]+)"),
    "test_balanced_acc": re.compile(r"│\s+test/balanced_acc\s+│\s+([0-9.]+)"),
    "test_regret": re.compile(r"│\s+test/regret\s+│\s+([0-9.]+)"),
}


def summarise(lines: list[tuple[float, str]], t_start: float, t_end: float) -> dict:
    """Per-step seconds and the figures from (arrival time s, line) pairs."""
    marks = []
    for t, line in lines:
        m = _STEP.search(line)
        if m and (not marks or marks[-1][0] != int(m.group(1))):
            marks.append((int(m.group(1)), m.group(2).split(":")[0].strip(), t))
    steps = []
    for i, (k, name, t) in enumerate(marks):
        t_next = marks[i + 1][2] if i + 1 < len(marks) else t_end
        steps.append({"step": k, "name": name, "seconds": round(t_next - t, 1)})
    found = {
        k: next((m for _, ln in lines if (m := rx.search(ln))), None) for k, rx in _FIGURES.items()
    }
    figures = {k: float(m.group(1)) for k, m in found.items() if m}
    total = t_end - t_start
    return {
        "total_s": round(total, 1),
        "setup_s": round(marks[0][2] - t_start, 1) if marks else None,
        "steps": steps,
        "figures": figures,
        "aim_s": AIM_S,
        "aim_met": total <= AIM_S,
    }


def _from_log(path: Path) -> tuple[list[tuple[float, str]], float, float]:
    """Lines of a log stamped ``HH:MM:SS `` (one day; the last line's time ends the run)."""
    out = []
    for raw in path.read_text(errors="replace").replace("\r", "\n").splitlines():
        m = re.match(r"(\d\d):(\d\d):(\d\d) (.*)", raw)
        if m:
            h, mi, s = (int(m.group(i)) for i in (1, 2, 3))
            out.append((h * 3600 + mi * 60 + s, m.group(4)))
    if not out:
        raise SystemExit(f"error: {path}: no line starts with HH:MM:SS")
    return out, out[0][0], out[-1][0]


def main() -> int:
    ap = bc.parser(__doc__, "bench/results/demo_time.json")
    ap.add_argument("--demo", default="out/demo_bench", help="the DEMO folder (overwritten)")
    ap.add_argument("--from-log", type=Path, help="summarise a stamped log instead of running")
    args = ap.parse_args()

    load_before = bc.loadavg()
    if args.from_log:
        lines, t0, t1 = _from_log(args.from_log)
        how = f"summarised from {args.from_log} (a `make demo` run with stamped lines)"
    else:
        lines, t0 = [], time.monotonic()
        cmd = ["make", "demo", f"DEMO={args.demo}"]
        pipe = dict(stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
        with subprocess.Popen(cmd, cwd=ROOT, **pipe) as proc:
            for line in proc.stdout:
                lines.append((time.monotonic(), line.rstrip("\n")))
                sys.stdout.write(f"{dt.datetime.now():%H:%M:%S} {line}")
        t1 = time.monotonic()
        if proc.returncode:
            print(f"error: `{' '.join(cmd)}` exited with {proc.returncode}", file=sys.stderr)
            return proc.returncode
        how = f"`make demo DEMO={args.demo}`, run by this script"
    result = summarise(lines, t0, t1)
    result.update(how=how, loadavg_before=load_before, loadavg_after=bc.loadavg())
    for s in result["steps"]:
        print(f"  {s['step']:>2}/10 {s['seconds']:7.1f} s  {s['name']}")
    bc.show("total", {k: result[k] for k in ("total_s", "aim_s", "aim_met", "figures")})
    bc.write(args.out, result, args=vars(args))
    return 0


if __name__ == "__main__":
    sys.exit(main())
