"""Majority baseline, balanced accuracy and navigation regret (of a sample set and of one
choice) on a hand-made case."""

from __future__ import annotations

import math

import pytest

from vinet_lightning.lit.nav_metrics import (
    balanced_accuracy,
    choice_regret,
    majority_baseline,
    nav_test_metrics,
    navigation_regret,
)

CLASSES = ["carpet", "soil"]
TERRAINS = ["carpet", "soil", "felt", "gravel", "moon"]
# eq. (1) evidence: RMSE (m) of each known controller driven on each unknown terrain
EVIDENCE = {
    "felt": {"carpet": {"overall": 0.01}, "soil": {"overall": 0.03}},  # carpet best; soil 3x
    "gravel": {"carpet": {"overall": 0.05}, "soil": {"overall": 0.04}},  # soil best; carpet 1.25x
}


def test_majority_and_balanced_accuracy():
    cm = [[6, 0], [3, 1]]  # truth rows: 6 carpet, 4 soil; 7 right
    assert majority_baseline(cm) == pytest.approx(0.6)
    assert balanced_accuracy(cm) == pytest.approx((1.0 + 0.25) / 2)
    assert balanced_accuracy([[0, 0], [1, 3]]) == pytest.approx(0.75)  # absent class skipped
    assert math.isnan(majority_baseline([[0, 0], [0, 0]]))


def test_regret_from_the_evidence():
    # terrain -> predicted class counts; felt: 3 right (carpet), 1 wrong (soil);
    # gravel: 2 right (soil), 2 wrong (carpet); moon has no evidence
    sem = [[5, 0], [0, 5], [3, 1], [2, 2], [4, 0]]
    r = navigation_regret(sem, CLASSES, TERRAINS, EVIDENCE)
    assert r["regret/felt"] == pytest.approx((3 * 0 + 1 * 2.0) / 4)
    assert r["regret/gravel"] == pytest.approx((2 * 0.25 + 2 * 0) / 4)
    assert r["regret"] == pytest.approx((2.0 + 0.5) / 8)
    assert r["regret_samples"] == 8 and "regret/moon" not in r
    perfect = navigation_regret([[0, 0], [0, 0], [4, 0], [0, 4]], CLASSES, TERRAINS[:4], EVIDENCE)
    assert perfect["regret"] == 0.0
    assert math.isnan(navigation_regret(sem, CLASSES, TERRAINS, {})["regret"])


def test_metrics_for_the_test_step():
    cm = [[5, 1], [2, 6]]
    sem = [[0, 0], [0, 0], [5, 1], [2, 6]]
    out = nav_test_metrics(cm, sem, CLASSES, TERRAINS[:4], EVIDENCE)
    assert out["majority_baseline"] == pytest.approx(8 / 14)
    assert out["regret"] == pytest.approx((1 * 2.0 + 2 * 0.25) / 14)
    assert set(nav_test_metrics(cm, sem, CLASSES, TERRAINS[:4], {})) == {"majority_baseline"}


def test_choice_regret_is_the_regret_of_one_terrain():
    assert choice_regret(EVIDENCE["felt"], "carpet") == 0.0
    assert choice_regret(EVIDENCE["felt"], "soil") == pytest.approx(2.0)
    assert choice_regret(EVIDENCE["gravel"], "carpet") == pytest.approx(0.25)
    # the same figure navigation_regret weighs by the samples of each predicted class
    sem = [[0, 0], [0, 0], [0, 7], [7, 0]]
    r = navigation_regret(sem, CLASSES, TERRAINS[:4], EVIDENCE)
    assert r["regret/felt"] == choice_regret(EVIDENCE["felt"], "soil")
    assert r["regret/gravel"] == choice_regret(EVIDENCE["gravel"], "carpet")
