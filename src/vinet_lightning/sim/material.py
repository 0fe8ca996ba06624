"""Materials (conf/sim/materials.yaml): one description per terrain, from which two fixed maps
derive how it looks (a texture :class:`Visual`) and how it drives (a :class:`Physical`).

Both maps were written from the facts of SIM-NOTES.md "Materials" (Bekker pressure-sinkage,
Janosi-Hanamoto shear, skid-steer turning, reflectance of wet ground) before any training run;
they are monotone in the directions stated beside each term and are never changed because of an
accuracy they produce. ``hue_deg`` and ``brightness`` are nuisances: they enter the look only.

Coupling of look and mechanics (dataset profiles, ``coupling``): ``material`` takes physics from
the material and the look from the material mixed with an independent draw from the prior by
``rho`` (:func:`mixed_material`); ``permuted`` shuffles looks among terrains; ``authored`` keeps
conf/sim/terrains.yaml as written. Per-log appearance variation (:func:`jitter_visual`) changes
hue, wetness darkening and brightness of a terrain's look from one log to the next.
"""

from __future__ import annotations

import colorsys
import math
import os
import zlib
from dataclasses import dataclass, field, fields, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError
from vinet_lightning.sim.terrain_types import Physical, Roughness, Terrain, Visual

__all__ = [
    "MATERIAL_PREFIX",
    "STRUCTURES",
    "Material",
    "MaterialPrior",
    "jitter_visual",
    "load_prior",
    "material_physical",
    "material_visual",
    "mixed_material",
    "sample_material",
]

STRUCTURES = (
    "pile",
    "vegetation",
    "bound_aggregate",
    "loose_organic",
    "loose_mineral",
    "mixed_organic_mineral",
    "cohesive_clods",
    "manufactured_flat",
)
MATERIAL_PREFIX = "m_"  # the paper's terrains as materials: m_grass, m_soil, ...
CONTINUOUS = (
    "element_size_m",
    "looseness",
    "veg_height_m",
    "veg_density",
    "moisture",
    "polish",
    "hue_deg",
    "brightness",
)


@dataclass(frozen=True)
class Material:
    """What a terrain is made of (see conf/sim/materials.yaml for each field's meaning)."""

    structure: str
    element_size_m: float
    looseness: float
    veg_height_m: float = 0.0
    veg_density: float = 0.0
    moisture: float = 0.0
    polish: float = 0.0
    hue_deg: float = 0.0
    brightness: float = 1.0
    description: str = ""

    def __post_init__(self):
        if self.structure not in STRUCTURES:
            raise ConfigError(
                f"structure: unknown structure {self.structure!r}; valid: {', '.join(STRUCTURES)}"
            )
        for name in CONTINUOUS:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ConfigError(f"{name}: must be a finite number, got {v!r}")

    @property
    def cover(self) -> float:
        """Plant cover in [0, 1]: density times how much of the ground the blades hide."""
        return self.veg_density * min(self.veg_height_m / 0.10, 1.0)


@dataclass(frozen=True)
class Structure:
    """One structure of the prior: its texture family, base palette, variation and ranges."""

    family: str
    palette: list[tuple[int, int, int]]
    variation: float
    ranges: dict[str, tuple[float, float]]


@dataclass(frozen=True)
class PerLog:
    """Standard deviations of the per-log appearance variation."""

    hue_deg: float = 10.0
    moisture: float = 0.12
    brightness: float = 0.08


@dataclass(frozen=True)
class PhysicsSwitches:
    roughness_traction: bool = True


@dataclass(frozen=True)
class MaterialPrior:
    """conf/sim/materials.yaml: structures with ranges (the prior), switches, paper-like set."""

    structures: dict[str, Structure]
    physics: PhysicsSwitches = field(default_factory=PhysicsSwitches)
    per_log: PerLog = field(default_factory=PerLog)
    paper_like: dict[str, Material] = field(default_factory=dict)
    source: str = ""

    def check(self, m: Material, where: str) -> Material:
        """``m`` if every field lies inside its structure's ranges, else one ConfigError."""
        st = self.structures.get(m.structure)
        if st is None:
            raise ConfigError(
                f"{where}: structure: unknown structure {m.structure!r}; {self.source} has "
                f"{', '.join(self.structures)}"
            )
        for name in CONTINUOUS:
            lo, hi = st.ranges[name]
            v = getattr(m, name)
            if not lo - 1e-12 <= v <= hi + 1e-12:
                raise ConfigError(
                    f"{where}: {name} = {v} is outside the prior's range [{lo}, {hi}] for "
                    f"structure {m.structure} ({self.source}: structures.{m.structure}.ranges)"
                )
        return m


