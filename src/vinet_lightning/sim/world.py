"""Worlds (conf/sim/worlds/*.yaml): a terrain map over the plane, with a drivable area and start."""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError
from vinet_lightning.sim.terrain import check_terrain_name, load_terrains
from vinet_lightning.sim.terrain_types import Terrain

__all__ = ["Region", "World", "WorldSpec", "list_worlds", "load_world"]

FIELD_PREFIX = "field_"


@dataclass(frozen=True)
class Region:
    """A patch of one terrain: exactly one of ``rect`` (xmin, xmax, ymin, ymax), ``circle``
    (cx, cy, r) or ``polygon`` ([[x, y], ...]); later regions paint over earlier ones."""

    terrain: str
    rect: tuple[float, float, float, float] | None = None
    circle: tuple[float, float, float] | None = None
    polygon: list[tuple[float, float]] | None = None

    def __post_init__(self):
        given = [s for s in ("rect", "circle", "polygon") if getattr(self, s) is not None]
        if len(given) != 1:
            raise ConfigError("region: give exactly one of rect, circle, polygon")
        if self.rect is not None and not (
            self.rect[0] < self.rect[1] and self.rect[2] < self.rect[3]
        ):
            raise ConfigError(f"rect: need xmin < xmax and ymin < ymax, got {list(self.rect)}")
        if self.circle is not None and not self.circle[2] > 0:
            raise ConfigError(f"circle: radius must be > 0, got {self.circle[2]}")
        if self.polygon is not None and len(self.polygon) < 3:
            raise ConfigError("polygon: need at least 3 vertices")

    def mask(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Boolean mask of the points inside this region."""
        if self.rect is not None:
            x0, x1, y0, y1 = self.rect
            return (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
        if self.circle is not None:
            cx, cy, r = self.circle
            return (x - cx) ** 2 + (y - cy) ** 2 < r * r
        poly = np.asarray(self.polygon, dtype=float)
        inside = np.zeros(x.shape, dtype=bool)
        xj, yj = poly[-1]
        for xi, yi in poly:  # even-odd rule
            crosses = ((yi > y) != (yj > y)) & (x < (xj - xi) * (y - yi) / (yj - yi + 1e-300) + xi)
            inside ^= crosses
            xj, yj = xi, yi
        return inside


@dataclass(frozen=True)
class WorldSpec:
    """A world file: the drivable ``bounds`` (xmin, xmax, ymin, ymax) in metres, the terrain
    ``default`` everywhere not covered by ``regions``, a start pose (x, y, yaw) and how irregular
    the edges between terrains are (``edge_noise_m``)."""

    name: str
    default: str | None = None
    description: str = ""
    bounds: tuple[float, float, float, float] = (-15.0, 15.0, -15.0, 15.0)
    regions: list[Region] = field(default_factory=list)
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    edge_noise_m: float = 0.0
    resolution_m: float = 0.02

    def __post_init__(self):
        b = self.bounds
        if not (b[0] < b[1] and b[2] < b[3]):
            raise ConfigError(f"bounds: need xmin < xmax and ymin < ymax, got {list(b)}")
        if not (b[0] <= self.start[0] <= b[1] and b[2] <= self.start[1] <= b[3]):
            raise ConfigError(f"start: {list(self.start[:2])} is outside bounds {list(b)}")
        if not 0 <= self.edge_noise_m <= 1:
            raise ConfigError(f"edge_noise_m: must be in [0, 1] m, got {self.edge_noise_m}")
        if not 0.005 <= self.resolution_m <= 0.5:
            raise ConfigError(f"resolution_m: must be in [0.005, 0.5] m, got {self.resolution_m}")


class World:
    """A terrain map: ``terrain_at(x, y)`` (vectorised) names the terrain at world points.

    The map is rasterised at ``spec.resolution_m``; outside the raster the edge terrain extends,
    so a robot never drives off the world, but drivers keep inside ``bounds``.
    """

    MARGIN_M = 3.0

    def __init__(self, spec: WorldSpec, catalogue: dict[str, Terrain], source: str = ""):
        self.spec = spec
        self.name = spec.name
        self.source = source
        self.catalogue = catalogue
        names: list[str] = []
        for t in ([spec.default] if spec.default else []) + [r.terrain for r in spec.regions]:
            if t not in names:
                names.append(t)
        if not names:
            raise ConfigError(f"{source or spec.name}: default: a world needs a default terrain")
        self.terrain_names = names
        self.terrains = [catalogue[n] for n in names]
        self.bounds = spec.bounds
        self.start = spec.start
        self._build_raster()

    def _build_raster(self) -> None:
        spec, m = self.spec, self.MARGIN_M
        res = spec.resolution_m
        x0, x1, y0, y1 = (
            spec.bounds[0] - m,
            spec.bounds[1] + m,
            spec.bounds[2] - m,
            spec.bounds[3] + m,
        )
        if not spec.regions:  # single terrain: one cell
            self._grid = np.zeros((1, 1), dtype=np.uint8)
            self._origin, self._res = (x0, y0), max(x1 - x0, y1 - y0)
            return
        nx, ny = int(np.ceil((x1 - x0) / res)), int(np.ceil((y1 - y0) / res))
        xs = x0 + (np.arange(nx) + 0.5) * res
        ys = y0 + (np.arange(ny) + 0.5) * res
        gx, gy = np.meshgrid(xs, ys)
        if spec.edge_noise_m > 0:  # smooth, deterministic wobble of the boundaries
            import cv2

            rng = np.random.default_rng(zlib.crc32(spec.name.encode()))
            coarse = max(2, int(np.ceil(max(x1 - x0, y1 - y0) / 0.4)))
            for g in (gx, gy):
                noise = rng.standard_normal((coarse, coarse)).astype(np.float32)
                noise = cv2.resize(noise, (nx, ny), interpolation=cv2.INTER_CUBIC)
                g += spec.edge_noise_m * noise / max(float(noise.std()), 1e-6)
        grid = np.full(
            (ny, nx), self.terrain_names.index(spec.default) if spec.default else 0, dtype=np.uint8
        )
        for region in spec.regions:
            grid[region.mask(gx, gy)] = self.terrain_names.index(region.terrain)
        self._grid, self._origin, self._res = grid, (x0, y0), res

    def terrain_index_at(self, x, y) -> np.ndarray:
        """Indices into ``terrain_names`` of the terrain at (x, y) (arrays or scalars)."""
        gh, gw = self._grid.shape
        ix = np.clip(((np.asarray(x) - self._origin[0]) / self._res).astype(np.int64), 0, gw - 1)
        iy = np.clip(((np.asarray(y) - self._origin[1]) / self._res).astype(np.int64), 0, gh - 1)
        return self._grid[iy, ix]

    def index_at(self, x: float, y: float) -> int:
        """Scalar fast path of ``terrain_index_at`` for the physics loop."""
        gh, gw = self._grid.shape
        if gh == 1 and gw == 1:
            return 0
        ix = min(max(int((x - self._origin[0]) / self._res), 0), gw - 1)
        iy = min(max(int((y - self._origin[1]) / self._res), 0), gh - 1)
        return int(self._grid[iy, ix])

    def terrain_at(self, x, y) -> np.ndarray:
        """Terrain names at world points (x, y): a numpy array of str shaped like x."""
        return np.asarray(self.terrain_names)[self.terrain_index_at(x, y)]

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        """Whether (x, y) lies inside ``bounds`` shrunk by ``margin``."""
        b = self.bounds
        return b[0] + margin <= x <= b[1] - margin and b[2] + margin <= y <= b[3] - margin

    def __repr__(self) -> str:
        return f"World({self.name!r}, terrains={self.terrain_names}, bounds={list(self.bounds)})"


def list_worlds() -> list[str]:
    """Names of the world files in conf/sim/worlds/ plus one ``field_<terrain>`` per terrain."""
    files = sorted(p.stem for p in conf_path("sim", "worlds").glob("*.yaml") if p.stem != "field")
    return files + [FIELD_PREFIX + t for t in load_terrains()]


def load_world(name_or_path: str | os.PathLike[str] | World, terrains: dict | None = None) -> World:
    """Load a world by name (conf/sim/worlds/<name>.yaml), by path, or a single-terrain field
    (``field_<terrain>``, or just the terrain name); unknown names list the valid choices."""
    if isinstance(name_or_path, World):
        return name_or_path
    catalogue = terrains if terrains is not None else load_terrains()
    text = str(name_or_path)
    path = Path(text)
    field_terrain = None
    if text.startswith(FIELD_PREFIX) and text[len(FIELD_PREFIX) :] in catalogue:
        field_terrain = text[len(FIELD_PREFIX) :]
    elif text in catalogue:
        field_terrain = text
    if field_terrain is not None:
        path = conf_path("sim", "worlds", "field.yaml")
    elif not (path.suffix in (".yaml", ".yml") and path.is_file()):
        path = conf_path("sim", "worlds", f"{text}.yaml")
        if not path.is_file():
            raise ConfigError(
                f"unknown world {text!r}; valid worlds: {', '.join(list_worlds())} "
                f"(or a path to a world .yaml)"
            )
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of world fields")
    data = dict(data)
    if field_terrain is not None:
        data["name"] = FIELD_PREFIX + field_terrain
        data["default"] = field_terrain
    data.setdefault("name", path.stem)
    spec = from_dict(WorldSpec, data, str(path))
    if spec.default is not None:
        check_terrain_name(spec.default, catalogue, f"{path}: default")
    for i, r in enumerate(spec.regions):
        check_terrain_name(r.terrain, catalogue, f"{path}: regions[{i}].terrain")
    return World(spec, catalogue, str(path))
