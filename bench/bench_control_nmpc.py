"""NMPC solve time per step over closed-loop runs: sqpmethod (qpOASES, the default) against
sqpmethod+qrqp, ipopt and the compiled solver (casadi-generated C of sqpmethod + DAQP, what a
bundle ships) on the same problems: each step of the closed loop (simulator field_<terrain>,
the terrain's GP) is recorded with its warm start and replayed through the other solvers.

    python bench/bench_control_nmpc.py                          # controllers from out/controllers
    python bench/bench_control_nmpc.py --controllers out/demo/controllers --terrain mulch

Median / p99 / max per step (ms, wall and thread CPU), ratios to qpOASES, max differences of u
and of whole plans; the compiled row counts the steps it convexified and those it fell back to
the portable solver on. Writes bench/results/bench_control_nmpc.json, with the load average.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import _common as bc


def _stats(times_s, cpu_s=None) -> dict:
    """Per-step wall figures (ms); with ``cpu_s``, the steps' CPU median and p99 too."""
    out = bc.ms(times_s, ("steps", "median", "p99", "max", "mean"))
    if cpu_s is not None:
        c = bc.ms(cpu_s, ("median", "p99"))
        out.update(cpu_median_ms=c["median_ms"], cpu_p99_ms=c["p99_ms"])
    return out


class Recorder:
    """Wraps NMPC.step to remember every problem (inputs and warm-start state) it was given."""

    def __init__(self, nmpc) -> None:
        self.nmpc, self.problems = nmpc, []
        self._step = nmpc.step
        nmpc.step = self

    def __call__(self, x0, x_ref, u_ref=None):
        n = self.nmpc
        plan = None if n._plan is None else n._plan.copy()
        self.problems.append(
            (np.array(x0), np.array(x_ref), np.array(u_ref), plan, n._plan_age, n._u_prev.copy())
        )
        return self._step(x0, x_ref, u_ref)


