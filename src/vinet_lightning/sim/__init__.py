"""The simulated terrain world: terrains, a tracked robot, sensors, drivers and MCAP recording.

Public API: ``load_world``, ``World``, ``Simulator``, ``Rollout``, ``rollout``, ``record``,
``Driver``, ``Command``, ``Odom``, ``NominalInverse``, the built-in drivers, ``load_robot``,
``Robot``, ``load_terrains``, ``Terrain``, ``record_dataset``, ``LiveSensors`` (sensor messages
during a run, for a driver with ``wants_sensors``). The terrain names of the default catalog are
``vinet_lightning.terrains.default_catalog()``'s lists. The camera (``sim.camera.CameraModel``,
OpenCV) is not re-exported: importing the package does not load cv2.
"""

from __future__ import annotations

from vinet_lightning.sim.dataset import load_profile, record_dataset
from vinet_lightning.sim.drivers import (
    Command,
    Driver,
    ExcitationDriver,
    NominalInverse,
    Odom,
    PurePursuitDriver,
    WanderDriver,
    ZeroDriver,
    reference_path,
)
from vinet_lightning.sim.live import LiveSensors
from vinet_lightning.sim.recorder import TOPICS, RecordResult, make_driver, record
from vinet_lightning.sim.robot import Robot, load_robot
from vinet_lightning.sim.sensors import START_NS
from vinet_lightning.sim.simulator import Rollout, Simulator, rollout
from vinet_lightning.sim.terrain import load_terrains
from vinet_lightning.sim.terrain_types import Terrain
from vinet_lightning.sim.world import World, list_worlds, load_world

__all__ = [
    "START_NS",
    "TOPICS",
    "Command",
    "Driver",
    "ExcitationDriver",
    "LiveSensors",
    "NominalInverse",
    "Odom",
    "PurePursuitDriver",
    "RecordResult",
    "Robot",
    "Rollout",
    "Simulator",
    "Terrain",
    "WanderDriver",
    "World",
    "ZeroDriver",
    "list_worlds",
    "load_profile",
    "load_robot",
    "load_terrains",
    "load_world",
    "make_driver",
    "record",
    "record_dataset",
    "reference_path",
    "rollout",
]
