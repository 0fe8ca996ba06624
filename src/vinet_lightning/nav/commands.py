"""The ``fit`` and ``label`` commands of ``python -m vinet_lightning.nav``: from parsed
arguments to controller bundles (with their measured tracking RMSE) and an eq. (1) label table,
with what the user sees printed on the way."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from vinet_lightning.atomic import check_overwrite
from vinet_lightning.config import conf_path
from vinet_lightning.control.reference import ReferenceSpec
from vinet_lightning.control.settings import load_gp_settings, load_reference_specs
from vinet_lightning.data.labels import load_label_table
from vinet_lightning.errors import UserError
from vinet_lightning.logs import find_logs
from vinet_lightning.nav.fit import bundle_catalog, fit_controllers, load_controllers
from vinet_lightning.nav.label import (
    format_label_table,
    label_from_logs,
    label_terrains,
    measure_controllers,
    measure_from_logs,
    write_label_table,
)
from vinet_lightning.nav.progress import progress_bar
from vinet_lightning.sim.terrain import load_terrains
from vinet_lightning.terrains import TerrainCatalog, load_catalog

__all__ = ["fit_command", "label_command"]


def _excitation_logs(items: list[str]) -> list[Path]:
    """Logs to fit from; a dataset folder stands for its ``excitation/`` logs."""
    return find_logs(
        [Path(it) / "excitation" if (Path(it) / "excitation").is_dir() else it for it in items]
    )


def _measure_specs(names: list[str]) -> dict[str, ReferenceSpec]:
    """The ``--measure`` references by name (conf/control/references.yaml); one error if any
    is not there."""
    if not names:
        return {}
    specs = load_reference_specs()
    bad = [r for r in names if r not in specs]
    if bad:
        raise UserError(
            f"--measure {' '.join(bad)}: not in conf/control/references.yaml ({', '.join(specs)})"
        )
    return {r: specs[r] for r in names}


def fit_command(args: argparse.Namespace) -> None:
    """``nav fit``: one GP + NMPC bundle per known terrain, then its tracking RMSE if asked."""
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
    bar, step = progress_bar(len(args.terrains or catalog.known), "fit", args.quiet)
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


def _measure_logs(args: argparse.Namespace, ctls: dict, catalog: TerrainCatalog, out: Path) -> None:
    """Each controller's tracking RMSE on its own terrain from held-out tracking logs."""
    logs = find_logs(args.tracking_logs)
    found = measure_from_logs(out, list(ctls), logs, None, catalog, args.topics, args.sidecar)
    for t, e in found.items():
        print(
            f"{t:<13} tracking RMSE on {t}: {1e3 * e.overall:.1f} mm (lateral "
            f"{1e3 * e.lateral:.1f}) from {e.runs} tracking log(s)"
        )
    missing = [t for t in ctls if t not in found]
    if missing:
        print(
            f"tracking RMSE not measured for {', '.join(missing)}: no tracking log of it on its "
            "own terrain among the --tracking-logs"
        )
    print(f"measured from {len(logs)} tracking logs -> {out / 'controllers.json'} (tracking_rmse)")


def _measure(
    args: argparse.Namespace,
    ctls: dict,
    catalog: TerrainCatalog,
    out: Path,
    specs: dict[str, ReferenceSpec],
) -> None:
    """Each controller's tracking RMSE on its own terrain, into controllers.json."""
    have = load_terrains()
    other = [t for t in ctls if t not in have]
    if other:  # another robot's terrains: the simulator cannot drive on them
        print(
            f"tracking RMSE not measured for {', '.join(other)}: the simulator has no such "
            "terrain (controllers.json leaves it missing; a policy's tracking_rmse_max_m "
            "then fails for them)"
        )
    ctls = {t: c for t, c in ctls.items() if t in have}
    if not ctls:
        return
    n = len(ctls) * len(specs) * len(args.measure_seeds)
    bar, step = progress_bar(n, "measure", args.quiet)
    with bar:
        res = measure_controllers(out, ctls, specs, args.measure_seeds, step, catalog)
    for t, per in res.evidence.items():
        e = per[t]
        print(
            f"{t:<13} tracking RMSE on {t}: {1e3 * e.overall:.1f} mm (lateral "
            f"{1e3 * e.lateral:.1f}) over {', '.join(specs)}, seeds {args.measure_seeds}"
        )
    print(f"measured in the simulator -> {out / 'controllers.json'} (tracking_rmse)")


def label_command(args: argparse.Namespace) -> None:
    """``nav label``: eq. (1) labels from simulator runs or tracking logs, written and printed."""
    out = Path(args.out) if args.out else conf_path("labels", "sim_eq1.yaml")
    check_overwrite(out, args.force)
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
        logs = find_logs(args.logs)
        bar, step = progress_bar(len(logs), "label (logs)", args.quiet)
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
            raise UserError(
                f"catalog {catalog.name!r} has no unknown or navigation-only "
                "terrain to label; pass --terrains"
            )
        if args.with_known:
            terrains = [t for t in catalog.known if t not in terrains] + list(terrains)
        total = len(terrains) * len(ctls) * len(specs) * len(args.seeds)
        bar, step = progress_bar(total, "label", args.quiet)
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
