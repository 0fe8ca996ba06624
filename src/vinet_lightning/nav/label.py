"""Navigation labels by eq. (1): each unknown terrain gets the known controller that tracks best.

In the simulator every known controller p_x tracks the same reference trajectories on a field of
the unknown terrain i; c_i = argmin_x MSE_i(p_x), MSE over all samples of all trajectories
(``tracking.pool``). For a real robot the same evidence comes from tracking logs (/plan against
/odom, the controller named in the log). The result is a label table (conf/labels/*.yaml) that the
datamodule applies at setup.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from vinet_lightning.control.controller import TerrainController
from vinet_lightning.control.reference import Reference, ReferenceSpec, make_reference
from vinet_lightning.control.tracking import TrackingError, pool, tracking_error
from vinet_lightning.errors import LogError, UserError
from vinet_lightning.nav.fit import log_terrain
from vinet_lightning.terrains import TerrainCatalog, load_catalog

__all__ = [
    "LabelResult",
    "compare_with",
    "format_label_table",
    "label_from_logs",
    "label_terrains",
    "measure_controllers",
    "measure_from_logs",
    "own_terrain_tracking",
    "track_once",
    "write_label_table",
]

# std_msgs/String the runtime writes each step (runtime/mcap_log.py; docs/architecture.md)
ACTIVE_TOPIC = "/controller/active"


@dataclasses.dataclass
class LabelResult:
    """Per terrain, per controller: the pooled tracking error (eq. (1)'s MSE, as RMSE), plus the
    per-trajectory errors behind it; ``labels`` holds the argmin of the pooled overall RMSE."""

    evidence: dict[str, dict[str, TrackingError]]
    per_reference: dict[str, dict[str, dict[str, TrackingError]]]  # terrain → ctl → ref → err
    faults: dict[str, dict[str, int]]  # terrain → ctl → faulty NMPC steps
    source: str = "simulator"
    classes: tuple[str, ...] = ()  # the catalog's known terrains (controllers), in class order
    catalog: str = "paper"  # the terrain catalog's name

    @property
    def labels(self) -> dict[str, str]:
        """eq. (1): c_i = argmin_x MSE_i(p_x) for each evaluated terrain."""
        out = {}
        for terrain, per in self.evidence.items():
            ok = {c: e.overall for c, e in per.items() if np.isfinite(e.overall)}
            if ok:
                out[terrain] = min(ok, key=ok.get)
        return out


def track_once(
    controllers: Mapping[str, TerrainController],
    controller: str,
    world: str,
    ref: Reference,
    seed: int,
    settle_s: float = 1.0,
) -> tuple[TrackingError, int]:
    """One closed-loop run of ``controller`` along ``ref`` in ``world``: (error, faulty steps)."""
    from vinet_lightning.nav.driver import TrackingDriver
    from vinet_lightning.sim.simulator import rollout

    drv = TrackingDriver(controllers, ref, fixed=controller)
    ro = rollout(world, drv, ref.duration + settle_s, seed=seed, start_pose=ref.start_pose())
    faults = drv.fault_counts()
    return tracking_error(ro.t, ro.pose[:, :2], ref), faults["shifted"] + faults["safe_stop"]


def label_terrains(
    controllers: Mapping[str, TerrainController],
    references: Mapping[str, ReferenceSpec],
    terrains: Sequence[str] | None = None,
    seeds: Sequence[int] = (0,),
    progress: Callable[[str], None] | None = None,
    catalog: TerrainCatalog | None = None,
) -> LabelResult:
    """Run every controller over every reference (and seed) on a field of each terrain.

    ``catalog`` (default: the default catalog) must hold every controller among its known
    terrains; its known terrains are the label table's classes; ``terrains`` default to its
    unknown and navigation-only ones."""
    if not controllers:
        raise UserError("no controllers to compare; run `python -m vinet_lightning.nav fit` first")
    cat = catalog or load_catalog()
    _check_controllers(controllers, cat)
    terrains = list(cat.unknown + cat.nav_only) if terrains is None else terrains
    from vinet_lightning.sim.terrain import check_simulated

    check_simulated(terrains, "nav label without --logs (label from tracking logs: --logs)")
    refs = _references(controllers, references)
    evidence: dict[str, dict[str, TrackingError]] = {}
    per_ref: dict[str, dict[str, dict[str, TrackingError]]] = {}
    faults: dict[str, dict[str, int]] = {}
    for terrain in terrains:
        evidence[terrain], per_ref[terrain], faults[terrain] = {}, {}, {}
        for ctl in controllers:
            runs = _track_all(controllers, ctl, terrain, refs, seeds, progress)
            evidence[terrain][ctl], per_ref[terrain][ctl], faults[terrain][ctl] = runs
    return LabelResult(evidence, per_ref, faults, classes=cat.known, catalog=cat.name)


def own_terrain_tracking(
    controllers: Mapping[str, TerrainController],
    references: Mapping[str, ReferenceSpec],
    seeds: Sequence[int] = (0,),
    progress: Callable[[str], None] | None = None,
    catalog: TerrainCatalog | None = None,
) -> LabelResult:
    """Each controller p_x along every reference (and seed) on a field of its own terrain x: the
    tracking error a registry policy bounds (``tracking_rmse_max_m``); the same closed-loop runs
    and pooled error as eq. (1), on the diagonal only."""
    if not controllers:
        raise UserError("no controllers to measure; run `python -m vinet_lightning.nav fit` first")
    cat = catalog or load_catalog()
    _check_controllers(controllers, cat)
    from vinet_lightning.sim.terrain import check_simulated

    check_simulated(list(controllers), "measuring the controllers in the simulator")
    refs = _references(controllers, references)
    evidence, per_ref, faults = {}, {}, {}
    for t in controllers:
        e, by_ref, nf = _track_all(controllers, t, t, refs, seeds, progress)
        evidence[t], per_ref[t], faults[t] = {t: e}, {t: by_ref}, {t: nf}
    return LabelResult(evidence, per_ref, faults, classes=cat.known, catalog=cat.name)


def measure_controllers(
    bundles: str | os.PathLike[str],
    controllers: Mapping[str, TerrainController],
    references: Mapping[str, ReferenceSpec],
    seeds: Sequence[int] = (0,),
    progress: Callable[[str], None] | None = None,
    catalog: TerrainCatalog | None = None,
) -> LabelResult:
    """``own_terrain_tracking`` written into ``bundles/controllers.json``: per controller its
    RMSE (m) and how it was measured (simulator world, references, seeds, per reference, faults,
    commit and time)."""
    from vinet_lightning.nav.fit import write_tracking
    from vinet_lightning.provenance import provenance

    res = own_terrain_tracking(controllers, references, seeds, progress, catalog)
    prov = provenance(seed=list(seeds))
    stamp = {k: prov[k] for k in ("commit", "dirty", "time_utc")}
    rmse, how = {}, {}
    for t, per in res.evidence.items():
        e = per[t]
        rmse[t] = e.overall
        how[t] = {
            "source": "simulator",
            "world": f"field_{t}",
            "method": "closed-loop NMPC of this controller alone along each reference (settle "
            "1 s); RMSE of the position to the reference in its path frame, pooled "
            "over all samples of all runs (the error of eq. 1)",
            "references": {n: dataclasses.asdict(sp) for n, sp in references.items()},
            "seeds": list(seeds),
            **e.as_dict(),
            "samples": e.samples,
            "per_reference": {n: round(x.overall, 6) for n, x in res.per_reference[t][t].items()},
            "faulty_steps": res.faults[t][t],
            **stamp,
        }
    write_tracking(bundles, rmse, how)
    return res


def measure_from_logs(
    bundles: str | os.PathLike[str],
    controllers: Sequence[str],
    paths: Sequence[str | os.PathLike[str]],
    progress: Callable[[str], None] | None = None,
    catalog: TerrainCatalog | None = None,
    topics=None,
    sidecar: str | os.PathLike[str] | None = None,
) -> dict[str, TrackingError]:
    """Each controller's tracking RMSE on its own terrain from held-out tracking logs (a real
    robot: /plan against /odom, as ``label_from_logs``), written into ``bundles/controllers.json``;
    controllers without a log of their own terrain are left out (returned: those measured)."""
    from vinet_lightning.nav.fit import write_tracking
    from vinet_lightning.provenance import provenance

    res = label_from_logs(paths, progress, catalog, topics, sidecar)
    found = {t: res.evidence[t][t] for t in controllers if t in res.evidence.get(t, {})}
    prov = provenance()
    stamp = {k: prov[k] for k in ("commit", "dirty", "time_utc")}
    how = {
        t: {
            "source": "logs",
            "logs": [str(p) for p in paths],
            "method": "/odom against /plan of the tracking logs this controller drove on its own "
            "terrain; RMSE in the plan's path frame, pooled over all their samples",
            **e.as_dict(),
            "samples": e.samples,
            **stamp,
        }
        for t, e in found.items()
    }
    if found:
        write_tracking(bundles, {t: e.overall for t, e in found.items()}, how)
    return found


def _references(
    controllers: Mapping[str, TerrainController], references: Mapping[str, ReferenceSpec]
) -> dict[str, Reference]:
    """The references, each checked feasible under the controllers' NMPC bounds."""
    if not references:
        raise UserError("no reference trajectories; check conf/control/references.yaml")
    refs = {name: make_reference(spec, name) for name, spec in references.items()}
    first = next(iter(controllers.values())).nmpc.settings
    for name, ref in refs.items():
        ref.check_feasible(
            np.array(first.u_min),
            np.array(first.u_max),
            np.array(first.du_max),
            f"references.{name}",
        )
    return refs


