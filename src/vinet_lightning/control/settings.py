"""Read conf/control/*.yaml into the typed settings of the GP, the NMPC, references, scheduler."""

from __future__ import annotations

import os
from pathlib import Path

from vinet_lightning.artifacts.nmpc_settings import NMPCSettings
from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.control.gp import GPSettings
from vinet_lightning.control.reference import ReferenceSpec
from vinet_lightning.control.scheduler import SchedulerSettings
from vinet_lightning.errors import ConfigError

__all__ = [
    "load_gp_settings",
    "load_nmpc_settings",
    "load_reference_specs",
    "load_scheduler_settings",
]

PathLike = str | os.PathLike[str]


def _file(path: PathLike | None, name: str) -> Path:
    return Path(path) if path is not None else conf_path("control", name)


def load_nmpc_settings(terrain: str, path: PathLike | None = None) -> NMPCSettings:
    """`default:` of nmpc.yaml overlaid with `terrains.<terrain>:` (terrain may be absent)."""
    f = _file(path, "nmpc.yaml")
    data = load_yaml(f) or {}
    base = dict(data.get("default") or {})
    per = (data.get("terrains") or {}).get(terrain) or {}
    unknown = sorted(set(data) - {"default", "terrains"})
    if unknown:
        raise ConfigError(
            f"{f}: unknown top-level key(s) {', '.join(unknown)}; use default, terrains"
        )
    base.update(per)
    return from_dict(NMPCSettings, base, f"{f}:terrains.{terrain}" if per else f"{f}:default")


def load_gp_settings(path: PathLike | None = None) -> GPSettings:
    """gp.yaml → GPSettings."""
    f = _file(path, "gp.yaml")
    return from_dict(GPSettings, load_yaml(f) or {}, str(f))


def load_scheduler_settings(path: PathLike | None = None, **overrides: object) -> SchedulerSettings:
    """scheduler.yaml → SchedulerSettings (keyword overrides win, e.g. from a CLI flag)."""
    f = _file(path, "scheduler.yaml")
    data = dict(load_yaml(f) or {})
    data.update(overrides)
    return from_dict(SchedulerSettings, data, str(f))


def load_reference_specs(path: PathLike | None = None) -> dict[str, ReferenceSpec]:
    """references.yaml → {name: ReferenceSpec}, in file order."""
    f = _file(path, "references.yaml")
    data = load_yaml(f) or {}
    refs = data.get("references")
    if not isinstance(refs, dict) or not refs:
        raise ConfigError(f"{f}: needs a non-empty mapping `references: {{name: {{shape: …}}}}`")
    return {
        name: from_dict(ReferenceSpec, spec, f"{f}:references.{name}")
        for name, spec in refs.items()
    }
