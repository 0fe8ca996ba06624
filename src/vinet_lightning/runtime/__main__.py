"""``python -m vinet_lightning.runtime --bundle B --replay LOG | --sim COURSE``: parse
(:mod:`~.runtime.arguments`, whose docstring is the help), then run (:mod:`~.runtime.commands`)."""

from __future__ import annotations

import sys

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.runtime.arguments import build_parser

__all__ = ["main"]


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    # after parsing: the loop's modules pull numpy, scipy.signal and casadi (seconds; --help
    # needs none of them: bench/results/cli_startup_before.json and _after.json)
    from vinet_lightning.runtime.commands import run_command

    return run_command(args)


if __name__ == "__main__":
    sys.exit(main())
