"""A registered version's files read back as the typed record (description + origin); versions
registered before (`vinet_model_card/1` card, `vinet_perception_spec/1` spec or none) are
migrated on read; an unknown `vinet.json` format is refused naming it. Real files, no store."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from vinet_lightning.artifacts.model import ModelDescription, describe_model
from vinet_lightning.artifacts.origin import ModelOrigin
from vinet_lightning.errors import UserError
from vinet_lightning.models.config import VINetConfig
from vinet_lightning.preprocess.settings import load_prep_config
from vinet_lightning.registry.model_record import ModelRecord, read_version_record

CLASSES = ["black_carpet", "concrete"]
CATALOG = {"name": "two", "known": CLASSES, "unknown": ["green_carpet"], "nav_only": []}


def _model() -> ModelDescription:
    prep = load_prep_config().resolved()
    net = VINetConfig(num_classes=2, imu_dims=8, window=prep["window"], patch_size=128)
    dm = {
        "prep": prep,
        "imu_mean": [0.1] * 8,
        "imu_std": [2.0] * 8,
        "imu_channels": 8,
        "label_map": {"green_carpet": "black_carpet"},
    }
    section = {"class_names": CLASSES, "terrain_names": CLASSES, "catalog": CATALOG}
    return describe_model(dataclasses.asdict(net), section, dm, "test")


ORIGIN = ModelOrigin("ab" * 32, "run1", "fp1", "sim_eq1", "checkpoint")
CONTROLLERS = {"terrains": ["black_carpet", "concrete"], "catalog": "two"}


def _old_card(model: ModelDescription) -> dict:
    """``vinet.json`` as `registry register` wrote it before (vinet_model_card/1)."""
    return {
        "format": "vinet_model_card/1",
        "class_names": list(model.class_names),
        "catalog": model.catalog,
        "catalog_source": "checkpoint",
        "label_map": model.label_map,
        "label_table": "sim_eq1",
        "imu_mean": list(model.imu_mean),
        "imu_std": list(model.imu_std),
        "imu_channels": model.imu_channels,
        "fingerprint": "fp1",
        "mlflow_run_id": "run1",
        "net": model.net,
        "checkpoint_sha256": "ab" * 32,
        "prep": None if model.synthetic else model.preprocessing,  # as the datamodule saved it
        "terrain_names": list(model.terrain_names),
        "controllers": CONTROLLERS,
    }


def _write(folder, card, spec=None):
    folder.mkdir()
    (folder / "vinet.json").write_text(json.dumps(card))
    if spec is not None:
        (folder / "spec.json").write_text(json.dumps(spec))
    return folder


def test_a_version_round_trips_as_the_same_type(tmp_path):
    rec = ModelRecord(_model(), ORIGIN, CONTROLLERS)
    arts = _write(tmp_path / "v", rec.version_json(), rec.model.to_dict())
    got = read_version_record(arts)
    assert got == rec and got.model == rec.model and got.origin == ORIGIN
    assert got.controllers == CONTROLLERS
    # the origin holds none of the description's fields
    assert not set(ORIGIN.to_dict()) & {"class_names", "catalog", "imu_mean", "channels", "net"}


def test_an_older_version_is_migrated(tmp_path):
    model = _model()
    old_spec = {k: v for k, v in model.to_dict().items() if k != "calibration"}
    old_spec["format"] = "vinet_perception_spec/1"
    got = read_version_record(_write(tmp_path / "v1", _old_card(model), old_spec))
    assert got.model == model and got.origin == ORIGIN and got.controllers == CONTROLLERS
    # a version from before spec.json: its card alone gives the same description
    got = read_version_record(_write(tmp_path / "v0", _old_card(model)))
    assert got.model == model and got.origin == ORIGIN


def test_an_unknown_version_format_is_refused_naming_it(tmp_path):
    rec = ModelRecord(_model(), ORIGIN)
    card = {**rec.version_json(), "format": "vinet_version/7"}
    arts = _write(tmp_path / "v", card, rec.model.to_dict())
    with pytest.raises(UserError) as info:
        read_version_record(arts)
    msg = str(info.value)
    assert "vinet.json" in msg and "'vinet_version/7'" in msg
    assert "vinet_version/2" in msg and "vinet_model_card/1" in msg
    spec = {**rec.model.to_dict(), "format": "vinet_model/9"}
    arts = _write(tmp_path / "w", rec.version_json(), spec)
    with pytest.raises(UserError, match=r"spec\.json: format: 'vinet_model/9'"):
        read_version_record(arts)


def test_registry_show_reads_a_version_registered_before(trained, capsys):
    """A version whose files are the older ones (vinet.json a vinet_model_card/1, no spec.json),
    in a real sqlite store: `registry show` and fetch_version read it, migrated."""
    from urllib.parse import unquote, urlparse

    from vinet_lightning.registry.__main__ import main
    from vinet_lightning.registry.versions import fetch_version

    args = ["--tracking-uri", trained.uri]
    main([*args, "register", "--ckpt", str(trained.ckpt), "--name", "t_old_files"])
    client = trained.client()
    uri = client.get_model_version_download_uri("t_old_files", "1")
    arts = Path(unquote(urlparse(uri).path)) / "artifacts"
    rec = read_version_record(arts)
    card = _old_card(rec.model)
    card.update(
        checkpoint_sha256=rec.origin.checkpoint_sha256,
        mlflow_run_id=rec.origin.mlflow_run_id,
        fingerprint=rec.origin.data_fingerprint,
        label_table=rec.origin.label_table,
        controllers=None,
    )
    (arts / "vinet.json").write_text(json.dumps(card))
    (arts / "spec.json").unlink()
    capsys.readouterr()
    main([*args, "show", "t_old_files/1"])
    out = capsys.readouterr().out
    assert f"classes     {', '.join(rec.model.class_names)}" in out
    assert f"imu norm    {rec.model.imu_channels} channels" in out
    got = fetch_version("t_old_files/1", tracking_uri=trained.uri)
    assert got.record.model == rec.model and got.record.origin == rec.origin
