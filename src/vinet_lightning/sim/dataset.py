"""Datasets: profiles (conf/sim/datasets/*.yaml) of many logs, recorded in parallel."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from vinet_lightning.atomic import atomic_path, atomic_write_json, check_overwrite
from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError
from vinet_lightning.sim.terrain import check_terrain_name, load_terrains
from vinet_lightning.sim.world import FIELD_PREFIX, load_world

__all__ = ["DatasetProfile", "LogGroup", "LogSpec", "load_profile", "plan_logs", "record_dataset"]

_KIND_DIR = {"perception": "perception", "excitation": "excitation", "tracking": "tracking"}


@dataclass(frozen=True)
class LogGroup:
    """``count`` logs per world (``worlds``, or one field per name in ``terrains``)."""

    kind: str
    duration_s: float
    driver: str = "wander"
    terrains: list[str] = field(default_factory=list)
    worlds: list[str] = field(default_factory=list)
    count: int = 1
    camera: bool = True
    imu: bool = True

    def __post_init__(self):
        if self.kind not in _KIND_DIR:
            raise ConfigError(f"kind: {self.kind!r} is not one of {', '.join(_KIND_DIR)}")
        if not self.duration_s > 0:
            raise ConfigError(f"duration_s: must be > 0, got {self.duration_s}")
        if self.count < 1:
            raise ConfigError(f"count: must be >= 1, got {self.count}")
        if not (self.terrains or self.worlds):
            raise ConfigError("terrains/worlds: give at least one")


@dataclass(frozen=True)
class DatasetProfile:
    """A dataset: groups of logs and a base seed (log i gets seed + i)."""

    name: str
    groups: list[LogGroup]
    description: str = ""
    seed: int = 0


@dataclass(frozen=True)
class LogSpec:
    """One log to record."""

    rel_path: str
    world: str
    kind: str
    seed: int
    duration_s: float
    driver: str
    camera: bool
    imu: bool


def list_profiles() -> list[str]:
    """Names of the dataset profiles in conf/sim/datasets/."""
    return sorted(p.stem for p in conf_path("sim", "datasets").glob("*.yaml"))


def load_profile(name_or_path: str) -> DatasetProfile:
    """A dataset profile by name or path; unknown names list the valid ones."""
    path = Path(name_or_path)
    if not (path.suffix in (".yaml", ".yml") and path.is_file()):
        path = conf_path("sim", "datasets", f"{name_or_path}.yaml")
        if not path.is_file():
            raise ConfigError(
                f"unknown dataset profile {name_or_path!r}; valid profiles: "
                f"{', '.join(list_profiles())} (or a path to a profile .yaml)"
            )
    data = load_yaml(path)
    prof = from_dict(DatasetProfile, data, str(path))
    cat = load_terrains()
    for gi, g in enumerate(prof.groups):
        for t in g.terrains:
            check_terrain_name(t, cat, f"{path}: groups[{gi}].terrains")
        for w in g.worlds:
            load_world(w)  # unknown worlds raise, listing the valid ones
    return prof


def plan_logs(prof: DatasetProfile) -> list[LogSpec]:
    """Every log of the profile with its path, world and seed (deterministic order)."""
    from vinet_lightning.sim.recorder import make_driver  # noqa: F401  (validates names below)

    specs, i = [], 0
    for g in prof.groups:
        worlds = [FIELD_PREFIX + t for t in g.terrains] + list(g.worlds)
        for w in worlds:
            for _ in range(g.count):
                seed = prof.seed + i
                i += 1
                rel = f"{_KIND_DIR[g.kind]}/{w}_s{seed:04d}.mcap"
                specs.append(LogSpec(rel, w, g.kind, seed, g.duration_s, g.driver, g.camera, g.imu))
    return specs


def _record_one(spec: LogSpec, root: str) -> dict:
    import cv2

    cv2.setNumThreads(1)  # parallelism comes from the worker processes
    from vinet_lightning.sim.recorder import record

    res = record(
        spec.world,
        Path(root) / spec.rel_path,
        duration_s=spec.duration_s,
        seed=spec.seed,
        driver=spec.driver,
        camera=spec.camera,
        imu=spec.imu,
        kind=spec.kind,
        force=True,
    )
    return {
        "path": spec.rel_path,
        "kind": spec.kind,
        "world": spec.world,
        "terrains": res.terrains,
        "seed": spec.seed,
        "duration_s": res.duration_s,
        "frames": res.frames,
        "driver": spec.driver,
        "messages": res.counts,
    }


def record_dataset(
    profile: str | DatasetProfile,
    out: str | os.PathLike[str],
    force: bool = False,
    workers: int = 1,
    progress: bool = True,
) -> dict:
    """Record every log of ``profile`` into ``out`` (written to a temporary folder and renamed
    when complete) and write ``out/dataset.json``; returns its content."""
    from tqdm import tqdm

    from vinet_lightning.sim.recorder import SIM_VERSION, make_driver

    prof = profile if isinstance(profile, DatasetProfile) else load_profile(profile)
    out = Path(out)
    check_overwrite(out, force)
    specs = plan_logs(prof)
    from vinet_lightning.sim.robot import load_robot

    robot = load_robot()
    for s in specs:  # bad driver names fail before any work
        make_driver(s.driver, robot, load_world(s.world), s.seed)
    total = round(sum(s.duration_s for s in specs), 1)
    entries: dict[str, dict] = {}
    with atomic_path(out) as tmp:
        tmp.mkdir(parents=True)
        bar = tqdm(total=total, unit="sim s", desc=f"dataset {prof.name}", disable=not progress)

        def advance(s: LogSpec) -> None:
            bar.n = round(bar.n + s.duration_s, 1)  # no 236.79999999999998 in the bar
            bar.refresh()

        if workers <= 1:
            for s in specs:
                entries[s.rel_path] = _record_one(s, str(tmp))
                advance(s)
        else:
            # spawn, not fork: a forked child inherits OpenCV/OpenMP thread state and can deadlock
            ctx = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
                futs = {pool.submit(_record_one, s, str(tmp)): s for s in specs}
                try:
                    for fut in as_completed(futs):
                        s = futs[fut]
                        entries[s.rel_path] = fut.result()
                        advance(s)
                except BaseException:  # a failed log or Ctrl-C: do not record the rest first
                    for fut in futs:
                        fut.cancel()
                    raise
        bar.close()
        logs = [entries[s.rel_path] for s in specs]
        manifest = {
            "profile": prof.name,
            "description": prof.description,
            "seed": prof.seed,
            "sim_version": SIM_VERSION,
            "logs": logs,
        }
        atomic_write_json(tmp / "dataset.json", manifest)
    return manifest