@lru_cache(maxsize=8)
def _load_prior(path: str, mtime_ns: int) -> MaterialPrior:
    data = load_yaml(path)
    if not isinstance(data, dict) or "structures" not in data:
        raise ConfigError(f"{path}: expected a mapping with `structures` (the prior)")
    structures = {}
    for name, spec in (data.get("structures") or {}).items():
        where = f"{path}: structures.{name}"
        if name not in STRUCTURES:
            raise ConfigError(f"{where}: unknown structure; valid: {', '.join(STRUCTURES)}")
        st = from_dict(Structure, spec, where)
        missing = [k for k in CONTINUOUS if k not in st.ranges]
        if missing:
            raise ConfigError(f"{where}.ranges: missing {', '.join(missing)}")
        for k, r in st.ranges.items():
            if k not in CONTINUOUS or len(r) != 2 or not r[0] <= r[1]:
                raise ConfigError(f"{where}.ranges.{k}: need a known field and [low, high]")
        structures[name] = replace(
            st, ranges={k: (float(a), float(b)) for k, (a, b) in st.ranges.items()}
        )
    prior = MaterialPrior(
        structures,
        from_dict(PhysicsSwitches, data.get("physics") or {}, f"{path}: physics"),
        from_dict(PerLog, data.get("per_log") or {}, f"{path}: per_log"),
        source=path,
    )
    paper = {}
    for name, spec in (data.get("paper_like") or {}).items():
        where = f"{path}: paper_like.{name}"
        paper[str(name)] = prior.check(from_dict(Material, spec, where), where)
    return replace(prior, paper_like=paper)


def load_prior(path: str | os.PathLike[str] | None = None) -> MaterialPrior:
    """The material prior (default conf/sim/materials.yaml), cached by path and mtime."""
    path = Path(path) if path is not None else conf_path("sim", "materials.yaml")
    if not path.is_file():
        raise ConfigError(f"{path}: no such file (the material prior)")
    return _load_prior(str(path), path.stat().st_mtime_ns)


def load_material(spec, where: str, prior: MaterialPrior | None = None) -> Material:
    """A material mapping validated against the prior (one ConfigError naming ``where``)."""
    prior = prior or load_prior()
    return prior.check(from_dict(Material, spec, where), where)


# ---------------------------------------------------------------------------------------------
# material -> texture (Visual)
# ---------------------------------------------------------------------------------------------


def _rotate_hue(rgb, hue_deg: float, gain: float) -> tuple[int, int, int]:
    r, g, b = (min(max(c / 255.0, 0.0), 1.0) for c in rgb)
    h, lightness, s = colorsys.rgb_to_hls(r, g, b)
    r, g, b = colorsys.hls_to_rgb((h + hue_deg / 360.0) % 1.0, lightness, s)
    return tuple(round(min(max(c * gain * 255.0, 0.0), 255.0)) for c in (r, g, b))


_SOIL_UNDER_PLANTS = (96, 74, 52)  # the ground between blades
_JOINT_RELIEF_M = 0.003  # manufactured flat surfaces: height steps at joints, whatever the tile


def material_visual(m: Material, prior: MaterialPrior | None = None) -> Visual:
    """How a material looks (fixed map; monotone where stated):

    - family: the structure's elements (bound aggregate with elements >= 4 cm: embedded stones);
    - scale_m: element size d (texture feature size; for vegetation the visible blade length,
      about half the plant height: blades lie over) - increasing in d (and in veg_height_m);
    - palette: the structure's, vegetation blended towards bare soil as cover falls; hue rotated
      by hue_deg (nuisance); albedo times brightness (nuisance), times (1 - 0.5 moisture) on
      porous ground (reflectance roughly halves from dry to wet; sealed, polished surfaces darken
      by (1 - polish) of that), plus a gloss lift of 0.15 polish - decreasing in moisture;
    - variation: the structure's, times (1 + 0.6 looseness) (loose elements lie at random),
      times (1 - 0.6 polish) (polish evens the surface) - decreasing in polish.
    """
    prior = prior or load_prior()
    st = prior.structures[m.structure]
    family = st.family
    if m.structure == "bound_aggregate" and m.element_size_m >= 0.04:
        family = "stones"
    scale = m.element_size_m
    if m.structure == "vegetation":
        scale = max(m.element_size_m, 0.5 * m.veg_height_m)
    palette = [tuple(float(c) for c in col) for col in st.palette]
    if m.structure == "vegetation":
        w = 0.7 * (1.0 - m.cover)
        palette = [
            tuple((1 - w) * c + w * s for c, s in zip(col, _SOIL_UNDER_PLANTS)) for col in palette
        ]
    wet = 1.0 - 0.5 * m.moisture * (1.0 - m.polish)
    gain = m.brightness * wet * (1.0 + 0.15 * m.polish)
    colors = [_rotate_hue(col, m.hue_deg, gain) for col in palette]
    variation = min(
        max(st.variation * (1.0 + 0.6 * m.looseness) * (1.0 - 0.6 * m.polish), 0.0), 1.0
    )
    return Visual(
        family=family,
        colors=colors,
        scale_m=float(min(max(scale, 0.001), 2.0)),
        variation=float(variation),
    )


