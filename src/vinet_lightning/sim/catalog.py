"""Sampled terrain catalogs: materials drawn from the prior (conf/sim/materials.yaml) become a
terrain catalog (conf/terrains/<name>.yaml) and its simulator terrains (conf/sim/sampled/<name>.yaml).

``python -m vinet_lightning.sim catalog --seed S --known K --unknown U`` draws K known terrains
of distinct structures (the navigation classes) and U unknown ones (any structure); ``nav fit``
and ``nav label`` then give the catalog's eq. (1) table from the simulator's own tracking.
Same seed and counts -> the same two files, byte for byte.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import yaml

from vinet_lightning.atomic import atomic_write_text, check_overwrite
from vinet_lightning.config import conf_dir
from vinet_lightning.errors import ConfigError
from vinet_lightning.sim.material import load_prior, material_fields, sample_material
from vinet_lightning.terrains import TerrainCatalog

__all__ = ["sample_catalog", "write_catalog"]


def sample_catalog(
    seed: int, known: int, unknown: int, name: str | None = None
) -> tuple[dict, dict]:
    """The catalog mapping and the sim file mapping (``materials``) for ``seed``."""
    prior = load_prior()
    structures = list(prior.structures)
    if not 2 <= known <= len(structures):
        raise ConfigError(
            f"--known: need 2..{len(structures)} known terrains (one structure each, "
            f"{prior.source} has {len(structures)}), got {known}"
        )
    if unknown < 0:
        raise ConfigError(f"--unknown: must be >= 0, got {unknown}")
    name = name or f"sampled_s{seed}"
    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, 0xCA7A])
    picks = [structures[int(i)] for i in rng.choice(len(structures), size=known, replace=False)]
    mats: dict[str, dict] = {}
    known_names, unknown_names = [], []
    for i, st in enumerate(picks):
        n = f"s{seed}_k{i}_{st}"
        mats[n] = material_fields(sample_material(rng, prior, st))
        known_names.append(n)
    for i in range(unknown):
        m = sample_material(rng, prior)
        n = f"s{seed}_u{i}_{m.structure}"
        mats[n] = material_fields(m)
        unknown_names.append(n)
    catalog = {
        "name": name,
        "description": f"sampled from the material prior (conf/sim/materials.yaml), seed {seed}, "
        f"{known} known + {unknown} unknown (python -m vinet_lightning.sim catalog)",
        "known": known_names,
        "unknown": unknown_names,
        "nav_only": [],
    }
    return catalog, {"catalog": name, "seed": int(seed), "materials": mats}


def write_catalog(
    seed: int,
    known: int,
    unknown: int,
    name: str | None = None,
    conf: str | os.PathLike[str] | None = None,
    force: bool = False,
) -> tuple[Path, Path]:
    """Write ``<conf>/terrains/<name>.yaml`` and ``<conf>/sim/sampled/<name>.yaml`` (both checked
    before either is written); returns their paths."""

    catalog, sim = sample_catalog(seed, known, unknown, name)
    root = Path(conf) if conf is not None else conf_dir()
    cat_path = root / "terrains" / f"{catalog['name']}.yaml"
    sim_path = root / "sim" / "sampled" / f"{catalog['name']}.yaml"
    check_overwrite(cat_path, force)
    check_overwrite(sim_path, force)
    TerrainCatalog.from_dict(catalog, str(cat_path))  # one error before anything is written
    head = "# Written by `python -m vinet_lightning.sim catalog`; do not edit by hand.\n"
    sim_path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(sim_path, head + yaml.safe_dump(sim, sort_keys=False))
    atomic_write_text(cat_path, head + yaml.safe_dump(catalog, sort_keys=False))
    return cat_path, sim_path
