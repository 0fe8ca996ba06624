"""The typed model description goes from the checkpoint to the registry version and to the
robot bundle unchanged: each carries it once and reads it back as the same ModelDescription
(== on the dataclass), the runtime included. Real checkpoint, real sqlite MLflow store, the
bundle built by `python -m vinet_lightning.deploy` (tests/bundle_fixtures.py)."""

from __future__ import annotations

import json

from vinet_lightning.artifacts.checkpoint_dict import (
    description_from_checkpoint,
    read_checkpoint_dict,
)
from vinet_lightning.artifacts.model import ModelDescription


def test_checkpoint_registry_bundle_runtime_carry_one_description(trained, bundle, tmp_path):
    from vinet_lightning.registry.model_record import read_model_checkpoint
    from vinet_lightning.registry.register import register
    from vinet_lightning.registry.store import open_store
    from vinet_lightning.registry.versions import fetch_version
    from vinet_lightning.runtime.robot_bundle import open_bundle

    _, ckpt, ctl = trained
    raw = read_checkpoint_dict(ckpt)
    model = description_from_checkpoint(raw, "checkpoint")
    assert isinstance(model, ModelDescription) and model.format == "vinet_model/2"
    assert ModelDescription.from_dict(raw["vinet"]["spec"], "ckpt") == model  # stored once
    assert read_model_checkpoint(ckpt).model == model

    uri = f"sqlite:///{tmp_path / 'store' / 'mlflow.db'}"
    made = register(open_store(uri), ckpt=ckpt, controllers=ctl, name="roundtrip")
    assert made.record.model == model
    got = fetch_version("roundtrip/1", tmp_path / "fetched", tracking_uri=uri)
    assert got.record.model == model and got.record.origin == made.record.origin
    spec_json = json.loads((got.root / "artifacts" / "spec.json").read_text("utf-8"))
    assert ModelDescription.from_dict(spec_json, "spec.json") == model
    # the version's weights-only checkpoint carries the same description
    copy = read_checkpoint_dict(got.checkpoint)
    assert description_from_checkpoint(copy, "version checkpoint") == model

    # the bundle's manifest carries it; the runtime reads it back as the same description
    assert open_bundle(bundle).spec == model
