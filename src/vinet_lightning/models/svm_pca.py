"""The SVM-with-PCA baseline of the paper's comparison tables, on IMU-window features (sklearn)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.decomposition import PCA
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

__all__ = ["SVMPCAConfig", "build_svm_pca", "imu_window_features"]


@dataclass(frozen=True)
class SVMPCAConfig:
    """Settings of the baseline.

    Fields:
        pca_variance: fraction of variance the PCA keeps (0 < v < 1) or, if ≥ 1, a component count.
        svm_c: the SVM's regularisation C.
        kernel: SVM kernel (``rbf``, ``linear``, ...).
        fft_bands: number of equal-width bands of the magnitude spectrum per channel.
        seed: random state of the SVM.
    """

    pca_variance: float = 0.95
    svm_c: float = 1.0
    kernel: str = "rbf"
    fft_bands: int = 4
    seed: int = 0


def imu_window_features(windows: np.ndarray, fft_bands: int = 4) -> np.ndarray:
    """Hand-made features of IMU windows (N, D, C) → (N, C · (8 + fft_bands)).

    The cited method publishes no code; we follow its kind: per channel, time-domain statistics
    (mean, std, min, max, median, RMS, skewness, kurtosis) and the energy of ``fft_bands``
    equal-width bands of the magnitude spectrum (vibration signature of the terrain).
    """
    x = np.asarray(windows, dtype=np.float64)
    if x.ndim != 3:
        raise ValueError(f"windows must be (N, D, C), got shape {x.shape}")
    mean = x.mean(axis=1)
    std = x.std(axis=1)
    centred = x - mean[:, None, :]
    safe = np.where(std > 1e-12, std, 1.0)
    skew = (centred**3).mean(axis=1) / safe**3
    kurt = (centred**4).mean(axis=1) / safe**4 - 3.0
    stats = [mean, std, x.min(axis=1), x.max(axis=1), np.median(x, axis=1)]
    stats += [np.sqrt((x**2).mean(axis=1)), skew, kurt]
    spectrum = np.abs(np.fft.rfft(centred, axis=1))  # (N, D//2+1, C)
    bands = np.array_split(spectrum[:, 1:, :], fft_bands, axis=1)
    stats += [(b**2).mean(axis=1) for b in bands]
    return np.concatenate(stats, axis=1).astype(np.float32)


def build_svm_pca(config: SVMPCAConfig | None = None) -> Pipeline:
    """StandardScaler → PCA → SVC, the classifier over :func:`imu_window_features`."""
    c = config or SVMPCAConfig()
    n_comp: float | int = c.pca_variance if c.pca_variance < 1 else int(c.pca_variance)
    return Pipeline(
        [
            ("scale", StandardScaler()),
            ("pca", PCA(n_components=n_comp, random_state=c.seed)),
            ("svm", SVC(C=c.svm_c, kernel=c.kernel, random_state=c.seed)),
        ]
    )
