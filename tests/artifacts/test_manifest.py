"""The typed bundle manifest: round trip, a vinet_bundle/1 bundle migrated on read (deploy's
loader and the runtime's), an unknown schema refused naming it."""

from __future__ import annotations

import dataclasses
import json
import shutil

import pytest

from vinet_lightning.artifacts.bundle import MANIFEST, BundleError, hash_tree, load_bundle
from vinet_lightning.artifacts.integrity import write_manifest, write_sums
from vinet_lightning.artifacts.manifest import SCHEMA, SCHEMAS_READ, BundleManifest


def _reseal(root, doc) -> None:
    """``doc`` as the bundle's manifest with checksums made anew (what a build of it writes)."""
    write_manifest(root, {**doc, "files": hash_tree(root)})
    write_sums(root)


def _as_bundle_1(doc: dict) -> dict:
    """A vinet_bundle/2 manifest in the shape deploy wrote as vinet_bundle/1 (deploy/build.py
    before the typed manifest): the description under ``perception`` in its own old format
    (``vinet_perception_spec/1``, no calibration) and nine of its values copied beside it."""
    d = doc["description"]
    spec_1 = {k: v for k, v in d.items() if k != "calibration"}
    spec_1["format"] = "vinet_perception_spec/1"
    prep = d["preprocessing"]
    p = prep["patch"]["size_px"]
    old = {k: v for k, v in doc.items() if k not in ("description", "control_hz")}
    return {
        **old,
        "schema": "vinet_bundle/1",
        "model": {**doc["model"], "net": d["net"]},
        "catalog": d["catalog"],
        "class_names": d["class_names"],
        "label_map": d["label_map"],
        "topics": prep.get("topics"),
        "rates": {"imu_hz": prep["imu_rate_hz"], "control_hz": doc["control_hz"]},
        "preprocessing": prep,
        "perception": spec_1,
        "pairing": {"trained": prep["pairing"]["mode"], "run_time": "same_time", "note": None},
        "inputs": {
            "image": {"dtype": "uint8", "shape": [-1, 3, p, p], "layout": "RGB"},
            "imu": {"dtype": "float32", "shape": [-1, prep["window"], len(d["channels"])]},
        },
        "output": "class probabilities (B, n), float32, in class_names order",
        "normalization": {
            "imu_mean": d["imu_mean"],
            "imu_std": d["imu_std"],
            "imu_channels": len(d["channels"]),
            "inside_model": True,
        },
    }


def test_the_manifest_round_trips_unchanged(bundle):
    raw = json.loads((bundle / MANIFEST).read_text())
    m = BundleManifest.from_dict(raw, "manifest")
    assert m.schema == SCHEMA == "vinet_bundle/2"
    assert m.to_dict() == raw and BundleManifest.from_dict(m.to_dict(), "again") == m
    assert m == load_bundle(bundle).manifest


def test_a_vinet_bundle_1_is_migrated_for_deploy_and_the_runtime(bundle, tmp_path):
    from vinet_lightning.runtime.robot_bundle import open_bundle

    want = load_bundle(bundle).manifest
    old = tmp_path / "old"
    shutil.copytree(bundle, old)
    _reseal(old, _as_bundle_1(json.loads((bundle / MANIFEST).read_text())))
    raw = json.loads((old / MANIFEST).read_text())
    assert raw["schema"] == "vinet_bundle/1" and "description" not in raw  # on disk: as it was
    got = load_bundle(old).manifest
    assert got == dataclasses.replace(want, files=got.files)  # the same, but its own sha256
    assert got.schema == SCHEMA and got.description == want.description
    rb = open_bundle(old)  # the robot reads it as it reads a new one
    assert rb.spec == want.description and rb.control_hz == want.control_hz
    assert set(rb.controllers) == set(want.controllers)


@pytest.mark.parametrize("schema", ["vinet_bundle/99", None, "vinet_bundle/0"])
def test_an_unknown_schema_is_refused_naming_it(bundle, tmp_path, schema):
    root = tmp_path / "b"
    shutil.copytree(bundle, root)
    doc = json.loads((root / MANIFEST).read_text())
    _reseal(root, {**doc, "schema": schema})
    with pytest.raises(BundleError) as info:
        load_bundle(root)
    msg = str(info.value)
    assert f"unknown schema {schema!r}" in msg and "manifest.json" in msg
    assert all(repr(s) in msg for s in SCHEMAS_READ)


def test_a_missing_or_mistyped_field_is_named(bundle):
    raw = json.loads((bundle / MANIFEST).read_text())
    with pytest.raises(BundleError, match=r"m.json.*control_hz: expected a number"):
        BundleManifest.from_dict({**raw, "control_hz": "fast"}, "m.json")
    with pytest.raises(BundleError, match=r"m.json: no `formats`"):
        BundleManifest.from_dict({k: v for k, v in raw.items() if k != "formats"}, "m.json")
    with pytest.raises(BundleError, match=r"m.json: unknown field\(s\) extra"):
        BundleManifest.from_dict({**raw, "extra": 1}, "m.json")
