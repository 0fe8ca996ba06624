"""Shared by the study-analysis tests: run ``python -m vinet_lightning.sweep.analysis`` in-process."""

from __future__ import annotations

import pytest

from vinet_lightning.sweep.analysis.__main__ import main


def analysis(*argv: str) -> int:
    """``python -m vinet_lightning.sweep.analysis *argv`` in this process; its exit status."""
    return main(list(argv))


def refused(capsys, *argv: str) -> str:
    """Run the command expecting a user's mistake: exit 2 and one ``error: …`` on stderr, no
    traceback; returns what it printed."""
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err, err
    return err
