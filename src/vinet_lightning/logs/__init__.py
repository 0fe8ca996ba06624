"""ROS 2 logs: read (MCAP, rosbag2), recover and repair damaged MCAP files, topic maps, time series.

Everything that reads or writes a log's bytes lives here; what a sample is lives in
:mod:`vinet_lightning.preprocess`, the training data in :mod:`vinet_lightning.data`.
"""

from __future__ import annotations

from vinet_lightning.logs.reader import LogData, LogWarning, find_logs, read_log
from vinet_lightning.logs.streams import Streams, load_streams
from vinet_lightning.logs.topics import TopicMap, load_topic_map

__all__ = [
    "LogData",
    "LogWarning",
    "Streams",
    "TopicMap",
    "find_logs",
    "load_streams",
    "load_topic_map",
    "read_log",
]
