"""``python -m vinet_lightning.nav fit|label|navigate``: parse (:mod:`~.nav.arguments`, whose
docstring is the help), then run one command (:mod:`~.nav.commands`, :mod:`~.nav.navigate`)."""

from __future__ import annotations

import sys

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.nav.arguments import build_parser

__all__ = ["main"]


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point; user mistakes print ``error: ...`` and exit 2."""
    args = build_parser().parse_args(argv)
    # after parsing: the commands import casadi and numpy (seconds), --help needs neither
    # (bench/results/cli_startup_after.json)
    if args.cmd == "navigate":
        from vinet_lightning.nav.navigate import navigate_command as command
    else:
        from vinet_lightning.nav.commands import fit_command, label_command

        command = fit_command if args.cmd == "fit" else label_command
    command(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
