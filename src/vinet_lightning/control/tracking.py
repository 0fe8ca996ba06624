"""Tracking error as the paper reports it: overall, longitudinal and lateral RMSE."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from vinet_lightning.control.reference import Reference

__all__ = ["TrackingError", "path_frame_errors", "pool", "tracking_error"]


@dataclasses.dataclass(frozen=True)
class TrackingError:
    """RMSE (m) of the position error; overall² = longitudinal² + lateral² (as in the paper)."""

    overall: float
    longitudinal: float
    lateral: float
    samples: int
    runs: int = 1

    def as_dict(self) -> dict[str, float | int]:
        """Fields as a plain mapping (the eq. (1) evidence in label tables)."""
        return {
            "overall": round(self.overall, 6),
            "longitudinal": round(self.longitudinal, 6),
            "lateral": round(self.lateral, 6),
            "runs": self.runs,
        }


def path_frame_errors(t: np.ndarray, xy: np.ndarray, ref: Reference) -> np.ndarray:
    """Errors (m, 2) = [longitudinal, lateral] of positions xy (m, 2) at times t.

    The error p − p_ref(t) is rotated into the reference's path frame at the same time: x along
    the reference heading θ_ref(t), y to its left.
    """
    r = ref.states(t)
    e = np.asarray(xy, dtype=float) - r[:, :2]
    c, s = np.cos(r[:, 2]), np.sin(r[:, 2])
    return np.stack([c * e[:, 0] + s * e[:, 1], -s * e[:, 0] + c * e[:, 1]], 1)


def tracking_error(t: np.ndarray, xy: np.ndarray, ref: Reference) -> TrackingError:
    """RMSE of one run (NaN samples, e.g. a lost pose, are left out)."""
    err = path_frame_errors(t, xy, ref)
    err = err[np.isfinite(err).all(1)]
    if len(err) == 0:
        return TrackingError(float("nan"), float("nan"), float("nan"), 0)
    lon2, lat2 = float(np.mean(err[:, 0] ** 2)), float(np.mean(err[:, 1] ** 2))
    return TrackingError(np.sqrt(lon2 + lat2), np.sqrt(lon2), np.sqrt(lat2), len(err))


def pool(errors: Sequence[TrackingError]) -> TrackingError:
    """RMSE over the samples of several runs together (eq. (1)'s MSE over a set of trajectories)."""
    errs = [e for e in errors if e.samples > 0]
    n = sum(e.samples for e in errs)
    if n == 0:
        return TrackingError(float("nan"), float("nan"), float("nan"), 0, len(errors))
    lon2 = sum(e.longitudinal**2 * e.samples for e in errs) / n
    lat2 = sum(e.lateral**2 * e.samples for e in errs) / n
    return TrackingError(
        float(np.sqrt(lon2 + lat2)), float(np.sqrt(lon2)), float(np.sqrt(lat2)), n, len(errors)
    )
