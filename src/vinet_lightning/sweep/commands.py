"""The commands of ``python -m vinet_lightning.sweep`` (parsed by :mod:`~.sweep.arguments`):
``run`` (or ``run --check``: the spec and the storage only), ``status``, ``prune`` and ``table``."""

from __future__ import annotations

import argparse
import warnings

import optuna

from vinet_lightning.sweep import driver
from vinet_lightning.sweep.spec import load_spec
from vinet_lightning.sweep.storage import open_storage
from vinet_lightning.sweep.validate import validate_spec

__all__ = ["run_command"]


def run_command(args: argparse.Namespace) -> int:
    """Run the parsed command line; prints what it did."""
    # heartbeats and fail_stale_trials are "experimental" in Optuna 5: the warning is noise here
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if args.command == "run" and args.check:
        spec = load_spec(args.spec)
        n = validate_spec(spec, driver._profile(spec, args.profile))
        open_storage(args.storage)
        print(f"{spec.path}: ok ({spec.n_trials} trials, {n} distinct command lines parsed)")
        return 0
    if args.command == "run":
        out = driver.run_sweep(
            args.spec,
            storage=args.storage,
            workers=args.workers,
            study=args.study,
            profile=args.profile,
            results_dir=args.results,
            runs_dir=args.runs,
            table=not args.no_table,
            progress=not args.no_progress,
            force=args.force,
        )
        states = ", ".join(f"{n} {k.lower()}" for k, n in sorted(out["states"].items()))
        print(f"study {out['study']}: {states}; {out['wall_s']:.1f} s here")
        for f in out["files"]:
            print(f"  {f}")
        return 0
    if args.command == "prune":
        driver.prune(args.spec, args.keep_top, args.storage, args.study, args.profile)
        return 0
    if args.command == "status":
        print(driver.status(args.spec, args.storage, args.study, args.profile))
        return 0
    for f in driver.table(args.spec, args.storage, args.study, args.profile, args.results):
        print(f)
    return 0
