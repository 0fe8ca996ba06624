"""The eager backend on a trained network: what the pyfunc model, nav's predictor and the
benchmarks run in memory. Its own module: it imports the model code (and timm through it), which
the robot's runtime never loads (``vinet_lightning.perception`` does not import this module)."""

from __future__ import annotations

from typing import Any

from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.models.raw_input import RawInputVINet
from vinet_lightning.perception.backends import Perception

__all__ = ["eager_perception"]


def eager_perception(spec: ModelDescription, net: Any, threads: int | None = None) -> Perception:
    """:meth:`Perception.eager` on a trained network (a checkpoint's ``module.net``) wrapped as
    the bundle exports it: :class:`RawInputVINet` with the spec's normalisation (raw uint8
    patches and raw IMU windows in, probabilities out)."""
    return Perception.eager(spec, RawInputVINet(net, spec.imu_mean, spec.imu_std), threads)
