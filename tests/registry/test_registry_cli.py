"""`python -m vinet_lightning.registry register|promote|list|show` on a real sqlite store: a run
becomes a version with its five controllers, promotion follows the policy, the pyfunc predicts."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from registry_helpers import MEAN, STD, PaperSynthetic

from vinet_lightning.registry.__main__ import main

KNOWN = ["black_carpet", "concrete", "grass", "soil", "mulch"]


def cli(trained, *args):
    return main(["--tracking-uri", trained.uri, *args])


def fails(capsys, trained, *args) -> str:
    """Run the CLI expecting one clear error (exit 2, no traceback); return the message."""
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        cli(trained, *args)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err, err
    return err


def write_policy(tmp_path, rules: dict) -> str:
    path = tmp_path / "policy.yaml"
    path.write_text(yaml.safe_dump(rules))
    return str(path)


@pytest.fixture(scope="module")
def champion(trained):
    """vinet version 1: the trained run with its five controllers, promoted to champion."""
    cli(trained, "register", "--run", trained.run_id, "--controllers", str(trained.controllers))
    return trained


def test_register_makes_a_complete_version(champion, capsys):
    from vinet_lightning.registry.versions import fetch_version

    c = champion.client()
    (mv,) = c.search_model_versions("name = 'vinet'")
    assert mv.run_id == champion.run_id and mv.source.startswith("models:/m-")
    tags = mv.tags
    run = c.get_run(champion.run_id)
    assert tags["data_fingerprint"] == run.data.tags["data_fingerprint"]
    assert tags["git_commit"] == run.data.tags["git_commit"] != "unknown"
    assert tags["classes"] == ",".join(KNOWN) and tags["controllers"] == ",".join(KNOWN)
    assert float(tags["metric.val/acc"]) == pytest.approx(run.data.metrics["val/acc"], rel=1e-5)
    assert "metric.test/acc_unknown" in tags and tags["terrain_catalog"] == "paper"

    got = fetch_version("vinet/1", tracking_uri=champion.uri)
    arts = got.root / "artifacts"
    # weights only: the network's weights and spec, no optimizer state, linked to the run's
    # full checkpoint by its sha256
    import torch

    from vinet_lightning.hashing import sha256_file

    full = torch.load(champion.ckpt, map_location="cpu", weights_only=True)
    mine = torch.load(got.checkpoint, map_location="cpu", weights_only=True)
    assert "optimizer_states" in full and "optimizer_states" not in mine
    assert "lr_schedulers" not in mine and "loops" not in mine and "callbacks" not in mine
    assert full["state_dict"].keys() == mine["state_dict"].keys()
    assert all(torch.equal(full["state_dict"][k], v) for k, v in mine["state_dict"].items())
    full_sha = sha256_file(champion.ckpt)
    assert mine["vinet"]["source_checkpoint_sha256"] == full_sha == tags["checkpoint_sha256"]
    assert tags["weights_sha256"] == sha256_file(got.checkpoint)
    assert got.checkpoint.stat().st_size < 0.5 * champion.ckpt.stat().st_size
    assert json.loads((arts / "spec.json").read_text()) == mine["vinet"]["spec"]
    assert mine["vinet"]["spec"] == full["vinet"]["spec"]
    assert (arts / "config" / "config_fit.yaml").is_file()
    # the description once (spec.json), read back as the checkpoint's; the origin beside it
    from vinet_lightning.registry.model_record import read_model_checkpoint

    model = got.record.model
    assert model == read_model_checkpoint(champion.ckpt).model
    assert model.format == "vinet_model/2" and model.calibration.temperature == 1.0
    assert list(model.catalog["known"]) == list(model.class_names) == KNOWN
    assert model.label_map == {"green_carpet": "black_carpet", "rocky_surface": "concrete"}
    assert list(model.imu_mean) == pytest.approx(MEAN)
    card = json.loads((arts / "vinet.json").read_text())
    assert card["format"] == "vinet_version/2" and sorted(card) == [
        "controllers",
        "format",
        "origin",
    ]
    assert card["origin"]["checkpoint_sha256"] == full_sha == got.record.origin.checkpoint_sha256
    assert card["origin"]["mlflow_run_id"] == champion.run_id
    assert card["controllers"]["terrains"] == KNOWN
    for copy in ("catalog.json", "class_names.json", "label_map.json", "normalization.json"):
        assert not (arts / copy).exists()  # no second copy of the description's fields
    assert sorted(p.name for p in got.controllers.iterdir() if p.is_dir()) == sorted(KNOWN)
    for t in KNOWN:
        man = json.loads((got.controllers / t / "manifest.json").read_text())
        assert man["format"] == "vinet_controller/1" and man["terrain"] == t
        assert all((got.controllers / t / f).is_file() for f in man["files"])
    # the controllers load from the version's own copy
    from vinet_lightning.nav.fit import load_controllers

    assert list(load_controllers(got.controllers)) == KNOWN


def test_promote_list_show(champion, capsys, tmp_path):
    policy = write_policy(
        tmp_path,
        {
            "champion": {
                "controllers_required": True,
                "metrics_min": {"val/acc": 0.0, "test/acc_unknown": 0.0},
                "per_class_min": {"val/acc": 0.0},
            }
        },
    )
    capsys.readouterr()
    cli(champion, "promote", "vinet", "1", "--alias", "champion", "--policy", policy)
    out = capsys.readouterr().out
    for rule in (
        "val/acc >= 0",
        "test/acc_unknown >= 0",
        "val/acc/mulch >= 0",
        "controllers registered",
    ):
        assert f"[ ok ] {rule}" in out, out
    assert "vinet@champion -> version 1" in out
    assert str(champion.client().get_model_version_by_alias("vinet", "champion").version) == "1"

    cli(champion, "list", "vinet")
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.strip().startswith("1 "))
    assert "champion" in row and f"5 ({','.join(KNOWN)})" in row

    cli(champion, "show", "vinet@champion")
    out = capsys.readouterr().out
    assert "vinet version 1  aliases: champion" in out
    assert all(f"    {t}" in out for t in KNOWN) and "controllers 5" in out


def test_pyfunc_predicts_from_raw_inputs(champion, tmp_path):
    """models:/vinet@champion on raw uint8 patches and raw (physical-unit) IMU windows equals the
    network on the training pipeline's normalised batch."""
    import mlflow
    import torch

    from vinet_lightning.lit.module import VINetModule
    from vinet_lightning.registry.pyfunc_model import VINetPyfunc  # noqa: F401 (import check)

    mlflow.set_tracking_uri(champion.uri)
    mlflow.set_registry_uri(champion.uri)
    model = mlflow.pyfunc.load_model("models:/vinet@champion")
    dm = PaperSynthetic(n_train=8, n_val=4, n_test=6, patch_size=32, seed=5)
    dm.setup()
    batch = next(iter(dm.test_dataloader()))
    u8 = batch["image"]
    if u8.dtype != torch.uint8:  # the batch contract before patches stayed uint8 to the model
        u8 = (u8 * 255).round().clamp(0, 255).to(torch.uint8)
    raw_imu = (batch["imu"].numpy() * np.float32(STD) + np.float32(MEAN)).astype(np.float32)
    out = model.predict({"image": u8.numpy(), "imu": raw_imu})

    ref = VINetModule.load_from_checkpoint(champion.ckpt, map_location="cpu", weights_only=False)
    ref.eval()
    with torch.inference_mode():
        probs = torch.softmax(ref(u8.float() / 255, batch["imu"]), 1).numpy()
    cols = [f"prob_{c}" for c in KNOWN]
    assert list(out.columns) == ["class", *cols]
    np.testing.assert_allclose(out[cols].to_numpy(), probs, atol=1e-4)
    assert list(out["class"]) == [KNOWN[i] for i in probs.argmax(1)]
    with pytest.raises(Exception, match="uint8"):  # float patches are not raw patches
        model.predict({"image": u8.numpy().astype(np.float32), "imu": raw_imu})


