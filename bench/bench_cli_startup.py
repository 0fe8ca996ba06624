"""Start-up cost of each command line's ``--help``: import time and which heavy packages load.

Runs ``python -X importtime -m vinet_lightning.<pkg> --help`` ``--repeats`` times per package (in
a fresh process each), and records the median and the minimum wall time and total import time
(the sum of the top-level modules' cumulative times that ``-X importtime`` prints), the project
modules imported and whether torch, casadi, lightning, mlflow, optuna, matplotlib or numpy were
among them; the probes time the imports a command makes once parsed. Used to decide which
imports of a ``__main__.py`` may sit at module level, and whether a lazy package face pays.

    python bench/bench_cli_startup.py --label after [--packages nav sim runtime] [--repeats 5]
    git archive 6e0675c | tar -x -C /tmp/base    # the tree before, measured the same way:
    python bench/bench_cli_startup.py --label before --src /tmp/base/src --commit 6e0675c
    python bench/bench_cli_startup.py --label after --baseline-src /tmp/base/src \\
        --baseline-commit 6e0675c     # both trees alternating: the one comparison to quote

Writes bench/results/cli_startup_<label>.json (with provenance: the load average is in it, and
on a loaded machine every time is inflated).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HEAVY = ("torch", "casadi", "lightning", "mlflow", "optuna", "matplotlib", "numpy", "scipy")
PACKAGES = ("nav", "sim", "runtime", "sweep", "registry", "deploy", "data")
# what a command imports once parsed (deferred in __main__.py when it costs more than --help):
# the nav commands, the runtime's modules navigate --bundle adds, VINet's predictor (torch)
PROBES = {
    "nav.commands": ["vinet_lightning.nav.commands"],
    "nav.navigate": ["vinet_lightning.nav.navigate"],
    "nav.navigate+runtime": [
        "vinet_lightning.nav.navigate",
        "vinet_lightning.runtime.robot_bundle",
        "vinet_lightning.runtime.sim_driver",
    ],
    "nav.navigate+vinet_predictor": [
        "vinet_lightning.nav.navigate",
        "vinet_lightning.nav.vinet_predictor",
    ],
    "sim.commands": ["vinet_lightning.sim.commands"],
    "runtime.commands": ["vinet_lightning.runtime.commands"],
    # what the lazy face of vinet_lightning.data (VINetDataModule) saves its other importers
    "data.labels": ["vinet_lightning.data.labels"],
    "data.datamodule": ["vinet_lightning.data.datamodule"],
}


def _one(pkg: str, src: str | None, imports: list[str] | None = None) -> tuple:
    """(wall s, total import s, names of every imported module) of one --help (or of
    ``import <imports>``)."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    if src:  # another tree's package first on the path (e.g. `git archive <commit>` unpacked)
        env["PYTHONPATH"] = src
    t0 = time.perf_counter()
    res = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", f"import {', '.join(imports)}"]
        if imports
        else [sys.executable, "-X", "importtime", "-m", f"vinet_lightning.{pkg}", "--help"],
        capture_output=True,
        text=True,
        env=env,
    )
    if res.returncode != 0:
        tail = res.stderr.strip().splitlines()[-1:]
        raise SystemExit(f"{pkg} --help failed (exit {res.returncode}): {tail}")
    wall = time.perf_counter() - t0
    total_us, modules = 0, set()
    for line in res.stderr.splitlines():
        if not line.startswith("import time:") or "cumulative" in line:
            continue
        _, cum, name = line[len("import time:") :].split("|")
        modules.add(name.strip())
        if not name.startswith("  "):  # top level: one space; nested imports are indented more
            total_us += int(cum)
    return wall, total_us / 1e6, modules


def _summary(runs: list[tuple[float, float, set[str]]]) -> dict:
    mods = runs[-1][2]
    return {
        "wall_s_median": round(statistics.median(r[0] for r in runs), 3),
        "import_s_median": round(statistics.median(r[1] for r in runs), 3),
        # on a shared machine the minimum over repeats is the figure least inflated by load
        "wall_s_min": round(min(r[0] for r in runs), 3),
        "import_s_min": round(min(r[1] for r in runs), 3),
        "wall_s_all": [round(r[0], 3) for r in runs],
        "heavy_imported": sorted(h for h in HEAVY if h in mods),
        "project_modules": sorted(m for m in mods if m.startswith("vinet_lightning")),
    }


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--label", required=True, help="result name: cli_startup_<label>.json")
    ap.add_argument("--packages", nargs="+", default=list(PACKAGES))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--src",
        default=None,
        help="measure the package under this src/ folder instead (a commit's tree: "
        "`git archive <commit> | tar -x -C DIR`, then DIR/src); record its commit with --commit",
    )
    ap.add_argument("--commit", default=None, help="with --src: the commit that tree is")
    ap.add_argument(
        "--baseline-src",
        default=None,
        help="also measure this src/ folder, alternating with the tree measured (same load for "
        "both: compare only within one result file); its commit: --baseline-commit",
    )
    ap.add_argument("--baseline-commit", default=None)
    ap.add_argument("--probes", nargs="*", default=list(PROBES), help="import sets of PROBES")
    ap.add_argument("--out-dir", default=str(Path(__file__).parent / "results"))
    args = ap.parse_args()

    from vinet_lightning.provenance import write_result

    out: dict[str, dict] = {}
    base: dict[str, dict] = {}
    for pkg in args.packages:
        runs, bruns = [], []
        for _ in range(args.repeats):
            runs.append(_one(pkg, args.src))
            if args.baseline_src:
                bruns.append(_one(pkg, args.baseline_src))
        out[pkg] = _summary(runs)
        line = (
            f"{pkg:<9} wall {out[pkg]['wall_s_median']:.3f} s  imports "
            f"{out[pkg]['import_s_median']:.3f} s  heavy: {', '.join(out[pkg]['heavy_imported'])}"
            f"  project modules: {len(out[pkg]['project_modules'])}"
        )
        if bruns:
            base[pkg] = _summary(bruns)
            line += (
                f"   | baseline wall {base[pkg]['wall_s_median']:.3f} s imports "
                f"{base[pkg]['import_s_median']:.3f} s heavy: "
                f"{', '.join(base[pkg]['heavy_imported'])}"
            )
        print(line)
    probes: dict[str, dict] = {}
    bprobes: dict[str, dict] = {}
    for name in args.probes:
        runs, bruns = [], []
        for _ in range(args.repeats):
            runs.append(_one(name, args.src, PROBES[name]))
            if args.baseline_src:
                bruns.append(_one(name, args.baseline_src, PROBES[name]))
        probes[name] = _summary(runs)
        line = (
            f"import {name:<28} {probes[name]['import_s_median']:.3f} s  heavy: "
            f"{', '.join(probes[name]['heavy_imported'])}"
        )
        if bruns:
            bprobes[name] = _summary(bruns)
            line += f"   | baseline {bprobes[name]['import_s_median']:.3f} s"
        print(line)
    path = Path(args.out_dir) / f"cli_startup_{args.label}.json"
    res = {"label": args.label, "repeats": args.repeats, "packages": out, "probes": probes}
    if base:
        res["baseline"] = {
            "src": args.baseline_src,
            "commit": args.baseline_commit,
            "packages": base,
            "probes": bprobes,
        }
    write_result(path, res, args=args)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
