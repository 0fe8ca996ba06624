"""Sweeps end to end with real trainings (subprocesses), real SQLite / PostgreSQL Optuna storages
and a real sqlite MLflow store: the smoke spec, parallel workers, SIGKILL + resume, a failing
trial."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import mlflow
import optuna
import pytest
import sqlalchemy
from sweep_helpers import completed_once, start, sweep_cmd, write_spec

from vinet_lightning.sweep.__main__ import main
from vinet_lightning.sweep.storage import public_url

REPO = Path(__file__).resolve().parents[2]


def _client(root: Path) -> mlflow.MlflowClient:
    return mlflow.MlflowClient(tracking_uri=f"sqlite:///{root / 'registry/mlflow.db'}")


def _check_mlflow(root: Path, study: optuna.Study, experiment: str) -> None:
    client = _client(root)
    runs = client.search_runs([client.get_experiment_by_name(experiment).experiment_id])
    parent_id = study.user_attrs["mlflow_parent_run_id"]
    by_id = {r.info.run_id: r for r in runs if r.info.run_id != parent_id}
    assert len(by_id) == len(study.trials)
    for t in study.trials:
        run = by_id[t.user_attrs["mlflow_run_id"]]
        tags = run.data.tags
        assert tags["mlflow.parentRunId"] == parent_id
        assert tags["optuna.study"] == study.study_name and tags["optuna.trial"] == str(t.number)
        assert tags["optuna.storage"].startswith("sqlite:///")
        if t.state.name == "COMPLETE":
            assert run.info.status == "FINISHED"
            assert run.data.metrics["val/acc"] == pytest.approx(t.user_attrs["metrics"]["val/acc"])
            assert "test/acc_unknown" in run.data.metrics
        else:
            assert run.info.status == "FAILED"
    parent = client.get_run(parent_id)
    assert parent.info.status == "FINISHED"
    logged = {a.path for a in client.list_artifacts(parent_id, "results")}
    assert {"results/table.md", "results/table.tex", "results/table.csv"} <= logged


def test_sweep_end_to_end_svm_row_and_a_failing_cell(workdir, capsys):
    """Three rows: VINet, the SVM-PCA baseline (``command: svm``) and one whose training raises
    (FAIL with its reason; the sweep goes on). Table files; every trial an MLflow child run with
    the contract's tags; the paper's number beside its row."""
    spec = write_spec(
        workdir,
        "e2e",
        choices={
            "model": {
                "vinet": {},
                "svm": {"command": "svm"},
                "broken": {"set": {"model.net.backbone": "no_such_net"}},
            }
        },
        grid={"model": ["vinet", "svm", "broken"]},
        table={
            "rows": ["model"],
            "metrics": ["val/acc", "test/acc_unknown"],
            "paper": [{"where": {"model": "svm"}, "value": 0.0282}],
        },
    )
    assert main(["run", str(spec), "--no-progress"]) == 0
    study = optuna.load_study(
        study_name="e2e", storage=f"sqlite:///{workdir / 'registry/optuna.db'}"
    )
    by_row = {t.params["model"]: t for t in study.trials}
    assert len(study.trials) == 3  # retries: 0, so the broken cell ran once
    assert by_row["vinet"].state.name == by_row["svm"].state.name == "COMPLETE"
    assert by_row["vinet"].intermediate_values  # val/acc reported per epoch from the training
    bad = by_row["broken"]
    assert bad.state.name == "FAIL" and "no_such_net" in bad.user_attrs["fail_reason"]
    assert bad.user_attrs["fail_kind"] == "error"
    _check_mlflow(workdir, study, "sweep-e2e")

    out = workdir / "sweeps/results/e2e"
    md = (out / "table.md").read_text()
    assert "| model |" in md and "0/1 (1 failed)" in md and "0.0282" in md
    assert md.count("1/1") == 2
    assert (out / "table.tex").read_text().startswith(r"\begin{table}")
    csv_lines = (out / "table.csv").read_text().splitlines()
    assert len(csv_lines) == 1 + 3 and "val/acc_mean" in csv_lines[0]
    assert list(out.glob("*.png"))
    assert (out / "learning_curves.png").stat().st_size > 0  # val/acc per epoch of vinet
    assert main(["status", str(spec)]) == 0
    assert "no_such_net" in capsys.readouterr().out


@pytest.mark.slow
def test_shipped_smoke_spec(workdir):
    """`sweep run smoke`: the 2 x 2 grid, each cell once, its table; a rerun runs nothing."""
    assert main(["run", "smoke", "--no-progress"]) == 0
    storage = f"sqlite:///{workdir / 'registry/optuna.db'}"
    study = optuna.load_study(study_name="smoke", storage=storage)
    assert len(study.trials) == 4 and all(t.state.name == "COMPLETE" for t in study.trials)
    assert set(completed_once(study).values()) == {1}
    assert all(t.intermediate_values for t in study.trials)
    _check_mlflow(workdir, study, "sweep-smoke")
    assert "| Shared dims |" in (workdir / "sweeps/results/smoke/table.md").read_text()
    assert main(["run", "smoke", "--no-progress", "--no-table"]) == 0
    assert len(optuna.load_study(study_name="smoke", storage=storage).trials) == 4


def _two_workers(root: Path, storage: str, name: str) -> optuna.Study:
    spec = write_spec(root, name, grid={"model.net.shared_dim": [16, 32]}, seeds=[0])
    procs = [start(sweep_cmd(spec, storage, "--no-table"), root) for _ in range(2)]
    outs = [p.communicate(timeout=400)[0] for p in procs]
    for p, out in zip(procs, outs):
        assert p.returncode == 0, out
    study = optuna.load_study(study_name=name, storage=storage)
    # both processes enqueued and claimed at once: still one trial per cell, each completed once
    assert len(study.trials) == 2, [t.user_attrs.get("cell") for t in study.trials]
    assert sorted(completed_once(study).values()) == [1, 1]
    return study


def test_two_worker_processes_on_sqlite_never_duplicate_a_cell(workdir):
    storage = f"sqlite:///{workdir / 'registry/optuna.db'}"
    _two_workers(workdir, storage, "two_sqlite")


@pytest.mark.postgres
def test_two_worker_processes_on_postgresql(workdir, postgres_url):
    _two_workers(workdir, postgres_url, "two_pg")
    client = _client(workdir)
    runs = client.search_runs([client.get_experiment_by_name("sweep-two_pg").experiment_id])
    assert {r.data.tags["optuna.storage"] for r in runs} == {public_url(postgres_url)}
    assert public_url(postgres_url).startswith("postgresql")


def test_sigkill_mid_trial_then_resume_runs_each_cell_once(workdir):
    """SIGKILL the worker while a trial trains; the same command again finishes the study."""
    storage = f"sqlite:///{workdir / 'registry/optuna.db'}"
    # trial 1 trains long enough to be killed in the middle (sleep per batch via many epochs)
    spec = write_spec(
        workdir,
        "killed",
        grid={"model.net.shared_dim": [16, 32]},
        fixed={**__import__("sweep_helpers").TINY_FIXED, "trainer.max_epochs": 12},
        table={"rows": ["model.net.shared_dim"]},
    )
    proc = start(sweep_cmd(spec, storage, "--no-table"), workdir)
    deadline = time.time() + 300
    victim = None
    while time.time() < deadline and victim is None:
        time.sleep(0.5)
        if not (workdir / "registry/optuna.db").exists():
            continue
        try:  # the worker may be creating the database's tables right now
            study = optuna.load_study(study_name="killed", storage=storage)
        except (KeyError, sqlalchemy.exc.SQLAlchemyError):
            continue
        trials = study.get_trials(deepcopy=False)
        done = [t for t in trials if t.state.name == "COMPLETE"]
        running = [t for t in trials if t.state.name == "RUNNING" and t.intermediate_values == {}]
        if (
            done
            and running
            and (
                workdir / "runs/sweeps/killed" / f"trial_{running[0].number:04d}" / "trial.log"
            ).exists()
        ):
            victim = running[0].number
    assert victim is not None, (
        proc.communicate(timeout=5)[0] if proc.poll() is not None else "timeout"
    )
    # kill once the victim's training is under way (an epoch reported) and it is still running:
    # a fixed sleep raced with fast trainings on a quiet machine
    while time.time() < deadline:
        t = optuna.load_study(study_name="killed", storage=storage).trials[victim]
        if t.state.name != "RUNNING" or t.intermediate_values:
            break
        time.sleep(0.1)
    assert t.state.name == "RUNNING", f"trial {victim} ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)

    rerun = start(sweep_cmd(spec, storage), workdir)
    out = rerun.communicate(timeout=400)[0]
    assert rerun.returncode == 0, out
    study = optuna.load_study(study_name="killed", storage=storage)
    states = {t.number: t.state.name for t in study.get_trials()}
    assert states[victim] == "FAIL"  # the dead worker's trial, failed by its stale heartbeat
    assert sorted(completed_once(study).values()) == [1, 1], states  # trial 0 was not rerun
    assert states[0] == "COMPLETE" and len(states) == 3
    killed_run = study.trials[victim].user_attrs["mlflow_run_id"]
    assert _client(workdir).get_run(killed_run).info.status == "KILLED"
    assert "worker lost" in main_status(spec, storage)


def main_status(spec: Path, storage: str) -> str:
    from vinet_lightning.sweep.driver import status

    return status(str(spec), storage)


def test_search_sweep_prunes_from_inside_the_training(workdir):
    """A sampled search (the ``tune`` path): the training reports val/acc to the study each
    epoch and stops when the pruner says so; the trial is PRUNED with its reason, its run
    FINISHED and tagged; the budget counts it; history plot and best-trials table."""
    spec = write_spec(
        workdir,
        "search",
        grid=None,
        search={"model.lr": {"type": "float", "low": 1e-4, "high": 1e-2, "log": True}},
        sampler={"type": "random", "n_trials": 2, "seed": 0},
        fixed={**__import__("sweep_helpers").TINY_FIXED, "trainer.max_epochs": 3},
        pruner={"type": "threshold", "lower": 1.01, "n_warmup_steps": 0},
        table={"metrics": ["val/acc"]},
    )
    assert main(["run", str(spec), "--no-progress"]) == 0
    study = optuna.load_study(
        study_name="search", storage=f"sqlite:///{workdir / 'registry/optuna.db'}"
    )
    assert len(study.trials) == 2
    client = _client(workdir)
    for t in study.trials:
        assert t.state.name == "PRUNED", t.user_attrs
        assert t.user_attrs["fail_reason"].startswith("pruned at epoch 0")
        assert list(t.intermediate_values) == [0]  # stopped after the first epoch of 3
        assert 1e-4 <= t.params["model.lr"] <= 1e-2
        run = client.get_run(t.user_attrs["mlflow_run_id"])
        assert run.info.status == "FINISHED" and run.data.tags["optuna.state"] == "PRUNED"
    assert (workdir / "sweeps/results/search/table.md").is_file()
