"""A fresh virtual environment with only torch, numpy, scipy, casadi, pyyaml, mcap (+ROS 2
support) and opencv replays a bundle: the robot needs nothing of the training stack.

Slow (a venv and a pip install of torch from the local wheel: ~2 min and ~6 GB on disk here)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

RUNTIME_PACKAGES = ["numpy", "scipy", "casadi", "pyyaml", "mcap", "mcap-ros2-support",
                    "opencv-python-headless"]  # fmt: skip
SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.fixture()
def venv(tmp_path):
    """An empty virtual environment, removed afterwards (it grows to ~6 GB)."""
    path = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(path)], check=True)
    yield path
    shutil.rmtree(path, ignore_errors=True)


@pytest.mark.slow
def test_fresh_venv_with_only_runtime_packages_replays_a_bundle(bundle, log, tmp_path, venv):
    import torch

    py = str(venv / "bin" / "python")
    torch_req = f"torch=={torch.__version__.split('+')[0]}"  # the installed wheel, reused
    r = subprocess.run(
        [py, "-m", "pip", "install", "-q", torch_req, *RUNTIME_PACKAGES],
        capture_output=True,
        text=True,
        timeout=1500,
    )
    if r.returncode != 0:
        pytest.skip(f"pip could not install the runtime's packages here: {r.stderr[-500:]}")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env.update(PYTHONPATH=str(SRC), OMP_NUM_THREADS="1")
    probe = (
        "import importlib.util as u; print([m for m in ('lightning', 'mlflow', 'optuna', "
        "'timm', 'sklearn', 'jsonargparse', 'rosbags') if u.find_spec(m)])"
    )
    out = subprocess.run([py, "-c", probe], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == "[]"  # none of the training stack is there
    mcap_out = tmp_path / "runtime.mcap"
    run = subprocess.run(
        [
            py,
            "-m",
            "vinet_lightning.runtime",
            "--bundle",
            str(bundle),
            "--replay",
            str(log),
            "--out",
            str(mcap_out),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert "latency per stage" in run.stdout and "perception" in run.stdout
    from mcap.reader import make_reader

    with mcap_out.open("rb") as fh:
        topics = {ch.topic for _, ch, _ in make_reader(fh).iter_messages()}
    assert {"/cmd_pwm", "/cmd_vel", "/terrain/prediction", "/controller/active"} <= topics
