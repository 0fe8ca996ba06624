"""The SVM-PCA baseline reports what every table shows beside accuracy: majority baseline,
balanced accuracy and navigation regret (a real SVM fitted on hand-made IMU windows)."""

from __future__ import annotations

import numpy as np
import pytest

from vinet_lightning.lit.svm_run import _metrics, evaluate_svm
from vinet_lightning.models.svm_pca import SVMPCAConfig

CLASSES = ["carpet", "soil"]
TERRAINS = ["carpet", "soil", "felt", "gravel"]
EVIDENCE = {  # eq. (1): felt is best driven by the carpet controller, gravel by soil's
    "felt": {"carpet": {"overall": 0.01}, "soil": {"overall": 0.03}},
    "gravel": {"carpet": {"overall": 0.05}, "soil": {"overall": 0.04}},
}


def _windows(rng, n: int, amp: float) -> np.ndarray:
    """(n, 20, 6) IMU windows whose vibration amplitude says the terrain."""
    return amp * rng.normal(size=(n, 20, 6))


def test_svm_test_split_has_majority_balanced_and_regret():
    rng = np.random.default_rng(0)
    train = {
        "imu": np.r_[_windows(rng, 30, 0.1), _windows(rng, 30, 3.0)],
        "label": np.r_[np.zeros(30, int), np.ones(30, int)],
    }
    train["semantic"] = train["label"].copy()
    # test: 6 felt windows (label carpet) that look like carpet, 2 gravel (label soil) that look
    # like carpet too: the SVM says carpet for all 8
    test = {
        "imu": np.r_[_windows(rng, 6, 0.1), _windows(rng, 2, 0.1)],
        "label": np.r_[np.zeros(6, int), np.ones(2, int)],
        "semantic": np.r_[np.full(6, 2), np.full(2, 3)],
    }
    cfg = SVMPCAConfig(pca_variance=0.9)
    res = evaluate_svm(train, {"test": test}, CLASSES, TERRAINS, cfg, EVIDENCE)["test"]
    assert res["acc"] == pytest.approx(6 / 8)
    assert res["balanced_acc"] == pytest.approx((1.0 + 0.0) / 2)
    assert res["nav"]["majority_baseline"] == pytest.approx(6 / 8)
    # gravel driven with the carpet controller: 0.05 / 0.04 - 1 = 0.25 regret on 2 of 8 windows
    assert res["nav"]["regret"] == pytest.approx(2 * 0.25 / 8)
    m = _metrics("test", res, CLASSES)
    assert m["test/majority_baseline"] == pytest.approx(0.75)
    assert m["test/regret"] == pytest.approx(0.0625)
    assert m["test/balanced_acc"] == pytest.approx(0.5)
    # without evidence (no label table) there is no regret, the baseline stays
    bare = evaluate_svm(train, {"test": test}, CLASSES, TERRAINS, cfg)["test"]["nav"]
    assert set(bare) == {"majority_baseline"}
