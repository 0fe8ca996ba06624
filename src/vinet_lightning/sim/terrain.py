"""The terrain catalogue of the simulator (conf/sim/terrains.yaml, and the material terrains):
``{name: Terrain}`` (:mod:`vinet_lightning.sim.terrain_types`), read once per file and checked."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError
from vinet_lightning.sim.material import material_terrains
from vinet_lightning.sim.terrain_types import Physical, Terrain, Visual
from vinet_lightning.terrains import default_catalog

__all__ = ["check_simulated", "check_terrain_name", "load_terrains"]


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
