"""sweep/analysis/intervals.py: the interval arithmetic the coupling verdicts stand on."""

from __future__ import annotations

import math

import pytest

from vinet_lightning.sweep.analysis import intervals as cv
from vinet_lightning.sweep.analysis.verdicts import BAND


def _with_seeds(values, seeds):
    return {**cv.interval(values), "seeds": list(seeds)}


def test_difference_pairs_by_seed_not_by_position():
    a = _with_seeds([0.30, 0.10, 0.20], [2, 0, 1])  # seed 0: 0.10, 1: 0.20, 2: 0.30
    b = _with_seeds([0.05, 0.15, 0.25], [0, 1, 2])
    d = cv.difference(a, b)
    assert d["paired"] and d["seeds"] == [2, 0, 1]
    assert d["values"] == pytest.approx([0.05, 0.05, 0.05]) and d["ci95"] == pytest.approx(0.0)
    assert cv.side(d) == 1


def test_difference_without_two_common_seeds_is_unpaired():
    a = _with_seeds([0.1, 0.3], [0, 1])
    b = _with_seeds([0.0, 0.1, 0.2], [1, 2, 3])  # one common seed
    d = cv.difference(a, b)
    assert not d["paired"]
    assert d["mean"] == pytest.approx(0.2 - 0.1)
    assert d["ci95"] == pytest.approx(math.hypot(a["ci95"], b["ci95"]))


def test_in_band_and_side_use_the_whole_interval():
    def x(mean, ci):
        return {"values": [], "mean": mean, "ci95": ci}

    assert cv.in_band(x(0.0, 0.049), BAND) == "inside"
    assert cv.in_band(x(0.02, 0.04), BAND) == "straddles"  # mean inside, upper end 0.06
    assert cv.in_band(x(-0.08, 0.03), BAND) == "outside"  # upper end -0.05: the band is open
    assert cv.in_band(x(0.08, 0.04), BAND) == "straddles"  # mean outside, lower end 0.04
    assert cv.in_band(x(0.0, math.nan), BAND) is None
    assert cv.side(x(0.05, 0.04)) == 1 and cv.side(x(-0.05, 0.04)) == -1
    assert cv.side(x(0.05, 0.06)) == 0 and cv.side(x(0.05, math.nan)) is None


def test_t95_beyond_the_table_is_students():
    assert cv.t95(3) == 4.303
    assert cv.t95(10) == pytest.approx(2.262, abs=1e-3)  # 9 degrees of freedom, not 1.96
    assert math.isnan(cv.t95(1))
