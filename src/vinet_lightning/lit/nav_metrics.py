"""What a test accuracy is worth: the majority-class baseline of the test set, balanced accuracy,
and navigation regret from the eq. (1) evidence (pure functions on confusion matrices).

Navigation regret of a sample of terrain t classified as class c is
``RMSE(t, controller c) / min_k RMSE(t, controller k) - 1``: 0 when the chosen controller is the
one that tracks t best, 0.5 when it tracks with 1.5x the best one's error. The RMSEs are the
label table's ``evidence`` (written by ``nav label``: each known controller driven on t);
terrains without evidence are left out and counted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = [
    "balanced_accuracy",
    "choice_regret",
    "majority_baseline",
    "nav_test_metrics",
    "navigation_regret",
]


def majority_baseline(cm) -> float:
    """Accuracy of always predicting the test set's most frequent true class (rows = truth)."""
    rows = np.asarray(cm, dtype=float).sum(axis=1)
    total = rows.sum()
    return float(rows.max() / total) if total > 0 else math.nan


def balanced_accuracy(cm) -> float:
    """Mean per-class recall over the classes present in the test set."""
    cm = np.asarray(cm, dtype=float)
    rows = cm.sum(axis=1)
    present = rows > 0
    if not present.any():
        return math.nan
    return float(np.mean(np.diag(cm)[present] / rows[present]))


def choice_regret(
    evidence: Mapping[str, Mapping[str, float]], choice: str, metric: str = "overall"
) -> float:
    """The regret of driving one terrain with ``choice``'s controller: its RMSE over the best
    controller's, minus 1 (``evidence``: controller -> {metric: RMSE} on that terrain)."""
    rmse = {c: float(e[metric]) for c, e in evidence.items()}
    return float(_regrets(np.array(list(rmse.values())))[list(rmse).index(choice)])


def _regrets(rmse: np.ndarray) -> np.ndarray:
    """Per controller, its RMSE over the least one minus 1 (the one formula of regret)."""
    return rmse / rmse.min() - 1.0


def navigation_regret(
    semantic,
    class_names: Sequence[str],
    terrain_names: Sequence[str],
    evidence: Mapping[str, Mapping[str, Mapping[str, float]]],
    metric: str = "overall",
) -> dict[str, float]:
    """Mean regret over the samples whose terrain has evidence for every class.

    ``semantic``: (terrains x classes) counts of terrain -> predicted class. Returns ``regret``
    (NaN when no sample has evidence), ``regret_samples`` (how many samples it covers) and
    ``regret/<terrain>`` per covered terrain.
    """
    sem = np.asarray(semantic, dtype=float)
    total, n = 0.0, 0.0
    out: dict[str, float] = {}
    for i, terrain in enumerate(terrain_names):
        ev = evidence.get(terrain) or {}
        if i >= sem.shape[0] or not all(c in ev and metric in ev[c] for c in class_names):
            continue
        rmse = np.array([float(ev[c][metric]) for c in class_names])
        best = rmse.min()
        if not best > 0:
            continue
        counts = sem[i, : len(class_names)]
        if counts.sum() == 0:
            continue
        r = _regrets(rmse)
        out[f"regret/{terrain}"] = float((counts * r).sum() / counts.sum())
        total += float((counts * r).sum())
        n += float(counts.sum())
    out["regret"] = total / n if n else math.nan
    out["regret_samples"] = n
    return out


def nav_test_metrics(cm, semantic, class_names, terrain_names, evidence) -> dict[str, float]:
    """What a table shows beside accuracy and balanced accuracy (logged with the confusion
    summary): the majority baseline and the regret (NaN entries dropped)."""
    res = {"majority_baseline": majority_baseline(cm)}
    if semantic is not None and evidence:
        res.update(navigation_regret(semantic, class_names, terrain_names, evidence))
    return {k: v for k, v in res.items() if not math.isnan(v)}
