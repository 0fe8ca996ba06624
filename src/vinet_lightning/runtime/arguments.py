"""``python -m vinet_lightning.runtime --bundle B --replay LOG | --sim COURSE``: the robot's loop.

Opens the bundle (refused, naming the file, when a hash, the schema or its safety fails), then
runs perception → scheduler → NMPC → GP → PWM at the bundle's control rate over the log's
messages in time order, prints each decision and fault as it happens and, at the end, the event
counts and a latency table per stage (p50, p99, max). ``--sim COURSE`` instead drives the
simulated robot with the loop along one of a course's references (closed loop) and prints the
tracking error. ``--out FILE.mcap`` writes the
predictions, the active controller, the plan, the commands and the events as a ROS 2 MCAP log.
"""

from __future__ import annotations

import argparse

__all__ = ["EPILOG", "build_parser"]

EPILOG = """examples:
  python -m vinet_lightning.runtime --bundle dist/vinet-v1 --replay logs/run3.mcap
  python -m vinet_lightning.runtime --bundle dist/vinet-v1.tar.gz --replay bag_dir/ \\
      --topics myrobot --out out/run3_runtime.mcap
  python -m vinet_lightning.runtime --bundle dist/vinet-v1 --replay logs/run3.mcap \\
      --blackout camera:5:9          # drill: no camera from 5 s to 9 s after the start
  python -m vinet_lightning.runtime --bundle dist/vinet-v1 --sim mulch_soil_artificial_grass \\
      --reference straight --out out/course_runtime.mcap     # closed loop in the simulator
  python -m vinet_lightning.runtime --bundle dist/vinet-v1 --replay logs/run3.mcap --live
                                     # watch it in Foxglove: ws://127.0.0.1:8765, real rate
  python -m vinet_lightning.runtime --bundle dist/vinet-v1 --replay logs/run3.mcap --publish \
      --domain 0                     # play the log into a ROS 2 graph (Cyclone DDS, loopback)
"""


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m vinet_lightning.runtime``; its help is this module's docstring."""
    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.runtime",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--bundle", required=True, help="robot bundle folder or .tar.gz (deploy's)")
    ap.add_argument(
        "--require-signature",
        metavar="PUB",
        help="refuse the bundle unless its "
        "SHA256SUMS.sig is a valid signature by this Ed25519 public key",
    )
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--replay",
        metavar="LOG",
        help="recorded log (.mcap or rosbag2 folder) to run the loop over",
    )
    src.add_argument(
        "--sim",
        metavar="COURSE",
        help="close the loop in the simulator on a course (conf/sim/courses/)",
    )
    ap.add_argument("--reference", help="--sim: which of the course's references (default first)")
    ap.add_argument("--seed", type=int, default=0, help="--sim: simulator seed")
    ap.add_argument(
        "--topics",
        help="topic map (conf/data/topics/<name>.yaml or a path) of the log; default: the bundle's",
    )
    ap.add_argument("--out", metavar="FILE.mcap", help="write the runtime's MCAP output log")
    ap.add_argument("--settings", help="runtime settings YAML (default conf/runtime/default.yaml)")
    ap.add_argument(
        "--blackout",
        action="append",
        default=[],
        metavar="SENSOR:START:END",
        help="fault drill (repeatable): silence camera or imu from START to END s "
        "after the log's start; nmpc: every solve then is too late",
    )
    ap.add_argument("--threads", type=int, help="torch threads for perception (default: settings)")
    ap.add_argument(
        "--backend",
        choices=["torchscript", "onnxruntime", "pt2"],
        help="perception backend (default: settings' torchscript; onnxruntime is the fastest here)",
    )
    ap.add_argument("--json", metavar="FILE", help="also write counts and latency as JSON")
    ap.add_argument("--quiet", action="store_true", help="only the summary")
    ap.add_argument(
        "--live",
        nargs="?",
        const=8765,
        type=int,
        metavar="PORT",
        help="serve a live Foxglove view on 127.0.0.1:PORT (default 8765; 0: any "
        "free port); a replay then runs at real rate",
    )
    ap.add_argument(
        "--publish",
        action="store_true",
        help="with --replay: publish the log's topics as ROS 2 topics on Cyclone DDS "
        "at real rate (stamps moved to now) instead of running the loop",
    )
    ap.add_argument("--domain", type=int, default=0, help="--publish: DDS domain (ROS_DOMAIN_ID)")
    ap.add_argument("--rate", type=float, default=1.0, help="--publish: times real time")
    return ap
