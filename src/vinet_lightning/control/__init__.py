"""Per-terrain GP + NMPC trajectory tracking, references, tracking error and the scheduler."""

from __future__ import annotations

__all__ = [
    "NMPC",
    "GaussianProcess",
    "NMPCSettings",
    "Reference",
    "Scheduler",
    "SchedulerSettings",
    "TerrainGP",
    "TrackingError",
    "make_reference",
    "tracking_error",
]


def __getattr__(name: str):
    # Lazy: `import vinet_lightning.control` stays cheap (casadi loads only when the NMPC is used).
    from importlib import import_module

    where = {
        "GaussianProcess": "gp",
        "TerrainGP": "terrain_gp",
        "NMPC": "nmpc",
        "NMPCSettings": "nmpc",
        "Reference": "reference",
        "make_reference": "reference",
        "TrackingError": "tracking",
        "tracking_error": "tracking",
        "Scheduler": "scheduler",
        "SchedulerSettings": "scheduler",
    }
    if name not in where:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{where[name]}"), name)
