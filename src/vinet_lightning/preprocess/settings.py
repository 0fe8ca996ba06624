"""Typed preprocessing settings (defaults in conf/data/default.yaml) and their fingerprint."""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError
from vinet_lightning.logs.topics import TopicMap, load_topic_map
from vinet_lightning.preprocess.code_digest import code_digest

__all__ = [
    "RUN_TIME_EXEMPT",
    "LabelSettings",
    "PairingSettings",
    "PatchSettings",
    "PrepConfig",
    "load_prep_config",
    "prep_config_from_resolved",
    "setting_at",
    "settings_diff",
]


@dataclass(frozen=True)
class PatchSettings:
    """Ground patch geometry (see conf/data/default.yaml for each field)."""

    size_px: int = 128
    side_m: float = 0.5
    lookahead_s: float = 2.0
    min_lookahead_m: float = 0.6
    max_lookahead_m: float = 1.0
    ground_z: float = 0.0
    min_speed: float = 0.05
    fit_in_view: bool = True
    jpeg_reduce: bool = True

    def __post_init__(self) -> None:
        if self.size_px < 8 or self.side_m <= 0:
            raise ConfigError("patch: need size_px >= 8 and side_m > 0")
        if not 0 <= self.min_lookahead_m <= self.max_lookahead_m:
            raise ConfigError("patch: need 0 <= min_lookahead_m <= max_lookahead_m")


@dataclass(frozen=True)
class PairingSettings:
    """How an IMU window is chosen for a frame: ``nearest`` (training) or ``same_time``."""

    mode: str = "nearest"
    max_distance_m: float = 0.15
    max_search_s: float = 15.0

    def __post_init__(self) -> None:
        if self.mode not in ("nearest", "same_time"):
            raise ConfigError(f"pairing.mode: {self.mode!r} is not one of 'nearest', 'same_time'")


@dataclass(frozen=True)
class LabelSettings:
    """Where semantic labels come from besides the log, and mixed-window policy."""

    sidecar: str | None = None
    drop_mixed: bool = True


@dataclass(frozen=True)
class PrepConfig:
    """Everything that determines the cached samples of a log (plus cache location, workers)."""

    topics: str | TopicMap = "default"  # a name, a YAML path, or the map itself (checkpoints)
    imu_rate_hz: float = 30.0
    window: int = 60
    filter_order: int = 4
    cutoff_ratio: float = 0.8
    imu_filter: str = "causal"  # causal (what the robot can compute) or zero_phase (offline)
    max_imu_gap_s: float = 0.1
    rotate_imu_to_base: bool = True
    patch: PatchSettings = field(default_factory=PatchSettings)
    pairing: PairingSettings = field(default_factory=PairingSettings)
    labels: LabelSettings = field(default_factory=LabelSettings)
    imu_only_stride_s: float = 0.5
    cache_dir: str = "cache/data"
    workers: int = 2

    def __post_init__(self) -> None:
        if self.imu_rate_hz <= 0 or self.window < 2:
            raise ConfigError("need imu_rate_hz > 0 and window >= 2")
        if not 0 < self.cutoff_ratio <= 1:
            raise ConfigError(f"cutoff_ratio: {self.cutoff_ratio} not in (0, 1]")
        if self.imu_filter not in ("causal", "zero_phase"):
            raise ConfigError(
                f"imu_filter: {self.imu_filter!r} is not one of 'causal' (run time, the default) "
                "or 'zero_phase' (offline analysis)"
            )

    def resolved(self) -> dict[str, Any]:
        """Every setting that changes samples, as plain JSON data: the topic map's content (not
        its name), the sidecar's content digest (not its path), and ``code``: the digest of the
        code that makes samples (``preprocess.code_digest``), so a code change rebuilds the cache.
        What :meth:`fingerprint` hashes, and what a VINetDataModule checkpoint carries."""
        d: dict[str, Any] = dataclasses.asdict(self)
        for k in ("cache_dir", "workers"):
            d.pop(k)
        d["topics"] = load_topic_map(self.topics).to_dict()
        side = self.labels.sidecar
        d["labels"]["sidecar"] = _file_digest(side) if side else None
        d["code"] = code_digest()
        return json.loads(json.dumps(d, default=str))  # tuples -> lists: plain, picklable data

    def fingerprint(self) -> str:
        """Hash of every setting that changes samples (topic map and sidecar content included)."""
        blob = json.dumps(self.resolved(), sort_keys=True, default=str).encode()
        return hashlib.blake2b(blob, digest_size=8).hexdigest()

    def replace(self, **changes: Any) -> PrepConfig:
        """A copy with top-level fields changed (nested: pass a dict, merged over the current)."""
        out: dict[str, Any] = {}
        for k, v in changes.items():
            cur = getattr(self, k)
            out[k] = dataclasses.replace(cur, **v) if isinstance(v, dict) else v
        return dataclasses.replace(self, **out)


def _file_digest(path: str) -> str:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"labels.sidecar: {p}: no such file")
    return hashlib.blake2b(p.read_bytes(), digest_size=8).hexdigest()


def load_prep_config(path: str | Path | None = None, **overrides: Any) -> PrepConfig:
    """PrepConfig from a YAML (default conf/data/default.yaml), then keyword overrides."""
    path = Path(path) if path else conf_path("data", "default.yaml")
    cfg = from_dict(PrepConfig, load_yaml(path) or {}, str(path))
    return cfg.replace(**overrides) if overrides else cfg


# settings a run-time sample does not depend on: pairing is same_time by nature at run time,
# labels and the IMU-only stride only concern the cache; ``code`` (and the ``version`` of older
# checkpoints) is checked on its own
RUN_TIME_EXEMPT = ("pairing", "labels", "imu_only_stride_s", "code", "version")


def prep_config_from_resolved(
    d: dict[str, Any], where: str = "preprocessing settings"
) -> PrepConfig:
    """The PrepConfig of :meth:`PrepConfig.resolved` settings (e.g. a checkpoint's): the topic map
    is the stored one itself; a label sidecar (stored as a digest) is left out; ``code`` (and an
    older checkpoint's ``version``) is ignored (compare it with ``code_digest()`` yourself).
    Unknown or bad fields: ConfigError."""
    d = copy.deepcopy(dict(d))
    d.pop("version", None)
    d.pop("code", None)
    # settings from before the causal filter existed were made with the zero-phase one
    d.setdefault("imu_filter", "zero_phase")
    if isinstance(d.get("labels"), dict):
        d["labels"]["sidecar"] = None
    return from_dict(PrepConfig, d, where)


def settings_diff(a: dict[str, Any], b: dict[str, Any], skip: tuple[str, ...] = ()) -> list[str]:
    """Dotted names of the leaves that differ between two resolved-settings dicts (``skip``:
    top-level keys left out), e.g. ``["patch.side_m", "imu_rate_hz"]``."""
    out: list[str] = []

    def walk(x: Any, y: Any, name: str) -> None:
        if isinstance(x, dict) and isinstance(y, dict):
            for k in sorted(set(x) | set(y)):
                if not name and k in skip:
                    continue
                walk(x.get(k), y.get(k), f"{name}.{k}" if name else str(k))
        elif x != y:
            out.append(name)

    walk(a, b, "")
    return out


def setting_at(d: dict[str, Any], dotted: str) -> Any:
    """The value at a dotted name of a nested dict (None where missing)."""
    for k in dotted.split("."):
        d = d.get(k) if isinstance(d, dict) else None
    return d
