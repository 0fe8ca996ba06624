"""Navigation experiments: fit per-terrain controllers, derive eq. (1) labels, drive courses.

fit       one GP + NMPC controller per known terrain, from excitation logs ({S, u} pairs from
          /cmd_pwm and /odom) or from fresh simulated excitation runs
label     eq. (1): every known controller tracks the same references on each unknown terrain
          (simulator, or tracking logs with --logs); the least-RMSE controller is the terrain's
          navigation label. Writes a label table (conf/labels/sim_eq1.yaml) with the RMSE
          evidence and prints it next to the paper's mapping
navigate  a closed-loop course (conf/sim/courses/): adaptive scheduling on oracle predictions,
          with and without debouncing, and with --ckpt on VINet's predictions from the simulated
          camera and IMU, against single-terrain baselines; prints the tracking table (lateral
          and overall RMSE, mean ± std over runs), saves a PNG and a JSON
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vinet_lightning.cli import user_errors_exit

EPILOG = """\
examples (demo size, about 2 minutes on 2 cores):
  python -m vinet_lightning.nav fit --logs out/demo/logs --out out/demo/controllers \\
      --hyperopt-points 200 --restarts 0 --force
  python -m vinet_lightning.nav label --controllers out/demo/controllers \\
      --references circle lane_change --out out/demo/sim_eq1.yaml --force
  python -m vinet_lightning.nav navigate --controllers out/demo/controllers \\
      --labels out/demo/sim_eq1.yaml --references slalom --seeds 0 --out-dir out/demo/nav --force