def test_promote_refuses_failing_rule_then_force_is_recorded(champion, capsys, tmp_path):
    policy = write_policy(tmp_path, {"candidate": {"metrics_min": {"val/acc": 1.01}}})
    err = fails(
        capsys, champion, "promote", "vinet", "1", "--alias", "candidate", "--policy", policy
    )
    assert "fails policy rule 'val/acc >= 1.01'" in err and "--force" in err
    assert "candidate" not in champion.client().get_registered_model("vinet").aliases
    cli(champion, "promote", "vinet", "1", "--alias", "candidate", "--policy", policy, "--force")
    mv = champion.client().get_model_version("vinet", "1")
    assert "val/acc >= 1.01" in mv.tags["promote.forced.candidate"]
    assert str(champion.client().get_registered_model("vinet").aliases["candidate"]) == "1"


def test_policy_naming_a_metric_the_run_lacks(champion, capsys, tmp_path):
    policy = write_policy(tmp_path, {"champion": {"metrics_min": {"test/no_such_metric": 0.5}}})
    err = fails(
        capsys, champion, "promote", "vinet", "1", "--alias", "champion", "--policy", policy
    )
    assert "'test/no_such_metric >= 0.5' cannot be checked" in err
    assert "the run has no metric 'test/no_such_metric'" in err


def test_policy_file_errors(champion, capsys, tmp_path):
    policy = write_policy(tmp_path, {"champion": {"metrics_minimum": {"val/acc": 0.5}}})
    err = fails(
        capsys, champion, "promote", "vinet", "1", "--alias", "champion", "--policy", policy
    )
    assert "unknown rule(s) metrics_minimum" in err
    err = fails(capsys, champion, "promote", "vinet", "7", "--alias", "champion")
    assert "vinet" in err and "not found" in err


def test_tracking_rmse_rule(trained, bundle_copy, capsys, tmp_path):
    """The controllers' own tracking RMSE (controllers.json) is a policy rule."""
    index = {
        "format": "vinet_controllers/1",
        "catalog": _paper(),
        "terrains": KNOWN,
        "tracking_rmse": dict.fromkeys(KNOWN, 0.01) | {"grass": 0.09},
    }
    (bundle_copy / "controllers.json").write_text(json.dumps(index))
    cli(
        trained,
        "register",
        "--ckpt",
        str(trained.ckpt),
        "--controllers",
        str(bundle_copy),
        "--name",
        "t_rmse",
    )
    policy = write_policy(tmp_path, {"champion": {"tracking_rmse_max_m": 0.05}})
    err = fails(
        capsys, trained, "promote", "t_rmse", "latest", "--alias", "champion", "--policy", policy
    )
    assert "'tracking RMSE of grass on grass <= 0.05 m' (value 0.09 m)" in err


def _paper() -> dict:
    from vinet_lightning.terrains import load_catalog

    return load_catalog("paper").to_dict()
