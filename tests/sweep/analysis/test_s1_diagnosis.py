"""sweep/analysis/s1_diagnosis.py (s1-diagnosis): the pure helpers behind the catalog-s1 diagnosis (issue 18)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vinet_lightning.control.tracking import TrackingError, pool
from vinet_lightning.lit.nav_metrics import majority_baseline
from vinet_lightning.sweep.analysis import s1_diagnosis

ROOT = Path(__file__).resolve().parents[3]


CLASSES = ["a", "b", "c"]
TERRAINS = ["a", "b", "c", "u", "v"]
# terrain -> predicted class counts; known terrains have no test samples
SEM = np.array([[0, 0, 0], [0, 0, 0], [0, 0, 0], [6, 3, 1], [0, 8, 2]])
EVIDENCE = {
    "u": {"a": {"overall": 0.010}, "b": {"overall": 0.0105}, "c": {"overall": 0.030}},
    "v": {"a": {"overall": 0.002}, "b": {"overall": 0.005}, "c": {"overall": 0.0024}},
}


def test_ranked_and_margin():
    b = s1_diagnosis
    assert [c for c, _ in b.ranked(EVIDENCE["u"])] == ["a", "b", "c"]
    assert b.margin(EVIDENCE["u"]) == pytest.approx(1.05)
    assert b.margin(EVIDENCE["v"]) == pytest.approx(1.2)


def test_accuracies_under_maps_remaps_and_tolerance():
    b = s1_diagnosis
    labels = {"u": "a", "v": "a"}  # eq. (1) on EVIDENCE
    assert b.accuracy_under(SEM, TERRAINS, CLASSES, labels) == pytest.approx(6 / 20)
    assert b.accuracy_under(SEM, TERRAINS, CLASSES, {"u": "a", "v": "b"}) == pytest.approx(14 / 20)
    # a prediction of b counts as a (b's own terrain tracked best by a's controller)
    assert b.accuracy_remapped(SEM, TERRAINS, CLASSES, labels, {"b": "a"}) == pytest.approx(17 / 20)
    # within 10 %: u accepts a and b (1.05), v only a; within 25 %: v also accepts c (1.2)
    assert b.tolerant_accuracy(SEM, TERRAINS, CLASSES, EVIDENCE, 1.10) == pytest.approx(9 / 20)
    assert b.tolerant_accuracy(SEM, TERRAINS, CLASSES, EVIDENCE, 1.25) == pytest.approx(11 / 20)
    assert math.isnan(b.accuracy_under(SEM, TERRAINS, CLASSES, {"w": "a"}))


def test_fold_semantic_gives_the_navigation_confusion():
    b = s1_diagnosis
    cm = b.fold_semantic(SEM, TERRAINS, CLASSES, {"u": "a", "v": "c"})
    assert cm.tolist() == [[6, 3, 1], [0, 0, 0], [0, 8, 2]]
    assert majority_baseline(cm) == pytest.approx(10 / 20)


def test_pooled_matches_tracking_pool():
    b = s1_diagnosis
    errs = {
        "r1": TrackingError(0.003, 0.002, math.sqrt(0.003**2 - 0.002**2), 300),
        "r2": TrackingError(0.010, 0.008, 0.006, 100),
    }
    by_ref = {r: {"overall": e.overall, "samples": e.samples} for r, e in errs.items()}
    assert b.pooled(by_ref, ["r1", "r2"]) == pytest.approx(pool(list(errs.values())).overall)
    assert b.pooled(by_ref, ["r1"]) == pytest.approx(0.003)


def test_diverged_references_and_nearest():
    b = s1_diagnosis
    run = {
        "per_reference": {
            "u": {"a": {"r1": {"overall": 0.004}, "r2": {"overall": 1.2}}},
            "v": {"a": {"r1": {"overall": 0.003}, "r2": {"overall": 0.005}}},
        }
    }
    assert b.diverged_references(run, ["r1", "r2"]) == ["r2"]
    vec = {"a": np.array([0.0, 0.0]), "b": np.array([10.0, 1.0]), "u": np.array([6.0, 0.0])}
    # z-scored: the second coordinate's small spread weighs as much as the first's
    assert b.nearest(vec, "u", ["a", "b"]) == "a"
