"""Every bad input of `registry register` is one clear error and leaves the store unchanged."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from registry_helpers import add_sha256, register_twice_at_once, store_state

from vinet_lightning.registry.__main__ import main


def refused(capsys, trained, name: str, *args) -> str:
    """Register expecting one clear error; the store must be exactly as before."""
    before = store_state(trained, name)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(["--tracking-uri", trained.uri, "register", *args, "--name", name])
    assert exc.value.code == 2
    err = capsys.readouterr().err  # progress lines, then the one error
    assert err.count("error: ") == 1 and "Traceback" not in err, err
    assert err.strip().splitlines()[-1].startswith("error: "), err
    assert store_state(trained, name) == before, "a failed register changed the store"
    return err.strip().splitlines()[-1]


def test_unknown_run_id(trained, capsys):
    err = refused(capsys, trained, "t_bad", "--run", "0123456789abcdef0123456789abcdef")
    assert "--run 0123456789abcdef0123456789abcdef" in err and "not found" in err


def test_run_without_checkpoint(trained, capsys):
    c = trained.client()
    exp = c.get_experiment_by_name("synthetic")
    run = c.create_run(exp.experiment_id, run_name="no-checkpoint")
    c.set_terminated(run.info.run_id)
    err = refused(capsys, trained, "t_bad", "--run", run.info.run_id)
    assert "has no checkpoint artifact" in err and "--ckpt FILE" in err


def test_checkpoint_of_another_kind(trained, capsys, tmp_path):
    other = tmp_path / "other.ckpt"  # a Lightning checkpoint of some other model
    torch.save(
        {
            "state_dict": {"layer.weight": torch.zeros(2, 2)},
            "epoch": 3,
            "pytorch-lightning_version": "2.6.6",
        },
        other,
    )
    err = refused(capsys, trained, "t_bad", "--ckpt", str(other))
    assert f"checkpoint {other}: not a VINet checkpoint" in err
    text = tmp_path / "notes.ckpt"
    text.write_text("not a checkpoint")
    err = refused(capsys, trained, "t_bad", "--ckpt", str(text))
    assert "not a readable PyTorch checkpoint" in err
    err = refused(capsys, trained, "t_bad", "--ckpt", str(tmp_path / "missing.ckpt"))
    assert "no such file" in err


def test_checkpoint_of_another_run(trained, capsys):
    c = trained.client()
    run = c.create_run(c.get_experiment_by_name("synthetic").experiment_id)
    err = refused(capsys, trained, "t_bad", "--run", run.info.run_id, "--ckpt", str(trained.ckpt))
    assert f"was written by run {trained.run_id}" in err


def test_bundle_lacking_a_class(trained, bundle_copy, capsys):
    shutil.rmtree(bundle_copy / "mulch")
    err = refused(
        capsys, trained, "t_bad", "--run", trained.run_id, "--controllers", str(bundle_copy)
    )
    assert "no controller for class 'mulch'" in err


def test_bundle_of_another_catalog(trained, bundle_copy, capsys):
    from vinet_lightning.terrains import load_catalog

    other = load_catalog("example_myrobot").to_dict()
    index = {"format": "vinet_controllers/1", "catalog": other, "terrains": other["known"]}
    (bundle_copy / "controllers.json").write_text(json.dumps(index))
    err = refused(
        capsys, trained, "t_bad", "--run", trained.run_id, "--controllers", str(bundle_copy)
    )
    assert f"fitted for terrain catalog {other['name']!r}" in err and "'paper'" in err


def test_bundle_file_failing_its_sha256(trained, bundle_copy, capsys):
    add_sha256(bundle_copy)
    victim = bundle_copy / "grass" / "gp.npz"
    data = bytearray(victim.read_bytes())
    data[len(data) // 2] ^= 0xFF
    victim.write_bytes(bytes(data))
    err = refused(
        capsys, trained, "t_bad", "--run", trained.run_id, "--controllers", str(bundle_copy)
    )
    assert f"{victim}: sha256" in err and "does not match its manifest" in err


def test_bundle_file_missing_or_unloadable(trained, bundle_copy, capsys):
    (bundle_copy / "soil" / "nmpc.json").unlink()
    err = refused(
        capsys, trained, "t_bad", "--run", trained.run_id, "--controllers", str(bundle_copy)
    )
    assert "nmpc.json" in err and "soil" in err
    shutil.copytree(trained.controllers / "soil", bundle_copy / "soil", dirs_exist_ok=True)
    man = bundle_copy / "concrete" / "manifest.json"  # an older manifest: no sha256 to catch it
    man.write_text(
        json.dumps({k: v for k, v in json.loads(man.read_text()).items() if k != "sha256"})
    )
    (bundle_copy / "concrete" / "nmpc.casadi").write_bytes(b"garbage")
    err = refused(
        capsys, trained, "t_bad", "--run", trained.run_id, "--controllers", str(bundle_copy)
    )
    assert "concrete" in err and "does not load" in err


def test_same_checkpoint_twice(trained, capsys):
    main(["--tracking-uri", trained.uri, "register", "--run", trained.run_id, "--name", "t_twice"])
    err = refused(capsys, trained, "t_twice", "--run", trained.run_id)
    assert "is already version 1 of 't_twice'" in err


def test_two_concurrent_registers_in_threads(trained):
    """Two register calls at once (threads of one process): one version, one clear error."""
    results = register_twice_at_once(trained.uri, trained.run_id, "t_threads")
    assert sorted(r[:6] for r in results) == ["error:", "ok"], results
    assert "already version 1 of 't_threads'" in next(r for r in results if r != "ok")
    versions = trained.client().search_model_versions("name = 't_threads'")
    assert [str(v.version) for v in versions] == ["1"]


@pytest.mark.slow  # two CLI processes importing torch + mlflow at once: 20-40 s on 2 cores
def test_two_concurrent_registers(trained):
    """Two processes register the same run at once: one version, one clear error."""
    cmd = [
        sys.executable,
        "-m",
        "vinet_lightning.registry",
        "--tracking-uri",
        trained.uri,
        "register",
        "--run",
        trained.run_id,
        "--name",
        "t_concurrent",
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONWARNINGS": "ignore"}
    procs = [
        subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        for _ in range(2)
    ]
    results = [(p.wait(timeout=240), *p.communicate()) for p in procs]
    codes = sorted(rc for rc, _, _ in results)
    assert codes == [0, 2], results
    (err,) = [e for rc, _, e in results if rc == 2]
    assert "error: " in err and "Traceback" not in err and "already version 1" in err, err
    versions = trained.client().search_model_versions("name = 't_concurrent'")
    assert [str(v.version) for v in versions] == ["1"]


def test_old_checkpoint_without_catalog(trained, capsys, tmp_path):
    """A checkpoint from before catalogs: the paper catalog is assumed (its classes match)."""
    raw = torch.load(trained.ckpt, map_location="cpu", weights_only=False)
    raw["vinet"].pop("catalog", None)
    for v in raw.values():
        if isinstance(v, dict) and "imu_mean" in v:
            v.pop("catalog", None)
            v.pop("label_map", None)
    old = tmp_path / "old.ckpt"
    torch.save(raw, old)
    with pytest.warns(UserWarning, match="paper catalog is assumed"):
        main(
            [
                "--tracking-uri",
                trained.uri,
                "register",
                "--ckpt",
                str(old),
                "--controllers",
                str(trained.controllers),
                "--name",
                "t_old",
            ]
        )
    (mv,) = trained.client().search_model_versions("name = 't_old'")
    assert mv.tags["catalog_source"].startswith("assumed: paper")
    assert mv.tags["controllers"].split(",")[0] == "black_carpet"


def test_register_best_trial_of_a_study(trained, capsys, tmp_path):
    import optuna

    storage = f"sqlite:///{tmp_path / 'optuna.db'}"
    study = optuna.create_study(study_name="cls5_demo", storage=storage, direction="maximize")
    for value, run_id in ((0.4, "0" * 32), (0.9, trained.run_id)):
        t = study.ask()
        t.set_user_attr("mlflow_run_id", run_id)
        study.tell(t, value)
    main(
        [
            "--tracking-uri",
            trained.uri,
            "register",
            "--study",
            "cls5_demo",
            "--best",
            "--storage",
            storage,
            "--name",
            "t_study",
        ]
    )
    (mv,) = trained.client().search_model_versions("name = 't_study'")
    assert mv.run_id == trained.run_id
    assert mv.tags["optuna.study"] == "cls5_demo" and mv.tags["optuna.trial"] == "1"
    err = refused(capsys, trained, "t_study2", "--study", "nope", "--best", "--storage", storage)
    assert "no such study" in err and "cls5_demo" in err
    err = refused(
        capsys,
        trained,
        "t_study2",
        "--study",
        "x",
        "--best",
        "--storage",
        f"sqlite:///{Path(tmp_path) / 'none.db'}",
    )
    assert "no such Optuna database" in err
