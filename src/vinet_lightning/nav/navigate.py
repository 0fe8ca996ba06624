"""The ``navigate`` command: a course driven by every mode — adaptive on the oracle (debounced
and not), on VINet's predictions (``--ckpt``), by the on-robot runtime (``--bundle``), and the
single-controller baselines — then the tracking table, the classifier summaries, a PNG and a
JSON."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path

from vinet_lightning.atomic import atomic_write_json, check_overwrite
from vinet_lightning.control.reference import Reference
from vinet_lightning.control.settings import load_scheduler_settings
from vinet_lightning.data.labels import LabelTable, load_label_table
from vinet_lightning.errors import ConfigError
from vinet_lightning.nav.course import (
    Course,
    Mode,
    default_modes,
    format_course_table,
    load_course,
    run_course,
)
from vinet_lightning.nav.course_summary import classifier_lines, run_rows
from vinet_lightning.nav.fit import bundle_catalog, load_controllers
from vinet_lightning.nav.plot import plot_course
from vinet_lightning.nav.predictors import Predictor
from vinet_lightning.nav.progress import progress_bar
from vinet_lightning.preprocess.settings import load_prep_config
from vinet_lightning.sim.world import load_world

__all__ = ["navigate_command", "oracle_labels", "runtime_mode", "vinet_predictors"]


def oracle_labels(name: str | None, course: Course) -> LabelTable:
    """The oracle's label table: ``name``, else the course's (``paper`` until `nav label` ran)."""
    try:
        return load_label_table(name or course.labels)
    except ConfigError:
        if name:
            raise
        print(f"note: label table {course.labels!r} not found (run `nav label`); using `paper`")
        return load_label_table("paper")


def vinet_predictors(
    ckpt: str, classes: Sequence[str], prep: str | None = None
) -> Callable[[int], Predictor]:
    """seed → a fresh VINet predictor from checkpoint ``ckpt`` (checked once, here); ``prep``:
    the preprocessing YAML of a checkpoint that does not carry its own."""
    # torch and the training stack load only when a checkpoint is given
    from vinet_lightning.nav.vinet_predictor import VINetPredictor, load_vinet_checkpoint

    loaded = load_vinet_checkpoint(ckpt)
    config = load_prep_config(prep) if prep else None  # None: the checkpoint's
    VINetPredictor(ckpt, list(classes), config, checkpoint=loaded)  # checks, once

    def vinet(seed: int) -> VINetPredictor:
        return VINetPredictor(ckpt, list(classes), config, checkpoint=loaded)

    return vinet


def runtime_mode(bundle: str, live: int | None = None) -> Mode:
    """``adaptive (runtime, <bundle>)``: the robot's own loop (runtime/) from a deploy bundle,
    driving the simulated robot; ``live``: a Foxglove view of its runs on 127.0.0.1:``live``."""
    # the runtime's modules cost seconds of imports that navigate without --bundle does not need
    from vinet_lightning.runtime.robot_bundle import open_bundle
    from vinet_lightning.runtime.settings import load_runtime_settings
    from vinet_lightning.runtime.sim_driver import RuntimeDriver

    rt = load_runtime_settings()
    rb = open_bundle(bundle, compiled_nmpc=rt.nmpc_solver == "compiled")
    view = None
    if live is not None:
        from vinet_lightning.runtime.live import LiveView

        view = LiveView(rb, port=live, realtime=True)

    def runtime_driver(ref: Reference, seed: int) -> RuntimeDriver:
        drv = RuntimeDriver(
            open_bundle(bundle, compiled_nmpc=rt.nmpc_solver == "compiled"), rt, ref
        )
        return view.attach_driver(drv) if view is not None else drv

    return Mode(f"adaptive (runtime, {rb.bundle.root.name})", driver=runtime_driver)


def navigate_command(args: argparse.Namespace) -> None:
    """``nav navigate``: every mode over the course's references and seeds; table, PNG, JSON."""
    course = load_course(args.course)
    out_dir = Path(args.out_dir)
    png, js = out_dir / f"{course.name}.png", out_dir / f"{course.name}.json"
    for p in (png, js):
        check_overwrite(p, args.force)
    ctls = load_controllers(args.controllers)
    table = oracle_labels(args.labels, course)
    labels = dict(table.labels)
    sched = load_scheduler_settings()
    baselines = list(ctls) if args.baselines == ["all"] else args.baselines
    vinet = vinet_predictors(args.ckpt, list(ctls), args.prep) if args.ckpt else None
    if args.live is not None and not args.bundle:
        raise ConfigError("--live shows the runtime's loop: give the robot bundle with --bundle")
    runtime = [runtime_mode(args.bundle, args.live)] if args.bundle else []
    modes = default_modes(course, ctls, labels, sched, baselines, vinet=vinet, adaptive=runtime)
    refs = args.references or list(course.references)
    seeds = args.seeds if args.seeds is not None else course.seeds
    bar, step = progress_bar(len(modes) * len(refs) * len(seeds), "navigate", args.quiet)
    with bar:
        res = run_course(course, ctls, modes, labels, seeds, refs, progress=step)
    print(format_course_table(res))
    unlisted = [t for t in load_world(course.world).terrain_names if t not in ctls]
    mapped = ", ".join(f"{t} -> {labels.get(t, '?')}" for t in unlisted)
    print(
        f"labels: {table.name} ({mapped}); "
        f"scheduler: window {sched.window}, min_votes {sched.min_votes}, dwell "
        f"{sched.min_dwell_s} s; no-debounce: every prediction switches"
    )
    for line in classifier_lines(res, labels, checkpoint=args.ckpt, bundle=args.bundle):
        print(line)
    plot_course(res, png, catalog=bundle_catalog(args.controllers))
    atomic_write_json(js, {"course": course.name, "labels": table.name, "runs": run_rows(res)})
    print(f"wrote {png} and {js}")
