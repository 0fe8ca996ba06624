"""What ``python -m vinet_lightning.registry`` runs once parsed: register a version (from a run,
a checkpoint or a study's best trial), promote it under a policy, list or show versions."""

from __future__ import annotations

import argparse
import sys

from vinet_lightning.atomic import atomic_write_text
from vinet_lightning.errors import UserError
from vinet_lightning.registry.best_trial import register_best_trial
from vinet_lightning.registry.promote import promote, promote_or
from vinet_lightning.registry.register import register
from vinet_lightning.registry.store import open_store
from vinet_lightning.registry.versions import format_list, format_show

__all__ = ["run_command"]


def run_command(args: argparse.Namespace) -> None:
    """Run the parsed command (``args.cmd``) against the store ``args.tracking_uri`` names."""
    store = open_store(args.tracking_uri)
    if args.cmd == "register":

        def say(msg: str) -> None:
            print(f"  {msg}", file=sys.stderr, flush=True)

        kw = {"controllers": args.controllers, "name": args.name, "progress": say}
        if args.study:
            if not args.best:
                raise UserError("--study NAME needs --best (the study's best trial)")
            if args.ckpt:
                raise UserError("--study registers the trial's own checkpoint; leave out --ckpt")
            made = register_best_trial(store, args.study, args.storage, **kw)
        else:
            if args.best or args.storage:
                raise UserError("--best and --storage go with --study NAME")
            if not args.run and not args.ckpt:
                raise UserError("register: pass --run RUN_ID, --ckpt FILE or --study NAME --best")
            made = register(store, run_id=args.run, ckpt=args.ckpt, **kw)
        ctl = ", ".join(made.bundle.terrains) if made.bundle else "none"
        print(
            f"registered {made.name} version {made.version} (run {made.run_id or 'none'}, "
            f"classes {', '.join(made.record.model.class_names)}, controllers {ctl}) in "
            f"{made.seconds:.1f} s"
        )
        for note in made.bundle.notes if made.bundle else []:
            print(f"  note: {note}")
        if not made.bundle:
            print(
                "  note: no controllers: this version cannot drive a robot; policies that "
                "require controllers refuse it"
            )
        print(
            f"  promote it: python -m vinet_lightning.registry promote {made.name} "
            f"{made.version} --alias candidate"
        )
    elif args.cmd == "promote":
        if args.else_alias and args.force:
            raise UserError("promote: --force and --else-alias exclude each other; choose one")
        if args.else_alias:
            ref = promote_or(
                store, args.name, args.version, args.alias, args.else_alias, args.policy
            )
        else:
            promote(store, args.name, args.version, args.alias, args.policy, args.force)
            ref = f"{args.name}@{args.alias}"
        if args.ref_out:
            atomic_write_text(args.ref_out, ref + "\n")
    elif args.cmd == "list":
        print(format_list(store, args.name))
    elif args.cmd == "show":
        print(format_show(store, args.ref))
