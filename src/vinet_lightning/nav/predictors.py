"""Terrain-class predictors for the adaptive scheduler: ``(t, x, y, yaw) -> class | None``.

The scheduler only sees this stream. ``OraclePredictor`` is ground truth as a camera would see
it: the terrain at a random point of the ground patch ahead (so a patch over a boundary gives
mixed answers, the paper's transition chattering), mapped to a navigation class by a label table,
at the classifier's rate. ``nav.vinet_predictor.VINetPredictor`` implements the same call from
the simulated camera and IMU (a predictor with ``wants_sensors`` gets the simulator's live
sensors through the tracking driver).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Protocol

import numpy as np

from vinet_lightning.errors import ConfigError

__all__ = ["OraclePredictor", "OracleSettings", "Predictor"]


class Predictor(Protocol):
    """What the scheduler is fed each control tick (None: no new prediction this tick)."""

    def __call__(self, t: float, x: float, y: float, yaw: float) -> str | None: ...


@dataclasses.dataclass
class OracleSettings:
    """The ground-truth predictor of a course (conf/sim/courses/*.yaml, key ``oracle``)."""

    rate_hz: float = 10.0
    """Predictions per second (the classifier's rate); between them the predictor gives None."""
    lookahead_m: float = 0.3
    """Centre of the ground patch ahead of base_link (the camera looks ahead)."""
    patch_m: float = 0.5
    """Side of the square patch; each prediction reads the terrain at a random point in it."""
    error_rate: float = 0.0
    """Probability that a prediction is replaced by a random other class (a classifier's error)."""

    def __post_init__(self) -> None:
        if not self.rate_hz > 0 or self.patch_m < 0 or not 0 <= self.error_rate <= 1:
            raise ConfigError("oracle: need rate_hz > 0, patch_m >= 0, 0 <= error_rate <= 1")


class OraclePredictor:
    """Ground-truth classes from the world's terrain map (see module docstring).

    A terrain the label table does not cover is returned by its own name, which the scheduler
    counts as an unknown class and ignores.
    """

    def __init__(
        self,
        world,
        labels: Mapping[str, str],
        classes: Sequence[str],
        settings: OracleSettings | None = None,
        seed: int = 0,
    ) -> None:
        self.world = world
        self.labels = dict(labels)
        self.classes = list(classes)
        self.settings = settings or OracleSettings()
        self.rng = np.random.default_rng(seed)
        self._next = 0.0

    def __call__(self, t: float, x: float, y: float, yaw: float) -> str | None:
        s = self.settings
        if t < self._next - 1e-9:
            return None
        self._next = t + 1.0 / s.rate_hz
        a, b = self.rng.uniform(-0.5, 0.5, 2) * s.patch_m
        c, sn = math.cos(yaw), math.sin(yaw)
        px = x + (s.lookahead_m + a) * c - b * sn
        py = y + (s.lookahead_m + a) * sn + b * c
        terrain = str(self.world.terrain_at(px, py))
        cls = self.labels.get(terrain, terrain)
        if s.error_rate > 0 and self.rng.random() < s.error_rate:
            others = [k for k in self.classes if k != cls]
            cls = others[self.rng.integers(len(others))] if others else cls
        return cls