full size (the paper's setting; about 3 + 5 + 3 minutes on 2 cores):
  python -m vinet_lightning.nav fit --out out/controllers --force        # 80 s excitation each
  python -m vinet_lightning.nav fit --logs out/sim_default --out out/controllers --force  # or logs
  python -m vinet_lightning.nav label --controllers out/controllers --force   # -> conf/labels/sim_eq1.yaml
  python -m vinet_lightning.nav navigate --controllers out/controllers --baselines all --force
  python -m vinet_lightning.nav navigate --controllers out/controllers \\
      --ckpt runs/cls5/checkpoints/best.ckpt --force        # + adaptive (VINet) in the loop
"""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m vinet_lightning.nav",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="cmd", required=True, metavar="{fit,label,navigate}")
    fmt = argparse.ArgumentDefaultsHelpFormatter

    f = sub.add_parser(
        "fit", help="fit one GP + NMPC controller bundle per known terrain", formatter_class=fmt
    )
    f.add_argument(
        "--logs",
        nargs="+",
        default=None,
        help="excitation .mcap files or folders (a dataset folder: its excitation/*.mcap);"
        " omit to simulate an excitation run per terrain",
    )
    f.add_argument(
        "--catalog",
        default="paper",
        help="terrain catalog (conf/terrains/<name>.yaml or a path): a controller per known "
        "terrain",
    )
    f.add_argument(
        "--terrains",
        nargs="+",
        default=None,
        help="known terrains to fit (default: the catalog's known terrains; with --logs, those "
        "the logs hold)",
    )
    f.add_argument(
        "--duration",
        type=float,
        default=80.0,
        help="without --logs: simulated excitation seconds per terrain (20 pairs/s)",
    )
    f.add_argument("--seed", type=int, default=0, help="without --logs: excitation seed")
    f.add_argument("--topics", default=None, help="with --logs: topic map (name or path)")
    f.add_argument(
        "--sidecar", default=None, help="with --logs: YAML/CSV naming each log's terrain"
    )
    f.add_argument(
        "--hyperopt-points",
        type=int,
        default=None,
        help="pairs used for the marginal-likelihood fit (default: conf/control/gp.yaml);"
        " fewer is much faster (O(n^3))",
    )
    f.add_argument(
        "--restarts",
        type=int,
        default=None,
        help="random L-BFGS restarts (default: conf/control/gp.yaml)",
    )
    f.add_argument("--no-torchscript", action="store_true", help="skip the TorchScript GP export")
    f.add_argument(
        "--measure",
        nargs="*",
        default=["lane_change"],
        metavar="REF",
        help="references (conf/control/references.yaml) each controller tracks on a simulated "
        "field of its own terrain; the RMSE and how it was measured go into controllers.json "
        "(a registry policy's tracking_rmse_max_m); none given: not measured",
    )
    f.add_argument("--measure-seeds", nargs="+", type=int, default=[0], help="seeds of --measure")
    f.add_argument(
        "--tracking-logs",
        nargs="+",
        default=None,
        help="held-out tracking logs (a real robot: /plan, /odom, the controller named): measure "
        "each controller's RMSE on its own terrain from them instead of the simulator",
    )
    f.add_argument("--out", default="out/controllers", help="folder of controller bundles")
    f.add_argument("--force", action="store_true", help="replace existing bundles")
    f.add_argument("--quiet", action="store_true", help="no progress bar")

    lb = sub.add_parser(
        "label", help="eq. (1) navigation labels for unknown terrains", formatter_class=fmt
    )
    lb.add_argument("--controllers", default="out/controllers", help="bundles from `nav fit`")
    lb.add_argument(
        "--catalog",
        default=None,
        help="terrain catalog (name or path; default: the one the controllers were fitted for)",
    )
    lb.add_argument(
        "--terrains",
        nargs="+",
        default=None,
        help="terrains to label (default: the catalog's unknown and navigation-only terrains)",
    )
    lb.add_argument(
        "--references",
        nargs="+",
        default=None,
        help="reference names from conf/control/references.yaml (default: all 6)",
    )
    lb.add_argument(
        "--with-known",
        action="store_true",
        help="also run the known terrains, to check eq. (1)'s premise that each known "
        "terrain's own controller tracks it best (their labels stay their own)",
    )
    lb.add_argument("--seeds", nargs="+", type=int, default=[0], help="runs per reference")
    lb.add_argument(
        "--logs",
        nargs="+",
        default=None,
        help="label from tracking logs (/plan vs /odom, controller named in the log) "
        "instead of the simulator",
    )
    lb.add_argument("--topics", default=None, help="with --logs: topic map (name or path)")
    lb.add_argument(
        "--sidecar", default=None, help="with --logs: YAML/CSV naming each log's terrain"
    )
    lb.add_argument("--paper", default="paper", help="label table to compare with")
    lb.add_argument(
        "--out", default=None, help="label table to write (default: conf/labels/sim_eq1.yaml)"
    )
    lb.add_argument("--force", action="store_true", help="overwrite an existing table")
    lb.add_argument("--quiet", action="store_true", help="no progress bar")

    n = sub.add_parser(
        "navigate", help="adaptive vs single-terrain controllers on a course", formatter_class=fmt
    )
    n.add_argument(
        "--course",
        default="mulch_soil_artificial_grass",
        help="course in conf/sim/courses/ or a path to a course .yaml",
    )
    n.add_argument("--controllers", default="out/controllers", help="bundles from `nav fit`")
    n.add_argument(
        "--labels",
        default=None,
        help="label table for the oracle (name in conf/labels/ or path; default: the "
        "course's, falling back to `paper` when it does not exist yet)",
    )
    n.add_argument(
        "--baselines",
        nargs="+",
        default=None,
        help="single controllers to compare (default: the course's; `all` = every one)",
    )
    n.add_argument(
        "--references", nargs="+", default=None, help="subset of the course's references"
    )
    n.add_argument("--seeds", nargs="+", type=int, default=None, help="default: the course's seeds")
    n.add_argument(
        "--ckpt",
        default=None,
        help="VINet checkpoint (`python -m vinet_lightning fit`, e.g. runs/cls5/checkpoints/"
        "best.ckpt): adds `adaptive (VINet)`, the scheduler fed by VINet's predictions from "
        "the simulated camera and IMU (same_time pairing, the checkpoint's preprocessing)",
    )
    n.add_argument(
        "--bundle",
        default=None,
        help="robot bundle (`python -m vinet_lightning.deploy`): adds `adaptive (runtime)`, the "
        "on-robot loop (runtime/) driving the simulated robot from the bundle alone",
    )
    n.add_argument(
        "--prep",
        default=None,
        help="with --ckpt: preprocessing YAML the checkpoint was trained with; only for a "
        "checkpoint that does not carry its own (older ones; default conf/data/default.yaml)",
    )
    n.add_argument(
        "--live",
        nargs="?",
        const=8765,
        type=int,
        metavar="PORT",
        help="with --bundle: a live Foxglove view of the runtime's runs on 127.0.0.1:PORT "
        "(default 8765; runtime/live.py)",
    )
    n.add_argument("--out-dir", default="out/nav", help="where <course>.png and <course>.json go")
    n.add_argument("--force", action="store_true", help="overwrite existing outputs")
    n.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _bar(total: int, desc: str, quiet: bool):
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit="run", disable=quiet, leave=False)

    def step(msg: str) -> None:
        bar.set_postfix_str(msg, refresh=False)
        bar.update(1)

    return bar, step


def _excitation_logs(items: list[str]) -> list[Path]:
    """Logs to fit from; a dataset folder stands for its ``excitation/`` logs."""
    from vinet_lightning.data import find_logs

    return find_logs(
        [Path(it) / "excitation" if (Path(it) / "excitation").is_dir() else it for it in items]
    )


def _tracking_logs(items: list[str]) -> list[Path]:
    from vinet_lightning.data import find_logs

    return find_logs(items)


def _fit(args) -> None:
    import dataclasses

    from vinet_lightning.atomic import check_overwrite
    from vinet_lightning.control.settings import load_gp_settings
    from vinet_lightning.nav.fit import fit_controllers
    from vinet_lightning.terrains import load_catalog

    catalog = load_catalog(args.catalog)
    out = Path(args.out)
    for t in args.terrains or catalog.known:
        check_overwrite(out / t, args.force)
    specs = _measure_specs(args.measure)  # checked before the fit, not after
    gs = load_gp_settings()
    over = {
        k: v
        for k, v in (("hyperopt_points", args.hyperopt_points), ("restarts", args.restarts))
        if v is not None
    }
    if "hyperopt_points" in over:
        over["min_points"] = min(gs.min_points, over["hyperopt_points"])
    gs = dataclasses.replace(gs, **over)
    logs = _excitation_logs(args.logs) if args.logs else None
    bar, step = _bar(len(args.terrains or catalog.known), "fit", args.quiet)
    done: list[str] = []
    dropped: list[str] = []

    def progress(terrain: str) -> None:
        if done:
            step(done[-1])
        done.append(terrain)

    with bar:
        ctls = fit_controllers(
            out,
            args.terrains,
            logs=logs,
            catalog=catalog,
            topics=args.topics,
            sidecar=args.sidecar,
            duration_s=args.duration,
            seed=args.seed,
            gp_settings=gs,
            torchscript=not args.no_torchscript,
            progress=progress,
            warnings=dropped,
        )
        step(done[-1])
    src = f"{len(logs)} excitation logs" if logs else f"{args.duration:.0f} s simulated excitation"
    for t, c in ctls.items():
        hp = c.gp.left.hyperparameters
        print(
            f"{t:<13} {len(c.gp.left.x):>5} pairs  ℓ(v, ω) left = "
            f"({hp['length_scales'][0]:.3f}, {hp['length_scales'][1]:.3f})  -> {out / t}"
        )
    for w in dropped:
        print(f"warning: {w}")
    if dropped:
        print(f"{len(dropped)} warning(s): messages dropped from the logs (see above)")
    print(f"fitted {len(ctls)} controllers from {src} (catalog {catalog.name}) -> {out}")
    if args.tracking_logs:
        _measure_logs(args, ctls, catalog, out)
    elif specs:
        _measure(args, ctls, catalog, out, specs)


def _measure_logs(args, ctls, catalog, out: Path) -> None:
    """Each controller's tracking RMSE on its own terrain from held-out tracking logs."""
    from vinet_lightning.data import find_logs
    from vinet_lightning.nav.label import measure_from_logs

    logs = find_logs(args.tracking_logs)
    found = measure_from_logs(out, list(ctls), logs, None, catalog, args.topics, args.sidecar)
    for t, e in found.items():
        print(f"{t:<13} tracking RMSE on {t}: {1e3 * e.overall:.1f} mm (lateral "
              f"{1e3 * e.lateral:.1f}) from {e.runs} tracking log(s)")  # fmt: skip
    missing = [t for t in ctls if t not in found]
    if missing:
        print(f"tracking RMSE not measured for {', '.join(missing)}: no tracking log of it on its "
              "own terrain among the --tracking-logs")  # fmt: skip
    print(f"measured from {len(logs)} tracking logs -> {out / 'controllers.json'} (tracking_rmse)")


def _measure_specs(names: list[str]) -> dict:
    """The ``--measure`` references by name (conf/control/references.yaml); one error if any
    is not there."""
    from vinet_lightning.control.settings import load_reference_specs
    from vinet_lightning.errors import UserError

    if not names:
        return {}
    specs = load_reference_specs()
    bad = [r for r in names if r not in specs]
    if bad:
        raise UserError(f"--measure {' '.join(bad)}: not in conf/control/references.yaml "
                        f"({', '.join(specs)})")  # fmt: skip
    return {r: specs[r] for r in names}


def _measure(args, ctls, catalog, out: Path, specs: dict) -> None:
    """Each controller's tracking RMSE on its own terrain, into controllers.json."""
    from vinet_lightning.nav.label import measure_controllers
    from vinet_lightning.sim.terrain import load_terrains

    have = load_terrains()
    other = [t for t in ctls if t not in have]
    if other:  # another robot's terrains: the simulator cannot drive on them
        print(f"tracking RMSE not measured for {', '.join(other)}: the simulator has no such "
              "terrain (controllers.json leaves it missing; a policy's tracking_rmse_max_m "
              "then fails for them)")  # fmt: skip
    ctls = {t: c for t, c in ctls.items() if t in have}
    if not ctls:
        return
    n = len(ctls) * len(specs) * len(args.measure_seeds)
    bar, step = _bar(n, "measure", args.quiet)
    with bar:
        res = measure_controllers(out, ctls, specs, args.measure_seeds, step, catalog)
    for t, per in res.evidence.items():
        e = per[t]
        print(f"{t:<13} tracking RMSE on {t}: {1e3 * e.overall:.1f} mm (lateral "
              f"{1e3 * e.lateral:.1f}) over {', '.join(specs)}, seeds {args.measure_seeds}")  # fmt: skip
    print(f"measured in the simulator -> {out / 'controllers.json'} (tracking_rmse)")


def _label(args) -> None:
    from vinet_lightning.config import conf_path
    from vinet_lightning.control.settings import load_reference_specs
    from vinet_lightning.data.labels import load_label_table
    from vinet_lightning.errors import UserError
    from vinet_lightning.nav.fit import bundle_catalog, load_controllers
    from vinet_lightning.nav.label import (
        format_label_table,
        label_from_logs,
        label_terrains,
        write_label_table,
    )

    out = Path(args.out) if args.out else conf_path("labels", "sim_eq1.yaml")
    from vinet_lightning.atomic import check_overwrite

    check_overwrite(out, args.force)
    from vinet_lightning.terrains import load_catalog

    fitted = bundle_catalog(args.controllers) if Path(args.controllers).is_dir() else None
    catalog = load_catalog(args.catalog) if args.catalog else (fitted or load_catalog())
    if fitted is not None and fitted.known != catalog.known:
        raise UserError(
            f"--catalog {args.catalog}: known terrains {', '.join(catalog.known)}, but the "
            f"controllers in {args.controllers} were fitted for catalog {fitted.name!r} "
            f"({', '.join(fitted.known)})"
        )
    paper = load_label_table(args.paper) if catalog.name == "paper" else None
    if args.logs:
        logs = _tracking_logs(args.logs)
        bar, step = _bar(len(logs), "label (logs)", args.quiet)
        with bar:
            res = label_from_logs(
                logs, progress=step, catalog=catalog, topics=args.topics, sidecar=args.sidecar
            )
        note = f"{len(logs)} logs"
    else:
        ctls = load_controllers(args.controllers)
        specs = load_reference_specs()
        if args.references:
            bad = [r for r in args.references if r not in specs]
            if bad:
                raise UserError(
                    f"--references: unknown {', '.join(bad)}; conf/control/"
                    f"references.yaml has {', '.join(specs)}"
                )
            specs = {r: specs[r] for r in args.references}
        terrains = args.terrains or list(catalog.unknown + catalog.nav_only)
        if not terrains:
            raise UserError(f"catalog {catalog.name!r} has no unknown or navigation-only "
                            "terrain to label; pass --terrains")  # fmt: skip
        if args.with_known:
            terrains = [t for t in catalog.known if t not in terrains] + list(terrains)
        total = len(terrains) * len(ctls) * len(specs) * len(args.seeds)
        bar, step = _bar(total, "label", args.quiet)
        with bar:
            res = label_terrains(ctls, specs, terrains, args.seeds, progress=step, catalog=catalog)
        note = (
            f"{len(specs)} references x {len(args.seeds)} seeds: {', '.join(specs)}; "
            f"controllers {args.controllers}"
        )
    write_label_table(out, res, force=args.force, note=note)
    print(format_label_table(res, paper.labels if paper else None))
    faults = sum(v for per in res.faults.values() for v in per.values())
    if res.faults:
        print(f"NMPC faulty steps over all runs: {faults}")
    print(f"wrote {out}")


def _navigate(args) -> None:
    import numpy as np

    from vinet_lightning.atomic import atomic_write_json, check_overwrite
    from vinet_lightning.control.settings import load_scheduler_settings
    from vinet_lightning.data.labels import load_label_table
    from vinet_lightning.errors import ConfigError
    from vinet_lightning.nav.course import (
        default_modes,
        format_course_table,
        load_course,
        run_course,
    )
    from vinet_lightning.nav.fit import load_controllers
    from vinet_lightning.nav.plot import plot_course

    course = load_course(args.course)
    out_dir = Path(args.out_dir)
    png, js = out_dir / f"{course.name}.png", out_dir / f"{course.name}.json"
    for p in (png, js):
        check_overwrite(p, args.force)
    ctls = load_controllers(args.controllers)
    try:
        table = load_label_table(args.labels or course.labels)
    except ConfigError:
        if args.labels:
            raise
        print(f"note: label table {course.labels!r} not found (run `nav label`); using `paper`")
        table = load_label_table("paper")
    labels = dict(table.labels)
    sched = load_scheduler_settings()
    baselines = args.baselines
    if baselines == ["all"]:
        baselines = list(ctls)
    vinet = None
    if args.ckpt:
        from vinet_lightning.data.settings import load_prep_config
        from vinet_lightning.nav.vinet_predictor import VINetPredictor, load_vinet_checkpoint

        loaded = load_vinet_checkpoint(args.ckpt)
        prep = load_prep_config(args.prep) if args.prep else None  # None: the checkpoint's
        VINetPredictor(args.ckpt, list(ctls), prep, checkpoint=loaded)  # checks, once

        def vinet(seed: int) -> VINetPredictor:
            return VINetPredictor(args.ckpt, list(ctls), prep, checkpoint=loaded)

    modes = default_modes(course, ctls, labels, sched, baselines, vinet=vinet)
    if args.live is not None and not args.bundle:
        raise ConfigError("--live shows the runtime's loop: give the robot bundle with --bundle")
    if args.bundle:  # the robot's own loop (runtime/) from a deploy bundle, in the simulator
        from vinet_lightning.nav.course import Mode
        from vinet_lightning.runtime.robot_bundle import open_bundle
        from vinet_lightning.runtime.settings import load_runtime_settings
        from vinet_lightning.runtime.sim_driver import RuntimeDriver

        rb = open_bundle(args.bundle)
        rt = load_runtime_settings()
        live = None
        if args.live is not None:
            from vinet_lightning.runtime.live import LiveView

            live = LiveView(rb, port=args.live, realtime=True)

        def runtime_driver(ref, seed: int) -> RuntimeDriver:
            drv = RuntimeDriver(open_bundle(args.bundle), rt, ref)
            return live.attach_driver(drv) if live is not None else drv

        at = 2 + (vinet is not None)
        modes.insert(at, Mode(f"adaptive (runtime, {rb.bundle.root.name})", driver=runtime_driver))
    refs = args.references or list(course.references)
    seeds = args.seeds if args.seeds is not None else course.seeds
    bar, step = _bar(len(modes) * len(refs) * len(seeds), "navigate", args.quiet)
    with bar:
        res = run_course(course, ctls, modes, labels, seeds, refs, progress=step)
    print(format_course_table(res))
    print(
        f"labels: {table.name} (artificial_grass -> {labels.get('artificial_grass', '?')}); "
        f"scheduler: window {sched.window}, min_votes {sched.min_votes}, dwell "
        f"{sched.min_dwell_s} s; no-debounce: every prediction switches"
    )
    for mode, runs in res.by_mode().items():
        cl = [r.classifier for r in runs if r.classifier]
        if cl and "latency" in cl[0]:  # the runtime's own summary
            n = sum(c["predictions"] for c in cl)
            print(f"{mode}: {n} predictions ({n / len(cl):.0f} per run) from {args.bundle}")
            continue
        if cl:
            n = sum(c["predictions"] for c in cl)
            skipped: dict[str, int] = {}
            for c in cl:
                for k, v in c["skipped"].items():
                    skipped[k] = skipped.get(k, 0) + v
            agree = np.mean([c["agreement"] for c in cl if "agreement" in c])
            ms = np.median([c["infer_ms_median"] for c in cl if c["infer_ms_median"]])
            print(
                f"{mode}: {n} predictions ({n / len(cl):.0f} per run), agreement with the "
                f"label of the terrain at the patch centre {agree:.3f}; frames without a "
                f"sample: {skipped or 'none'}; inference median {ms:.1f} ms ({args.ckpt})"
            )
            by: dict[str, dict[str, int]] = {}
            for c in cl:
                for ter, counts in c.get("by_terrain", {}).items():
                    for k, v in counts.items():
                        by.setdefault(ter, {})[k] = by.setdefault(ter, {}).get(k, 0) + v
            for ter, counts in by.items():
                tot = sum(counts.values())
                want = labels.get(ter, ter)
                top = ", ".join(f"{k} {v / tot:.2f}" for k, v in
                                sorted(counts.items(), key=lambda kv: -kv[1]))  # fmt: skip
                print(f"  patch on {ter:<17} (label {want:<12}) {tot:>5} predictions: {top}")
    plot_course(res, png)
    rows = [
        {
            "mode": r.mode,
            "reference": r.reference,
            "seed": r.seed,
            **r.error.as_dict(),
            "switches": r.switches,
            "ideal_switches": r.ideal_switches,
            "faults": r.faults,
            "fault_kinds": r.fault_kinds,
            "unknown_predictions": r.unknown,
            **({"classifier": r.classifier} if r.classifier else {}),
        }
        for r in res.runs
    ]
    atomic_write_json(js, {"course": course.name, "labels": table.name, "runs": rows})
    print(f"wrote {png} and {js}")


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point; user mistakes print ``error: ...`` and exit 2."""
    args = _parser().parse_args(argv)
    {"fit": _fit, "label": _label, "navigate": _navigate}[args.cmd](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
