"""The disk estimate before a study (issue 30, item 1): the parameter rule with no finished
trial, the measured rule with some, the refusal that names the estimate and the free space
(``--force`` overrides), and ``sweeps/results/<study>/disk.json`` after a sweep and after a
prune. Real trainings, real sqlite Optuna and MLflow stores; only the OS's free-space figure is
a test double."""

from __future__ import annotations

import json
import shutil
from collections import namedtuple

import mlflow
import optuna
import pytest
from sweep_helpers import TINY_FIXED, write_spec

from vinet_lightning.sweep import disk
from vinet_lightning.sweep.__main__ import main
from vinet_lightning.sweep.spec import load_spec

Usage = namedtuple("Usage", "total used free")


def _stores(root):
    study = optuna.load_study(study_name="dk", storage=f"sqlite:///{root / 'registry/optuna.db'}")
    uri = f"sqlite:///{root / 'registry/mlflow.db'}"
    return study, mlflow.MlflowClient(tracking_uri=uri, registry_uri=uri)


def _on_disk(root, study, client, number):
    """A trial's bytes counted from the files themselves: run folder plus its artifact folder."""
    t = study.trials[number]
    uri = client.get_run(t.user_attrs["mlflow_run_id"]).info.artifact_uri
    art = disk._local_root(uri)
    files = [*(root / "runs/sweeps/dk" / f"trial_{number:04d}").rglob("*"), *art.rglob("*")]
    return sum(f.stat().st_size for f in files if f.is_file())


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A 2-trial study refused first for want of space (nothing runs), then forced; the tests
    below read it in order (the prune last)."""
    root = tmp_path_factory.mktemp("disk")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(root)
        mp.delenv("MLFLOW_TRACKING_URI", raising=False)
        mp.delenv("OPTUNA_STORAGE", raising=False)
        mp.setenv("VINET_SWEEP_FORK", "0")
        spec = write_spec(
            root,
            "dk",
            fixed={**TINY_FIXED, "trainer.logger.init_args.log_model": True},
            grid={"model.net.shared_dim": [16, 32]},
        )
        real = shutil.disk_usage
        mp.setattr(shutil, "disk_usage", lambda p: Usage(real(p).total, real(p).used, 1000))
        with pytest.raises(SystemExit) as exc:
            main(["run", str(spec), "--no-progress", "--no-table"])
        refused = (exc.value.code, _stores(root)[0].trials)
        assert main(["run", str(spec), "--no-progress", "--no-table", "--force"]) == 0
        mp.setattr(shutil, "disk_usage", real)
        yield spec, root, refused


def test_no_finished_trial_uses_the_parameter_rule_and_refuses(swept):
    _spec, root, (code, trials) = swept
    assert code == 2 and trials == []  # refused before any trial was claimed
    study, _ = _stores(root)
    est = study.user_attrs[disk.ESTIMATE_ATTR]
    n = est["parameters"]
    assert n > 100_000  # the shared_dim 32 cell's VINet, built on the meta device
    assert est["rule"] == "parameters" and est["cells_left"] == 2
    assert est["bytes_per_trial"] == int(n * 4 * 1.1) + disk.FIGURES_BYTES
    assert set(est["free_bytes"]) == {"run root", "artifact root"}


def test_the_refusal_names_the_estimate_and_the_free_space(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    real = shutil.disk_usage
    monkeypatch.setattr(shutil, "disk_usage", lambda p: Usage(real(p).total, 0, 2_500_000))
    est = disk.DiskEstimate("parameters", 1_000_000, 4, {})
    with pytest.raises(Exception) as exc:
        disk.check_fits(est, "dk", tmp_path / "runs", f"file://{tmp_path}/art", force=False)
    msg = str(exc.value)
    assert "study dk: disk estimate 4.0 MB (4 cells × 1.00 MB, parameters rule)" in msg
    assert "run root" in msg and "artifact root" in msg and "0.00 GB free" in msg
    assert "--force" in msg
    out = disk.check_fits(est, "dk", tmp_path / "runs", f"file://{tmp_path}/art", force=True)
    assert out["free_bytes"] == {"run root": 2_500_000, "artifact root": 2_500_000}
    roomy = disk.DiskEstimate("parameters", 1_000_000, 2, {})
    disk.check_fits(roomy, "dk", tmp_path / "runs", f"file://{tmp_path}/art", force=False)


def test_finished_trials_give_the_measured_rule(swept, tmp_path):
    _spec, root, _ = swept
    study, client = _stores(root)
    assert [t.state.name for t in study.trials] == ["COMPLETE"] * 2
    wider = load_spec(write_spec(tmp_path, "dk", grid={"model.net.shared_dim": [16, 32, 48, 64]}))
    est = disk.estimate(wider, study, client, root / "runs/sweeps/dk", None)
    expected = round(sum(_on_disk(root, study, client, i) for i in (0, 1)) / 2)
    assert est.rule == "measured" and est.cells_left == 2 and est.per_trial == expected
    assert est.total == 2 * expected


def test_disk_json_after_the_sweep_and_after_prune(swept, monkeypatch):
    spec, root, _ = swept
    monkeypatch.chdir(root)
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    study, client = _stores(root)
    path = root / "sweeps/results/dk/disk.json"
    body = json.loads(path.read_text())
    assert set(body) == {
        "study",
        "estimate",
        "before_prune",
        "after_prune",
        "bytes_per_trial",
        "provenance",
    }
    assert body["after_prune"] is None and body["estimate"]["rule"] == "parameters"
    assert "commit" in body["provenance"] and "dirty" in body["provenance"]
    for n in ("0", "1"):
        t = body["before_prune"][n]
        assert t["run_folder"] + t["artifacts"] == _on_disk(root, study, client, int(n))
    assert main(["prune", str(spec), "--keep-top", "1"]) == 0
    body = json.loads(path.read_text())
    kept = str(study.best_trial.number)
    gone = "1" if kept == "0" else "0"
    assert body["after_prune"][kept] == body["before_prune"][kept]
    assert body["after_prune"][gone]["artifacts"] < body["before_prune"][gone]["artifacts"]
    per = body["bytes_per_trial"]
    assert per["after_prune"] < per["before_prune"]
