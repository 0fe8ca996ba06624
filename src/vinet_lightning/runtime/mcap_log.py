"""The runtime's output log: ROS 2 MCAP of predictions, the active controller, plan, commands, events.

Topics (ROS 2 types, ``cdr``; Foxglove and ``rosbags`` read them):

| topic | type |
|---|---|
| /terrain/prediction | vinet_msgs/msg/TerrainPrediction (class, confidence, probabilities) |
| /controller/active | std_msgs/msg/String (each step) |
| /plan | nav_msgs/msg/Path (the NMPC's planned states) |
| /cmd_vel | geometry_msgs/msg/Twist (u = [v, ω]) |
| /cmd_pwm | vinet_msgs/msg/TrackPwm (per-track duty) |
| /runtime/events | std_msgs/msg/String (JSON: t, kind, detail) |

The event counts and the latency summary are MCAP metadata ``runtime`` at the end. The file is
written atomically: it appears complete or not at all.
"""

from __future__ import annotations

import contextlib
import json
from pathlib import Path
from typing import Any

from vinet_lightning.msgs import MSGDEFS
from vinet_lightning.runtime.messages import (
    event_message,
    path_message,
    prediction_message,
    track_pwm_message,
    twist_message,
)

__all__ = ["TOPICS", "McapSink"]

TOPICS = {
    "prediction": ("/terrain/prediction", "vinet_msgs/msg/TerrainPrediction"),
    "active": ("/controller/active", "std_msgs/msg/String"),
    "plan": ("/plan", "nav_msgs/msg/Path"),
    "cmd_vel": ("/cmd_vel", "geometry_msgs/msg/Twist"),
    "cmd_pwm": ("/cmd_pwm", "vinet_msgs/msg/TrackPwm"),
    "events": ("/runtime/events", "std_msgs/msg/String"),
}


def _ns(t: float) -> int:
    return round(t * 1e9)


class McapSink:
    """``with McapSink(path) as sink: sink.step(out, ...)``; messages from the loop's outputs."""

    def __init__(self, path: str | Path, class_names: list[str], frame_id: str = "odom") -> None:
        self.path = Path(path)
        self.class_names = list(class_names)
        self.frame_id = frame_id
        self._stack = contextlib.ExitStack()
        self.metadata: dict[str, Any] = {}

    def __enter__(self) -> McapSink:
        from mcap.writer import CompressionType
        from mcap_ros2.writer import Writer

        from vinet_lightning.atomic import atomic_path

        tmp = self._stack.enter_context(atomic_path(self.path))
        fh = self._stack.enter_context(tmp.open("wb"))
        self._w = Writer(fh, compression=CompressionType.ZSTD)
        self._schemas = {
            k: self._w.register_msgdef(typ, MSGDEFS[typ]) for k, (_, typ) in TOPICS.items()
        }
        return self

    def __exit__(self, *exc: Any) -> None:
        try:
            if exc[0] is None:
                self._w.add_metadata(
                    "runtime", {k: json.dumps(v) for k, v in self.metadata.items()}
                )
                self._w.finish()
        finally:
            self._stack.__exit__(*exc)

    def _write(self, key: str, t: float, msg: dict) -> None:
        ns = _ns(t)
        self._w.write_message(TOPICS[key][0], self._schemas[key], msg, log_time=ns, publish_time=ns)

    def prediction(self, pred) -> None:
        """A perception output (``runtime.perception.Prediction``)."""
        self._write("prediction", pred.t, prediction_message(pred, self.class_names))

    def step(self, out) -> None:
        """One control step (``runtime.loop.StepOutput``): controller, commands, plan."""
        self._write("active", out.t, {"data": out.active})
        self._write("cmd_vel", out.t, twist_message(out.u))
        self._write("cmd_pwm", out.t, track_pwm_message(out.t, out.pwm))
        if out.plan is not None:
            self._write("plan", out.t, path_message(out.t, out.plan, self.frame_id))

    def event(self, ev) -> None:
        """A runtime event (``runtime.events.Event``)."""
        self._write("events", ev.t, event_message(ev.t, ev.kind, ev.detail))