# ---------------------------------------------------------------------------------------------
# material -> physics (Physical)
# ---------------------------------------------------------------------------------------------


def material_physical(m: Material, prior: MaterialPrior | None = None) -> Physical:
    """How a material drives under the tracks (fixed map; see physics.py for the equations):

    - rolling_resistance = 0.02 (the track's own losses on hard ground) + 0.18 looseness
      (Bekker: sinkage z and compaction resistance R_c grow as k_phi falls and n rises)
      + 0.04 moisture * looseness (wet loose ground sinks further) + 0.05 cover (flattening
      plants) + 0.03 on pile (fibre compression) - increasing in looseness, moisture, cover;
    - slip (at zero traction) = 0.008 + 0.07 looseness + 0.03 cover + 0.04 moisture *
      max(cohesive, polish) (Janosi-Hanamoto: low c, phi and large K slip more; water
      lubricates clay and polished faces) - increasing in looseness and moisture;
    - slip_gain = 0.05 + 0.30 looseness + 0.10 cover + 0.10 moisture * max(cohesive, polish)
      (shear modulus K larger on loose ground: more slip per unit thrust);
    - turning_resistance mu_t = 0.15 + 0.20 (1 - polish)(1 - 0.5 looseness) (lateral friction,
      lowered by polish and by loose grains rolling) + 0.10 looseness (bulldozing the sunk
      track sideways) + 0.12 on pile (grousers interlock with fibres) - 0.05 moisture
      - decreasing in polish and moisture;
    - icr_expansion chi = 1 + 1.6 mu_t (the ICR spreads with lateral friction; Mandow et al.);
    - deadband = 0.02 + 0.05 looseness + 0.02 cover (breakaway before the tracks move);
    - roughness (d: element size; for manufactured flat surfaces the 3 mm relief of their
      joints, not the tile edge): level = 40 (d / 1 cm)^2 (1 - 0.8 polish)(1 + looseness)(1 - 0.5 cover) (height
      amplitude grows with element size d; displacement PSD with its square; plants cushion),
      n_max = 1 / (2 d) cycles/m in [5, 100] - level increasing in d;
    - compliance = 0.85 looseness + 0.3 cover + 0.2 on pile, in [0, 1];
    - vibration_slip (only with ``physics.roughness_traction``) = 0.12 min(sqrt(level / 2000), 2)
      (1 - 0.5 compliance) slip per m/s of track speed: on rough ground the normal load under
      the track fluctuates with the profile at speed-scaled frequency, and the shear strength
      (c + p tan phi) falls where the load does; a compliant ground keeps contact better.
    """
    prior = prior or load_prior()
    loose, wet, pol, cover = m.looseness, m.moisture, m.polish, m.cover
    pile = 1.0 if m.structure == "pile" else 0.0
    slick = max(1.0 if m.structure == "cohesive_clods" else 0.0, pol)
    mu_t = 0.15 + 0.20 * (1 - pol) * (1 - 0.5 * loose) + 0.10 * loose + 0.12 * pile - 0.05 * wet
    d = max(m.element_size_m, 1e-4)
    if m.structure == "manufactured_flat":  # laid flat: relief is the joints' lippage, not d
        d = min(d, _JOINT_RELIEF_M)
    level = 40.0 * (d / 0.01) ** 2 * (1 - 0.8 * pol) * (1 + loose) * (1 - 0.5 * cover)
    level = float(min(max(level, 0.5), 8000.0))
    n_max = float(min(max(1.0 / (2.0 * d), 5.0), 100.0))
    compliance = float(min(max(0.85 * loose + 0.3 * cover + 0.2 * pile, 0.0), 1.0))
    vib = 0.0
    if prior.physics.roughness_traction:
        vib = 0.12 * min(math.sqrt(level / 2000.0), 2.0) * (1 - 0.5 * compliance)
    return Physical(
        rolling_resistance=0.02 + 0.18 * loose + 0.04 * wet * loose + 0.05 * cover + 0.03 * pile,
        slip=0.008 + 0.07 * loose + 0.03 * cover + 0.04 * wet * slick,
        slip_gain=0.05 + 0.30 * loose + 0.10 * cover + 0.10 * wet * slick,
        turning_resistance=mu_t,
        icr_expansion=1.0 + 1.6 * mu_t,
        deadband=0.02 + 0.05 * loose + 0.02 * cover,
        roughness=Roughness(level=level, waviness=2.0, n_min=0.5, n_max=n_max),
        compliance=compliance,
        vibration_slip=float(vib),
    )


