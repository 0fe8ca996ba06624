"""``python -m vinet_lightning.data prepare|inspect|repair|import``: parse
(:mod:`~vinet_lightning.data.arguments`), then run one command (:mod:`~vinet_lightning.data.commands`)."""

from __future__ import annotations

import sys
import warnings

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.data.arguments import build_parser

__all__ = ["main"]


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m vinet_lightning.data``."""
    args = build_parser().parse_args(argv)
    # after parsing: the commands import numpy, the reader and the preprocessing; --help does not
    from vinet_lightning.data.commands import COMMANDS
    from vinet_lightning.logs.reader import LogWarning

    # log problems are summarised by the commands themselves; no Python warning spam
    warnings.simplefilter("ignore", LogWarning)
    return COMMANDS[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