def _track_all(
    controllers: Mapping[str, TerrainController],
    ctl: str,
    terrain: str,
    refs: Mapping[str, Reference],
    seeds: Sequence[int],
    progress: Callable[[str], None] | None,
) -> tuple[TrackingError, dict[str, TrackingError], int]:
    """``ctl`` along every reference and seed on ``field_<terrain>``: (pooled error, pooled per
    reference, faulty NMPC steps)."""
    runs, by_ref, nf = [], {}, 0
    for rname, ref in refs.items():
        errs = []
        for seed in seeds:
            err, f = track_once(controllers, ctl, f"field_{terrain}", ref, seed)
            errs.append(err)
            nf += f
            if progress:
                progress(f"{terrain} · {ctl} · {rname}")
        by_ref[rname] = pool(errs)
        runs += errs
    return pool(runs), by_ref, nf


def _check_controllers(controllers: Mapping[str, TerrainController], cat: TerrainCatalog) -> None:
    """Every controller must be a known terrain of the catalog (the classes a label names)."""
    stray = [c for c in controllers if c not in cat.known]
    if stray:
        raise UserError(
            f"controllers {', '.join(stray)} are not known terrains of catalog {cat.name!r} "
            f"({', '.join(cat.known)}); pass the catalog they were fitted for (--catalog)"
        )


