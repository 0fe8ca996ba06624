"""Another robot's logs, with its own terrain names, by configuration alone (no code edits).

rosbag2 logs written by `rosbags` with foreign topic names, raw rgb8 images, a 400 Hz IMU, PWM as
std_msgs/Float32MultiArray and extrinsics in /tf_static; terrains from a sidecar CSV; a catalog
of those terrains. Through the real CLIs: `data prepare` -> `fit` -> `test`, in all_known,
by_log and known_unknown (with the robot's own navigation-label table).
"""

from __future__ import annotations

import json

import pytest
import torch
import yaml

from vinet_lightning.config import conf_path

CLS11 = str(conf_path("experiment", "cls11.yaml"))
SMOKE = str(conf_path("profile", "cpu_smoke.yaml"))
QUICK = [
    "--trainer.max_epochs",
    "1",
    "--trainer.enable_progress_bar",
    "false",
    "--trainer.enable_model_summary",
    "false",
]
TOPICS = {
    "image": "/front_cam/image_raw",
    "camera_info": "/front_cam/camera_info",
    "imu": "/vectornav/imu",
    "pwm": "/motors/pwm",
    "odom": "/wheel_odom",
    "terrain": "/unused/terrain",
}
# robot terrains -> (speed, colour); mud is the unknown terrain of this robot
TERRAINS = {
    "gravel": (0.30, (140, 130, 120)),
    "sand": (0.40, (210, 190, 140)),
    "snow": (0.50, (245, 245, 250)),
    "mud": (0.35, (90, 60, 40)),
}
LOGS_PER_TERRAIN = 3


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    """12 rosbag2 logs, a sidecar CSV, a topic map, a catalog and a label table."""
    from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log

    root = tmp_path_factory.mktemp("rover")
    rows = ["log,start_s,end_s,terrain"]
    k = 0
    for name, (v, colour) in TERRAINS.items():
        for _ in range(LOGS_PER_TERRAIN):
            cfg = SynthLog(
                duration_s=7.0,
                v=v,
                imu_hz=400.0,
                camera_hz=3.0,
                width=128,
                height=96,
                fx=88.0,
                raw_image="rgb8",
                pwm_type="std_msgs/msg/Float32MultiArray",
                topics=TOPICS,
                camera=True,
                seed=k,
                stripes=[(-1e9, "concrete")],
                colours={"concrete": colour},
            )
            bag = f"run_{k:02d}"
            write_synthetic_log(root / "logs" / bag, cfg, writer="rosbags")
            rows.append(f"{bag},,,{name}")
            k += 1
    (root / "labels.csv").write_text("\n".join(rows) + "\n", "utf-8")
    tmap = yaml.safe_load(conf_path("data", "topics", "default.yaml").read_text("utf-8"))
    tmap.update(
        name="rover",
        image=TOPICS["image"],
        camera_info=TOPICS["camera_info"],
        imu=TOPICS["imu"],
        pwm=TOPICS["pwm"],
        odom=TOPICS["odom"],
        terrain=TOPICS["terrain"],
        pwm_fields=["data[0]", "data[1]"],
    )
    (root / "rover_topics.yaml").write_text(yaml.safe_dump(tmap), "utf-8")
    (root / "rover.yaml").write_text(
        "name: rover\nknown: [gravel, sand, snow]\nunknown: [mud]\nnav_only: []\n", "utf-8"
    )
    (root / "rover_labels.yaml").write_text(
        yaml.safe_dump(
            {
                "name": "rover_labels",
                "catalog": "rover",
                "classes": ["gravel", "sand", "snow"],
                "labels": {"gravel": "gravel", "sand": "sand", "snow": "snow", "mud": "sand"},
            }
        ),
        "utf-8",
    )
    return root


def _data_args(robot, workdir, split: str) -> list[str]:
    return [
        "--data.init_args.sources",
        str(robot / "logs"),
        "--data.init_args.topics",
        str(robot / "rover_topics.yaml"),
        "--data.init_args.sidecar",
        str(robot / "labels.csv"),
        "--data.init_args.terrains",
        str(robot / "rover.yaml"),
        "--data.init_args.split",
        split,
        "--data.init_args.cache_dir",
        str(workdir / "cache"),
        "--data.init_args.prepare_workers",
        "1",
        "--data.init_args.block_s",
        "2",
        "--data.init_args.guard_s",
        "0.5",
    ]


def _train_args(robot, workdir, split: str, classes: int) -> list[str]:
    return [
        "--config",
        CLS11,
        "--config",
        SMOKE,
        *QUICK,
        *_data_args(robot, workdir, split),
        "--model.net.num_classes",
        str(classes),
        "--model.net.backbone",
        "test_efficientnet",
        "--trainer.default_root_dir",
        str(workdir / "runs" / split),
    ]


