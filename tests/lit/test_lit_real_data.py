"""The cls5 experiment on real MCAP logs through the real VINetDataModule (no synthetic tensors)."""

from __future__ import annotations

import json

import pytest

from conftest import QUICK
from vinet_lightning.__main__ import main
from vinet_lightning.config import conf_path

CLS5 = str(conf_path("experiment", "cls5.yaml"))
SMOKE = str(conf_path("profile", "cpu_smoke.yaml"))
# 5 known terrains and one unknown one (asphalt: navigation label in conf/labels/paper.yaml)
SPEEDS = {
    "black_carpet": 0.30,
    "concrete": 0.35,
    "grass": 0.40,
    "soil": 0.45,
    "mulch": 0.50,
    "asphalt": 0.60,
}


def _write(root, names, duration_s):
    from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log

    for k, name in enumerate(names):
        cfg = SynthLog(
            duration_s=duration_s,
            v=SPEEDS[name],
            imu_hz=100.0,
            stripes=[(-1e9, name)],
            camera_hz=3.0,
            seed=k,
            width=128,
            height=96,
            fx=88.0,
        )
        write_synthetic_log(root / f"{name}.mcap", cfg)
    return root


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """Six 25 s single-terrain MCAP logs written by the data package's log writer."""
    return _write(tmp_path_factory.mktemp("cls5_logs"), list(SPEEDS), 25.0)


def _args(sources, workdir) -> list[str]:
    return [
        "--config",
        CLS5,
        "--config",
        SMOKE,
        *QUICK[:6],
        "--data.init_args.sources",
        str(sources),
        "--data.init_args.cache_dir",
        str(workdir / "cache"),
        "--data.init_args.prepare_workers",
        "1",
        "--data.init_args.block_s",
        "5",
        "--model.net.backbone",
        "test_efficientnet",
    ]


@pytest.mark.slow
def test_cls5_fit_and_test_on_mcap_logs(logs, workdir, mlflow_client):
    main(["fit", *_args(logs, workdir)])
    best = workdir / "runs/cls5/checkpoints/best.ckpt"
    main(["test", *_args(logs, workdir), "--ckpt_path", str(best)])
    (run,) = mlflow_client.search_runs([mlflow_client.get_experiment_by_name("cls5").experiment_id])
    m = run.data.metrics
    assert {"val/acc", "val/balanced_acc", "test/acc_unknown", "test/acc_terrain/asphalt"} <= set(m)
    assert len(run.data.tags["data_fingerprint"]) >= 8 and run.data.tags["label_table"] == "sim_eq1"
    res = json.loads((workdir / "runs/cls5/figures/test_results.json").read_text())
    assert set(res["per_terrain"]) == {"asphalt"}  # cls5 test = the unknown terrain only
    assert res["class_names"] == ["black_carpet", "concrete", "grass", "soil", "mulch"]
    (path,) = (workdir / "registry/artifacts").rglob(f"{run.info.run_id}/**/normalization.json")
    norm = json.loads(path.read_text())
    assert norm["imu_channels"] == 8 and len(norm["imu_std"]) == 8


def test_train_split_missing_classes_stops_before_training(workdir, capsys, tmp_path):
    (tmp_path / "subset").mkdir()
    subset = _write(tmp_path / "subset", ["concrete", "grass", "asphalt"], 8.0)
    with pytest.raises(SystemExit) as info:
        main(["fit", *_args(subset, workdir)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    # black_carpet, soil, mulch are in no log (short logs may leave another class to val only)
    assert "the train split of VINetDataModule has no sample of class(es) black_carpet" in err
    assert "soil, mulch (counts:" in err and "Traceback" not in err
    assert not (workdir / "runs/cls5/checkpoints").exists()
