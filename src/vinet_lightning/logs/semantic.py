"""A log's semantic labels: the terrain name per time, from a sidecar, a topic or metadata.

Sources, first match wins: a sidecar file the user names (YAML or CSV mapping a log, and
optionally time ranges in seconds from its first message, to a terrain), the ground-truth topic,
then MCAP metadata (a ``terrain`` key, or ``vinet_sim``'s ``terrains`` when it names only one).
"""

from __future__ import annotations

import csv
import fnmatch
import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vinet_lightning.config import load_yaml
from vinet_lightning.errors import ConfigError

__all__ = ["SemanticLabels", "SidecarEntry", "load_sidecar", "semantic_labels"]


@dataclass
class SidecarEntry:
    """One log pattern of a sidecar and its (start_s, end_s, terrain) ranges (None = open)."""

    pattern: str
    ranges: list[tuple[float | None, float | None, str]]


def load_sidecar(path: str | Path) -> list[SidecarEntry]:
    """Parse a labels sidecar (.yaml: ``logs: [{log, terrain | ranges: [[start, end, terrain]]}]``;
    .csv: columns ``log,start_s,end_s,terrain``, empty start/end = whole log)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"labels sidecar {path}: no such file")
    entries: list[SidecarEntry] = []
    if path.suffix == ".csv":
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        need = {"log", "terrain"}
        if rows and not need <= set(rows[0]):
            raise ConfigError(f"{path}: CSV needs columns log,start_s,end_s,terrain")
        for n, r in enumerate(rows, start=2):
            try:
                s = float(r["start_s"]) if r.get("start_s") else None
                e = float(r["end_s"]) if r.get("end_s") else None
            except ValueError:
                raise ConfigError(f"{path} line {n}: start_s/end_s must be numbers") from None
            entries.append(SidecarEntry(r["log"].strip(), [(s, e, r["terrain"].strip())]))
        return _merge(entries, path)
    doc = load_yaml(path) or {}
    for i, item in enumerate(doc.get("logs", [])):
        where = f"{path}: logs[{i}]"
        if not isinstance(item, dict) or "log" not in item:
            raise ConfigError(f"{where}: needs a `log` pattern and `terrain` or `ranges`")
        if "terrain" in item:
            entries.append(SidecarEntry(str(item["log"]), [(None, None, str(item["terrain"]))]))
        else:
            rng = []
            for j, r in enumerate(item.get("ranges", [])):
                if not (isinstance(r, (list, tuple)) and len(r) == 3):
                    raise ConfigError(f"{where}.ranges[{j}]: expected [start_s, end_s, terrain]")
                rng.append((float(r[0]), float(r[1]), str(r[2])))
            if not rng:
                raise ConfigError(f"{where}: give `terrain` or a non-empty `ranges`")
            entries.append(SidecarEntry(str(item["log"]), rng))
    return _merge(entries, path)


def _merge(entries: list[SidecarEntry], path: Path) -> list[SidecarEntry]:
    """One entry per log pattern (rows of a CSV add ranges to it); overlapping ranges raise."""
    by: dict[str, SidecarEntry] = {}
    for e in entries:
        by.setdefault(e.pattern, SidecarEntry(e.pattern, [])).ranges.extend(e.ranges)
    for e in by.values():
        rs = sorted(e.ranges, key=lambda r: -np.inf if r[0] is None else r[0])
        for a, b in itertools.pairwise(rs):
            end_a = np.inf if a[1] is None else a[1]
            start_b = -np.inf if b[0] is None else b[0]
            if start_b < end_a:
                raise ConfigError(
                    f"{path}: log {e.pattern!r}: time ranges overlap ({a[2]} until "
                    f"{'the end' if a[1] is None else a[1]} s, {b[2]} from "
                    f"{'the start' if b[0] is None else b[0]} s); make them disjoint"
                )
        e.ranges = rs
    return list(by.values())


@dataclass
class SemanticLabels:
    """Terrain name per time for one log ('' where unknown) and where it came from."""

    t: np.ndarray  # change times (s), increasing
    names: np.ndarray  # names in force from each change time ('' = unknown)
    source: str

    def at(self, times: np.ndarray) -> np.ndarray:
        """Names in force at ``times`` (any shape)."""
        times = np.asarray(times, dtype=np.float64)
        if len(self.t) == 0:
            return np.full(times.shape, "", dtype="U64")
        i = np.searchsorted(self.t, times, side="right") - 1
        out = self.names[np.clip(i, 0, None)].astype("U64")
        out[i < 0] = ""
        return out


def semantic_labels(
    log_path: Path,
    t0: float,
    terrain_stream: np.ndarray | None,
    metadata: dict[str, dict[str, str]],
    sidecar: list[SidecarEntry] | None,
) -> SemanticLabels:
    """The semantic labels of one log (see module docstring for the order of sources)."""
    for entry in sidecar or []:
        if _matches(entry.pattern, log_path):
            ts, names = [], []
            for s, e, name in sorted(entry.ranges, key=lambda r: -np.inf if r[0] is None else r[0]):
                start = -np.inf if s is None else t0 + s
                ts.append(start)
                names.append(name)
                if e is not None:
                    ts.append(t0 + e)
                    names.append("")
            order = np.argsort(ts, kind="stable")
            return SemanticLabels(np.asarray(ts)[order], np.asarray(names)[order], "sidecar")
    if terrain_stream is not None and len(terrain_stream):
        return SemanticLabels(terrain_stream["t"], terrain_stream["name"], "topic")
    for name, rec in metadata.items():
        terrain = rec.get("terrain")
        if terrain is None and name == "vinet_sim":
            many = [x for x in rec.get("terrains", "").split(",") if x]
            terrain = many[0] if len(many) == 1 else None
        if terrain:
            return SemanticLabels(np.array([-np.inf]), np.array([terrain]), f"metadata:{name}")
    return SemanticLabels(np.zeros(0), np.zeros(0, dtype="U64"), "none")


def _matches(pattern: str, path: Path) -> bool:
    return (
        fnmatch.fnmatch(path.name, pattern)
        or fnmatch.fnmatch(path.stem, pattern)
        or fnmatch.fnmatch(str(path), pattern)
        or fnmatch.fnmatch(str(path), f"*/{pattern}")
    )
