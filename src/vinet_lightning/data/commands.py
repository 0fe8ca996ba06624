"""The commands of ``python -m vinet_lightning.data``: each calls one function of data/, logs/ or
preprocess/ and prints its result. ``__main__`` imports this module after parsing, so ``--help``
stays light."""

from __future__ import annotations

import argparse
import json
import time

from vinet_lightning.atomic import atomic_write_json
from vinet_lightning.data.prepare import prepare
from vinet_lightning.logs.importers.borealtc import import_borealtc
from vinet_lightning.logs.inspect import describe_log, format_description
from vinet_lightning.logs.repair import repair_log_with_bar
from vinet_lightning.preprocess.contact_sheet import contact_sheet
from vinet_lightning.preprocess.settings import PrepConfig, load_prep_config

__all__ = [
    "COMMANDS",
    "import_command",
    "inspect_command",
    "prep_config",
    "prepare_command",
    "repair_command",
]


def prep_config(args: argparse.Namespace) -> PrepConfig:
    """The preprocessing settings: the config file with the command line's overrides."""
    over = {
        "topics": args.topics,
        "pairing": args.pairing and {"mode": args.pairing},
        "labels": args.sidecar and {"sidecar": args.sidecar},
        "cache_dir": getattr(args, "cache_dir", None),
        "workers": getattr(args, "workers", None),
    }
    return load_prep_config(args.config, **{k: v for k, v in over.items() if v})


def prepare_command(args: argparse.Namespace) -> int:
    """``prepare``: build the cache of the sources, print the summary (and write it as JSON)."""
    t0 = time.perf_counter()
    kw = {k: getattr(args, k) for k in ("terrains", "block_s", "guard_s", "seed", "skip_bad")}
    res = prepare(args.sources, prep_config(args), splits=args.split, unlisted=args.unlisted, **kw)
    print(res.text)
    if args.json:
        atomic_write_json(args.json, res.table)
    print(f"done in {time.perf_counter() - t0:.2f} s")
    return 0


def inspect_command(args: argparse.Namespace) -> int:
    """``inspect``: describe a log (text or JSON); with ``--sheet``, draw its contact sheet."""
    d = describe_log(args.log)
    print(json.dumps(d, indent=1, default=float) if args.json else format_description(d))
    if args.sheet:
        print(f"contact sheet: {contact_sheet(args.log, prep_config(args), args.sheet, n=args.n)}")
    return 0


def repair_command(args: argparse.Namespace) -> int:
    """``repair``: rewrite a damaged MCAP log as a clean one and print what was lost."""
    print(repair_log_with_bar(args.log, args.out, force=args.force, quiet=args.quiet).summary())
    return 0


def import_command(args: argparse.Namespace) -> int:
    """``import``: convert another dataset's layout (BorealTC) into MCAP logs."""
    kw = {"force": args.force, "partition_s": args.partition_s, "track_m": args.track_m}
    res = import_borealtc(args.src, args.out, progress=not args.quiet, **kw)
    print(res.summary(args.format, args.out))
    return 0


COMMANDS = {
    "prepare": prepare_command,
    "inspect": inspect_command,
    "repair": repair_command,
    "import": import_command,
}
