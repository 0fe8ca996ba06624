"""Fixtures of the lit tests: a clean working directory with its own sqlite MLflow store."""

from __future__ import annotations

import os

import pytest
import torch

from vinet_lightning.config import conf_path

torch.set_num_threads(2)

SYNTHETIC = str(conf_path("experiment", "synthetic.yaml"))
# a tiny run: 1 epoch of 2 batches; no progress bars in test logs
QUICK = [
    "--trainer.max_epochs",
    "1",
    "--trainer.enable_progress_bar",
    "false",
    "--trainer.enable_model_summary",
    "false",
    "--data.init_args.n_train",
    "32",
    "--data.init_args.n_val",
    "16",
    "--data.init_args.n_test",
    "16",
]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """cwd = tmp_path, so registry/ (sqlite + artifacts) and runs/ land there."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    os.environ.setdefault("JSONARGPARSE_DEPRECATION_WARNINGS", "off")
    return tmp_path


@pytest.fixture
def mlflow_client(workdir):
    """A client on the working directory's ``sqlite:///registry/mlflow.db``."""
    import mlflow

    return mlflow.MlflowClient(tracking_uri=f"sqlite:///{workdir / 'registry/mlflow.db'}")
