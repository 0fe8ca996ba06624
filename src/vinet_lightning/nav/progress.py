"""The commands' progress bar: one step per closed-loop run (or fit), its last message shown."""

from __future__ import annotations

from collections.abc import Callable

from tqdm import tqdm

__all__ = ["progress_bar"]


def progress_bar(total: int, desc: str, quiet: bool) -> tuple[tqdm, Callable[[str], None]]:
    """A bar of ``total`` runs (hidden with ``quiet``) and its ``step(message)``."""
    bar = tqdm(total=total, desc=desc, unit="run", disable=quiet, leave=False)

    def step(msg: str) -> None:
        bar.set_postfix_str(msg, refresh=False)
        bar.update(1)

    return bar, step
