"""The Optuna study of a spec: creation, the cell queue, claiming the next trial, dead workers.

Grid cells run exactly once: every missing cell is enqueued (under the study lock, so two workers
starting together add it once) and workers take trials only from the queue, through Optuna's
atomic WAITING → RUNNING transition, never by sampling. A cell counts as done or taken while it
has a WAITING, RUNNING, COMPLETE or PRUNED trial; a cell whose trials all failed is enqueued again
while its failures are fewer than ``1 + retries`` (training errors) — a trial lost with its worker
(RUNNING without heartbeat, marked FAIL by Optuna's ``fail_stale_trials``) or interrupted
by Ctrl-C does not count against that budget.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable
from typing import Any

import optuna
from optuna.trial import TrialState

from vinet_lightning.errors import UserError
from vinet_lightning.sweep.spec import FINGERPRINT_VERSION, Cell, SweepSpec
from vinet_lightning.sweep.storage import study_lock

__all__ = [
    "DATA_ATTR",
    "FIELDS_ATTR",
    "LIVE",
    "MAX_LOST",
    "build_pruner",
    "build_sampler",
    "cell_of",
    "check_data",
    "claim_next",
    "enqueue_missing",
    "open_study",
    "param_choices",
]

LIVE = (TrialState.WAITING, TrialState.RUNNING, TrialState.COMPLETE, TrialState.PRUNED)
#: a cell whose trial died with its worker this many times is left alone (something kills it)
MAX_LOST = 3
#: study user attrs: per field of the fingerprint its digest; per cell (key) its dataset
FIELDS_ATTR = "fingerprint_fields"
DATA_ATTR = "data_fingerprints"


def build_pruner(cfg: dict[str, Any]) -> optuna.pruners.BasePruner:
    """The spec's pruner (``none``, ``median``, ``percentile``, ``threshold``,
    ``successive_halving``, ``hyperband``); the other keys are the Optuna pruner's arguments."""
    kind = cfg.get("type", "none")
    kw = {k: v for k, v in cfg.items() if k != "type"}
    if kind == "none":
        return optuna.pruners.NopPruner()
    if kind == "median":
        return optuna.pruners.MedianPruner(**kw)
    if kind == "percentile":
        return optuna.pruners.PercentilePruner(**kw)
    if kind == "threshold":
        return optuna.pruners.ThresholdPruner(**kw)
    if kind == "successive_halving":
        return optuna.pruners.SuccessiveHalvingPruner(**kw)
    return optuna.pruners.HyperbandPruner(**kw)


def build_sampler(spec: SweepSpec) -> optuna.samplers.BaseSampler:
    """TPE or random for a search; for a grid the sampler is never asked (cells are enqueued)."""
    kw = {k: v for k, v in spec.sampler.items() if k not in ("type", "n_trials")}
    if spec.sampler.get("type") == "tpe":
        return optuna.samplers.TPESampler(**kw)
    return optuna.samplers.RandomSampler(seed=kw.get("seed"))


def param_choices(spec: SweepSpec) -> dict[str, list[Any]]:
    """Every grid parameter's values over all blocks (one categorical distribution each)."""
    out: dict[str, list[Any]] = {}
    for block in spec.grid:
        for name, values in block.items():
            out.setdefault(name, [])
            out[name] += [v for v in values if v not in out[name]]
    out["seed"] = list(spec.seeds)
    return out


def open_study(
    spec: SweepSpec,
    storage: optuna.storages.BaseStorage,
    name: str,
    profile: str | None,
    log: Callable[[str], Any] = print,
) -> optuna.Study:
    """Create or load the study; refuse one made from a different spec, naming the fields that
    differ (:meth:`SweepSpec.fingerprint_fields`). A study made before ``fingerprint_version``
    (its fingerprint covered the spec's fields only) is taken, with a line through ``log``
    saying so, and stamped with today's fingerprint."""
    try:
        study = optuna.create_study(
            study_name=name,
            storage=storage,
            direction=spec.direction,
            sampler=build_sampler(spec),
            pruner=build_pruner(spec.pruner),
            load_if_exists=True,
        )
    except ValueError as exc:  # e.g. the study exists with another direction
        raise UserError(f"study {name!r}: {exc}") from None
    fields = spec.fingerprint_fields(profile)
    fingerprint = spec.fingerprint(profile)
    with study_lock(storage, name):
        attrs = study.user_attrs
        if "spec_fingerprint" in attrs and "fingerprint_version" not in attrs:
            log(
                f"study {name!r} was made before its fingerprint covered the grid, seeds, config "
                f"files, code and data (fingerprint {attrs['spec_fingerprint']}): taken as made "
                f"from {spec.path.name} as it is now, and stamped {fingerprint}"
            )
        elif "spec_fingerprint" in attrs and attrs["spec_fingerprint"] != fingerprint:
            raise UserError(_refusal(name, spec, attrs, fields))
        elif "spec_fingerprint" in attrs:
            return study
        study.set_user_attr("spec_fingerprint", fingerprint)
        study.set_user_attr("fingerprint_version", FINGERPRINT_VERSION)
        study.set_user_attr(FIELDS_ATTR, fields)
        study.set_user_attr("spec", str(spec.path))
        study.set_user_attr("n_trials", spec.n_trials)
    return study


