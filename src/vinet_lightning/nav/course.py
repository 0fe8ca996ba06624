"""Closed-loop courses (conf/sim/courses/*.yaml): adaptive scheduling against single controllers.

Every mode drives the same references from the same start with the same seeds; the table is the
paper's "Tracking Error Comparison" (lateral and overall RMSE, mean ± std over runs), plus the
scheduler's switches per terrain transition with and without debouncing.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.control.controller import TerrainController
from vinet_lightning.control.reference import Reference, ReferenceSpec, make_reference
from vinet_lightning.control.scheduler import Scheduler, SchedulerSettings
from vinet_lightning.control.tracking import TrackingError, tracking_error
from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.nav.driver import TrackingDriver
from vinet_lightning.nav.predictors import OraclePredictor, OracleSettings, Predictor
from vinet_lightning.sim.simulator import Simulator, rollout
from vinet_lightning.sim.world import load_world

__all__ = [
    "Course",
    "CourseResult",
    "Mode",
    "RunRecord",
    "format_course_table",
    "list_courses",
    "load_course",
    "run_course",
]


@dataclasses.dataclass
class Course:
    """A course file: a world, a start pose, references placed there, seeds and baselines."""

    name: str
    world: str
    references: dict[str, ReferenceSpec]
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seeds: list[int] = dataclasses.field(default_factory=lambda: [0, 1, 2])
    baselines: list[str] = dataclasses.field(default_factory=list)  # the course file names them
    labels: str = "sim_eq1"
    oracle: OracleSettings = dataclasses.field(default_factory=OracleSettings)
    description: str = ""
    settle_s: float = 1.0

    def placed(self) -> dict[str, Reference]:
        """The references, moved to start at ``start``."""
        return {
            n: make_reference(s, n).transformed(*self.start) for n, s in self.references.items()
        }


def list_courses() -> list[str]:
    """Names of the course files in conf/sim/courses/."""
    return sorted(p.stem for p in conf_path("sim", "courses").glob("*.yaml"))


def load_course(name_or_path: str | os.PathLike[str]) -> Course:
    """A course by name (conf/sim/courses/<name>.yaml) or path; unknown names list the valid."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = conf_path("sim", "courses", f"{name_or_path}.yaml")
        if not path.is_file():
            raise ConfigError(
                f"unknown course {name_or_path!r}; valid: {', '.join(list_courses())}"
                " (or a path to a course .yaml)"
            )
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of course fields")
    data = dict(data)
    data.setdefault("name", path.stem)
    refs = data.pop("references", None)
    if not isinstance(refs, dict) or not refs:
        raise ConfigError(f"{path}: references: needs a mapping {{name: {{shape: ...}}}}")
    oracle = from_dict(OracleSettings, data.pop("oracle", {}) or {}, f"{path}:oracle")
    specs = {n: from_dict(ReferenceSpec, s, f"{path}:references.{n}") for n, s in refs.items()}
    course = from_dict(Course, {**data, "references": {}}, str(path))
    return dataclasses.replace(course, references=specs, oracle=oracle)


@dataclasses.dataclass
class Mode:
    """One way of driving the course: a fixed controller, or the scheduler fed by a predictor."""

    name: str
    fixed: str | None = None
    scheduler: SchedulerSettings | None = None
    predictor: Callable[[int], Predictor] | None = None  # seed → a fresh predictor for one run
    #: (reference, seed) → a simulator driver that runs its own loop (the on-robot runtime:
    #: ``runtime.sim_driver.RuntimeDriver`` over a bundle); it gets the live camera and IMU
    driver: Callable[[Reference, int], object] | None = None


@dataclasses.dataclass
class RunRecord:
    """One run of one mode on one reference with one seed."""

    mode: str
    reference: str
    seed: int
    error: TrackingError
    switches: int
    ideal_switches: int
    faults: int
    unknown: int
    fault_kinds: dict[str, int]
    t: np.ndarray
    xy: np.ndarray
    active: list[str]
    classifier: dict = dataclasses.field(default_factory=dict)  # a VINet predictor's summary