def replay(problems, settings, name: str, compiled=None) -> dict:
    """Solve the recorded problems with another solver (or the ``compiled`` one) from the same
    warm start: per step its wall and CPU times, u, plan (NaN when not ok), whether the
    compiled library took its convexified solver and whether it fell back to the portable one."""
    from vinet_lightning.control.nmpc import NMPC

    nmpc = NMPC(settings, name=name).setup()
    if compiled is not None:
        nmpc.use_compiled(compiled)
    out: dict[str, list] = {k: [] for k in ("times", "cpu", "u", "plan", "fallback", "convexified")}
    nan_plan = np.full((settings.horizon, 2), np.nan)
    for x0, x_ref, u_ref, plan, age, u_prev in problems:
        nmpc._plan, nmpc._plan_age, nmpc._u_prev = plan, age, u_prev
        fb, cvx = nmpc.faults.compiled_fallback, getattr(compiled, "convexified", 0)
        c0 = time.thread_time()
        res = nmpc.step(x0, x_ref, u_ref)
        out["cpu"].append(time.thread_time() - c0)  # CPU time: other processes cannot inflate it
        out["times"].append(nmpc.solve_times[-1])
        out["u"].append(res.u)
        out["plan"].append(res.plan if res.status == "ok" else nan_plan)
        out["fallback"].append(nmpc.faults.compiled_fallback > fb)
        out["convexified"].append(getattr(compiled, "convexified", 0) > cvx)
    return {k: np.asarray(v) for k, v in out.items()}


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, bc.RESULTS / "bench_control_nmpc.json")
    ap.add_argument("--controllers", default="out/controllers", help="bundles from `nav fit`")
    ap.add_argument("--terrain", default="mulch", help="controller and field terrain")
    ap.add_argument("--references", nargs="+", default=["circle", "figure_eight", "lane_change"])
    ap.add_argument("--no-compiled", action="store_true", help="skip the compiled solver")
    ap.add_argument(
        "--skip", nargs="*", default=[], choices=["qrqp", "ipopt"], help="replays to leave out"
    )
    ap.add_argument("--cc", help="C compiler for the compiled solver (default $CC, else cc)")
    args = ap.parse_args(argv)

    from vinet_lightning.control.reference import make_reference
    from vinet_lightning.control.settings import load_reference_specs
    from vinet_lightning.errors import UserError
    from vinet_lightning.nav.driver import TrackingDriver
    from vinet_lightning.nav.fit import load_controllers
    from vinet_lightning.sim.simulator import rollout

    load0 = bc.loadavg()
    try:
        ctls = load_controllers(args.controllers, [args.terrain])
        source = args.controllers
    except UserError:  # no `nav fit` output yet (e.g. `make bench` on a fresh checkout)
        from vinet_lightning.control.gp import GPSettings
        from vinet_lightning.nav.fit import fit_controllers

        tmp = tempfile.mkdtemp(prefix="bench_nmpc_")
        print(
            f"no bundles in {args.controllers}: fitting {args.terrain} (40 s excitation) in {tmp}"
        )
        gs = GPSettings(restarts=0, hyperopt_points=300)
        ctls = fit_controllers(
            tmp, [args.terrain], duration_s=40.0, gp_settings=gs, torchscript=False
        )
        source = "fitted by the bench (40 s excitation)"
    ctl = ctls[args.terrain]
    specs = load_reference_specs()
    rec = Recorder(ctl.nmpc)
    sqp_times = []
    for name in args.references:
        ref = make_reference(specs[name], name)
        drv = TrackingDriver(ctls, ref, fixed=args.terrain)
        world, pose = f"field_{args.terrain}", ref.start_pose()
        _, wall = bc.timed(rollout, world, drv, ref.duration + 1.0, seed=0, start_pose=pose)
        sqp_times += ctl.nmpc.solve_times  # reset() per run clears them
        print(f"{name}: {len(ctl.nmpc.solve_times)} steps, run {wall:.2f} s wall")
    base = ctl.nmpc.settings
    out = {"controllers": source, "terrain": args.terrain, "references": args.references}
    out.update(horizon=base.horizon, ts=base.ts, machine=platform.processor() or platform.machine())
    out.update(cpus=os.cpu_count(), loadavg_before=load0)
    results = {"sqpmethod+qpoases (closed loop)": _stats(sqp_times)}
    budget = dataclasses.replace(base, time_budget_s=10.0)
    variants = {
        "sqpmethod+qpoases (replay)": budget,
        "sqpmethod+qrqp (replay)": dataclasses.replace(budget, qpsol="qrqp"),
        "ipopt (replay)": dataclasses.replace(budget, solver="ipopt", max_iter=100),
    }
    for k in dict.fromkeys(args.skip):  # each once
        variants.pop(next(v for v in variants if k in v))
    out["skipped"] = list(args.skip)
    compiled = None
    if not args.no_compiled:
        from vinet_lightning.control.nmpc_compiled import compile_solver, load_compiled

        cc_dir = Path(tempfile.mkdtemp(prefix="bench_nmpc_cc_"))
        cs, build_s = bc.timed(compile_solver, base, cc_dir, args.cc)
        out["compiled"] = {**cs.describe(), "build_s": round(build_s, 2)}
        compiled = load_compiled(cs.library)
        variants["compiled sqpmethod+daqp (replay)"] = variants["sqpmethod+qpoases (replay)"]
    runs = {}
    for label, s in variants.items():
        r = replay(rec.problems, s, label, compiled if label.startswith("compiled") else None)
        results[label] = _stats(r["times"], r["cpu"])
        results[label]["not_ok"] = int(np.isnan(r["plan"]).any(axis=(1, 2)).sum())
        if label.startswith("compiled"):
            own = ~r["fallback"]  # the steps the compiled solver converged on itself
            results[label]["compiled_fallback"] = int(r["fallback"].sum())
            # the exact-Hessian solver did not converge; the convexified one was tried
            results[label]["compiled_convexified"] = int(r["convexified"].sum())
            if own.any():
                results[label]["converged_itself"] = _stats(r["times"][own], r["cpu"][own])
        runs[label] = r
    ref = runs["sqpmethod+qpoases (replay)"]
    for label, r in runs.items():
        both = ~(np.isnan(r["plan"]).any(axis=(1, 2)) | np.isnan(ref["plan"]).any(axis=(1, 2)))
        results[label]["max_du_vs_qpoases"] = round(float(np.abs(r["u"] - ref["u"]).max()), 9)
        d_plan = np.abs(r["plan"] - ref["plan"])[both].max(axis=(1, 2))
        results[label]["max_dplan_vs_qpoases"] = (
            float(f"{d_plan.max():.3g}") if both.any() else None
        )
        results[label]["steps_dplan_over_1e-6"] = int((d_plan > 1e-6).sum())
    q = results["sqpmethod+qpoases (replay)"]
    for label, r in results.items():
        if label.startswith("sqpmethod+qpoases"):
            continue
        r["ratio_median_vs_qpoases"] = round(r["median_ms"] / q["median_ms"], 2)
        r["ratio_p99_vs_qpoases"] = round(r["p99_ms"] / q["p99_ms"], 2)
    out["results"] = results
    out["loadavg_after"] = bc.loadavg()
    out["aim"] = {"compiled median_ms": 0.1, "compiled p99_ms": 0.5, "compiled max_dplan": 1e-6}
    print(
        f"NMPC per-step solve time, N={base.horizon}, T_s={base.ts} s, {args.terrain}, "
        f"{len(rec.problems)} steps (load {out['loadavg_before']} -> {out['loadavg_after']})"
    )
    for label, r in results.items():
        bc.show(label, r)
    print(
        "wall = perf_counter around the solver call (what the loop sees; inflated by other "
        "processes on a shared CPU); cpu = thread CPU time of the whole step() call"
    )
    bc.write(args.out, out, args=args, seed=0, data=source)
    return 0


if __name__ == "__main__":
    sys.exit(main())
