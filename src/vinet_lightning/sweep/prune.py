"""``sweep prune SPEC --keep-top K``: delete the weights of every trial but the study's K best.

A trial's weights are its MLflow run's checkpoint artifacts (``best/``, and ``last/`` from
trials before weights-only retention); they are deleted through MLflow's artifact repository of
the run, so a tracking server's store works as a local one. Metrics, configs, figures and
provenance stay; the run gets the tag ``weights_pruned`` and the study's user attr of that name
maps each pruned trial's number to the time. A trial whose run backs a registered model version
keeps its weights: such a prune is refused, naming the version and its aliases, before anything
is deleted.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlparse

import optuna
from mlflow.store.artifact.artifact_repository_registry import get_artifact_repository
from optuna.trial import TrialState

from vinet_lightning.errors import UserError

__all__ = ["WEIGHT_FOLDERS", "PruneResult", "prune_study"]

#: the run artifact folders that hold a trial's checkpoint (see registry/register.py)
WEIGHT_FOLDERS = ("best", "last")
PRUNED = "weights_pruned"


@dataclass(frozen=True)
class PruneResult:
    """What a prune kept and deleted (trial numbers), and the bytes freed where measurable."""

    kept: tuple[int, ...]
    pruned: tuple[int, ...]
    bytes_freed: int | None


def _ranked(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    done = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]
    done = [t for t in done if t.value is not None]
    best_first = study.direction == optuna.study.StudyDirection.MAXIMIZE
    return sorted(done, key=lambda t: (-t.value if best_first else t.value, t.number))


def _versions_by_run(client: Any) -> dict[str, list[str]]:
    """run id -> ``NAME version N (aliases …)`` of every registered version made from it."""
    out: dict[str, list[str]] = {}
    aliases: dict[str, dict[str, list[str]]] = {}  # name -> version -> its aliases
    for mv in client.search_model_versions():
        if not mv.run_id:
            continue
        if mv.name not in aliases:  # a search's versions carry no aliases: the model's do
            aliases[mv.name] = {}
            for alias, v in (client.get_registered_model(mv.name).aliases or {}).items():
                aliases[mv.name].setdefault(str(v), []).append(alias)
        have = sorted(aliases[mv.name].get(str(mv.version), []))
        what = f"{mv.name} version {mv.version}"
        what += f" (aliases {', '.join('@' + a for a in have)})" if have else ""
        out.setdefault(mv.run_id, []).append(what)
    return out


def _local_bytes(artifact_uri: str, folder: str) -> int | None:
    """Bytes of a run's artifact folder on a ``file:`` store, else None (not measurable here)."""
    u = urlparse(artifact_uri)
    if u.scheme not in ("file", ""):
        return None
    root = Path(unquote(u.path)) / folder
    return sum(f.stat().st_size for f in root.rglob("*") if f.is_file()) if root.is_dir() else 0


def prune_study(
    study: optuna.Study, client: Any, keep_top: int, say: Callable[[str], None] = print
) -> PruneResult:
    """Keep the weights of the ``keep_top`` best completed trials (by the study's objective);
    delete every other trial's. UserError, nothing deleted, if one of them backs a version."""
    if keep_top < 0:
        raise UserError(f"--keep-top {keep_top}: give 0 or more trials to keep")
    ranked = _ranked(study)
    kept = [t.number for t in ranked[:keep_top]]
    others = [
        t
        for t in study.get_trials(deepcopy=False)
        if t.number not in kept and t.user_attrs.get("mlflow_run_id")
    ]
    versions = _versions_by_run(client)
    backed = [(t, versions.get(t.user_attrs["mlflow_run_id"])) for t in others]
    backed = [(t, v) for t, v in backed if v]
    if backed:
        t, v = backed[0]
        raise UserError(
            f"study {study.study_name!r}: trial {t.number} (run {t.user_attrs['mlflow_run_id']}) "
            f"is registered as {'; '.join(v)}: its weights stay. Keep more trials (--keep-top) "
            f"or delete that version first; nothing was deleted"
        )
    freed: int | None = 0
    pruned = []
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    for t in others:
        run_id = t.user_attrs["mlflow_run_id"]
        run = client.get_run(run_id)
        repo = get_artifact_repository(run.info.artifact_uri)
        present = {a.path for a in client.list_artifacts(run_id)}
        gone = [f for f in WEIGHT_FOLDERS if f in present]
        if not gone:
            continue
        for folder in gone:
            size = _local_bytes(run.info.artifact_uri, folder)
            freed = None if freed is None or size is None else freed + size
            repo.delete_artifacts(folder)
        client.set_tag(run_id, PRUNED, f"sweep prune --keep-top {keep_top} at {stamp}")
        pruned.append(t.number)
    if pruned:  # a finished trial's attrs are frozen: the study records which were pruned
        done = dict(study.user_attrs.get(PRUNED) or {})
        study.set_user_attr(PRUNED, {**done, **{str(n): stamp for n in pruned}})
    shown = "unknown (not a local store)" if freed is None else f"{freed / 1e6:.1f} MB"
    say(
        f"study {study.study_name}: kept the weights of trial(s) {kept or 'none'} (best "
        f"{keep_top} by the objective), deleted those of {len(pruned)} trial(s) {pruned}; "
        f"freed {shown}"
    )
    return PruneResult(tuple(kept), tuple(pruned), freed)
