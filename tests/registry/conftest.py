"""Fixtures of the registry tests: one tiny model trained and tested through the real CLI into a
real sqlite MLflow store, and five real controllers fitted on short simulated excitation runs."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest
import torch
from registry_helpers import QUICK, SYNTHETIC

from vinet_lightning.terrains import load_catalog

torch.set_num_threads(2)


@dataclass(frozen=True)
class Trained:
    """A store holding one finished training run (fit + test) and its checkpoint."""

    root: Path
    uri: str
    ckpt: Path
    run_id: str
    controllers: Path

    def client(self):
        import mlflow

        return mlflow.MlflowClient(tracking_uri=self.uri, registry_uri=self.uri)


def _fit_controllers(out: Path) -> Path:
    from vinet_lightning.control.gp import GPSettings
    from vinet_lightning.nav.fit import fit_controllers

    # cheap but real: 20 s of excitation per terrain, the likelihood on 150 pairs, no restarts
    fast = GPSettings(restarts=0, max_iter=100, hyperopt_points=150, min_points=30)
    known = list(load_catalog("paper").known)
    fit_controllers(out, known, duration_s=20.0, seed=0, gp_settings=fast, torchscript=False)
    return out


@pytest.fixture(scope="session")
def trained(tmp_path_factory) -> Trained:
    """``python -m vinet_lightning fit`` then ``test`` (synthetic data with the paper's known
    terrains as classes, see registry_helpers.PaperSynthetic) into ``<root>/registry``."""
    from vinet_lightning.__main__ import main

    root = tmp_path_factory.mktemp("registry_store")
    uri = f"sqlite:///{root / 'registry' / 'mlflow.db'}"
    args = [
        "--config",
        SYNTHETIC,
        *QUICK,
        "--data.class_path",
        "registry_helpers.PaperSynthetic",
        "--trainer.default_root_dir",
        str(root / "runs"),
        "--trainer.logger.init_args.tracking_uri",
        uri,
        "--trainer.logger.init_args.artifact_location",
        (root / "registry/artifacts").as_uri(),
    ]
    main(["fit", *args])
    ckpt = root / "runs" / "checkpoints" / "best.ckpt"
    main(["test", *args, "--ckpt_path", str(ckpt)])
    run_id = torch.load(ckpt, map_location="cpu", weights_only=True)["vinet"]["mlflow_run_id"]
    controllers = _fit_controllers(root / "controllers")
    return Trained(root, uri, ckpt, run_id, controllers)


@pytest.fixture()
def bundle_copy(trained, tmp_path) -> Path:
    """A private copy of the controllers, to damage."""
    return Path(shutil.copytree(trained.controllers, tmp_path / "controllers"))