# -- from logs (a real robot) ----------------------------------------------------------------------
def _reference_from_plan(plan: np.ndarray, where: str) -> Reference:
    """A Reference through the planned (t, x, y) poses; heading from the path tangent."""
    t, idx = np.unique(plan[:, 0], return_index=True)
    xy = plan[idx, 1:3]
    if len(t) < 3:
        raise LogError(f"{where}: /plan has {len(t)} timed poses; at least 3 are needed")
    d = np.gradient(xy, axis=0)
    moving = np.linalg.norm(d, axis=1) > 1e-9
    if not moving.any():
        raise LogError(f"{where}: /plan does not move; nothing to track")
    th = np.arctan2(d[:, 1], d[:, 0])
    th[~moving] = np.interp(np.flatnonzero(~moving), np.flatnonzero(moving), th[moving])
    th = np.unwrap(th)
    v = np.gradient(
        np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))]), t
    )
    return Reference("plan", t, xy[:, 0], xy[:, 1], th, v, np.gradient(th, t))


def _controller_of(path: Path, metadata: Mapping[str, Mapping[str, str]], active: list[str]) -> str:
    """The controller that drove a log: /controller/active (majority), a `controller` metadata
    key, or the simulator's driver name ``nmpc_<terrain>``."""
    if active:
        vals, counts = np.unique(np.asarray(active), return_counts=True)
        return str(vals[np.argmax(counts)])
    for rec in metadata.values():
        if rec.get("controller"):
            return str(rec["controller"])
    drv = str(metadata.get("vinet_sim", {}).get("driver", ""))
    if drv.startswith("nmpc_") and drv != "nmpc_adaptive":
        return drv[len("nmpc_") :]
    raise LogError(
        f"{path}: cannot tell which controller tracked this log (no /controller/active,"
        " no `controller` metadata, driver is not nmpc_<terrain>); record it with a "
        "fixed TrackingDriver or add the metadata"
    )