@dataclasses.dataclass
class CourseResult:
    """All runs of a course, and the references they tracked."""

    course: Course
    runs: list[RunRecord]
    references: dict[str, Reference]

    def by_mode(self) -> dict[str, list[RunRecord]]:
        """Runs grouped by mode, in the order they were run."""
        out: dict[str, list[RunRecord]] = {}
        for r in self.runs:
            out.setdefault(r.mode, []).append(r)
        return out


def _ideal_switches(classes: Sequence[str], start: str) -> int:
    """Switches a perfect scheduler makes: class changes along the path, from the fallback."""
    n, cur = 0, start
    for c in classes:
        if c != cur:
            n, cur = n + 1, c
    return n


def default_modes(
    course: Course,
    controllers: Mapping[str, TerrainController],
    labels: Mapping[str, str],
    scheduler: SchedulerSettings,
    baselines: Sequence[str] | None = None,
    vinet: Callable[[int], Predictor] | None = None,
    adaptive: Sequence[Mode] = (),
) -> list[Mode]:
    """Adaptive with the oracle (debounced and not), with VINet (``vinet``: seed → a fresh
    predictor, e.g. :class:`~vinet_lightning.nav.vinet_predictor.VINetPredictor`), then the
    other ``adaptive`` modes (e.g. the on-robot runtime's loop), then each single-controller
    baseline."""
    world = load_world(course.world)
    classes = list(controllers)

    def oracle(seed: int) -> Predictor:
        return OraclePredictor(world, labels, classes, course.oracle, seed=10_000 + seed)

    nodeb = SchedulerSettings.no_debounce(scheduler.fallback, scheduler.timeout_s)
    modes = [
        Mode("adaptive (oracle)", scheduler=scheduler, predictor=oracle),
        Mode("adaptive (oracle, no debounce)", scheduler=nodeb, predictor=oracle),
    ]
    if vinet is not None:
        modes.append(Mode("adaptive (VINet)", scheduler=scheduler, predictor=vinet))
    modes += list(adaptive)
    for b in baselines if baselines is not None else course.baselines:
        if b not in controllers:
            raise UserError(f"baseline {b!r}: no such controller (have {', '.join(controllers)})")
        modes.append(Mode(f"baseline {b}", fixed=b))
    return modes


