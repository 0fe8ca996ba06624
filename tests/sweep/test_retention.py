"""Checkpoint retention (issue 30, item 1): a sweep trial keeps one checkpoint, its best epoch's
weights, as its MLflow run's artifact; no ``last.ckpt``, nothing left in the run folders; and
``sweep prune --keep-top K`` deletes the others' weights through MLflow's artifact repository,
keeping metrics and refusing a registered (aliased) version's. Real trainings, real sqlite
Optuna and MLflow stores."""

from __future__ import annotations

import mlflow
import optuna
import pytest
import torch
from sweep_helpers import TINY_FIXED, write_spec

from vinet_lightning.registry.__main__ import main as registry
from vinet_lightning.sweep.__main__ import main


def _stores(root):
    study = optuna.load_study(study_name="keep", storage=f"sqlite:///{root / 'registry/optuna.db'}")
    uri = f"sqlite:///{root / 'registry/mlflow.db'}"
    return study, mlflow.MlflowClient(tracking_uri=uri, registry_uri=uri)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A 4-trial study (two cells × two seeds) whose trainings log their checkpoints; the tests
    below run in order on it (the refusal leaves it as it was, the prune last)."""
    root = tmp_path_factory.mktemp("retention")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(root)
        mp.delenv("MLFLOW_TRACKING_URI", raising=False)
        mp.delenv("OPTUNA_STORAGE", raising=False)
        mp.setenv("VINET_SWEEP_FORK", "0")
        spec = write_spec(
            root,
            "keep",
            fixed={**TINY_FIXED, "trainer.logger.init_args.log_model": True},
            grid={"model.net.shared_dim": [16, 32]},
            seeds=[0, 1],
            table={"rows": ["model.net.shared_dim"], "metrics": ["val/acc", "test/acc_unknown"]},
        )
        assert main(["run", str(spec), "--no-progress", "--no-table"]) == 0
        yield spec, root


def test_each_trial_keeps_one_weights_only_checkpoint_in_mlflow(swept, tmp_path):
    swept, workdir = swept
    study, client = _stores(workdir)
    assert [t.state.name for t in study.trials] == ["COMPLETE"] * 4
    assert not list((workdir / "runs").rglob("*.ckpt"))  # the run folders keep none
    assert not list((workdir / "registry").rglob("last.ckpt"))
    for t in study.trials:
        run_id = t.user_attrs["mlflow_run_id"]
        top = {a.path for a in client.list_artifacts(run_id)}
        assert "best" in top and "last" not in top
        ckpt = client.download_artifacts(run_id, "best/best.ckpt", str(tmp_path / str(t.number)))
        state = torch.load(ckpt, map_location="cpu", weights_only=True)
        assert "state_dict" in state and "vinet" in state  # the registry's keys
        assert "optimizer_states" not in state and "callbacks" not in state
    assert len(list((workdir / "registry").rglob("best.ckpt"))) == 4


def test_prune_refuses_to_delete_a_registered_versions_weights(swept, capsys, monkeypatch):
    swept, workdir = swept
    monkeypatch.chdir(workdir)
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    study, client = _stores(workdir)
    worst = sorted(study.trials, key=lambda t: (t.value, -t.number))[0]
    run = client.get_run(worst.user_attrs["mlflow_run_id"])
    client.create_registered_model("vinet")
    mv = client.create_model_version("vinet", f"{run.info.artifact_uri}/best", run.info.run_id)
    client.set_registered_model_alias("vinet", "champion", mv.version)
    before = sorted(str(p) for p in (workdir / "registry").rglob("best.ckpt"))
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(["prune", str(swept), "--keep-top", "1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"trial {worst.number}" in err and "vinet version 1 (aliases @champion)" in err
    assert "nothing was deleted" in err and "'keep'" in err
    assert sorted(str(p) for p in (workdir / "registry").rglob("best.ckpt")) == before
    assert main(["prune", str(swept), "--keep-top", "4"]) == 0  # keeping all: nothing to refuse
    client.delete_registered_model("vinet")  # leaves the study for the prune below


def test_prune_keeps_the_best_k_and_every_metric(swept, capsys, monkeypatch):
    swept, workdir = swept
    monkeypatch.chdir(workdir)
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    study, client = _stores(workdir)
    ranked = sorted(study.trials, key=lambda t: (-t.value, t.number))
    metrics = {t.number: client.get_run(t.user_attrs["mlflow_run_id"]).data.metrics for t in ranked}
    capsys.readouterr()
    assert main(["prune", str(swept), "--keep-top", "1"]) == 0
    assert f"kept the weights of trial(s) [{ranked[0].number}]" in capsys.readouterr().out
    for t in ranked:
        run = client.get_run(t.user_attrs["mlflow_run_id"])
        assert run.data.metrics == metrics[t.number]  # metrics stay
        top = {a.path for a in client.list_artifacts(run.info.run_id)}
        if t is ranked[0]:
            assert "best" in top and "weights_pruned" not in run.data.tags
        else:
            assert "best" not in top and "weights_pruned" in run.data.tags
            assert any(p.startswith("config") for p in top)  # the configs stay
    assert len(list((workdir / "registry").rglob("best.ckpt"))) == 1
    study, _ = _stores(workdir)
    assert sorted(study.user_attrs["weights_pruned"]) == sorted(str(t.number) for t in ranked[1:])
    assert main(["prune", str(swept), "--keep-top", "1"]) == 0  # again: nothing left to delete
    assert "deleted those of 0 trial(s)" in capsys.readouterr().out
    # the kept weights-only checkpoint is what `registry register --study --best` reads
    uri = f"sqlite:///{workdir / 'registry/mlflow.db'}"
    storage = f"sqlite:///{workdir / 'registry/optuna.db'}"
    registry(["--tracking-uri", uri, "register", "--study", "keep", "--best", "--storage", storage])
    (mv,) = client.search_model_versions("name = 'vinet'")
    assert mv.run_id == ranked[0].user_attrs["mlflow_run_id"]
