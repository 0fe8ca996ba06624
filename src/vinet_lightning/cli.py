"""What every command-line entry point shares: one clear line for a user's mistake, no traceback."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from typing import TypeVar

from vinet_lightning.errors import UserError

F = TypeVar("F", bound=Callable[..., int | None])

__all__ = ["user_errors_exit"]


def user_errors_exit(fn: F) -> F:
    """Decorate a ``main(argv=None) -> int | None``: a UserError prints ``error: …`` and exits 2,
    Ctrl-C prints ``interrupted`` and exits 130 (whatever was written atomically stays valid)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except UserError as exc:
            print(f"error: {exc}", file=sys.stderr)
            raise SystemExit(2) from None
        except KeyboardInterrupt:
            print("interrupted", file=sys.stderr)
            raise SystemExit(130) from None

    return wrapper  # type: ignore[return-value]