def run_course(
    course: Course,
    controllers: Mapping[str, TerrainController],
    modes: Sequence[Mode],
    labels: Mapping[str, str],
    seeds: Sequence[int] | None = None,
    references: Sequence[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> CourseResult:
    """Drive every mode over every (reference, seed) of the course in its world."""
    world = load_world(course.world)
    refs = course.placed()
    if references:
        missing = [r for r in references if r not in refs]
        if missing:
            raise UserError(
                f"course {course.name}: no reference {', '.join(missing)} (have {', '.join(refs)})"
            )
        refs = {r: refs[r] for r in references}
    first = next(iter(controllers.values())).nmpc.settings
    for n, ref in refs.items():
        ref.check_feasible(
            np.array(first.u_min),
            np.array(first.u_max),
            np.array(first.du_max),
            f"course {course.name}: references.{n}",
        )
        if not all(world.contains(float(x), float(y)) for x, y in zip(ref.x[::50], ref.y[::50])):
            raise UserError(
                f"course {course.name}: reference {n} leaves the world's bounds "
                f"{list(world.bounds)}; shorten it or move `start`"
            )
    runs: list[RunRecord] = []
    for mode in modes:
        for rname, ref in refs.items():
            for seed in seeds if seeds is not None else course.seeds:
                if mode.driver is not None:
                    runs.append(_run_driver(mode, world, ref, rname, seed, course, labels))
                    if progress:
                        progress(f"{mode.name} · {rname} · seed {seed}")
                    continue
                sched = None
                if mode.scheduler is not None:
                    sched = Scheduler(list(controllers), mode.scheduler)
                drv = TrackingDriver(
                    controllers,
                    ref,
                    fixed=mode.fixed,
                    scheduler=sched,
                    predictor=mode.predictor(seed) if mode.predictor else None,
                )
                ro = rollout(
                    world,
                    drv,
                    ref.duration + course.settle_s,
                    seed=seed,
                    start_pose=ref.start_pose(),
                )
                f = drv.fault_counts()
                path_classes = [labels.get(str(t), str(t)) for t in ro.terrain]
                runs.append(
                    RunRecord(
                        mode.name,
                        rname,
                        seed,
                        tracking_error(ro.t, ro.pose[:, :2], ref),
                        sched.counts.switches if sched else 0,
                        _ideal_switches(path_classes, sched.settings.fallback) if sched else 0,
                        f["shifted"] + f["safe_stop"],
                        sched.counts.unknown if sched else 0,
                        {k: v for k, v in f.items() if k not in ("shifted", "safe_stop") and v},
                        ro.t,
                        ro.pose[:, :2].copy(),
                        list(drv.log.active),
                        drv.predictor.summary(world, labels)
                        if hasattr(drv.predictor, "summary")
                        else {},
                    )
                )
                if progress:
                    progress(f"{mode.name} · {rname} · seed {seed}")
    return CourseResult(course, runs, refs)


def _run_driver(
    mode: Mode,
    world,
    ref: Reference,
    rname: str,
    seed: int,
    course: Course,
    labels: Mapping[str, str],
) -> RunRecord:
    """One run of a mode whose driver is its own loop (the runtime over a robot bundle)."""
    drv = mode.driver(ref, seed)
    ro = Simulator(world, seed=seed).run(
        drv, ref.duration + course.settle_s, start_pose=ref.start_pose(), keep_history=False
    )
    loop = drv.loop
    counts = dict(loop.events.counts)
    sched = loop.scheduler
    path_classes = [labels.get(str(t), str(t)) for t in ro.terrain]
    return RunRecord(
        mode.name,
        rname,
        seed,
        tracking_error(ro.t, ro.pose[:, :2], ref),
        sched.counts.switches,
        _ideal_switches(path_classes, sched.settings.fallback),
        counts.get("nmpc_shifted", 0) + counts.get("nmpc_safe_stop", 0),
        sched.counts.unknown,
        {k: v for k, v in counts.items() if k.startswith(("camera_", "imu_", "model_", "step_"))},
        ro.t,
        ro.pose[:, :2].copy(),
        [st.active for st in drv.steps],
        {"predictions": counts.get("predictions", 0), "latency": loop.latency.summary()},
    )


def format_course_table(result: CourseResult) -> str:
    """The paper's tracking table: lateral and overall RMSE (m), mean ± std over runs."""
    head = (
        f"{'controller':<32}{'lateral RMSE (m)':>20}{'overall RMSE (m)':>20}{'runs':>6}"
        f"{'switches/transition':>21}{'faults':>8}"
    )
    lines = [
        f"course {result.course.name} (world {result.course.world}; references "
        f"{', '.join(result.references)})",
        head,
        "-" * len(head),
    ]
    for mode, runs in result.by_mode().items():
        lat = np.array([r.error.lateral for r in runs])
        ov = np.array([r.error.overall for r in runs])
        ideal = sum(r.ideal_switches for r in runs)
        sw = sum(r.switches for r in runs)
        per = f"{sw / ideal:.2f} ({sw}/{ideal})" if ideal else "-"
        lines.append(
            f"{mode:<32}{lat.mean():>11.4f} ± {lat.std():.4f}"
            f"{ov.mean():>11.4f} ± {ov.std():.4f}{len(runs):>6}{per:>21}"
            f"{sum(r.faults for r in runs):>8}"
        )
    kinds: dict[str, int] = {}
    for r in result.runs:
        for k, v in r.fault_kinds.items():
            kinds[k] = kinds.get(k, 0) + v
    if kinds:
        lines.append(
            "faults = NMPC steps bridged by the shifted plan or a safe stop; causes: "
            + ", ".join(f"{k} {v}" for k, v in sorted(kinds.items()))
            + " (over_budget: solve slower than time_budget_s, e.g. a loaded CPU)"
        )
    return "\n".join(lines)
