"""What each ``python -m vinet_lightning.deploy`` command does with its parsed arguments.

torch, casadi and the training stack load only for the command that needs them (``build`` and
``verify``), so ``--help`` and ``keygen`` start at once.
"""

from __future__ import annotations

import argparse

from vinet_lightning.artifacts.signing import check_private_key, generate_keypair

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """Run the parsed command (``build``, ``verify`` or ``keygen``); 0 when it succeeded."""
    if args.cmd == "verify":
        from vinet_lightning.deploy.verify import verify_bundle  # torch: only to verify

        verify_bundle(args.bundle, public_key=args.key, allow_unchecked=args.allow_unchecked)
        return 0
    if args.cmd == "keygen":
        priv, pub = generate_keypair(args.key, force=args.force)
        print(
            f"wrote {priv} (private, keep it off the robot) and {pub} (key "
            f"{check_private_key(priv)})"
        )
        return 0
    from vinet_lightning.deploy.build import build_bundle  # torch and lightning: only to build
    from vinet_lightning.deploy.options import BuildOptions

    names = {f for f in BuildOptions.__dataclass_fields__ if f != "notes"}
    opts = {k: v for k, v in vars(args).items() if k in names}
    build_bundle(BuildOptions(**{**opts, "formats": tuple(args.formats)}))
    return 0
