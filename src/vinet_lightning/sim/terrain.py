"""The terrain catalogue (conf/sim/terrains.yaml): per terrain, visual and physical parameters."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError
from vinet_lightning.terrains import default_catalog

__all__ = [
    "Physical",
    "Roughness",
    "Terrain",
    "Visual",
    "check_simulated",
    "load_terrains",
]

_DEFAULT_LISTS = {
    "KNOWN_TERRAINS": "known",
    "UNKNOWN_TERRAINS": "unknown",
    "PERCEPTION_TERRAINS": "classified",
    "NAVIGATION_ONLY": "nav_only",
}


def __getattr__(name: str) -> tuple[str, ...]:
    # the default terrain catalog's lists (vinet_lightning.terrains), read when first asked for
    if name in _DEFAULT_LISTS:
        return getattr(default_catalog(), _DEFAULT_LISTS[name])
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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


@dataclass(frozen=True)
class _Entry:
    visual: Visual
    physical: Physical
    description: str = ""


_CACHE: dict[str, dict[str, Terrain]] = {}


def load_terrains(path: str | os.PathLike[str] | None = None) -> dict[str, Terrain]:
    """Load the catalogue (default conf/sim/terrains.yaml) as ``{name: Terrain}``, cached by path.

    Every shared terrain name must be present; a bad field raises one ConfigError naming it.
    The default catalogue also holds the material terrains (sim/material.py): the paper's
    terrains as materials (``m_<name>``, conf/sim/materials.yaml ``paper_like``) and the
    terrains of sampled catalogs (conf/sim/sampled/*.yaml, written by ``sim catalog``).
    """
    default = path is None
    path = Path(path) if path is not None else conf_path("sim", "terrains.yaml")
    key = str(path.resolve())
    if default:
        key += "+materials:" + _materials_key()
    if key in _CACHE:
        return _CACHE[key]
    data = load_yaml(path)
    if not isinstance(data, dict) or not data:
        raise ConfigError(f"{path}: expected a mapping of terrain name -> parameters")
    out: dict[str, Terrain] = {}
    for name, spec in data.items():
        entry = from_dict(_Entry, spec, f"{path}: {name}")
        out[str(name)] = Terrain(str(name), entry.visual, entry.physical, entry.description)
    shared = default_catalog()
    missing = [n for n in shared.classified + shared.nav_only if n not in out]
    if missing:
        raise ConfigError(
            f"{path}: missing terrain(s) {', '.join(missing)} (every shared name must be defined)"
        )
    if default:
        from vinet_lightning.sim.material import material_terrains

        for name, t in material_terrains().items():
            if name in out:
                raise ConfigError(f"{t.description}: terrain {name!r} is already defined in {path}")
            out[name] = t
    _CACHE[key] = out
    return out


def _materials_key() -> str:
    """Changes when the material prior or a sampled catalog's terrains change."""
    files = [
        conf_path("sim", "materials.yaml"),
        *sorted(conf_path("sim", "sampled").glob("*.yaml")),
    ]
    return ";".join(f"{p}:{p.stat().st_mtime_ns}" for p in files if p.is_file())


def check_simulated(names, what: str) -> None:
    """Raise one ConfigError when the simulator (conf/sim/terrains.yaml) lacks any of ``names``
    (e.g. a terrain catalog's terrains it is asked to drive on); ``what`` says what needs them."""
    have = load_terrains()
    missing = [n for n in names if n not in have]
    if missing:
        raise ConfigError(
            f"{what}: the simulator has no terrain {', '.join(missing)} (conf/sim/terrains.yaml "
            f"has {', '.join(have)}); use logs recorded on the robot, or add them to the simulator"
        )


def check_terrain_name(name: str, catalogue: dict[str, Terrain], where: str) -> str:
    """Return ``name`` if it is in the catalogue, else raise ConfigError listing valid names."""
    if name not in catalogue:
        raise ConfigError(
            f"{where}: unknown terrain {name!r}; valid terrains: {', '.join(catalogue)}"
        )
    return name
