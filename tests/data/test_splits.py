"""Splits by contiguous time blocks (cls5, cls11, k-fold): no neighbouring frames across splits."""

from __future__ import annotations

import numpy as np
import pytest

from vinet_lightning.data.splits import (
    NONE,
    TEST,
    TRAIN,
    VAL,
    SplitSpec,
    assign_splits,
    time_blocks,
)
from vinet_lightning.terrains import default_catalog

KNOWN_TERRAINS = default_catalog().known  # the default catalog's lists
TERRAINS = default_catalog().classified
UNKNOWN_TERRAINS = default_catalog().unknown


@pytest.fixture(scope="module")
def samples():
    """11 terrains x 2 logs x 120 s of samples at 5 Hz (one terrain per log)."""
    log_id, t, terrain = [], [], []
    for k, name in enumerate(TERRAINS):
        for j in range(2):
            tt = np.arange(0, 120, 0.2)
            log_id.append(np.full(len(tt), 2 * k + j))
            t.append(1000.0 + tt)
            terrain.append(np.full(len(tt), name))
    return np.concatenate(log_id), np.concatenate(t), np.concatenate(terrain)


def _min_gap_between(log_id, t, split, a, b):
    gap = np.inf
    for lg in np.unique(log_id):
        ta = t[(log_id == lg) & (split == a)]
        tb = t[(log_id == lg) & (split == b)]
        if len(ta) and len(tb):
            gap = min(gap, np.abs(ta[:, None] - tb[None, :]).min())
    return gap


def test_cls5_known_train_val_unknown_test(samples):
    log_id, t, terrain = samples
    spec = SplitSpec("cls5", block_s=10.0, guard_s=3.0)
    sp = assign_splits(log_id, t, terrain, spec)
    assert set(terrain[sp == TEST]) == set(UNKNOWN_TERRAINS)
    assert set(terrain[sp == TRAIN]) == set(KNOWN_TERRAINS) == set(terrain[sp == VAL])
    val_share = (sp == VAL).sum() / ((sp == VAL) | (sp == TRAIN)).sum()
    assert 0.08 < val_share < 0.25
    # nothing of train within guard_s of val in the same log
    assert _min_gap_between(log_id, t, sp, TRAIN, VAL) >= 3.0


def test_cls11_all_terrains_seven_to_three(samples):
    log_id, t, terrain = samples
    sp = assign_splits(log_id, t, terrain, SplitSpec("cls11", block_s=10.0, guard_s=3.0))
    for name in TERRAINS:
        m = terrain == name
        n_test, n_rest = (sp[m] == TEST).sum(), ((sp[m] == TRAIN) | (sp[m] == VAL)).sum()
        assert 0.2 < n_test / (n_test + n_rest) < 0.4, name
    for a, b in ((TRAIN, TEST), (VAL, TEST), (TRAIN, VAL)):
        assert _min_gap_between(log_id, t, sp, a, b) >= 3.0


def test_blocks_are_contiguous_and_split_whole(samples):
    log_id, t, terrain = samples
    block = time_blocks(log_id, t, terrain, 10.0)
    sp = assign_splits(log_id, t, terrain, SplitSpec("cls11", block_s=10.0, guard_s=0.0))
    for b in np.unique(block):
        m = block == b
        assert len(np.unique(log_id[m])) == 1 and len(np.unique(terrain[m])) == 1
        assert t[m].max() - t[m].min() < 10.0
        assert len(np.unique(sp[m])) == 1  # a block is never cut between splits
    # a terrain change starts a new block even within 10 s
    lg = np.zeros(10, int)
    tt = np.arange(10.0)
    ter = np.array(["grass"] * 5 + ["soil"] * 5)
    assert len(np.unique(time_blocks(lg, tt, ter, 100.0))) == 2


def test_kfold_holds_every_block_out_exactly_once(samples):
    log_id, t, terrain = samples
    k = 4
    held = np.zeros(len(t), int)
    for f in range(k):
        sp = assign_splits(
            log_id, t, terrain, SplitSpec("cls11", block_s=10.0, guard_s=0.0, folds=k, fold=f)
        )
        held += sp == TEST
        share = (sp == TEST).sum() / (sp >= 0).sum()
        assert 0.15 < share < 0.35
    assert np.all(held == 1)


def test_seeded_and_deterministic(samples):
    log_id, t, terrain = samples
    a = assign_splits(log_id, t, terrain, SplitSpec("cls5", seed=1))
    b = assign_splits(log_id, t, terrain, SplitSpec("cls5", seed=1))
    c = assign_splits(log_id, t, terrain, SplitSpec("cls5", seed=2))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_guard_prefers_dropping_training_samples():
    lg = np.zeros(100, int)
    t = np.arange(100.0)
    ter = np.full(100, "grass")
    sp = assign_splits(lg, t, ter, SplitSpec("cls11", block_s=20.0, guard_s=5.0, seed=3))
    n_none = (sp == NONE).sum()
    assert n_none > 0
    test_rows = np.flatnonzero(sp == TEST)
    assert len(test_rows) % 20 == 0  # whole test blocks kept; the guard ate training rows


def test_bad_spec():
    from vinet_lightning.errors import ConfigError

    with pytest.raises(ConfigError, match="split: 'cls7'"):
        SplitSpec("cls7")
    with pytest.raises(ConfigError, match=r"fold: 5 not in \[0, 5\)"):
        SplitSpec("cls5", folds=5, fold=5)
