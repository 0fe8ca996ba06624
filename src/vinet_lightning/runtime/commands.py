"""What ``python -m vinet_lightning.runtime`` runs: the loop over a replayed log or in the
simulator (``--sim``), or a log published on DDS (``--publish``); it prints the decisions, the
event counts and the latency table, and writes the MCAP and JSON outputs asked for."""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable

import numpy as np

from vinet_lightning.atomic import atomic_write_json
from vinet_lightning.control.tracking import tracking_error
from vinet_lightning.errors import UserError
from vinet_lightning.runtime.dds_replay import publish_log
from vinet_lightning.runtime.live import LiveView
from vinet_lightning.runtime.loop import RuntimeLoop
from vinet_lightning.runtime.mcap_log import McapSink
from vinet_lightning.runtime.replay import replay
from vinet_lightning.runtime.robot_bundle import RobotBundle, open_bundle
from vinet_lightning.runtime.settings import RuntimeSettings, load_runtime_settings
from vinet_lightning.runtime.sim_driver import RuntimeDriver, course_reference
from vinet_lightning.sim.simulator import Simulator

__all__ = ["blackouts", "run_command"]


def blackouts(specs: list[str]) -> dict[str, tuple[float, float]]:
    """``--blackout SENSOR:START:END`` (repeatable) → sensor → (start, end) seconds."""
    out = {}
    for s in specs:
        parts = s.split(":")
        try:
            name, a, b = parts[0], float(parts[1]), float(parts[2])
        except (IndexError, ValueError):
            raise UserError(f"--blackout {s}: expected SENSOR:START:END, e.g. camera:5:9") from None
        out[name] = (a, b)
    return out


def _publish(args: argparse.Namespace) -> int:
    """--replay LOG --publish: the log's topics on DDS at real rate (runtime/dds_replay.py)."""
    if not args.replay:
        raise UserError("--publish plays a log: use it with --replay LOG")
    topics = args.topics
    if topics is None:
        topics = open_bundle(args.bundle).prep.topics
    res = publish_log(
        args.replay,
        topics,
        domain_id=args.domain,
        rate=args.rate,
        blackout=blackouts(args.blackout) or None,
        wait_for=("imu",),
    )
    print("published " + ", ".join(f"{k} {v}" for k, v in res.counts.items()))
    return 0


def _sim(
    rb: RobotBundle,
    settings: RuntimeSettings,
    args: argparse.Namespace,
    say: Callable[[str], None] | None,
    live: LiveView | None = None,
) -> tuple[RuntimeLoop, str | None, str]:
    """--sim COURSE: the loop drives the simulated robot along one of the course's references."""
    world, ref, name, settle = course_reference(args.sim, args.reference)
    sink = McapSink(args.out, rb.class_names).__enter__() if args.out else None
    drv = RuntimeDriver(rb, settings, ref, sink=sink, say=say)
    if live is not None:
        live.attach_driver(drv)
    ok = False
    try:
        ro = Simulator(world, seed=args.seed).run(
            drv, ref.duration + settle, start_pose=ref.start_pose(), keep_history=True
        )
        ok = True
    finally:
        if sink is not None:
            sink.metadata = {
                "course": args.sim,
                "reference": name,
                "seed": args.seed,
                "counts": dict(drv.loop.events.counts),
                "latency": drv.loop.latency.summary(),
            }
            sink.__exit__(*((None, None, None) if ok else (RuntimeError, RuntimeError(), None)))
    h = np.asarray(ro.history)
    err = tracking_error(h[:, 0], h[:, 1:3], ref)
    print(
        f"course {args.sim} reference {name} (world {world}, seed {args.seed}): tracking RMSE "
        f"{err.overall:.3f} m (lateral {err.lateral:.3f} m); controllers used "
        f"{', '.join(sorted({s.active for s in drv.steps}))}"
    )
    return drv.loop, args.out if ok and args.out else None, f"course {args.sim}/{name}"


def run_command(args: argparse.Namespace) -> int:
    """Open the bundle and run the loop (replay or sim), or publish a log; the exit status."""
    if args.publish:
        return _publish(args)
    settings = load_runtime_settings(args.settings)
    if args.threads:
        settings = dataclasses.replace(settings, threads=args.threads)
    if args.backend:
        settings = dataclasses.replace(settings, backend=args.backend)
    black = blackouts(args.blackout)
    rb = open_bundle(
        args.bundle,
        require_signature=args.require_signature,
        compiled_nmpc=settings.nmpc_solver == "compiled",
    )
    m = rb.manifest.model
    print(
        f"bundle {rb.bundle.root}: model {m.name} v{m.version} classes "
        f"{', '.join(rb.class_names)}; controllers {', '.join(rb.controllers)} at "
        f"{rb.control_hz:g} Hz; fallback {rb.scheduler.fallback}"
    )
    for n in rb.notes:
        print(f"note: {n}")
    say = None if args.quiet else print
    live = LiveView(rb, port=args.live, realtime=True) if args.live is not None else None
    if args.sim:
        if black:
            raise UserError("--blackout is a replay drill; not with --sim")
        loop, out_path, what = _sim(rb, settings, args, say, live)
    else:
        res = replay(
            rb,
            args.replay,
            settings,
            topics=args.topics,
            out=args.out,
            say=say,
            blackout=black,
            keep_steps=False,
            prepare=live.attach if live is not None else None,
        )
        loop, out_path, what = res.loop, res.out, args.replay
    print(
        f"\n{what}: {loop.latency.summary().get('step', {}).get('n', 0)} steps, "
        f"{loop.events.counts.get('predictions', 0)} predictions, "
        f"{len(loop.scheduler.history)} switches"
    )
    events = ", ".join(f"{k} {v}" for k, v in sorted(loop.events.counts.items()))
    print("events: " + (events or "none"))
    print("\nlatency per stage (ms; step = perception to PWM, without ingest/output)")
    print(loop.latency.table())
    if out_path:
        print(f"\nwrote {out_path}")
    if args.json:
        atomic_write_json(
            args.json,
            {
                "counts": dict(loop.events.counts),
                "latency": loop.latency.summary(),
                "switches": loop.scheduler.history,
            },
        )
    if live is not None:
        live.close()
    return 0
