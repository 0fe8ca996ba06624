"""MLflow side of a sweep: the study's parent run and one child run per trial (tags per contract).

The worker creates a trial's run before it starts the training (``--trainer.logger.init_args
.run_id``), so the trial knows its run even if the training dies at once, and a dead or
interrupted training's run is closed as FAILED / KILLED instead of staying RUNNING.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mlflow
import optuna

from vinet_lightning.lit.mlflow_logging import (
    DEFAULT_ARTIFACTS,
    git_commit,
    resolve_tracking_uri,
)

__all__ = [
    "PARENT_ATTR",
    "client",
    "close_run",
    "create_trial_run",
    "ensure_parent_run",
    "experiment_id",
    "log_results",
]

PARENT_ATTR = "mlflow_parent_run_id"


def client() -> mlflow.MlflowClient:
    """A client on ``$MLFLOW_TRACKING_URI`` or the local ``sqlite:///registry/mlflow.db``, its
    model registry in the same store (as the registry's own client): never the process-wide
    registry URI that an earlier ``mlflow.set_registry_uri`` left behind."""
    uri = resolve_tracking_uri()
    return mlflow.MlflowClient(tracking_uri=uri, registry_uri=uri)


def experiment_id(c: mlflow.MlflowClient, name: str) -> str:
    """The experiment's id, created (artifacts under ``registry/artifacts`` locally) if new."""
    exp = c.get_experiment_by_name(name)
    if exp is not None and exp.lifecycle_stage != "deleted":
        return exp.experiment_id
    location = None
    if not str(c.tracking_uri).startswith(("http:", "https:", "databricks")):
        location = Path(DEFAULT_ARTIFACTS).resolve().as_uri()
    try:
        return c.create_experiment(name, artifact_location=location)
    except mlflow.exceptions.MlflowException:  # another worker created it first
        exp = c.get_experiment_by_name(name)
        if exp is None:
            raise
        return exp.experiment_id


def ensure_parent_run(
    c: mlflow.MlflowClient, study: optuna.Study, experiment: str, storage: str, spec_path: str
) -> str:
    """The study's parent run (its id kept in the study's user attrs), created if missing.

    Call under the study lock so that workers starting together agree on one run.
    """
    run_id = study.user_attrs.get(PARENT_ATTR)
    if run_id:
        try:
            run = c.get_run(run_id)
            if run.info.lifecycle_stage != "deleted":
                if run.info.status != "RUNNING":
                    c.update_run(run_id, status="RUNNING")
                return run_id
        except mlflow.exceptions.MlflowException:
            pass  # another tracking server than the one that made it: make one here
    run = c.create_run(
        experiment_id(c, experiment),
        run_name=study.study_name,
        tags={
            "optuna.study": study.study_name,
            "optuna.storage": storage,
            "sweep.spec": spec_path,
            "git_commit": git_commit(),
        },
    )
    study.set_user_attr(PARENT_ATTR, run.info.run_id)
    return run.info.run_id


def create_trial_run(
    c: mlflow.MlflowClient,
    parent_run_id: str,
    study_name: str,
    trial_number: int,
    storage: str,
    run_name: str,
    params: dict[str, Any],
) -> str:
    """A child run of the parent for one trial, tagged with study, trial number and storage."""
    parent = c.get_run(parent_run_id)
    tags = {
        "mlflow.parentRunId": parent_run_id,
        "optuna.study": study_name,
        "optuna.trial": str(trial_number),
        "optuna.storage": storage,
    }
    tags.update({f"sweep.param.{k}": str(v) for k, v in params.items()})
    run = c.create_run(parent.info.experiment_id, run_name=run_name, tags=tags)
    return run.info.run_id


def close_run(c: mlflow.MlflowClient, run_id: str | None, status: str, reason: str = "") -> None:
    """Mark a trial's run FAILED / KILLED (with its reason) unless the training closed it."""
    if not run_id:
        return
    try:
        run = c.get_run(run_id)
        if reason:
            c.set_tag(run_id, "sweep.reason", reason[:4000])
        if run.info.status == "RUNNING" or status != "FINISHED":
            c.set_terminated(run_id, status)
    except mlflow.exceptions.MlflowException:
        pass  # the run is gone: nothing to close


def log_results(c: mlflow.MlflowClient, run_id: str, files: list[Path], finished: bool) -> None:
    """Log the rendered tables and plots to the parent run (``results/``); close it if done."""
    for f in files:
        c.log_artifact(run_id, str(f), "results")
    if finished:
        c.set_terminated(run_id, "FINISHED")
