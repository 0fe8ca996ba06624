"""SVM-with-PCA baseline on IMU-window features."""

from __future__ import annotations

import numpy as np
import pytest

from vinet_lightning.models import SVMPCAConfig, build_svm_pca, imu_window_features


def test_features_shape_and_finite():
    x = np.random.default_rng(0).normal(size=(5, 60, 8))
    f = imu_window_features(x, fft_bands=4)
    assert f.shape == (5, 8 * 12) and np.isfinite(f).all()
    np.testing.assert_allclose(f[:, :8], x.mean(axis=1), rtol=1e-5, atol=1e-6)


def test_constant_channel_gives_finite_features():
    x = np.zeros((2, 60, 6))
    assert np.isfinite(imu_window_features(x)).all()


def test_rejects_wrong_rank():
    with pytest.raises(ValueError, match=r"\(N, D, C\)"):
        imu_window_features(np.zeros((60, 6)))


def test_separates_terrains_by_vibration():
    rng = np.random.default_rng(0)
    t = np.arange(60) / 30.0
    windows, labels = [], []
    for label, (freq, amp) in enumerate([(2.0, 0.2), (6.0, 1.0), (12.0, 0.5)]):
        for _ in range(40):
            sig = amp * np.sin(2 * np.pi * freq * t + rng.uniform(0, 6.28))
            w = rng.normal(scale=0.3, size=(60, 6)) + sig[:, None]
            windows.append(w)
            labels.append(label)
    x, y = imu_window_features(np.stack(windows)), np.array(labels)
    order = rng.permutation(len(y))
    x, y = x[order], y[order]
    clf = build_svm_pca(SVMPCAConfig()).fit(x[:90], y[:90])
    assert (clf.predict(x[90:]) == y[90:]).mean() > 0.8
