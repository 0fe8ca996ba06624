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
import sys

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.errors import UserError

__all__ = ["main"]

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


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m vinet_lightning.runtime", description=__doc__,
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--bundle", required=True, help="robot bundle folder or .tar.gz (deploy's)")
    ap.add_argument("--require-signature", metavar="PUB", help="refuse the bundle unless its "
                    "SHA256SUMS.sig is a valid signature by this Ed25519 public key")  # fmt: skip
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--replay", metavar="LOG",
                     help="recorded log (.mcap or rosbag2 folder) to run the loop over")  # fmt: skip
    src.add_argument(
        "--sim",
        metavar="COURSE",
        help="close the loop in the simulator on a course (conf/sim/courses/)",
    )
    ap.add_argument("--reference", help="--sim: which of the course's references (default first)")
    ap.add_argument("--seed", type=int, default=0, help="--sim: simulator seed")
    ap.add_argument("--topics", help="topic map (conf/data/topics/<name>.yaml or a path) of the "
                    "log; default: the bundle's")  # fmt: skip
    ap.add_argument("--out", metavar="FILE.mcap", help="write the runtime's MCAP output log")
    ap.add_argument("--settings", help="runtime settings YAML (default conf/runtime/default.yaml)")
    ap.add_argument("--blackout", action="append", default=[], metavar="SENSOR:START:END",
                    help="fault drill (repeatable): silence camera or imu from START to END s "
                         "after the log's start; nmpc: every solve then is too late")  # fmt: skip
    ap.add_argument("--threads", type=int, help="torch threads for perception (default: settings)")
    ap.add_argument("--backend", choices=["torchscript", "onnxruntime", "pt2"], help="perception "
                    "backend (default: settings' torchscript; onnxruntime is the fastest here)")  # fmt: skip
    ap.add_argument("--json", metavar="FILE", help="also write counts and latency as JSON")
    ap.add_argument("--quiet", action="store_true", help="only the summary")
    ap.add_argument("--live", nargs="?", const=8765, type=int, metavar="PORT",
                    help="serve a live Foxglove view on 127.0.0.1:PORT (default 8765; 0: any "
                         "free port); a replay then runs at real rate")  # fmt: skip
    ap.add_argument("--publish", action="store_true",
                    help="with --replay: publish the log's topics as ROS 2 topics on Cyclone DDS "
                         "at real rate (stamps moved to now) instead of running the loop")  # fmt: skip
    ap.add_argument("--domain", type=int, default=0, help="--publish: DDS domain (ROS_DOMAIN_ID)")
    ap.add_argument("--rate", type=float, default=1.0, help="--publish: times real time")
    return ap


def _blackouts(specs: list[str]) -> dict[str, tuple[float, float]]:
    out = {}
    for s in specs:
        parts = s.split(":")
        try:
            name, a, b = parts[0], float(parts[1]), float(parts[2])
        except (IndexError, ValueError):
            raise UserError(f"--blackout {s}: expected SENSOR:START:END, e.g. camera:5:9") from None
        out[name] = (a, b)
    return out


def _publish(args) -> int:
    """--replay LOG --publish: the log's topics on DDS at real rate (runtime/dds_replay.py)."""
    from vinet_lightning.runtime.dds_replay import publish_log

    if not args.replay:
        raise UserError("--publish plays a log: use it with --replay LOG")
    topics = args.topics
    if topics is None:
        from vinet_lightning.runtime.robot_bundle import open_bundle

        topics = open_bundle(args.bundle).prep.topics
    res = publish_log(args.replay, topics, domain_id=args.domain, rate=args.rate,
                      blackout=_blackouts(args.blackout) or None, wait_for=("imu",))  # fmt: skip
    print("published " + ", ".join(f"{k} {v}" for k, v in res.counts.items()))
    return 0


