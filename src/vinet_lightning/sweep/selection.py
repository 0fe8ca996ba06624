"""The choice of a refit spec (``select:``), made on the cells of the choosing spec's study.

Nested model selection: the choosing spec's cells (e.g. candidate × inner fold, per outer fold)
score every option of the choice; for each combination of the refit's ``by`` parameters (e.g.
protocol × outer fold) the option with the best mean ``metric`` over that study's matching cells
(every inner fold and seed) is the one the refit trains and tests. Ties go to the option listed
first. Every matching cell must be complete: a choice on part of the inner folds is refused,
naming the cells that are missing.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Callable
from typing import Any

import optuna
from optuna.trial import TrialState

from vinet_lightning.errors import UserError
from vinet_lightning.sweep.spec import SweepSpec, load_spec

__all__ = ["choose", "resolve"]


def _arg(spec: SweepSpec) -> str:
    """How ``sweep run`` names ``spec``: its stem in sweeps/, else its path."""
    return spec.name if spec.path.parent.name == "sweeps" else str(spec.path)


def _scores(study: optuna.Study, metric: str) -> dict[str, float]:
    """Cell key -> ``metric`` of its completed trial (the first, if a cell ran twice)."""
    out: dict[str, float] = {}
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        key, metrics = t.user_attrs.get("cell"), t.user_attrs.get("metrics") or {}
        if key and metric in metrics and key not in out:
            out[key] = float(metrics[metric])
    return out


def choose(spec: SweepSpec, chooser: SweepSpec, study: optuna.Study) -> dict[str, dict[str, Any]]:
    """Per ``by`` combination of ``spec`` (key: ``spec.selection_key``): ``{"where", "chosen",
    "mean", "n"}`` from ``chooser``'s cells in ``study``; UserError naming missing cells."""
    sel = spec.select
    if sel is None:
        raise ValueError(f"{spec.path}: no select: to resolve")
    scores = _scores(study, sel.metric)
    options = list(chooser.choices[sel.choice])
    out: dict[str, dict[str, Any]] = {}
    missing: list[str] = []
    for where in spec.selection_combos():
        got: dict[str, list[float]] = {}
        for cell in chooser.cells():
            if any(json.dumps(cell.params.get(b)) != json.dumps(v) for b, v in where.items()):
                continue
            option = cell.params.get(sel.choice)
            if cell.key in scores:
                got.setdefault(option, []).append(scores[cell.key])
            else:
                missing.append(f"{cell.params} seed {cell.seed}")
            got.setdefault(option, [])
        if not any(got.values()) and not missing:
            raise UserError(
                f"{spec.path}: select: {chooser.path} has no cells with {where}; add them to "
                "its grid"
            )
        means = {o: statistics.fmean(v) for o, v in got.items() if v}
        if means:
            sign = 1.0 if sel.direction == "maximize" else -1.0
            best = max((o for o in options if o in means), key=lambda o: sign * means[o])
            n = {o: len(got[o]) for o in means}
            out[spec.selection_key(where)] = {
                "where": where,
                "chosen": best,
                "mean": means,
                "n": n,
            }
    if missing:
        head = ", ".join(missing[:6]) + (
            f" and {len(missing) - 6} more" if len(missing) > 6 else ""
        )
        raise UserError(
            f"{spec.path}: select: the choice of {sel.choice!r} needs every matching cell of "
            f"study {study.study_name!r} complete ({sel.metric}); missing: {head}. Run it first "
            f"(resumable): python -m vinet_lightning.sweep run {_arg(chooser)}"
        )
    return out


def resolve(
    spec: SweepSpec, storage: optuna.storages.BaseStorage, study_name: Callable[[SweepSpec], str]
) -> tuple[SweepSpec, dict[str, dict[str, Any]]]:
    """``spec`` with its selected choice filled in from the choosing spec's study in ``storage``
    (named by ``study_name``), and the choices (:func:`choose`); a spec without select: itself."""
    if spec.select is None:
        return spec, {}
    chooser = load_spec(spec.select.spec)
    name = study_name(chooser)
    try:
        study = optuna.load_study(study_name=name, storage=storage)
    except KeyError:
        raise UserError(
            f"{spec.path}: select: no study {name!r} to choose {spec.select.choice!r} from; run "
            f"it first (resumable): python -m vinet_lightning.sweep run {_arg(chooser)}"
        ) from None
    picks = choose(spec, chooser, study)
    return spec.with_selection({k: v["chosen"] for k, v in picks.items()}), picks
