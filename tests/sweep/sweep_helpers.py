"""Tiny sweep specs for the tests: the synthetic datamodule, one epoch of two batches."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import optuna
import yaml

from vinet_lightning.config import conf_path

TINY_FIXED = {
    "trainer.max_epochs": 1,
    "trainer.enable_model_summary": False,
    "trainer.num_sanity_val_steps": 0,
    "trainer.logger.init_args.log_model": False,
    "data.init_args.n_train": 32,
    "data.init_args.n_val": 16,
    "data.init_args.n_test": 16,
}


def write_spec(directory: Path, name: str, **overrides) -> Path:
    """A spec file ``directory/name.yaml``: smoke-like, with ``overrides`` of top-level keys."""
    spec = {
        "base": [str(conf_path("experiment", "synthetic.yaml"))],
        "fixed": dict(TINY_FIXED),
        "grid": {"model.net.shared_dim": [16, 32]},
        "seeds": [0],
        "objective": {"metric": "val/acc", "direction": "maximize"},
        "intermediate": "val/acc",
        "retries": 0,
        "heartbeat": {"interval": 1, "grace": 4},
        "table": {"rows": ["model.net.shared_dim"], "metrics": ["val/acc"]},
    }
    if "grid" in overrides and "table" not in overrides and isinstance(overrides["grid"], dict):
        spec["table"] = {"rows": list(overrides["grid"])[:1], "metrics": ["val/acc"]}
    spec.update(overrides)
    path = directory / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def sweep_cmd(spec: Path, storage: str, *extra: str) -> list[str]:
    """The `sweep run` command line of a worker process."""
    return [
        sys.executable,
        "-m",
        "vinet_lightning.sweep",
        "run",
        str(spec),
        "--storage",
        storage,
        "--no-progress",
        *extra,
    ]


def env() -> dict[str, str]:
    """Environment of worker processes: one torch thread, no stray MLflow server."""
    e = {k: v for k, v in os.environ.items() if k != "MLFLOW_TRACKING_URI"}
    e.update({"OMP_NUM_THREADS": "1", "PYTHONWARNINGS": "ignore", "VINET_SWEEP_FORK": "1"})
    return e


def start(cmd: list[str], cwd: Path) -> subprocess.Popen:
    """Start a worker process (its output kept for the assertion messages)."""
    return subprocess.Popen(
        cmd, cwd=cwd, env=env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def completed_once(study: optuna.Study) -> dict[str, int]:
    """cell key -> how many COMPLETE trials it has."""
    out: dict[str, int] = {}
    for t in study.get_trials(deepcopy=False):
        if t.state == optuna.trial.TrialState.COMPLETE:
            out[t.user_attrs["cell"]] = out.get(t.user_attrs["cell"], 0) + 1
    return out
