"""``python -m vinet_lightning.sim record|dataset|catalog|summary|list``: parse
(:mod:`~.sim.arguments`, whose docstring is the help), then run one command (:mod:`~.sim.commands`)."""

from __future__ import annotations

import sys

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.sim.arguments import build_parser

__all__ = ["main"]


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point; user mistakes print ``error: ...`` and exit 2."""
    args = build_parser().parse_args(argv)
    # after parsing: the commands add tqdm, the catalog sampler and the log summaries to what the
    # package itself imports (bench/results/cli_startup_house_after.json, probe sim.commands)
    from vinet_lightning.sim.commands import run_command

    run_command(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
