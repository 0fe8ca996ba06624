"""``python -m vinet_lightning.sweep run|status|table SPEC``: parse (:mod:`~.sweep.arguments`,
whose docstring is the help), then run one command (:mod:`~.sweep.commands`)."""

from __future__ import annotations

import os
import sys

os.environ.setdefault("JSONARGPARSE_DEPRECATION_WARNINGS", "off")

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.sweep.arguments import build_parser

__all__ = ["main"]


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point; user mistakes print ``error: ...`` and exit 2."""
    args = build_parser().parse_args(argv)
    # after parsing: the commands import Optuna and the training CLI's parser; --help needs neither
    from vinet_lightning.sweep.commands import run_command

    return run_command(args)


if __name__ == "__main__":
    sys.exit(main())
