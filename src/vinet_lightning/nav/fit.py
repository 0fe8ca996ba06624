"""Fit one controller per known terrain: {S, u} pairs (sim excitation or logs) → GP → bundle."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.artifacts.controllers import INDEX, ControllersRecord, CostMatrix
from vinet_lightning.control.controller import TerrainController
from vinet_lightning.control.gp import GPSettings
from vinet_lightning.control.settings import load_gp_settings, load_nmpc_settings
from vinet_lightning.control.terrain_gp import TerrainGP
from vinet_lightning.errors import LogError, UserError
from vinet_lightning.terrains import TerrainCatalog, default_catalog, load_catalog

__all__ = [
    "bundle_catalog",
    "excitation_pairs",
    "fit_controllers",
    "load_controllers",
    "log_terrain",
    "pairs_from_log",
    "pairs_from_streams",
    "write_cost",
    "write_tracking",
]


def _pair(t_pwm: np.ndarray, pwm: np.ndarray, t_odom: np.ndarray, vw: np.ndarray, lag_s: float):
    """PWM applied at t paired with the twist measured at t + lag (the motors' response time)."""
    tq = t_pwm + lag_s
    keep = (tq >= t_odom[0]) & (tq <= t_odom[-1])
    u = np.stack([np.interp(tq[keep], t_odom, vw[:, 0]), np.interp(tq[keep], t_odom, vw[:, 1])], 1)
    return u, pwm[keep]


def excitation_pairs(
    terrain: str, duration_s: float = 80.0, seed: int = 0, lag_s: float = 0.1
) -> tuple[np.ndarray, np.ndarray]:
    """{u, S} pairs from a simulated excitation run on ``field_<terrain>`` (20 Hz: 80 s → 1,600).

    u is the odometry twist [v, ω] (with the simulator's odometry noise), S the applied PWM.
    """
    from vinet_lightning.sim.drivers import ExcitationDriver
    from vinet_lightning.sim.robot import load_robot
    from vinet_lightning.sim.simulator import rollout
    from vinet_lightning.sim.world import load_world

    robot = load_robot()
    world = load_world(f"field_{terrain}")
    driver = ExcitationDriver(robot, world.bounds, seed=seed)
    ro = rollout(world, driver, duration_s, seed=seed)
    rng = np.random.default_rng(seed + 1)
    noise = np.array([robot.odom.v_noise, robot.odom.w_noise])
    twist = ro.twist + noise * rng.standard_normal(ro.twist.shape)
    return _pair(ro.t, ro.pwm, ro.t, twist, lag_s)


def pairs_from_streams(
    streams, lag_s: float = 0.1, where: str = "log", warnings: list[str] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """{u, S} pairs from a log's /cmd_pwm and /odom (``vinet_lightning.logs.Streams``).

    Messages with NaN/inf are dropped (counted in ``warnings``): one bad message must not cost
    the whole log; the GP's own checks then decide whether enough pairs are left.
    """
    odom, pwm = streams.odom, streams.pwm
    for name in ("odom", "pwm"):
        arr = odom if name == "odom" else pwm
        bad = ~np.isfinite(arr).all(1) if len(arr) else np.zeros(0, bool)
        if bad.any():
            if warnings is not None:
                warnings.append(
                    f"{where}: {int(bad.sum())} /{name} message(s) with NaN/inf dropped"
                )
            arr = arr[~bad]
            odom, pwm = (arr, pwm) if name == "odom" else (odom, arr)
    if len(odom) < 2 or len(pwm) < 2:
        raise LogError(
            f"{where}: needs /odom and /cmd_pwm messages to fit a GP (found {len(odom)} odom, "
            f"{len(pwm)} pwm); record an excitation log on this terrain"
        )
    return _pair(pwm[:, 0], pwm[:, 1:3], odom[:, 0], odom[:, 4:6], lag_s)


def log_terrain(streams, path, kind: str, sidecar=None) -> str:
    """The one terrain of a single-terrain log: from a sidecar entry that matches it (the most
    frequent name over its odometry times), its ``vinet_sim`` metadata, else the most frequent
    ``/terrain/ground_truth`` value; a clear error when none says."""
    if sidecar:
        sem = streams.semantic(sidecar)
        if sem.source == "sidecar":
            names = sem.at(streams.odom[:, 0]) if len(streams.odom) else sem.names
            names = names[names != ""]
            if len(names):
                vals, counts = np.unique(names, return_counts=True)
                return str(vals[np.argmax(counts)])
    meta = (streams.metadata or {}).get("vinet_sim", {})
    names = [n for n in str(meta.get("terrains", "")).split(",") if n]
    if len(names) == 1:
        return names[0]
    if streams.terrain is not None and len(streams.terrain):
        vals, counts = np.unique(streams.terrain["name"], return_counts=True)
        return str(vals[np.argmax(counts)])
    raise LogError(
        f"{path}: cannot tell the terrain (no sidecar entry, no vinet_sim.terrains metadata and "
        f"no terrain topic); record one terrain per {kind} log or name it in a --sidecar"
    )


def pairs_from_log(
    path: str | os.PathLike[str],
    lag_s: float = 0.1,
    warnings: list[str] | None = None,
    topics=None,
    sidecar=None,
) -> tuple[str, np.ndarray, np.ndarray]:
    """(terrain, u, S) from one excitation log read through ``topics`` (a topic map; default
    ``default``); the terrain comes from ``sidecar`` entries (``labels.load_sidecar``), its
    `vinet_sim` metadata (a single terrain) or else from the terrain topic (the majority)."""
    from vinet_lightning.logs.streams import load_streams

    s = load_streams(path, topics, require=("odom", "pwm"))
    terrain = log_terrain(s, path, "excitation", sidecar)
    u, pwm = pairs_from_streams(s, lag_s, str(path), warnings)
    if warnings is not None:
        warnings += [f"{path}: {w}" for w in s.warnings]
    return terrain, u, pwm


def fit_controllers(
    out: str | os.PathLike[str],
    terrains: Sequence[str] | None = None,
    logs: Sequence[str | os.PathLike[str]] | None = None,
    duration_s: float = 80.0,
    seed: int = 0,
    gp_settings: GPSettings | None = None,
    nmpc_conf: str | os.PathLike[str] | None = None,
    torchscript: bool = True,
    progress: Callable[[str], None] | None = None,
    warnings: list[str] | None = None,
    catalog: TerrainCatalog | str | None = None,
    topics=None,
    sidecar: str | os.PathLike[str] | None = None,
) -> dict[str, TerrainController]:
    """Fit a GP per known terrain and write ``out/<terrain>/`` bundles (GP + NMPC settings +
    solver) and ``out/controllers.json`` (the catalog and the terrains, in class order).

    ``terrains`` defaults to the catalog's known terrains (with ``logs``: those the logs hold).
    With ``logs`` (excitation MCAP files or a dataset folder's excitation/*.mcap) the pairs come
    from /cmd_pwm and /odom; without, from a simulated excitation run per terrain. What was
    dropped from the logs (NaN/inf, time going backwards) is appended to ``warnings``. Another
    robot's logs: ``topics`` (its topic map) and ``sidecar`` (a file naming each log's terrain).
    """
    cat = load_catalog(catalog)
    entries = None
    if sidecar:
        from vinet_lightning.logs.semantic import load_sidecar

        entries = load_sidecar(sidecar)
    gs = gp_settings or load_gp_settings()
    if terrains is not None:
        bad = [t for t in terrains if t not in cat.known]
        if bad:
            raise UserError(
                f"{', '.join(bad)}: not a known terrain of catalog {cat.name!r} ({cat.source}); "
                f"controllers are fitted for its known terrains {', '.join(cat.known)}"
            )
    found: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    if logs:
        for path in logs:
            terrain, u, pwm = pairs_from_log(
                path, warnings=warnings, topics=topics, sidecar=entries
            )
            found.setdefault(terrain, []).append((u, pwm))
        others = sorted(t for t in found if t not in cat.known)
        if others and warnings is not None:
            warnings.append(
                f"excitation logs of terrains that are not known in catalog "
                f"{cat.name!r} were not used: {', '.join(others)}"
            )
        if terrains is None:
            terrains = [t for t in cat.known if t in found]
            if not terrains:
                raise UserError(
                    f"none of the {len(logs)} excitation logs is on a known terrain of catalog "
                    f"{cat.name!r} ({', '.join(cat.known)}); they hold "
                    f"{', '.join(sorted(found)) or 'no terrain'}"
                )
        missing = [t for t in terrains if t not in found]
        if missing:
            raise UserError(
                f"no excitation log for {', '.join(missing)} among {len(logs)} logs; "
                "record them (sim dataset) or pass --terrains"
            )
    else:
        terrains = list(cat.known) if terrains is None else list(terrains)
        from vinet_lightning.sim.terrain import check_simulated

        check_simulated(terrains, "nav fit without --logs")
    pairs = {t: found.get(t, []) for t in terrains}
    out = Path(out)
    result = {}
    for terrain in terrains:
        if progress:
            progress(terrain)
        if logs:
            u = np.concatenate([p[0] for p in pairs[terrain]])
            pwm = np.concatenate([p[1] for p in pairs[terrain]])
        else:
            u, pwm = excitation_pairs(terrain, duration_s, seed)
        gp = TerrainGP.fit(terrain, u, pwm, gs)
        ctl = TerrainController.build(terrain, gp, load_nmpc_settings(terrain, nmpc_conf))
        ctl.save(out / terrain, torchscript=torchscript)
        result[terrain] = ctl
    _write_index(out, cat, refitted=list(terrains))
    return result


def _write_index(out: Path, cat: TerrainCatalog, refitted: Sequence[str] = ()) -> None:
    """``controllers.json``: the catalog and every bundle present, in the catalog's class order;
    the tracking measurements of bundles kept as they were (not of those ``refitted`` now); a
    cost matrix only while none of its controllers was refitted."""
    present = [t for t in cat.known if (out / t / "manifest.json").is_file()]
    keep = [t for t in present if t not in set(refitted)]
    try:
        prev = ControllersRecord.read(out)
    except UserError:  # a damaged record is replaced by the one written now
        prev = None
    rmse = {k: v for k, v in prev.tracking_rmse.items() if k in keep} if prev else {}
    how = {k: v for k, v in prev.tracking_measured.items() if k in keep} if prev else {}
    cost = (
        prev.cost if prev and prev.cost and not set(refitted) & set(prev.cost.controllers) else None
    )
    ControllersRecord(cat.to_dict(), tuple(present), rmse, how, cost).write(out)


def write_tracking(
    bundles: str | os.PathLike[str],
    rmse: Mapping[str, float],
    measured: Mapping[str, Mapping[str, Any]],
) -> Path:
    """Record each controller's measured tracking RMSE on its own terrain (metres) in
    ``controllers.json`` (``tracking_rmse``, what a registry policy's ``tracking_rmse_max_m``
    checks) with how it was measured (``tracking_measured``: source, references, seeds, ...)."""
    path = Path(bundles) / INDEX
    rec = ControllersRecord.read(bundles)
    if rec is None:
        raise UserError(f"{path}: no controllers.json; run `python -m vinet_lightning.nav fit`")
    stray = sorted(set(rmse) - set(rec.terrains))
    if stray:
        raise UserError(f"{path}: no bundle for {', '.join(stray)}; cannot record its tracking")
    bad = [t for t, v in rmse.items() if not np.isfinite(v)]
    if bad:
        raise UserError(f"tracking RMSE of {', '.join(bad)} is not finite (no samples tracked?)")
    rec = dataclasses.replace(
        rec,
        tracking_rmse={**rec.tracking_rmse, **{t: round(float(v), 6) for t, v in rmse.items()}},
        tracking_measured={**rec.tracking_measured, **{t: dict(m) for t, m in measured.items()}},
    )
    return rec.write(bundles)


def write_cost(bundles: str | os.PathLike[str], cost: CostMatrix) -> Path:
    """Record the cost matrix ``C[terrain][controller]`` (each controller's RMSE and regret on
    each terrain) in ``controllers.json``; its controllers must be the folder's."""
    path = Path(bundles) / INDEX
    rec = ControllersRecord.read(bundles)
    if rec is None:
        raise UserError(f"{path}: no controllers.json; run `python -m vinet_lightning.nav fit`")
    stray = sorted(set(cost.controllers) - set(rec.terrains))
    if stray:
        raise UserError(f"{path}: cost: no controller {', '.join(stray)} in this folder")
    return dataclasses.replace(rec, cost=cost).write(bundles)


def bundle_catalog(bundles: str | os.PathLike[str]) -> TerrainCatalog | None:
    """The catalog a bundle folder was fitted for (its controllers.json), or None (older folder)."""
    rec = ControllersRecord.read(bundles)
    if rec is None:
        return None
    return TerrainCatalog.from_dict(rec.catalog, f"{Path(bundles) / INDEX}: catalog")


def load_controllers(
    bundles: str | os.PathLike[str], terrains: Sequence[str] | None = None
) -> dict[str, TerrainController]:
    """The bundles under ``bundles/`` (all, or the named terrains), in the class order of the
    catalog they were fitted for (``controllers.json``; the paper's p0..p4 for older folders)."""
    root = Path(bundles)
    if not root.is_dir():
        raise UserError(f"{root}: no controller bundles; run `python -m vinet_lightning.nav fit`")
    found = sorted(p.name for p in root.iterdir() if (p / "manifest.json").is_file())
    want = list(terrains) if terrains else found
    missing = [t for t in want if t not in found]
    if missing:
        raise UserError(
            f"{root}: no bundle for {', '.join(missing)} (found: {', '.join(found) or 'none'});"
            " run nav fit for them"
        )
    cat = bundle_catalog(root)
    order = {t: i for i, t in enumerate((cat or default_catalog()).known)}
    want.sort(key=lambda t: (order.get(t, len(order)), t))
    return {t: TerrainController.load(root / t) for t in want}
