"""Atomic file output: write under a temporary name beside the target, rename when complete.

An interrupted run never leaves a truncated file that looks finished, and a rerun that finds
the final name can trust it.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from vinet_lightning.errors import UserError

__all__ = ["atomic_path", "atomic_write_json", "atomic_write_text", "check_overwrite"]


def check_overwrite(path: str | os.PathLike[str], force: bool) -> None:
    """Refuse to replace an existing output unless ``force`` (the CLI's ``--force``)."""
    path = Path(path)
    if path.exists() and not force:
        raise UserError(f"{path} exists; pass --force to overwrite it")


@contextlib.contextmanager
def atomic_path(final: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path (file or directory) next to ``final``; on success replace ``final``.

    On any exception (Ctrl-C included) the temporary is removed and ``final`` is untouched.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f".{final.name}.tmp-{os.getpid()}")
    _remove(tmp)
    try:
        yield tmp
        if tmp.is_dir() and final.exists():
            _remove(final)
        os.replace(tmp, final)
    except BaseException:
        _remove(tmp)
        raise


def atomic_write_text(final: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``final`` atomically (fsync'd before the rename)."""
    with atomic_path(final) as tmp:
        with tmp.open("w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(final)


def atomic_write_json(final: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as indented JSON to ``final`` atomically."""
    return atomic_write_text(final, json.dumps(data, indent=2, sort_keys=False) + "\n")


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif path.exists() or path.is_symlink():
        path.unlink()