def label_from_logs(
    paths: Sequence[str | os.PathLike[str]],
    progress: Callable[[str], None] | None = None,
    catalog: TerrainCatalog | None = None,
    topics=None,
    sidecar: str | os.PathLike[str] | None = None,
) -> LabelResult:
    """eq. (1) from tracking logs: RMSE of /odom against /plan per (terrain, controller);
    controllers that are not known terrains of ``catalog`` (default: the paper's) are refused.
    Another robot's logs: ``topics`` (its topic map), ``sidecar`` (each log's terrain)."""
    from vinet_lightning.logs.semantic import load_sidecar

    cat = catalog or load_catalog()
    entries = load_sidecar(sidecar) if sidecar else None
    from vinet_lightning.logs import load_topic_map, read_log
    from vinet_lightning.logs.streams import extract_streams

    tmap = load_topic_map(topics or "default")
    wanted = {t for t in tmap.streams().values() if t} | {ACTIVE_TOPIC}

    runs: dict[str, dict[str, list[TrackingError]]] = {}
    for p in paths:
        path = Path(p)
        log = read_log(path, wanted)
        s = extract_streams(log, tmap, require=("odom", "plan"))
        meta = s.metadata or {}
        active = [str(getattr(m, "data", "")) for _, m in log.messages.get(ACTIVE_TOPIC, [])]
        ctl = _controller_of(path, meta, [a for a in active if a])
        if ctl not in cat.known:
            raise LogError(
                f"{path}: tracked by controller {ctl!r}, which is not a known terrain of catalog "
                f"{cat.name!r} ({', '.join(cat.known)}); pass the catalog of that robot"
            )
        terrain = log_terrain(s, path, "tracking", entries)
        ref = _reference_from_plan(s.plan, str(path)) if s.plan is not None else None
        if ref is None:
            raise LogError(f"{path}: no /plan messages; a tracking log needs its reference")
        odom = s.odom
        keep = (odom[:, 0] >= ref.t[0]) & (odom[:, 0] <= ref.t[-1] + 1.0)
        if keep.sum() < 10:
            raise LogError(f"{path}: only {int(keep.sum())} /odom messages during the /plan")
        runs.setdefault(terrain, {}).setdefault(ctl, []).append(
            tracking_error(odom[keep, 0], odom[keep, 1:3], ref)
        )
        if progress:
            progress(f"{terrain} · {ctl} · {path.name}")
    if not runs:
        raise UserError("no tracking logs given; pass --logs with .mcap files or folders")
    evidence = {t: {c: pool(e) for c, e in per.items()} for t, per in runs.items()}
    return LabelResult(evidence, {}, {}, source="logs", classes=cat.known, catalog=cat.name)


