"""Ctrl-C and resume, determinism, and checkpoints of other models: through the real CLI."""

from __future__ import annotations

import json
import signal

import lightning.pytorch as pl
import pytest
import torch
from lightning.pytorch.demos.boring_classes import BoringModel

from conftest import QUICK, SYNTHETIC
from vinet_lightning.__main__ import cli, main


@pytest.fixture
def keep_sigint():
    """Lightning ignores SIGINT after a KeyboardInterrupt; give pytest its handler back."""
    handler = signal.getsignal(signal.SIGINT)
    yield
    signal.signal(signal.SIGINT, handler)


def test_ctrl_c_leaves_a_checkpoint_that_fit_resumes(workdir, mlflow_client, keep_sigint, capsys):
    # 2 batches per epoch; Ctrl-C at global step 3 (epoch 1, second batch)
    three = [*QUICK, "--trainer.max_epochs", "3"]
    with pytest.raises(SystemExit) as info:
        main(
            [
                "fit",
                "--config",
                SYNTHETIC,
                *three,
                "--trainer.callbacks+=lit_helpers.KeyboardInterruptAt",
            ]
        )
    assert info.value.code == 1
    ckpt = workdir / "runs/synthetic/checkpoints/interrupted.ckpt"
    assert ckpt.is_file()
    rel = "runs/synthetic/checkpoints/interrupted.ckpt"
    assert f"resume with: fit ... --ckpt_path {rel}" in capsys.readouterr().out
    saved = torch.load(ckpt, map_location="cpu", weights_only=True)
    assert saved["global_step"] == 3 and saved["optimizer_states"]

    main(
        [
            "fit",
            "--config",
            SYNTHETIC,
            *three,
            "--ckpt_path",
            str(ckpt),
            "--trainer.callbacks+=lit_helpers.RecordTrainStart",
        ]
    )
    start = json.loads((workdir / "train_start.json").read_text())
    assert start == {"global_step": 3, "epoch": 1}  # resumed, not restarted
    last = torch.load(workdir / "runs/synthetic/checkpoints/last.ckpt", weights_only=True)
    assert last["global_step"] == 6  # 3 epochs x 2 batches in all
    # the resumed fit continued the interrupted MLflow run
    exp = mlflow_client.get_experiment_by_name("synthetic")
    (run,) = mlflow_client.search_runs([exp.experiment_id])
    steps = [m.step for m in mlflow_client.get_metric_history(run.info.run_id, "val/acc")]
    assert len(steps) == 3  # one per epoch: epoch 0 before Ctrl-C, epochs 1 and 2 after resume


def test_fresh_fit_does_not_resume_silently(workdir, keep_sigint):
    with pytest.raises(SystemExit):
        main(
            [
                "fit",
                "--config",
                SYNTHETIC,
                *QUICK,
                "--trainer.max_epochs",
                "3",
                "--trainer.callbacks+=lit_helpers.KeyboardInterruptAt",
            ]
        )
    main(
        ["fit", "--config", SYNTHETIC, *QUICK, "--trainer.callbacks+=lit_helpers.RecordTrainStart"]
    )
    assert json.loads((workdir / "train_start.json").read_text())["global_step"] == 0


def _fit_metrics(args: list[str]) -> tuple[dict[str, float], dict[str, torch.Tensor]]:
    c = cli(["fit", "--config", SYNTHETIC, *QUICK, "--trainer.max_epochs", "1", *args])
    metrics = {k: float(v) for k, v in c.trainer.callback_metrics.items()}
    return metrics, {k: v.clone() for k, v in c.model.state_dict().items()}


@pytest.mark.slow
def test_same_config_and_data_give_the_same_metrics(workdir, monkeypatch):
    (workdir / "a").mkdir()
    (workdir / "b").mkdir()
    monkeypatch.chdir(workdir / "a")
    m1, w1 = _fit_metrics([])
    monkeypatch.chdir(workdir / "b")
    m2, w2 = _fit_metrics([])
    assert {"val/acc", "val/loss", "train/loss"} <= set(m1)
    assert m1 == m2
    assert all(torch.equal(w1[k], w2[k]) for k in w1)
    m3, _ = _fit_metrics(["--seed_everything", "7"])  # the seed matters: not a constant
    assert m3["train/loss"] != m1["train/loss"]


def test_checkpoint_of_another_model_or_modality_is_refused(workdir, capsys):
    foreign = workdir / "boring.ckpt"
    trainer = pl.Trainer(
        max_steps=1,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
    )
    trainer.fit(BoringModel())
    trainer.save_checkpoint(foreign)
    with pytest.raises(SystemExit) as info:
        main(["test", "--config", SYNTHETIC, *QUICK, "--ckpt_path", str(foreign)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "boring.ckpt: not a VINet checkpoint" in err and "Traceback" not in err

    main(["fit", "--config", SYNTHETIC, *QUICK, "--model.net.modality", "imu"])
    best = workdir / "runs/synthetic/checkpoints/best.ckpt"
    with pytest.raises(SystemExit) as info:
        main(["test", "--config", SYNTHETIC, *QUICK, "--ckpt_path", str(best)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "modality: checkpoint 'imu', config 'both'" in err
    assert "--model.net.modality imu" in err

    junk = workdir / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(SystemExit) as info:
        main(["test", "--config", SYNTHETIC, *QUICK, "--ckpt_path", str(junk)])
    assert "junk.ckpt: not a readable PyTorch checkpoint" in capsys.readouterr().err
