"""lit/metrics.py's one numpy confusion count (confusion_matrix) against the training loop's torch
accumulator (confusion_update) on the same predictions."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vinet_lightning.lit.metrics import confusion_matrix, confusion_update, summarize_confusion


def test_counts_rows_truth_columns_prediction():
    label = [0, 0, 1, 2, 2, 2]
    pred = [0, 1, 1, 2, 0, 2]
    cm = confusion_matrix(pred, label, 3)
    assert cm.dtype == np.int64 and cm.shape == (3, 3)
    assert cm.tolist() == [[1, 1, 0], [0, 1, 0], [1, 0, 2]]
    assert summarize_confusion(cm)["acc"] == pytest.approx(4 / 6)
    assert confusion_matrix([], [], 2).tolist() == [[0, 0], [0, 0]]


def test_agrees_with_the_torch_accumulator_also_when_rows_are_terrains():
    rng = np.random.default_rng(0)
    pred, cls = rng.integers(0, 3, 200), rng.integers(0, 3, 200)
    terrain = rng.integers(0, 5, 200)
    square = confusion_update(
        torch.zeros(3, 3, dtype=torch.long), torch.tensor(pred), torch.tensor(cls)
    )
    assert confusion_matrix(pred, cls, 3).tolist() == square.tolist()
    rect = confusion_update(
        torch.zeros(5, 3, dtype=torch.long), torch.tensor(pred), torch.tensor(terrain), 3
    )
    semantic = confusion_matrix(pred, terrain, 5, 3)
    assert semantic.shape == (5, 3) and semantic.tolist() == rect.tolist()


def test_an_index_outside_its_range_is_refused():
    with pytest.raises(ValueError, match=r"prediction index outside 0\.\.1"):
        confusion_matrix([0, 2], [0, 1], 2)
    with pytest.raises(ValueError, match=r"label index outside 0\.\.1"):
        confusion_matrix([0, 1], [0, -1], 2)
    with pytest.raises(ValueError, match="3 predictions for 2 labels"):
        confusion_matrix([0, 1, 1], [0, 1], 2)
