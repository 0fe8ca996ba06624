"""Experiments over sim + control: fit controllers, eq. (1) navigation labels, closed-loop courses."""

from __future__ import annotations

__all__ = [
    "TrackingDriver",
    "fit_controllers",
    "label_terrains",
    "load_controllers",
    "run_course",
]


def __getattr__(name: str):
    # Lazy: the CLI's --help stays fast, and importing nav does not pull casadi or torch.
    from importlib import import_module

    where = {
        "TrackingDriver": "driver",
        "fit_controllers": "fit",
        "load_controllers": "fit",
        "label_terrains": "label",
        "run_course": "course",
    }
    if name not in where:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{where[name]}"), name)