def _refusal(name: str, spec: SweepSpec, attrs: dict[str, Any], fields: dict[str, str]) -> str:
    stored = attrs.get(FIELDS_ATTR) or {}
    differ = [f for f in sorted(set(stored) | set(fields)) if stored.get(f) != fields.get(f)]
    if attrs.get("fingerprint_version") != FINGERPRINT_VERSION:
        differ = [f"fingerprint_version {attrs.get('fingerprint_version')}", *differ]
    what = ", ".join(differ) or "the fingerprint"
    return (
        f"study {name!r} in this storage was made from a different {spec.path.name} (or another "
        f"--profile, or other training code or config files): {what} differ; its results would "
        "not be comparable. Give a new name with --study NAME (or delete the study)."
    )


def check_data(study: optuna.Study, cell: str, data_fingerprint: str | None) -> str | None:
    """Stamp a cell's dataset fingerprint on its first finished trial (the study's user attr
    ``data_fingerprints``: cell key -> fingerprint; it is known only once a training has read
    its data, and it may depend on the seed: the synthetic data's does); for a later trial of
    the cell (a rerun) whose data differs, the reason to refuse it (else None). A trial that
    recorded no fingerprint (``unknown``) is neither stamped nor refused."""
    if not data_fingerprint or data_fingerprint == "unknown":
        return None
    with study_lock(study._storage, study.study_name):
        stamped = dict(study.user_attrs.get(DATA_ATTR) or {})
        seen = stamped.get(cell)
        if seen is None:
            stamped[cell] = data_fingerprint
            study.set_user_attr(DATA_ATTR, stamped)
            return None
    if seen == data_fingerprint:
        return None
    return (
        f"study {study.study_name!r}: this trial read dataset {data_fingerprint}, the same "
        f"cell's earlier trial dataset {seen}: the data changed under the study; its results would "
        "not be comparable. Give a new name with --study NAME (or restore the data)."
    )


def _failures(trials: list[optuna.trial.FrozenTrial]) -> tuple[int, int]:
    """(training errors, trials lost with their worker) among FAIL trials; an interrupted
    trial (Ctrl-C) counts as neither: the user stopped it, the next run reruns it."""
    failed = [t for t in trials if t.state == TrialState.FAIL]
    errors = sum(1 for t in failed if t.user_attrs.get("fail_kind") == "error")
    lost = sum(1 for t in failed if "fail_kind" not in t.user_attrs)
    return errors, lost


def enqueue_missing(study: optuna.Study, spec: SweepSpec) -> int:
    """Fail stale trials, then enqueue every grid cell that is neither done nor taken.

    Run under the study lock. Returns how many cells were enqueued.
    """
    optuna.storages.fail_stale_trials(study)
    by_cell: dict[str, list[optuna.trial.FrozenTrial]] = {}
    for t in study.get_trials(deepcopy=False):
        key = t.user_attrs.get("cell")
        if key:
            by_cell.setdefault(key, []).append(t)
    added = 0
    for cell in spec.cells():
        trials = by_cell.get(cell.key, [])
        if any(t.state in LIVE for t in trials):
            continue
        errors, lost = _failures(trials)
        if errors > spec.retries or lost >= MAX_LOST:
            continue
        study.enqueue_trial(
            {**cell.params, "seed": cell.seed},
            user_attrs={"cell": cell.key, "group": cell.group, "attempt": len(trials) + 1},
            skip_if_exists=False,
        )
        added += 1
    return added


def _claim_waiting(study: optuna.Study) -> optuna.Trial | None:
    storage = study._storage  # Optuna's own queue pop does the same (Study._pop_waiting_trial_id)
    for t in study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        try:
            if storage.set_trial_state_values(t._trial_id, state=TrialState.RUNNING):
                return optuna.Trial(study, t._trial_id)
        except optuna.exceptions.UpdateFinishedTrialError:
            continue
    return None


def claim_next(study: optuna.Study, spec: SweepSpec) -> optuna.Trial | None:
    """The next trial for this worker (RUNNING now), or None if nothing is left to start.

    Grid: an enqueued cell. Search: a new sampled trial while the budget (non-failed trials)
    is not spent; failures are replaced, up to ``n_trials`` of them.
    """
    with study_lock(study._storage, study.study_name):
        if spec.is_grid:
            enqueue_missing(study, spec)
            return _claim_waiting(study)
        optuna.storages.fail_stale_trials(study)
        states = Counter(t.state for t in study.get_trials(deepcopy=False))
        used = sum(states[s] for s in LIVE)
        if used >= spec.n_trials or states[TrialState.FAIL] >= spec.n_trials:
            return None
        return study.ask()


def cell_of(trial: optuna.Trial, spec: SweepSpec) -> Cell:
    """The grid cell of a claimed trial; its parameters suggested (they are the enqueued ones),
    so that they are the trial's params in Optuna (dashboard, tables)."""
    data = json.loads(trial.user_attrs["cell"])
    choices = param_choices(spec)
    params = {}
    for name, value in data["params"].items():
        values = choices.get(name) or [value]
        params[name] = trial.suggest_categorical(name, values if value in values else [value])
    seeds = choices["seed"] if data["seed"] in choices["seed"] else [data["seed"]]
    return Cell(params, int(trial.suggest_categorical("seed", seeds)))
