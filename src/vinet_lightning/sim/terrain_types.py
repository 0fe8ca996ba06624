"""What a simulator terrain is: how it looks (:class:`Visual`), how it behaves under the tracks
(:class:`Physical`, with its :class:`Roughness`) and the :class:`Terrain` that holds both.

The catalogue that names them is read by :mod:`vinet_lightning.sim.terrain`; the material terrains
(:mod:`vinet_lightning.sim.material`) derive both from a material.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

from vinet_lightning.errors import ConfigError

__all__ = ["Family", "Physical", "Roughness", "Terrain", "Visual"]

Family = Literal["fibers", "noise", "blades", "clumps", "chips", "stones", "chips_stones", "tiles"]


@dataclass(frozen=True)
class Visual:
    """How a terrain looks: a procedural texture family, palette, feature scale and variation."""

    family: Family
    colors: list[tuple[int, int, int]]
    scale_m: float
    variation: float = 0.4

    def __post_init__(self):
        if not self.colors:
            raise ConfigError("colors: need at least one [r, g, b] colour")
        for i, c in enumerate(self.colors):
            if not all(0 <= v <= 255 for v in c):
                raise ConfigError(f"colors[{i}]: RGB values must be in 0..255, got {list(c)}")
        if not 0.0005 <= self.scale_m <= 2.0:
            raise ConfigError(f"scale_m: must be in [0.0005, 2] m, got {self.scale_m}")
        if not 0 <= self.variation <= 1:
            raise ConfigError(f"variation: must be in [0, 1], got {self.variation}")


@dataclass(frozen=True)
class Roughness:
    """ISO-8608-style displacement PSD G_d(n) = level*1e-6*(n/0.1)^-waviness on [n_min, n_max]."""

    level: float
    waviness: float = 2.0
    n_min: float = 0.5
    n_max: float = 60.0

    def __post_init__(self):
        if not (self.level >= 0 and math.isfinite(self.level)):
            raise ConfigError(f"level: must be >= 0 (1e-6 m^3), got {self.level}")
        if not 0 < self.waviness < 5:
            raise ConfigError(f"waviness: must be in (0, 5), got {self.waviness}")
        if not 0 < self.n_min < self.n_max:
            raise ConfigError(
                f"n_min/n_max: need 0 < n_min < n_max, got {self.n_min}, {self.n_max}"
            )


@dataclass(frozen=True)
class Physical:
    """How a terrain behaves under the tracks (see physics.py for the equations)."""

    rolling_resistance: float
    slip: float
    slip_gain: float
    turning_resistance: float
    icr_expansion: float
    deadband: float
    roughness: Roughness
    compliance: float
    vibration_slip: float = 0.0
    """Slip per m/s of track speed lost to vibration on rough ground (material terrains with
    ``physics.roughness_traction``; 0 in conf/sim/terrains.yaml, where roughness reaches only
    the IMU)."""

    def __post_init__(self):
        for name in (
            "rolling_resistance",
            "slip",
            "slip_gain",
            "turning_resistance",
            "deadband",
            "vibration_slip",
        ):
            value = getattr(self, name)
            if not (value >= 0 and math.isfinite(value)):
                raise ConfigError(f"{name}: must be >= 0, got {value!r}")
        if self.slip >= 0.8:
            raise ConfigError(f"slip: must be < 0.8 (fraction of track speed), got {self.slip}")
        if self.rolling_resistance >= 1.0:
            raise ConfigError(f"rolling_resistance: must be < 1, got {self.rolling_resistance}")
        if not 1.0 <= self.icr_expansion <= 4.0:
            raise ConfigError(f"icr_expansion: must be in [1, 4], got {self.icr_expansion}")
        if self.deadband >= 0.5:
            raise ConfigError(f"deadband: must be < 0.5 (duty), got {self.deadband}")
        if not 0 <= self.compliance <= 1:
            raise ConfigError(f"compliance: must be in [0, 1], got {self.compliance}")


@dataclass(frozen=True)
class Terrain:
    """One terrain of the simulator: authored (appearance and behaviour independent knobs) or
    derived from a ``material`` (sim/material.py: both come from it)."""

    name: str
    visual: Visual
    physical: Physical
    description: str = ""
    material: Any = None  # a sim.material.Material for material terrains