def _sim(rb, settings, args, say, live=None):
    """--sim COURSE: the loop drives the simulated robot along one of the course's references."""
    import numpy as np

    from vinet_lightning.control.tracking import tracking_error
    from vinet_lightning.runtime.mcap_log import McapSink
    from vinet_lightning.runtime.sim_driver import RuntimeDriver, course_reference
    from vinet_lightning.sim.simulator import Simulator

    world, ref, name, settle = course_reference(args.sim, args.reference)
    sink = McapSink(args.out, rb.class_names).__enter__() if args.out else None
    drv = RuntimeDriver(rb, settings, ref, sink=sink, say=say)
    if live is not None:
        live.attach_driver(drv)
    ok = False
    try:
        ro = Simulator(world, seed=args.seed).run(drv, ref.duration + settle,
                                                  start_pose=ref.start_pose(), keep_history=True)  # fmt: skip
        ok = True
    finally:
        if sink is not None:
            sink.metadata = {"course": args.sim, "reference": name, "seed": args.seed,
                             "counts": dict(drv.loop.events.counts),
                             "latency": drv.loop.latency.summary()}  # fmt: skip
            sink.__exit__(*((None, None, None) if ok else (RuntimeError, RuntimeError(), None)))
    h = np.asarray(ro.history)
    err = tracking_error(h[:, 0], h[:, 1:3], ref)
    print(f"course {args.sim} reference {name} (world {world}, seed {args.seed}): tracking RMSE "
          f"{err.overall:.3f} m (lateral {err.lateral:.3f} m); controllers used "
          f"{', '.join(sorted({s.active for s in drv.steps}))}")  # fmt: skip
    return drv.loop, args.out if ok and args.out else None, f"course {args.sim}/{name}"


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    import dataclasses

    from vinet_lightning.atomic import atomic_write_json
    from vinet_lightning.runtime.replay import replay
    from vinet_lightning.runtime.robot_bundle import open_bundle
    from vinet_lightning.runtime.settings import load_runtime_settings

    args = _parser().parse_args(argv)
    if args.publish:
        return _publish(args)
    settings = load_runtime_settings(args.settings)
    if args.threads:
        settings = dataclasses.replace(settings, threads=args.threads)
    if args.backend:
        settings = dataclasses.replace(settings, backend=args.backend)
    black = _blackouts(args.blackout)
    rb = open_bundle(args.bundle, require_signature=args.require_signature)
    m = rb.manifest["model"]
    print(f"bundle {rb.bundle.root}: model {m.get('name')} v{m.get('version')} classes "
          f"{', '.join(rb.class_names)}; controllers {', '.join(rb.controllers)} at "
          f"{rb.control_hz:g} Hz; fallback {rb.scheduler.fallback}")  # fmt: skip
    for n in rb.notes:
        print(f"note: {n}")
    say = None if args.quiet else print
    live = None
    if args.live is not None:
        from vinet_lightning.runtime.live import LiveView

        live = LiveView(rb, port=args.live, realtime=True)
    if args.sim:
        if black:
            raise UserError("--blackout is a replay drill; not with --sim")
        loop, out_path, what = _sim(rb, settings, args, say, live)
    else:
        res = replay(rb, args.replay, settings, topics=args.topics, out=args.out, say=say,
                     blackout=black, keep_steps=False,
                     prepare=live.attach if live is not None else None)  # fmt: skip
        loop, out_path, what = res.loop, res.out, args.replay
    print(f"\n{what}: {loop.latency.summary().get('step', {}).get('n', 0)} steps, "
          f"{loop.events.counts.get('predictions', 0)} predictions, "
          f"{len(loop.scheduler.history)} switches")  # fmt: skip
    print("events: " + (", ".join(f"{k} {v}" for k, v in sorted(loop.events.counts.items()))
                        or "none"))  # fmt: skip
    print("\nlatency per stage (ms; step = perception to PWM, without ingest/output)")
    print(loop.latency.table())
    if out_path:
        print(f"\nwrote {out_path}")
    if args.json:
        atomic_write_json(args.json, {"counts": dict(loop.events.counts),
                                      "latency": loop.latency.summary(),
                                      "switches": loop.scheduler.history})  # fmt: skip
    if live is not None:
        live.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