def test_prepare_summarises_the_robots_splits(robot, workdir, capsys):
    from vinet_lightning.data.__main__ import main

    out = workdir / "summary.json"
    assert (
        main(
            [
                "prepare",
                str(robot / "logs"),
                "--topics",
                str(robot / "rover_topics.yaml"),
                "--sidecar",
                str(robot / "labels.csv"),
                "--terrains",
                str(robot / "rover.yaml"),
                "--split",
                "all_known",
                "--split",
                "by_log",
                "--split",
                "known_unknown",
                "--cache-dir",
                str(workdir / "cache"),
                "--block-s",
                "2",
                "--guard-s",
                "0.5",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    doc = json.loads(out.read_text())
    assert doc["logs"] == len(TERRAINS) * LOGS_PER_TERRAIN and doc["not_in_catalog"] == {}
    assert doc["catalog"]["name"] == "rover"
    for split in ("all_known", "by_log"):
        assert set(doc["splits"][split]["train"]) == set(TERRAINS), split
        assert set(doc["splits"][split]["test"]) <= set(TERRAINS) and doc["splits"][split]["test"]
    ku = doc["splits"]["known_unknown"]
    assert set(ku["train"]) == {"gravel", "sand", "snow"} and set(ku["test"]) == {"mud"}
    text = capsys.readouterr().out
    assert "terrain catalog rover" in text and "mud" in text


@pytest.mark.parametrize(("split", "classes"), [("all_known", 4), ("by_log", 4)])
def test_fit_and_test_on_another_robot(robot, workdir, mlflow_client, split, classes):
    from vinet_lightning.__main__ import main

    main(["fit", *_train_args(robot, workdir, split, classes)])
    best = workdir / "runs" / split / "checkpoints" / "best.ckpt"
    ckpt = torch.load(best, map_location="cpu", weights_only=True)
    assert ckpt["vinet"]["class_names"] == ["gravel", "sand", "snow", "mud"]
    assert ckpt["vinet"]["catalog"]["name"] == "rover"  # the checkpoint describes itself
    main(["test", *_train_args(robot, workdir, split, classes), "--ckpt_path", str(best)])
    res = json.loads((workdir / "runs" / split / "figures" / "test_results.json").read_text())
    assert res["class_names"] == ["gravel", "sand", "snow", "mud"]
    assert set(res["per_terrain"]) <= set(TERRAINS) and res["per_terrain"]
    (run,) = mlflow_client.search_runs(
        [mlflow_client.get_experiment_by_name("cls11").experiment_id]
    )
    assert run.data.tags["terrain_catalog"] == "rover" and "test/acc" in run.data.metrics


def test_known_unknown_with_the_robots_label_table(robot, workdir):
    from vinet_lightning.data import VINetDataModule

    dm = VINetDataModule(
        str(robot / "logs"),
        terrains=str(robot / "rover.yaml"),
        split="known_unknown",
        label_table=str(robot / "rover_labels.yaml"),
        topics=str(robot / "rover_topics.yaml"),
        sidecar=str(robot / "labels.csv"),
        cache_dir=str(workdir / "cache"),
        block_s=2.0,
        guard_s=0.5,
        num_workers=0,
        prepare_workers=1,
    )
    dm.setup("fit")
    assert dm.class_names == ["gravel", "sand", "snow"] and dm.num_classes == 3
    assert dm.summary()["test"].keys() == {"mud"}
    # mud is scored against its navigation label: sand (class 1)
    test_labels = dm._labels[dm.split_rows["test"]]
    assert len(test_labels) and (test_labels == 1).all()
    assert dm.state_dict()["catalog"]["name"] == "rover"
    assert dm.state_dict()["label_map"]["mud"] == "sand"


def test_bad_robot_configs_get_one_clear_error(robot, workdir, tmp_path, capsys):
    from vinet_lightning.__main__ import main
    from vinet_lightning.data import VINetDataModule
    from vinet_lightning.errors import ConfigError

    common = dict(
        topics=str(robot / "rover_topics.yaml"),
        sidecar=str(robot / "labels.csv"),
        cache_dir=str(workdir / "cache"),
        num_workers=0,
        prepare_workers=1,
    )
    # the paper's catalog lacks this robot's terrains: listed with their counts
    with pytest.raises(ConfigError, match=r"'paper' .*lacks terrains found in the logs: gravel \("):
        VINetDataModule(str(robot / "logs"), split="all_known", **common).setup("fit")
    # ... unless left out on purpose: then nothing is left to train on, said plainly
    with pytest.raises(ConfigError, match="no training samples"):
        VINetDataModule(str(robot / "logs"), split="all_known", unlisted="drop", **common).setup()
    # a label table of another catalog (the paper's classes)
    with pytest.raises(ConfigError, match=r"paper.yaml: classes .* are not the known terrains"):
        VINetDataModule(
            str(robot / "logs"), terrains=str(robot / "rover.yaml"), label_table="paper", **common
        ).setup("fit")
    # a label table naming a terrain the catalog lacks
    bad = tmp_path / "bad_labels.yaml"
    bad.write_text(
        yaml.safe_dump(
            {
                "name": "bad",
                "classes": ["gravel", "sand", "snow"],
                "labels": {"mud": "sand", "ice": "snow"},
            }
        ),
        "utf-8",
    )
    with pytest.raises(ConfigError, match=r"bad_labels.yaml: labels for terrain\(s\) ice"):
        VINetDataModule(
            str(robot / "logs"), terrains=str(robot / "rover.yaml"), label_table=str(bad), **common
        ).setup("fit")
    # known_unknown without a label table for the unknown terrain
    with pytest.raises(
        ConfigError, match="unknown terrains mud of catalog 'rover' need navigation"
    ):
        VINetDataModule(str(robot / "logs"), terrains=str(robot / "rover.yaml"), **common).setup()
    # model.net.num_classes vs the catalog, through the real CLI: one line, no traceback
    with pytest.raises(SystemExit) as info:
        main(["fit", *_train_args(robot, workdir, "all_known", 11)])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "Traceback" not in err
    assert "model.net.num_classes is 11" in err and "terrain catalog 'rover'" in err
