"""DDP with two CPU processes (gloo) through the real CLI gives the result shape of one process."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import torch

from conftest import QUICK, SYNTHETIC
from vinet_lightning.config import conf_path

DDP_CPU = str(conf_path("trainer", "ddp_cpu.yaml"))


def _fit_test(workdir, name: str, extra: list[str]) -> tuple[dict, dict]:
    root = f"runs/{name}"
    args = ["--config", SYNTHETIC, *QUICK, "--trainer.default_root_dir", root, *extra]
    env = {**os.environ, "JSONARGPARSE_DEPRECATION_WARNINGS": "off", "OMP_NUM_THREADS": "1"}
    for stage in ("fit", "test"):
        ckpt = ["--ckpt_path", f"{root}/checkpoints/best.ckpt"] if stage == "test" else []
        # the CLI as a user runs it: Lightning's DDP launcher starts the second process itself
        proc = subprocess.run(
            [sys.executable, "-m", "vinet_lightning", stage, *args, *ckpt],
            cwd=workdir,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 0, proc.stderr[-3000:]
    res = json.loads((workdir / root / "figures/test_results.json").read_text())
    ckpt = torch.load(workdir / root / "checkpoints/best.ckpt", weights_only=True)
    return res, ckpt


@pytest.mark.ddp
@pytest.mark.slow
def test_two_gloo_processes_give_the_result_shape_of_one(workdir, mlflow_client):
    one, ckpt1 = _fit_test(workdir, "single", [])
    two, ckpt2 = _fit_test(workdir, "ddp", ["--config", DDP_CPU])
    assert set(one) == set(two)
    assert two["support"] == one["support"]  # every test sample counted once over both ranks
    assert sum(two["support"]) == 16
    assert set(ckpt1["state_dict"]) == set(ckpt2["state_dict"])
    assert all(ckpt1["state_dict"][k].shape == v.shape for k, v in ckpt2["state_dict"].items())
    # 32 training samples, batch 16 per process: one optimiser step per epoch on 2 processes
    assert ckpt1["global_step"] == 2 and ckpt2["global_step"] == 1
    runs = mlflow_client.search_runs(
        [mlflow_client.get_experiment_by_name("synthetic").experiment_id]
    )
    assert len(runs) == 2  # rank 0 alone logs: one run per training, no run of rank 1
    assert all("test/acc" in r.data.metrics for r in runs)
