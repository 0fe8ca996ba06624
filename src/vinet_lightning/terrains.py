"""Terrain catalogs: which terrains a robot classifies, controls and only drives on.

A catalog (``conf/terrains/<name>.yaml``, selected by name or path; ``paper`` is the default)
names ``known`` terrains — the navigation classes p0..pk, in this order, one controller each —,
``unknown`` terrains, classified through their navigation labels (paper eq. 1, conf/labels/), and
``nav_only`` terrains, driven on but never classified; optionally a colour per terrain for plots.
Every part that names classes (datamodule, LightningModule, metrics, label tables, ``nav``) reads
a catalog; the paper's benchmark is one catalog among many.

Nothing is read at import: :func:`default_catalog` reads the default catalog on its first call
(cached, like every :func:`load_catalog`); its lists (``known``, ``unknown``, ``classified``,
``nav_only``) are the default terrain names.
"""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from vinet_lightning.config import conf_path, load_yaml
from vinet_lightning.errors import ConfigError

__all__ = [
    "DEFAULT_CATALOG",
    "TerrainCatalog",
    "default_catalog",
    "load_catalog",
]

DEFAULT_CATALOG = "paper"
_FIELDS = ("name", "known", "unknown", "nav_only", "colors", "description")


@dataclass(frozen=True)
class TerrainCatalog:
    """A robot's terrains (see module docstring). ``source`` is the file it came from."""

    name: str
    known: tuple[str, ...]
    unknown: tuple[str, ...] = ()
    nav_only: tuple[str, ...] = ()
    colors: dict[str, str] = field(default_factory=dict)
    description: str = ""
    source: str = ""

    @property
    def classified(self) -> tuple[str, ...]:
        """Terrains with samples a classifier sees: known, then unknown."""
        return self.known + self.unknown

    @property
    def terrains(self) -> tuple[str, ...]:
        """Every terrain of the catalog: known, unknown, then navigation-only."""
        return self.known + self.unknown + self.nav_only

    def role(self, terrain: str) -> str | None:
        """``known``, ``unknown``, ``nav_only``, or None when the catalog lacks the terrain."""
        for role in ("known", "unknown", "nav_only"):
            if terrain in getattr(self, role):
                return role
        return None

    def color(self, terrain: str) -> str:
        """The terrain's plot colour (its own, else one of matplotlib's tab20 by position)."""
        if terrain in self.colors:
            return self.colors[terrain]
        tab20 = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                 "#7f7f7f", "#bcbd22", "#17becf", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896",
                 "#c5b0d5", "#c49c94", "#f7b6d2", "#c7c7c7", "#dbdb8d", "#9edae5")  # fmt: skip
        names = self.terrains
        k = names.index(terrain) if terrain in names else zlib.crc32(terrain.encode())
        return tab20[k % len(tab20)]

    def lacking(self, counts: dict[str, int], unlisted: str = "error", hint: str = "") -> dict:
        """Terrains of ``counts`` (terrain -> samples in the logs) that the catalog lacks.

        ``unlisted="error"`` refuses them with one ConfigError that lists them with their counts
        (``hint``: how to leave them out instead); ``"drop"`` returns them (sorted) to be left out.
        """
        out = {n: int(c) for n, c in sorted(counts.items()) if n and n not in self.terrains}
        if out and unlisted == "error":
            listed = ", ".join(f"{n} ({c} samples)" for n, c in out.items())
            raise ConfigError(
                f"terrain catalog {self.name!r} ({self.source or 'given'}) lacks terrains found in "
                f"the logs: {listed}; add them to its known/unknown/nav_only lists"
                + (f", or {hint}" if hint else "")
            )
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON/YAML/checkpoints); :meth:`from_dict` reads it back."""
        out: dict[str, Any] = {
            "name": self.name,
            "known": list(self.known),
            "unknown": list(self.unknown),
            "nav_only": list(self.nav_only),
        }
        if self.colors:
            out["colors"] = dict(self.colors)
        if self.description:
            out["description"] = self.description
        return out

    @classmethod
    def from_dict(cls, data: Any, where: str) -> TerrainCatalog:
        """Validate a catalog mapping; one ConfigError naming ``where`` and the field."""
        if not isinstance(data, dict):
            raise ConfigError(
                f"{where}: a terrain catalog is a mapping (name, known, unknown, nav_only)"
            )
        extra = sorted(set(data) - set(_FIELDS))
        if extra:
            raise ConfigError(
                f"{where}: unknown field(s) {', '.join(extra)}; a catalog has {', '.join(_FIELDS)}"
            )
        name = data.get("name")
        if not isinstance(name, str) or not name:
            raise ConfigError(f"{where}: `name` must be a non-empty string")
        lists: dict[str, tuple[str, ...]] = {}
        for key in ("known", "unknown", "nav_only"):
            value = data.get(key) or []
            if not isinstance(value, (list, tuple)) or not all(
                isinstance(v, str) and v for v in value
            ):
                raise ConfigError(f"{where}: `{key}` must be a list of terrain names")
            dup = sorted({v for v in value if list(value).count(v) > 1})
            if dup:
                raise ConfigError(f"{where}: `{key}` lists {', '.join(dup)} more than once")
            lists[key] = tuple(value)
        if len(lists["known"]) < 2:
            raise ConfigError(
                f"{where}: `known` needs at least 2 terrains (the navigation "
                f"classes), got {list(lists['known'])}"
            )
        for a, b in (("known", "unknown"), ("known", "nav_only"), ("unknown", "nav_only")):
            both = sorted(set(lists[a]) & set(lists[b]))
            if both:
                raise ConfigError(
                    f"{where}: {', '.join(both)} cannot be both {a} and {b}; list each terrain once"
                )
        colors = data.get("colors") or {}
        if not isinstance(colors, dict):
            raise ConfigError(f"{where}: `colors` must map terrain -> colour (e.g. '#3f9b35')")
        all_names = set(lists["known"]) | set(lists["unknown"]) | set(lists["nav_only"])
        stray = sorted(set(colors) - all_names)
        if stray:
            raise ConfigError(f"{where}: `colors` names {', '.join(stray)}, not in the catalog")
        return cls(
            name,
            lists["known"],
            lists["unknown"],
            lists["nav_only"],
            {str(k): str(v) for k, v in colors.items()},
            str(data.get("description") or ""),
            where,
        )


def _resolve(name_or_path: str | os.PathLike[str]) -> Path:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.is_file():
        return path
    path = conf_path("terrains", f"{name_or_path}.yaml")
    if not path.is_file():
        have = sorted(p.stem for p in path.parent.glob("*.yaml"))
        raise ConfigError(
            f"terrain catalog {str(name_or_path)!r}: no {path}; available: {', '.join(have)} "
            "(or give a YAML path)"
        )
    return path


@lru_cache(maxsize=32)
def _load(path: str, mtime_ns: int) -> TerrainCatalog:
    return TerrainCatalog.from_dict(load_yaml(path), path)


def load_catalog(
    name_or_path: str | os.PathLike[str] | TerrainCatalog | dict | None = None,
) -> TerrainCatalog:
    """A catalog by name (``conf/terrains/<name>.yaml``), YAML path, mapping, or as is."""
    if isinstance(name_or_path, TerrainCatalog):
        return name_or_path
    if isinstance(name_or_path, dict):
        return TerrainCatalog.from_dict(name_or_path, "terrain catalog")
    path = _resolve(name_or_path or DEFAULT_CATALOG)
    if not path.is_file():
        raise ConfigError(f"terrain catalog {path}: no such file")
    return _load(str(path), path.stat().st_mtime_ns)


def default_catalog() -> TerrainCatalog:
    """The default catalog (``conf/terrains/paper.yaml``), read on the first call and cached
    (read again only when the file changes)."""
    return load_catalog(DEFAULT_CATALOG)