# -- the table ------------------------------------------------------------------------------------
def table_dict(result: LabelResult, name: str = "sim_eq1", note: str = "") -> dict:
    """The label-table mapping (conf/labels contract): classes, labels (known → themselves)."""
    known = list(result.classes)
    labels = {k: k for k in known}  # eq. (1): a known terrain is its own class, whatever runs say
    labels.update({t: c for t, c in result.labels.items() if t not in known})
    evidence = {t: {c: e.as_dict() for c, e in per.items()} for t, per in result.evidence.items()}
    return {
        "name": name,
        "source": f"eq. (1) over {result.source} tracking runs" + (f" ({note})" if note else ""),
        "catalog": result.catalog,
        "classes": known,
        "labels": labels,
        "evidence": evidence,
    }


def write_label_table(
    path: str | os.PathLike[str], result: LabelResult, force: bool = False, note: str = ""
) -> Path:
    """Write the table atomically as YAML; refuses to replace an existing file unless ``force``.

    The written file is read back with the datamodule's loader before it replaces the old one.
    """
    import yaml

    from vinet_lightning.atomic import atomic_write_text, check_overwrite
    from vinet_lightning.config import from_dict
    from vinet_lightning.data.labels import LabelTable

    path = Path(path)
    check_overwrite(path, force)
    data = table_dict(result, path.stem, note)
    header = (
        "# Navigation labels derived by eq. (1) (written by `python -m vinet_lightning.nav "
        "label`; do not edit by hand).\n# evidence: RMSE (m) of each known controller, pooled"
        " over all runs on that terrain.\n"
    )
    text = header + yaml.safe_dump(data, sort_keys=False)
    # the contract: the datamodule's loader must accept what we write (same parse, same checks)
    from_dict(LabelTable, yaml.safe_load(text), str(path))
    atomic_write_text(path, text)
    return path


def compare_with(result: LabelResult, reference: Mapping[str, str]) -> tuple[int, int]:
    """(agreements, compared) of the derived labels against another mapping (e.g. the paper's)."""
    both = [t for t in result.labels if t in reference and t not in result.classes]
    return sum(result.labels[t] == reference[t] for t in both), len(both)


def format_label_table(result: LabelResult, paper: Mapping[str, str] | None = None) -> str:
    """The per-terrain RMSE table (overall / lateral, mm) with the derived label and the paper's."""
    ctls = list(next(iter(result.evidence.values())))
    head = f"{'terrain':<17}" + "".join(f"{c:>18}" for c in ctls) + f"  {'eq.(1) label':<14}"
    head += "  paper" if paper else ""
    lines = ["overall / lateral RMSE (mm) per controller; * = least overall", head, "-" * len(head)]
    labels = result.labels
    for terrain, per in result.evidence.items():
        row = f"{terrain:<17}"
        for c in ctls:
            e = per.get(c)
            cell = "n/a" if e is None else f"{1e3 * e.overall:.1f}/{1e3 * e.lateral:.1f}"
            row += f"{(('*' if labels.get(terrain) == c else '') + cell):>18}"
        lab = labels.get(terrain, "?")
        if terrain in result.classes:  # eq. (1) assumes argmin_x MSE_i(p_x) = i: does it hold?
            lab = f"{terrain} ({'holds' if lab == terrain else 'best: ' + lab})"
        row += f"  {lab:<14}"
        if paper:
            pl = paper.get(terrain, "-")
            row += f"  {pl}{'' if terrain in result.classes or pl == lab else '  (differs)'}"
        lines.append(row)
    agree, n = compare_with(result, paper) if paper else (0, 0)
    if n:
        lines.append(f"agreement with the paper's mapping (unknown terrains): {agree}/{n}")
    return "\n".join(lines)
