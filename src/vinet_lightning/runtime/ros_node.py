"""A thin ROS 2 node (rclpy) over the node core: topics in → ``NodeCore`` → commands out.

``python -m vinet_lightning.runtime.ros_node --bundle B [--topics MAP]`` on a robot with ROS 2.
The node only moves messages: it subscribes to what the core asks for (the topic map's camera,
camera info, /tf_static, IMU, odometry, PWM and plan, with the map's types and ROS 2's sensor or
default QoS), hands each message to ``NodeCore.on_message`` and publishes what
``NodeCore.tick`` returns at the bundle's control rate (/cmd_pwm, /cmd_vel,
/terrain/classification, /controller/active, /runtime/plan, /runtime/events), the latched
/terrain/label_info once and /diagnostics at 1 Hz; a plain node named ``vinet_terrain`` that
commands from the start (the managed, lifecycle node is the DDS one: docs/ros2.md). Everything
else — mounts before the loop starts, the safe stop while inputs are missing or stale,
faults — is the core's (``runtime/node_core.py``), shared with the Cyclone DDS node
(``runtime/dds_node.py``, which runs here without ROS and is tested on loopback). rclpy cannot
be installed in this environment, so this adapter itself has not run here; it needs the
``vinet_msgs`` package (``runtime/ros2/vinet_msgs``) built in the robot's workspace, and
``vision_msgs`` and ``diagnostic_msgs``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from vinet_lightning.runtime import messages as M
from vinet_lightning.runtime.diagnostics import Diagnostics
from vinet_lightning.runtime.node_core import LATCHED, OUTPUTS, NodeCore
from vinet_lightning.runtime.node_params import NODE_NAME

__all__ = ["build_parser", "main", "make_node", "ros_class"]

_SENSORS = ("image", "camera_info", "imu", "odom")


def ros_class(ros_type: str):
    """The rclpy message class of ``pkg/msg/Name`` (imports the package's Python module)."""
    pkg, _, name = ros_type.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def make_node(core: NodeCore):
    """The rclpy Node around ``core`` (imports rclpy only when called)."""
    from rclpy.node import Node
    from rclpy.qos import (
        DurabilityPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_sensor_data,
    )

    latched = QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
    )
    pose_stamped = ros_class("geometry_msgs/msg/PoseStamped")

    class RuntimeNode(Node):
        def __init__(self) -> None:
            super().__init__(NODE_NAME)
            core.log = lambda s: self.get_logger().info(s)
            for stream, (topic, typ) in core.inputs().items():
                qos = (
                    qos_profile_sensor_data
                    if stream in _SENSORS
                    else (latched if stream == "tf_static" else 10)
                )
                self.create_subscription(ros_class(typ), topic, self._cb(stream), qos)
            self.pubs = {
                k: (
                    self.create_publisher(ros_class(t), topic, latched if k in LATCHED else 10),
                    ros_class(t),
                )
                for k, (topic, t) in OUTPUTS.items()
            }
            self.diagnostics = Diagnostics(NODE_NAME)
            core.events.sinks.append(self.diagnostics.on_event)
            self._publish("label_info", core.label_info(self._now()))
            self.create_timer(1.0 / core.rb.control_hz, self._tick)
            self.create_timer(
                1.0,
                lambda: self._publish(
                    "diagnostics", self.diagnostics.report(self._now(), core, "active")
                ),
            )
            self.create_timer(1.0, self._check_types)
            self._reported: set[str] = set()

        def _now(self) -> float:
            return self.get_clock().now().nanoseconds * 1e-9

        def _cb(self, stream: str):
            return lambda m: core.on_message(stream, m, self._now())

        def _check_types(self) -> None:
            """A topic that the graph carries with another type than the map's: one event."""
            graph = dict(self.get_topic_names_and_types())
            for topic, typ in core.inputs().values():
                have = graph.get(topic, [])
                if have and typ not in have and topic not in self._reported:
                    self._reported.add(topic)
                    core.events.add(
                        self._now(),
                        "wrong_type",
                        f"{topic}: published as {', '.join(have)}, the topic map says {typ}",
                    )

        def _publish(self, key: str, d: dict) -> None:
            pub, cls = self.pubs[key]
            factory = {
                "plan": lambda parent, name: pose_stamped(),
                "classification": lambda parent, name: ros_class(
                    "vision_msgs/msg/ObjectHypothesis"
                )(),
                "label_info": lambda parent, name: ros_class("vision_msgs/msg/VisionClass")(),
                "diagnostics": lambda parent, name: ros_class(
                    "diagnostic_msgs/msg/"
                    + ("KeyValue" if name == "values" else "DiagnosticStatus")
                )(),
            }.get(key)
            pub.publish(M.fill(cls(), d, factory))

        def _tick(self) -> None:
            _, msgs = core.tick(self._now())
            for key, d in msgs:
                self._publish(key, d)

    return RuntimeNode()


def build_parser() -> argparse.ArgumentParser:
    """The node's command line (the docs' commands are checked against it)."""
    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.runtime.ros_node", description=__doc__
    )
    ap.add_argument("--bundle", required=True)
    ap.add_argument("--topics", help="topic map (default: the bundle's)")
    ap.add_argument("--settings", help="runtime settings YAML")
    ap.add_argument("--image-type", help="the camera topic's type (default: by its name)")
    return ap


def main(argv: list[str] | None = None) -> int:
    """``--bundle B [--topics MAP] [--settings YAML]``: spin the node until Ctrl-C."""
    from vinet_lightning.cli import user_errors_exit
    from vinet_lightning.logs.topics import load_topic_map
    from vinet_lightning.runtime.robot_bundle import open_bundle
    from vinet_lightning.runtime.settings import load_runtime_settings

    ap = build_parser()

    @user_errors_exit
    def run() -> int:
        args = ap.parse_args(argv)
        import rclpy

        rt = load_runtime_settings(args.settings)
        rb = open_bundle(args.bundle, compiled_nmpc=rt.nmpc_solver == "compiled")
        tmap = load_topic_map(args.topics) if args.topics else load_topic_map(rb.prep.topics)
        rclpy.init()
        core = NodeCore(rb, rt, tmap, args.image_type)
        node = make_node(core)
        try:
            rclpy.spin(node)
        finally:
            node.destroy_node()
            rclpy.shutdown()
        return 0

    return run()


if __name__ == "__main__":
    sys.exit(main())
