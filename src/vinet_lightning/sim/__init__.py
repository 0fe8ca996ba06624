"""The simulated terrain world: terrains, a tracked robot, sensors, drivers and MCAP recording.

Public API (imported lazily, so ``import vinet_lightning.sim`` stays light):
``load_world``, ``World``, ``Simulator``, ``Rollout``, ``rollout``, ``record``, ``Driver``,
``Command``, ``Odom``, ``NominalInverse``, the built-in drivers, ``load_robot``, ``Robot``,
``load_terrains``, ``record_dataset``, ``LiveSensors`` (sensor messages during a run, for a
driver with ``wants_sensors``) and the terrain-name constants.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "load_world": "world",
    "World": "world",
    "list_worlds": "world",
    "Simulator": "simulator",
    "Rollout": "simulator",
    "rollout": "simulator",
    "record": "recorder",
    "RecordResult": "recorder",
    "make_driver": "recorder",
    "START_NS": "sensors",
    "TOPICS": "recorder",
    "Driver": "drivers",
    "Command": "drivers",
    "Odom": "drivers",
    "NominalInverse": "drivers",
    "ExcitationDriver": "drivers",
    "WanderDriver": "drivers",
    "PurePursuitDriver": "drivers",
    "ZeroDriver": "drivers",
    "reference_path": "drivers",
    "load_robot": "robot",
    "Robot": "robot",
    "load_terrains": "terrain",
    "Terrain": "terrain",
    "KNOWN_TERRAINS": "terrain",
    "UNKNOWN_TERRAINS": "terrain",
    "PERCEPTION_TERRAINS": "terrain",
    "NAVIGATION_ONLY": "terrain",
    "record_dataset": "dataset",
    "load_profile": "dataset",
    "CameraModel": "camera",
    "LiveSensors": "live",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
