"""The commands of ``python -m vinet_lightning.sim``: record one log, a dataset profile, draw a
terrain catalog, summarise logs, list what exists; what the user sees is printed here."""

from __future__ import annotations

import argparse

import yaml
from tqdm import tqdm

from vinet_lightning.errors import UserError
from vinet_lightning.sim.catalog import write_catalog
from vinet_lightning.sim.dataset import list_profiles, load_profile, record_dataset
from vinet_lightning.sim.recorder import DRIVERS, record
from vinet_lightning.sim.summary import format_summary, summarize
from vinet_lightning.sim.terrain import load_terrains
from vinet_lightning.sim.world import list_worlds

__all__ = ["COMMANDS", "run_command"]


def record_command(args: argparse.Namespace) -> None:
    """``sim record``: one world, one MCAP log, with a progress bar in simulated seconds."""
    if not args.duration > 0:
        raise UserError(f"--duration: must be > 0 seconds, got {args.duration}")
    with tqdm(
        total=round(args.duration, 3), unit="sim s", desc="record", disable=args.quiet
    ) as bar:

        def progress(t: float) -> None:
            bar.n = round(min(t, args.duration), 3)
            bar.refresh()

        res = record(
            args.world,
            args.out,
            duration_s=args.duration,
            seed=args.seed,
            driver=args.driver,
            camera=not args.no_camera,
            imu=not args.no_imu,
            force=args.force,
            kind=args.kind,
            progress=progress,
        )
    print(
        f"wrote {res.path}: world {res.world}, {res.kind}, {res.duration_s:.1f} s, "
        f"{res.frames} frames, terrains {','.join(res.terrains)}"
    )
    print("messages: " + ", ".join(f"{t} {n}" for t, n in sorted(res.counts.items())))


def dataset_command(args: argparse.Namespace) -> None:
    """``sim dataset``: a profile's logs in parallel, then their summary."""
    if args.workers < 1:
        raise UserError(f"--workers: must be >= 1, got {args.workers}")
    prof = load_profile(
        args.profile,
        coupling=args.coupling,
        rho=args.rho,
        appearance=args.appearance,
        catalog=args.catalog,
        seed=args.seed,
    )
    record_dataset(prof, args.out, force=args.force, workers=args.workers, progress=not args.quiet)
    print(format_summary(summarize(args.out)))
    print(f"coupling {prof.coupling} (rho {prof.rho}), appearance {prof.appearance}")


def catalog_command(args: argparse.Namespace) -> None:
    """``sim catalog``: a terrain catalog drawn from the material prior, and what to run next."""
    cat_path, sim_path = write_catalog(
        args.seed, args.known, args.unknown, args.name, args.conf, args.force
    )
    print(f"wrote {cat_path} (terrain catalog) and {sim_path} (its materials)")
    if args.conf is None:
        have = load_terrains()
        for n in yaml.safe_load(cat_path.read_text())["known"]:
            p = have[n].physical
            print(
                f"  {n:<36} rolling {p.rolling_resistance:.3f} slip {p.slip:.3f} "
                f"chi {p.icr_expansion:.2f} roughness {p.roughness.level:.0f}"
            )
    name = cat_path.stem
    print(
        f"next: python -m vinet_lightning.nav fit --catalog {name} --out out/{name}/controllers"
        f"\n      python -m vinet_lightning.nav label --controllers out/{name}/controllers "
        f"--out conf/labels/{name}_eq1.yaml"
    )


def summary_command(args: argparse.Namespace) -> None:
    """``sim summary``: what a dataset folder or log holds."""
    print(format_summary(summarize(args.target)))


def list_command(args: argparse.Namespace) -> None:
    """``sim list``: terrains, worlds, drivers and dataset profiles."""
    print("terrains: " + ", ".join(load_terrains()))
    print("worlds:   " + ", ".join(list_worlds()))
    print("drivers:  " + ", ".join(DRIVERS))
    print("profiles: " + ", ".join(list_profiles()))


COMMANDS = {
    "record": record_command,
    "dataset": dataset_command,
    "catalog": catalog_command,
    "summary": summary_command,
    "list": list_command,
}


def run_command(args: argparse.Namespace) -> None:
    """Run the parsed command (``args.cmd``)."""
    COMMANDS[args.cmd](args)
