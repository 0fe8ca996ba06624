"""`nav fit` and `nav label` on another robot's logs, by configuration alone: its topic map
(Float32MultiArray PWM, other topic names), a sidecar naming each log's terrain, its catalog."""

from __future__ import annotations

import json

import pytest
import yaml

from vinet_lightning.config import conf_path
from vinet_lightning.data.labels import load_label_table
from vinet_lightning.nav.__main__ import main
from vinet_lightning.nav.fit import bundle_catalog, load_controllers
from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log

TOPICS = {
    "imu": "/vectornav/imu",
    "pwm": "/motors/pwm",
    "odom": "/wheel_odom",
    "plan": "/rover/plan",
}
PWM = "std_msgs/msg/Float32MultiArray"


@pytest.fixture(scope="module")
def rover(tmp_path_factory):
    root = tmp_path_factory.mktemp("rover_nav")
    rows, k = ["log,start_s,end_s,terrain"], 0
    for name in ("gravel", "sand"):  # 16 short excitation runs per known terrain
        for i in range(16):
            cfg = SynthLog(
                duration_s=3.0,
                v=0.15 + 0.05 * i,
                w=0.2 * ((i * 7) % 5 - 2),
                camera=False,
                pwm_type=PWM,
                topics=TOPICS,
                seed=k,
            )
            write_synthetic_log(root / "excitation" / f"ex_{k:02d}", cfg, writer="rosbags")
            rows.append(f"ex_{k:02d},,,{name}")
            k += 1
    # tracking logs: on mud the sand controller tracks best (2 cm against 5 cm)
    for name, offsets in (
        ("mud", {"gravel": 0.05, "sand": 0.02}),
        ("gravel", {"gravel": 0.01, "sand": 0.04}),
    ):
        for ctl, off in offsets.items():
            cfg = SynthLog(
                duration_s=6.0,
                v=0.3,
                w=0.2,
                camera=False,
                topics=TOPICS,
                seed=k,
                plan_offset_m=off,
                controller=ctl,
                pwm_type=PWM,
            )
            write_synthetic_log(root / "tracking" / f"tr_{k:02d}", cfg, writer="rosbags")
            rows.append(f"tr_{k:02d},,,{name}")
            k += 1
    (root / "labels.csv").write_text("\n".join(rows) + "\n", "utf-8")
    tmap = yaml.safe_load(conf_path("data", "topics", "default.yaml").read_text("utf-8"))
    tmap.update(
        name="rover",
        imu=TOPICS["imu"],
        pwm=TOPICS["pwm"],
        odom=TOPICS["odom"],
        plan=TOPICS["plan"],
        pwm_fields=["data[0]", "data[1]"],
    )
    (root / "topics.yaml").write_text(yaml.safe_dump(tmap), "utf-8")
    (root / "rover.yaml").write_text("name: rover\nknown: [gravel, sand]\nunknown: [mud]\n")
    return root


def _fit(rover, *extra):
    return main(
        [
            "fit",
            "--logs",
            str(rover / "excitation"),
            "--catalog",
            str(rover / "rover.yaml"),
            "--topics",
            str(rover / "topics.yaml"),
            "--sidecar",
            str(rover / "labels.csv"),
            "--out",
            str(rover / "ctl"),
            "--hyperopt-points",
            "100",
            "--restarts",
            "0",
            "--quiet",
            *extra,
        ]
    )


def test_fit_and_label_another_robot(rover, capsys):
    _fit(rover)
    index = json.loads((rover / "ctl" / "controllers.json").read_text())
    assert index["terrains"] == ["gravel", "sand"] and index["catalog"]["name"] == "rover"
    assert bundle_catalog(rover / "ctl").unknown == ("mud",)
    assert list(load_controllers(rover / "ctl")) == ["gravel", "sand"]
    man = json.loads((rover / "ctl" / "gravel" / "manifest.json").read_text())
    assert set(man["sha256"]) == set(man["files"])
    # the tracking logs go through the rover's topic map; the catalog comes from controllers.json
    out = rover / "rover_eq1.yaml"
    main(
        [
            "label",
            "--logs",
            str(rover / "tracking"),
            "--controllers",
            str(rover / "ctl"),
            "--topics",
            str(rover / "topics.yaml"),
            "--sidecar",
            str(rover / "labels.csv"),
            "--out",
            str(out),
            "--quiet",
        ]
    )
    table = load_label_table(out)
    assert table.classes == ["gravel", "sand"] and table.catalog == "rover"
    assert table.labels["mud"] == "sand" and table.labels["gravel"] == "gravel"
    assert "mud" in capsys.readouterr().out


def test_bad_inputs_name_the_problem(rover, capsys, tmp_path):
    # a tampered controller file: refused on load, naming it
    _fit(rover, "--force")
    gp = rover / "ctl" / "sand" / "gp.json"
    gp.write_text(gp.read_text() + " ")
    with pytest.raises(SystemExit) as info:
        main(
            [
                "label",
                "--logs",
                str(rover / "tracking"),
                "--controllers",
                str(rover / "ctl"),
                "--quiet",
                "--out",
                str(tmp_path / "x.yaml"),
            ]
        )
    err = capsys.readouterr().err
    # the rover's logs through the default topic map: one error naming the log and the topic
    assert info.value.code == 2 and "Traceback" not in err
    # a fit asking for a terrain that is not known in the catalog
    with pytest.raises(SystemExit):
        _fit(rover, "--force", "--terrains", "mud")
    assert "mud: not a known terrain of catalog 'rover'" in capsys.readouterr().err
    from vinet_lightning.control.controller import TerrainController
    from vinet_lightning.errors import UserError

    with pytest.raises(UserError, match=r"gp.json: sha256 \w+… does not match its manifest"):
        TerrainController.load(rover / "ctl" / "sand")


def test_simulating_terrains_the_simulator_lacks_is_one_error(rover, capsys):
    with pytest.raises(SystemExit):  # no --logs: the simulator would drive gravel and sand
        main(
            [
                "fit",
                "--catalog",
                str(rover / "rover.yaml"),
                "--out",
                str(rover / "sim_ctl"),
                "--quiet",
            ]
        )
    err = capsys.readouterr().err
    assert "nav fit without --logs: the simulator has no terrain gravel, sand" in err
    assert not (rover / "sim_ctl").exists()
