"""Register the best trial of an Optuna study (a sweep): its MLflow run, tagged with study and
trial (each trial of ``python -m vinet_lightning.sweep`` sets the user attr ``mlflow_run_id``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from vinet_lightning.errors import UserError
from vinet_lightning.registry.register import Registered, register
from vinet_lightning.registry.store import Store

__all__ = ["register_best_trial"]


def _optuna_storage(storage: str | None) -> str:
    url = storage or os.environ.get("OPTUNA_STORAGE") or "sqlite:///registry/optuna.db"
    if url.startswith("sqlite:///") and not url.startswith("sqlite:////"):
        url = f"sqlite:///{Path(url[len('sqlite:///') :]).resolve()}"
    if url.startswith("sqlite:///") and not Path(url[len("sqlite:///") :]).is_file():
        raise UserError(f"--storage {url}: no such Optuna database; run the sweep first")
    return url


def register_best_trial(
    store: Store, study: str, storage: str | None = None, **kwargs: Any
) -> Registered:
    """Register the best trial of Optuna study ``study`` (its user attr ``mlflow_run_id``)."""
    import optuna

    url = _optuna_storage(storage)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        s = optuna.load_study(study_name=study, storage=url)
    except KeyError:
        have = optuna.get_all_study_names(url)
        raise UserError(
            f"--study {study}: no such study in {url} (studies: {', '.join(have) or 'none'})"
        ) from None
    if len(s.directions) > 1:
        raise UserError(f"--study {study}: multi-objective; pick a trial's run with --run RUN_ID")
    try:
        best = s.best_trial
    except ValueError:
        raise UserError(f"--study {study}: no completed trial yet in {url}") from None
    run_id = best.user_attrs.get("mlflow_run_id")
    if not run_id:
        raise UserError(
            f"--study {study}: best trial {best.number} has no user attr mlflow_run_id (not run "
            "by `python -m vinet_lightning.sweep`?); register its run with --run RUN_ID"
        )
    extra = {
        "optuna.study": study,
        "optuna.trial": str(best.number),
        "optuna.value": f"{best.value:.6g}",
        "optuna.storage": _safe_url(url),
    }
    extra.update(kwargs.pop("extra_tags", None) or {})
    return register(store, run_id=run_id, extra_tags=extra, **kwargs)


def _safe_url(url: str) -> str:
    """A storage URL without its password."""
    from urllib.parse import urlsplit, urlunsplit

    parts = urlsplit(url)
    if parts.password:
        netloc = f"{parts.username}@{parts.hostname}" + (f":{parts.port}" if parts.port else "")
        return urlunsplit(parts._replace(netloc=netloc))
    return url
