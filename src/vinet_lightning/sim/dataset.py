"""Datasets: profiles (conf/sim/datasets/*.yaml) of many logs, recorded in parallel."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from vinet_lightning.atomic import atomic_path, atomic_write_json, check_overwrite
from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError
from vinet_lightning.sim.material import jitter_visual, load_prior, material_visual, mixed_material
from vinet_lightning.sim.recorder import SIM_VERSION, make_driver, record
from vinet_lightning.sim.robot import load_robot
from vinet_lightning.sim.terrain import check_terrain_name, load_terrains
from vinet_lightning.sim.world import FIELD_PREFIX, load_world
from vinet_lightning.terrains import load_catalog

__all__ = ["DatasetProfile", "LogGroup", "LogSpec", "load_profile", "plan_logs", "record_dataset"]

_KIND_DIR = {"perception": "perception", "excitation": "excitation", "tracking": "tracking"}
_ROLES = ("known", "unknown", "classified", "nav_only")
COUPLINGS = ("authored", "material", "permuted")
APPEARANCES = ("fixed", "per_log")


@dataclass(frozen=True)
class LogGroup:
    """``count`` logs per world (``worlds``, or one field per name in ``terrains``)."""

    kind: str
    duration_s: float
    driver: str = "wander"
    terrains: list[str] = field(default_factory=list)
    worlds: list[str] = field(default_factory=list)
    terrains_from: str | None = None
    """Terrains from the profile's ``catalog``: known, unknown, classified or nav_only."""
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
        if not (self.terrains or self.worlds or self.terrains_from):
            raise ConfigError("terrains/worlds/terrains_from: give at least one")
        if self.terrains_from not in (None, *_ROLES):
            raise ConfigError(
                f"terrains_from: {self.terrains_from!r} is not one of {', '.join(_ROLES)}"
            )


@dataclass(frozen=True)
class DatasetProfile:
    """A dataset: groups of logs and a base seed (log i gets seed + i)."""

    name: str
    groups: list[LogGroup]
    description: str = ""
    seed: int = 0
    coupling: str = "authored"
    """How look and mechanics relate (sim/material.py): ``authored`` (conf/sim/terrains.yaml as
    written), ``material`` (physics from the material, look from it mixed with an independent
    draw by ``rho``) or ``permuted`` (looks shuffled among the profile's terrains)."""
    rho: float = 1.0
    appearance: str = "fixed"
    """``per_log``: every log varies each terrain's hue, wetness and brightness (appearance only)."""
    catalog: str | None = None
    """A terrain catalog (conf/terrains/) whose lists groups take with ``terrains_from``."""

    def __post_init__(self):
        if self.coupling not in COUPLINGS:
            raise ConfigError(f"coupling: {self.coupling!r} is not one of {', '.join(COUPLINGS)}")
        if not (isinstance(self.rho, (int, float)) and 0.0 <= self.rho <= 1.0):
            raise ConfigError(f"rho: must be in [0, 1], got {self.rho!r}")
        if self.appearance not in APPEARANCES:
            raise ConfigError(
                f"appearance: {self.appearance!r} is not one of {', '.join(APPEARANCES)}"
            )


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
    coupling: str = "authored"
    rho: float = 1.0
    appearance: str = "fixed"
    profile_seed: int = 0
    pool: tuple[str, ...] = ()  # the profile's terrains, among which looks are mixed/permuted

    @property
    def restyled(self) -> bool:
        """Whether this log's terrains look other than their catalogue entry."""
        return self.coupling != "authored" or self.appearance != "fixed"


def list_profiles() -> list[str]:
    """Names of the dataset profiles in conf/sim/datasets/."""
    return sorted(p.stem for p in conf_path("sim", "datasets").glob("*.yaml"))


