"""Interrupted runs: Ctrl-C or SIGKILL during `record` or a parallel `dataset` never leaves a
finished-looking log (writes go to a temporary name, renamed when complete)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vinet_lightning.errors import LogError
from vinet_lightning.sim.summary import summarize_log

pytestmark = pytest.mark.skipif(os.name != "posix", reason="signals")


def _sigint_default() -> None:
    """In the child: Ctrl-C's default action, even when this test runs as a background job (a
    non-interactive shell starts those with SIGINT ignored, and Python keeps an ignored SIGINT)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_for(proc: subprocess.Popen, found, what: str, limit_s: float = 120) -> None:
    deadline = time.monotonic() + limit_s
    while not found():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, f"{what} never appeared"
        time.sleep(0.02)


def _start_record(tmp_path: Path, out: Path) -> subprocess.Popen:
    """A long camera log in a subprocess; returns once its temporary file is being written."""
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vinet_lightning.sim",
            "record",
            "--world",
            "concrete",
            "--duration",
            "60",
            "--out",
            str(out),
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_sigint_default,
    )
    _wait_for(proc, lambda: list(tmp_path.glob(f".{out.name}.tmp-*")), "the temporary log")
    time.sleep(0.3)  # some messages are in it now
    return proc


def test_ctrl_c_during_record_leaves_nothing(tmp_path):
    out = tmp_path / "long.mcap"
    proc = _start_record(tmp_path, out)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "interrupted" in err
    assert list(tmp_path.iterdir()) == []


def test_killed_record_leaves_only_an_unfinished_looking_temporary(tmp_path):
    out = tmp_path / "long.mcap"
    proc = _start_record(tmp_path, out)
    proc.kill()  # SIGKILL: no cleanup runs
    proc.communicate(timeout=60)
    left = list(tmp_path.iterdir())
    assert not out.exists() and not list(tmp_path.glob("*.mcap"))
    assert len(left) == 1 and left[0].name.startswith(".long.mcap.tmp-")
    with pytest.raises(LogError, match=r"summary|not a readable"):
        summarize_log(left[0])  # and it is visibly not a complete log


def test_ctrl_c_during_parallel_dataset_stops_and_leaves_nothing(tmp_path):
    profile = tmp_path / "many.yaml"  # ten short logs without camera: two run, eight wait
    profile.write_text(
        "name: many\ngroups:\n  - {kind: excitation, driver: excite, camera: false, count: 2,\n"
        "     duration_s: 20, terrains: [concrete, grass, soil, mulch, asphalt]}\n"
    )
    out = tmp_path / "ds"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "vinet_lightning.sim",
            "dataset",
            "--profile",
            str(profile),
            "--workers",
            "2",
            "--quiet",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_sigint_default,
    )
    # a worker is writing a log (hidden temporary name inside the hidden temporary folder)
    _wait_for(proc, lambda: list(tmp_path.glob(".ds.tmp-*/*/.*.mcap.tmp-*")), "a log")
    proc.send_signal(signal.SIGINT)  # the parent only: it must stop its workers itself
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "interrupted" in err, err
    assert list(tmp_path.iterdir()) == [profile]
