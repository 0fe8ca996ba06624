"""A trained checkpoint, its controllers and its logs (made once per session), and a robot bundle
built from them: shared by tests/deploy and tests/runtime (registered in tests/conftest.py)."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import pytest

from vinet_lightning.config import conf_path

SPEEDS = {"black_carpet": 0.30, "concrete": 0.35, "grass": 0.40, "soil": 0.45, "mulch": 0.50,
          "asphalt": 0.60}  # fmt: skip


def cls5_fit_args(root: Path, runs: Path, *extra: str) -> list[str]:
    """``fit`` of cls5 (cpu_smoke profile, 1 epoch, the tiny test backbone) on the logs of
    :func:`trained` (``root/logs``, cached in ``root/cache``) into ``runs``; ``extra``: more
    arguments (the MLflow store, another preprocessing)."""
    return [
        "fit",
        "--config",
        str(conf_path("experiment", "cls5.yaml")),
        "--config",
        str(conf_path("profile", "cpu_smoke.yaml")),
        "--trainer.max_epochs",
        "1",
        "--trainer.enable_progress_bar",
        "false",
        "--data.init_args.sources",
        str(root / "logs"),
        "--data.init_args.block_s",
        "5",
        "--data.init_args.cache_dir",
        str(root / "cache"),
        "--data.init_args.prepare_workers",
        "1",
        "--model.net.backbone",
        "test_efficientnet",
        "--trainer.default_root_dir",
        str(runs),
        *extra,
    ]


@pytest.fixture(scope="session")
def trained(tmp_path_factory):
    """(workdir, checkpoint, controllers): cls5 on 6 synthetic MCAP logs (1 epoch, tiny backbone),
    and a GP + NMPC controller per known terrain (short simulated excitation)."""
    from vinet_lightning.__main__ import main
    from vinet_lightning.control.settings import load_gp_settings
    from vinet_lightning.nav.fit import fit_controllers
    from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log

    root = tmp_path_factory.mktemp("deploy")
    (root / "logs").mkdir()
    for k, name in enumerate(SPEEDS):
        cfg = SynthLog(
            duration_s=20.0,
            v=SPEEDS[name],
            imu_hz=100.0,
            stripes=[(-1e9, name)],
            camera_hz=3.0,
            seed=k,
            width=128,
            height=96,
            fx=88.0,
        )
        write_synthetic_log(root / "logs" / f"{name}.mcap", cfg)
    old = Path.cwd()
    os.chdir(root)
    try:
        # explicit: the bundle's parity check finds the run (and its config) in this store
        uri = f"sqlite:///{root / 'registry/mlflow.db'}"
        main(cls5_fit_args(root, root / "runs", "--trainer.logger.init_args.tracking_uri", uri))
    finally:
        os.chdir(old)
    gs = dataclasses.replace(load_gp_settings(), hyperopt_points=100, min_points=50, restarts=0)
    fit_controllers(root / "controllers", duration_s=20.0, gp_settings=gs)
    return root, root / "runs" / "checkpoints" / "best.ckpt", root / "controllers"


@pytest.fixture(scope="session")
def bundle(trained):
    """A bundle built through the CLI from the checkpoint (its MLflow run gives the config)."""
    from vinet_lightning.deploy.__main__ import main

    root, ckpt, ctl = trained
    os.environ["MLFLOW_TRACKING_URI"] = f"sqlite:///{root / 'registry' / 'mlflow.db'}"
    try:
        assert (
            main(["--ckpt", str(ckpt), "--controllers", str(ctl), "--out", str(root / "dist")]) == 0
        )
    finally:
        del os.environ["MLFLOW_TRACKING_URI"]
    return root / "dist" / "best"
