"""``python -m vinet_lightning.registry register|promote|list|show``: parse
(:mod:`~.registry.arguments`), then run one command (:mod:`~.registry.commands`)."""

from __future__ import annotations

import os
import sys

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.registry.arguments import build_parser

__all__ = ["main"]


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point (see ``--help``)."""
    args = build_parser().parse_args(argv)
    os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")
    # after parsing: the commands import MLflow (seconds; --help needs none of it)
    from vinet_lightning.registry.commands import run_command

    run_command(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
