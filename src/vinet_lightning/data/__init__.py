"""ROS 2 logs → cached, aligned (patch, IMU+PWM window, label) samples and a LightningDataModule.

Light names import eagerly; the datamodule (which imports Lightning) loads on first use.
"""

from __future__ import annotations

from typing import Any

from vinet_lightning.data.reader import LogData, LogWarning, find_logs, read_log
from vinet_lightning.data.streams import Streams, load_streams
from vinet_lightning.data.topics import TopicMap, load_topic_map

__all__ = [
    "LogData",
    "LogWarning",
    "Streams",
    "TopicMap",
    "VINetDataModule",
    "find_logs",
    "load_streams",
    "load_topic_map",
    "read_log",
]


def __getattr__(name: str) -> Any:
    if name == "VINetDataModule":
        from vinet_lightning.data.datamodule import VINetDataModule

        return VINetDataModule
    raise AttributeError(f"module 'vinet_lightning.data' has no attribute {name!r}")
