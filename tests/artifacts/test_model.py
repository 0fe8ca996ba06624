"""ModelDescription: one typed contract; the 10-channel BorealTC layout is written correctly; a
bad field is one error naming it; a network that disagrees with its preprocessing is refused; the
older `vinet_perception_spec/1` is migrated on read, an unknown format refused naming it; the
calibration is typed and checked."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vinet_lightning.artifacts.model import (
    MODEL_FORMAT,
    Calibration,
    ModelDescription,
    describe_model,
)
from vinet_lightning.errors import ConfigError
from vinet_lightning.models.config import VINetConfig
from vinet_lightning.preprocess.settings import load_prep_config


def _spec(prep_path=None, channels=8, **net):
    prep = load_prep_config(prep_path).resolved()
    cfg = VINetConfig(
        num_classes=2,
        imu_dims=channels,
        window=prep["window"],
        patch_size=prep["patch"]["size_px"],
        **net,
    )
    dm = {
        "prep": prep,
        "imu_mean": [0.1] * channels,
        "imu_std": [2.0] * channels,
        "imu_channels": channels,
        "class_names": ["a", "b"],
        "label_map": {"x": "a"},
    }
    return describe_model(dataclasses.asdict(cfg), {"class_names": ["a", "b"]}, dm, "test")


def test_borealtc_ten_channel_layout():
    from vinet_lightning.config import conf_path

    spec = _spec(
        conf_path("data", "borealtc.yaml"), channels=10, modality="imu", imu_encoder="spectral"
    )
    names = [c.name for c in spec.channels]
    assert names == [
        "ax",
        "ay",
        "az",
        "wx",
        "wy",
        "wz",
        "/wheels.velocity[0]",
        "/wheels.velocity[1]",
        "/wheels.effort[0]",
        "/wheels.effort[1]",
    ]
    assert [c.unit for c in spec.channels[:6]] == ["m/s^2"] * 3 + ["rad/s"] * 3
    imu = spec.input_layout()["imu"]
    assert imu["shape"] == [-1, 170, 10]  # D of conf/data/borealtc.yaml, C = 10
    assert imu["layout"].endswith(
        "/wheels.effort[0] (as logged (held)), /wheels.effort[1] (as logged (held))"
    )
    assert "pwm_left" not in imu["layout"]  # the old fixed 8-channel layout
    assert imu["rate_hz"] == 100.0
    # the BorealTC IMU is not rotated: its channels say so
    assert "IMU frame" in spec.channels[0].source


def test_default_eight_channels_and_round_trip():
    spec = _spec()
    assert [c.name for c in spec.channels][6:] == ["/cmd_pwm.left", "/cmd_pwm.right"]
    assert "base_link" in spec.channels[0].source
    assert (spec.window, spec.imu_channels, spec.patch_px) == (60, 8, 128)
    assert spec.pairing == "nearest" and spec.skew_note() is not None
    d = spec.to_dict()
    assert ModelDescription.from_dict(d, "x") == spec
    assert spec.net["pretrained"] == "off"
    same = _spec()
    assert same == spec


def test_bad_fields_name_themselves():
    d = _spec().to_dict()
    bad = {**d, "imu_std": [1.0] * 7}
    with pytest.raises(ConfigError, match=r"^manifest\.imu_mean/imu_std: 8/7 values for 8"):
        ModelDescription.from_dict(bad, "manifest")
    with pytest.raises(
        ConfigError, match=r"manifest\.channels\[2\]: missing required field 'unit'"
    ):
        ModelDescription.from_dict(
            {
                **d,
                "channels": [
                    *d["channels"][:2],
                    {"name": "az", "source": "/imu"},
                    *d["channels"][3:],
                ],
            },
            "manifest",
        )
    with pytest.raises(ConfigError, match=r"manifest: unknown field\(s\) colour"):
        ModelDescription.from_dict({**d, "colour": 1}, "manifest")


def test_a_network_that_disagrees_with_its_preprocessing_is_refused():
    d = _spec().to_dict()
    d["net"]["window"] = 50  # D written twice, differently
    with pytest.raises(ConfigError, match=r"net\.window: 50, but the preprocessing gives 60"):
        ModelDescription.from_dict(d, "ckpt")


def test_network_geometry_comes_from_the_data():
    """conf/model/vinet.yaml leaves D, C, the patch size and the number of classes to the data
    (null): they resolve to the data's, and the IMU branch's shapes follow D."""
    from vinet_lightning.config import conf_path, load_yaml
    from vinet_lightning.config import from_dict as typed
    from vinet_lightning.models.vinet import VINet

    net = typed(VINetConfig, load_yaml(conf_path("model", "vinet.yaml"))["model"]["net"], "net")
    assert net.derived and (net.window, net.imu_dims, net.patch_size) == (None, None, None)
    assert net.num_classes is None
    a = net.resolved(patch_size=32, imu_dims=8, window=60, num_classes=5)
    b = net.resolved(patch_size=32, imu_dims=8, window=40, num_classes=5)
    assert not a.derived and a.num_classes == 5
    # a stated value stays (check_datamodule then refuses one that disagrees with the data)
    assert dataclasses.replace(net, num_classes=3).resolved(32, 8, 60, 5).num_classes == 3
    assert (a.kept_steps, b.kept_steps) == (50, 33)
    shapes = [
        {
            k: tuple(v.shape)
            for k, v in VINet(dataclasses.replace(c, backbone="test_efficientnet"))
            .state_dict()
            .items()
        }
        for c in (a, b)
    ]
    assert shapes[0] != shapes[1]
    assert np.all([shapes[0][k] == shapes[1][k] for k in shapes[0] if "imu" not in k])


def test_one_time_upgrade_of_an_older_checkpoint(tmp_path, capsys):
    """A checkpoint from before specs (VINet section + datamodule state with its preprocessing):
    `python -m vinet_lightning.lit.checkpoint upgrade` writes the spec in; without preprocessing
    settings it is one clear error and nothing is written."""
    import torch

    from vinet_lightning.artifacts.checkpoint_dict import (
        description_from_checkpoint,
        read_checkpoint_dict,
    )
    from vinet_lightning.lit.checkpoint import main

    spec = _spec()
    old = {
        "state_dict": {"w": torch.ones(2)},
        "vinet": {"net": spec.net, "class_names": ["a", "b"]},
        "VINetDataModule": {
            "prep": spec.preprocessing,
            "imu_mean": list(spec.imu_mean),
            "imu_std": list(spec.imu_std),
            "imu_channels": 8,
            "label_map": {"x": "a"},
            "class_names": ["a", "b"],
        },
    }
    torch.save(old, tmp_path / "old.ckpt")
    assert main(["upgrade", str(tmp_path / "old.ckpt"), str(tmp_path / "new.ckpt")]) == 0
    assert "spec D=60, C=8, patch 128 px, pairing nearest" in capsys.readouterr().out
    new = read_checkpoint_dict(tmp_path / "new.ckpt")
    assert ModelDescription.from_dict(new["vinet"]["spec"], "new") == spec
    assert (
        description_from_checkpoint(new, "new") == description_from_checkpoint(old, "old") == spec
    )
    del old["VINetDataModule"]["prep"]
    torch.save(old, tmp_path / "older.ckpt")
    with pytest.raises(SystemExit) as info:
        main(["upgrade", str(tmp_path / "older.ckpt"), str(tmp_path / "newer.ckpt")])
    assert info.value.code == 2
    assert "no preprocessing settings" in capsys.readouterr().err
    assert not (tmp_path / "newer.ckpt").exists()


def test_an_older_format_is_migrated_with_the_default_calibration():
    """What checkpoints, registry versions and bundles stored before `vinet_model/2` (no
    calibration field) reads back as the same model, uncalibrated."""
    spec = _spec()
    assert spec.format == MODEL_FORMAT == "vinet_model/2"
    assert spec.calibration == Calibration(temperature=1.0, method="none", fitted_on="")
    old = spec.to_dict()
    del old["calibration"]
    old["format"] = "vinet_perception_spec/1"
    got = ModelDescription.from_dict(old, "old")
    assert got == spec and got.format == MODEL_FORMAT
    assert got.to_dict()["calibration"] == {"temperature": 1.0, "method": "none", "fitted_on": ""}
    assert old["format"] == "vinet_perception_spec/1"  # the stored data is not changed


def test_an_unknown_format_is_refused_naming_it_and_the_formats_read():
    d = {**_spec().to_dict(), "format": "vinet_model/9"}
    with pytest.raises(ConfigError) as info:
        ModelDescription.from_dict(d, "manifest.json: perception")
    msg = str(info.value)
    assert msg.startswith("manifest.json: perception: format: 'vinet_model/9'")
    assert "vinet_model/2" in msg and "vinet_perception_spec/1" in msg


def test_calibration_round_trips_and_its_temperature_must_be_positive():
    spec = dataclasses.replace(
        _spec(), calibration=Calibration(1.7, "temperature_scaling", "val split of cls5")
    )
    assert ModelDescription.from_dict(spec.to_dict(), "x") == spec
    assert ModelDescription.from_dict(spec.to_dict(), "x").calibration.temperature == 1.7
    for bad in (0.0, -1.0, float("nan")):
        d = spec.to_dict()
        d["calibration"]["temperature"] = bad
        with pytest.raises(ConfigError, match=r"^ckpt\.calibration\.temperature: .*must be > 0"):
            ModelDescription.from_dict(d, "ckpt")


def test_navigation_classes_of_the_description():
    """A cls11 model's unknown terrains select their navigation label's controller; the known
    ones their own; each controller once, in class order."""
    spec = dataclasses.replace(
        _spec(),
        class_names=("a", "b"),
        catalog={"name": "t", "known": ["a"], "unknown": ["b"], "nav_only": []},
        label_map={"b": "a"},
    )
    assert [spec.navigation_class(c) for c in spec.class_names] == ["a", "a"]
    assert spec.controllers_needed == ["a"]