# ---------------------------------------------------------------------------------------------
# sampling, mixing, per-log variation
# ---------------------------------------------------------------------------------------------


def sample_material(
    rng: np.random.Generator, prior: MaterialPrior | None = None, structure: str | None = None
) -> Material:
    """A material drawn from the prior: a structure (uniform unless given), then every field
    uniform inside that structure's ranges."""
    prior = prior or load_prior()
    names = list(prior.structures)
    st_name = structure if structure is not None else names[int(rng.integers(len(names)))]
    st = prior.structures[st_name]
    values = {k: float(rng.uniform(*st.ranges[k])) for k in CONTINUOUS}
    return Material(structure=st_name, **{k: round(v, 4) for k, v in values.items()})


def _name_rng(seed: int, name: str, stream: int) -> np.random.Generator:
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, zlib.crc32(name.encode()), stream])


def mixed_material(
    m: Material, rho: float, seed: int, name: str, prior: MaterialPrior | None = None
) -> Material:
    """The material the *look* of terrain ``name`` comes from at coupling ``rho``: every
    continuous field rho * own + (1 - rho) * an independent draw from the prior (fixed by
    ``seed`` and ``name``); the structure (texture family) is its own with probability rho.
    rho = 1: the material itself; rho = 0: an independent draw, no link to the physics."""
    if not 0.0 <= rho <= 1.0:
        raise ConfigError(f"rho: must be in [0, 1], got {rho}")
    prior = prior or load_prior()
    rng = _name_rng(seed, name, 1)
    keep = float(rng.uniform()) < rho
    draw = sample_material(rng, prior)
    out = {k: rho * getattr(m, k) + (1.0 - rho) * getattr(draw, k) for k in CONTINUOUS}
    return replace(m, structure=m.structure if keep else draw.structure, **out)


def jitter_visual(vis: Visual, rng: np.random.Generator, per_log: PerLog) -> Visual:
    """One log's look of a terrain: hue rotated, darkened as if wetter (or drier), brighter or
    dimmer; appearance only (the physics of the terrain stay those of its material)."""
    dh = float(rng.normal(0.0, per_log.hue_deg))
    dm = float(rng.normal(0.0, per_log.moisture))
    db = float(rng.normal(0.0, per_log.brightness))
    gain = max(0.2, (1.0 - 0.5 * dm) * (1.0 + db))
    colors = [_rotate_hue(c, dh, gain) for c in vis.colors]
    return replace(vis, colors=colors)


def material_fields(m: Material) -> dict:
    """Plain data of a material (for YAML), without empty descriptions."""
    out = {f.name: getattr(m, f.name) for f in fields(m)}
    if not out["description"]:
        out.pop("description")
    return out


def material_terrain(
    name: str, m: Material, source: str = "", prior: MaterialPrior | None = None
) -> Terrain:
    """The simulator terrain of material ``m``: look and physics both from the material."""
    prior = prior or load_prior()
    desc = m.description or f"{m.structure} material ({source or prior.source})"
    return Terrain(name, material_visual(m, prior), material_physical(m, prior), desc, m)


def load_sampled(path: str | os.PathLike[str], prior: MaterialPrior | None = None) -> dict:
    """The materials of a sampled catalog's sim file (conf/sim/sampled/<name>.yaml):
    ``{terrain: Material}``, each checked against the prior."""
    prior = prior or load_prior()
    data = load_yaml(path)
    mats = data.get("materials") if isinstance(data, dict) else None
    if not isinstance(mats, dict) or not mats:
        raise ConfigError(f"{path}: expected `materials:` mapping terrain -> material")
    return {str(n): load_material(s, f"{path}: materials.{n}", prior) for n, s in mats.items()}


def material_terrains() -> dict[str, Terrain]:
    """Every material terrain of the simulator: ``m_<name>`` for the prior's ``paper_like``
    materials, then the terrains of each conf/sim/sampled/*.yaml."""
    prior = load_prior()
    out = {
        MATERIAL_PREFIX + n: material_terrain(MATERIAL_PREFIX + n, m, prior.source, prior)
        for n, m in prior.paper_like.items()
    }
    for path in sorted(conf_path("sim", "sampled").glob("*.yaml")):
        for n, m in load_sampled(path, prior).items():
            if n in out:
                raise ConfigError(f"{path}: materials.{n}: terrain {n!r} is defined twice")
            out[n] = material_terrain(n, m, str(path), prior)
    return out