def load_profile(name_or_path: str, **overrides) -> DatasetProfile:
    """A dataset profile by name or path; unknown names list the valid ones. ``overrides``
    (coupling, rho, appearance, catalog, seed; None = the profile's) replace its fields."""
    path = Path(name_or_path)
    if not (path.suffix in (".yaml", ".yml") and path.is_file()):
        path = conf_path("sim", "datasets", f"{name_or_path}.yaml")
        if not path.is_file():
            raise ConfigError(
                f"unknown dataset profile {name_or_path!r}; valid profiles: "
                f"{', '.join(list_profiles())} (or a path to a profile .yaml)"
            )
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of profile fields")
    data = {**data, **{k: v for k, v in overrides.items() if v is not None}}
    prof = from_dict(DatasetProfile, data, str(path))
    cat = load_terrains()
    if prof.catalog is not None:
        tc = load_catalog(prof.catalog)
        missing = [n for n in tc.terrains if n not in cat]
        if missing:
            raise ConfigError(
                f"{path}: catalog: terrain catalog {tc.name!r} ({tc.source}) names "
                f"{', '.join(missing)}, which the simulator lacks (conf/sim/terrains.yaml, "
                "conf/sim/materials.yaml paper_like as m_<name>, conf/sim/sampled/); write its "
                "sim terrains with `python -m vinet_lightning.sim catalog`"
            )
    for gi, g in enumerate(prof.groups):
        if g.terrains_from and prof.catalog is None:
            raise ConfigError(f"{path}: groups[{gi}].terrains_from needs the profile's `catalog`")
        for t in g.terrains:
            check_terrain_name(t, cat, f"{path}: groups[{gi}].terrains")
        for w in g.worlds:
            load_world(w)  # unknown worlds raise, listing the valid ones
    if prof.coupling == "material":
        lacking = [t for t in _pool(prof) if cat[t].material is None]
        if lacking:
            raise ConfigError(
                f"{path}: coupling: `material` needs material terrains, but "
                f"{', '.join(lacking)} are authored (conf/sim/terrains.yaml); use their material "
                "versions (m_<name>) or a sampled catalog, or coupling authored/permuted"
            )
    return prof


def _group_terrains(prof: DatasetProfile, g: LogGroup) -> list[str]:
    names = list(g.terrains)
    if g.terrains_from:
        tc = load_catalog(prof.catalog)
        role = tc.classified if g.terrains_from == "classified" else getattr(tc, g.terrains_from)
        names += [t for t in role if t not in names]
    return names


def _pool(prof: DatasetProfile) -> tuple[str, ...]:
    """Every terrain the profile's logs drive on (fields and worlds), in first-seen order."""
    out: list[str] = []
    for g in prof.groups:
        for t in _group_terrains(prof, g):
            if t not in out:
                out.append(t)
        for w in g.worlds:
            out += [t for t in load_world(w).terrain_names if t not in out]
    return tuple(out)


def log_terrains(spec: LogSpec) -> dict:
    """The simulator's terrains as this log sees them: the catalogue, with the looks of the
    profile's terrains set by its coupling and (``per_log``) varied for this log's seed."""

    base = load_terrains()
    if not spec.restyled:
        return base
    prior = load_prior()
    looks = {n: base[n].visual for n in spec.pool}
    if spec.coupling == "material":
        looks = {
            n: material_visual(mixed_material(base[n].material, spec.rho, spec.profile_seed, n))
            for n in spec.pool
        }
    elif spec.coupling == "permuted" and len(spec.pool) > 1:
        names = list(spec.pool)
        rng = np.random.default_rng([spec.profile_seed & 0xFFFFFFFF, 0x5E3D])
        while True:  # a derangement: no terrain keeps its own look
            perm = rng.permutation(len(names))
            if all(int(p) != i for i, p in enumerate(perm)):
                break
        looks = {n: looks[names[int(p)]] for n, p in zip(names, perm)}
    if spec.appearance == "per_log":
        for k, n in enumerate(spec.pool):
            rng = np.random.default_rng([spec.seed & 0xFFFFFFFF, 0xA77E, k])
            looks[n] = jitter_visual(looks[n], rng, prior.per_log)
    out = dict(base)
    for n, vis in looks.items():
        out[n] = replace(base[n], visual=vis)
    return out


def plan_logs(prof: DatasetProfile) -> list[LogSpec]:
    """Every log of the profile with its path, world and seed (deterministic order)."""

    specs, i = [], 0
    pool = _pool(prof)
    for g in prof.groups:
        worlds = [FIELD_PREFIX + t for t in _group_terrains(prof, g)] + list(g.worlds)
        for w in worlds:
            for _ in range(g.count):
                seed = prof.seed + i
                i += 1
                rel = f"{_KIND_DIR[g.kind]}/{w}_s{seed:04d}.mcap"
                specs.append(
                    LogSpec(
                        rel,
                        w,
                        g.kind,
                        seed,
                        g.duration_s,
                        g.driver,
                        g.camera,
                        g.imu,
                        prof.coupling,
                        float(prof.rho),
                        prof.appearance,
                        prof.seed,
                        pool,
                    )
                )
    return specs


def _record_one(spec: LogSpec, root: str) -> dict:
    import cv2

    cv2.setNumThreads(1)  # parallelism comes from the worker processes

    world = load_world(spec.world, terrains=log_terrains(spec)) if spec.restyled else spec.world
    res = record(
        world,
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

    prof = profile if isinstance(profile, DatasetProfile) else load_profile(profile)
    out = Path(out)
    check_overwrite(out, force)
    specs = plan_logs(prof)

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
            "coupling": prof.coupling,
            "rho": prof.rho,
            "appearance": prof.appearance,
            "catalog": prof.catalog,
            "sim_version": SIM_VERSION,
            "logs": logs,
        }
        atomic_write_json(tmp / "dataset.json", manifest)
    return manifest
