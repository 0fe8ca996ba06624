"""Simulator speed: simulated seconds per wall second of `record` (camera on and off, one- and
two-terrain worlds), the parts of a camera frame, and the wall time of the full `dataset`
(default profile, paper-sized) with N worker processes.

    python bench/bench_sim.py                 # everything (the dataset takes minutes)
    python bench/bench_sim.py --quick         # record figures only
    python bench/bench_sim.py --workers 2 --profile default

Prints the figures and writes bench/results/bench_sim.json. Other processes competing for the
CPU slow every figure down: the load average before and after is recorded with them.
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import _common as bc


def bench_record(
    tmp: Path, world: str, duration_s: float, camera: bool, driver: str, repeats: int
) -> dict:
    """Best-of-``repeats`` wall time of one ``record`` call (the process is already warm)."""
    from vinet_lightning.sim.recorder import record

    kw = dict(duration_s=duration_s, driver=driver, camera=camera, force=True)
    runs = [
        bc.timed(record, world, tmp / f"{world}_{i}.mcap", seed=i, **kw) for i in range(repeats)
    ]
    walls = [w for _, w in runs]
    size = (tmp / f"{world}_0.mcap").stat().st_size
    return {
        "world": world,
        "driver": driver,
        "camera": camera,
        "sim_s": duration_s,
        "frames": runs[-1][0].frames,
        "wall_s": [round(w, 3) for w in walls],
        "sim_s_per_wall_s": round(duration_s / min(walls), 2),
        "mb_per_sim_min": round(size / 1e6 * 60 / duration_s, 2),
    }


def bench_parts(duration_s: float = 30.0) -> dict:
    """Physics-only closed loop, the IMU model, one frame's render and JPEG encode."""
    import cv2
    import numpy as np

    from vinet_lightning.sim.camera import GroundRenderer
    from vinet_lightning.sim.drivers import WanderDriver
    from vinet_lightning.sim.imu import make_profiles, simulate_imu
    from vinet_lightning.sim.robot import load_robot
    from vinet_lightning.sim.simulator import HISTORY_FIELDS, Simulator, rollout
    from vinet_lightning.sim.texture import make_texture
    from vinet_lightning.sim.world import load_world

    robot, world = load_robot(), load_world("field_grass")
    _, physics = bc.timed(rollout, world, WanderDriver(robot, world.bounds, seed=0), duration_s)
    sim = Simulator(world, robot=robot, seed=0, camera=False)
    ro = sim.run(WanderDriver(robot, world.bounds, seed=0), duration_s, keep_history=True)
    hist = {k: ro.history[:, i] for i, k in enumerate(HISTORY_FIELDS)}
    profiles = make_profiles(world, robot, sim.rngs["profile"])
    _, imu = bc.timed(simulate_imu, hist, world, robot, profiles, sim.rngs["imu"])
    rng, tx = np.random.default_rng, robot.texture
    tex, texture = bc.timed(
        make_texture, world.terrains[0].visual, tx.tile_px, tx.resolution_m, rng(0)
    )
    r = GroundRenderer(world, robot, rng(0), rng(1), rng(2), textures={"grass": tex})
    n, q = 20, [cv2.IMWRITE_JPEG_QUALITY, robot.camera.jpeg_quality]
    frames, render = bc.timed(
        lambda: [r.render(0.2 * k, 0.05 * k, 0.0, 0.0, 0.4) for k in range(n)]
    )
    _, encode = bc.timed(lambda: [cv2.imencode(".jpg", f, q) for f in frames])
    return {
        "physics_only_sim_s_per_wall_s": round(duration_s / physics, 1),
        "imu_model_sim_s_per_wall_s": round(duration_s / imu, 1),
        "texture_s_grass": round(texture, 3),
        "frame_render_ms": round(1e3 * render / n, 2),
        "frame_jpeg_ms": round(1e3 * encode / n, 2),
        "frame_px": [robot.camera.width, robot.camera.height],
    }


def bench_dataset(profile: str, workers: int) -> dict:
    """Wall time of ``record_dataset(profile)`` into a temporary folder (removed afterwards)."""
    from vinet_lightning.sim.dataset import record_dataset

    with tempfile.TemporaryDirectory(prefix="bench_sim_ds_") as tmp:
        ds = Path(tmp) / "ds"
        manifest, wall, cpu = bc.timed_cpu(record_dataset, profile, ds, workers=workers)
        size = sum(p.stat().st_size for p in Path(tmp).rglob("*.mcap"))
    logs = manifest["logs"]
    sim_s = sum(e["duration_s"] for e in logs)
    return {
        "profile": profile,
        "workers": workers,
        "wall_s": round(wall, 1),
        "logs": len(logs),
        "sim_s": round(sim_s, 1),
        "frames": sum(e["frames"] for e in logs),
        "size_mb": round(size / 1e6, 1),
        "sim_s_per_wall_s": round(sim_s / wall, 2),
        "under_5_min": wall < 300,
        # CPU seconds of this process and its (finished) workers: the wall time the same
        # work would take with every one of ``workers`` cores to itself
        "cpu_s": round(cpu, 1),
        "uncontended_wall_s_estimate": round(cpu / workers, 1),
    }


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, bc.RESULTS / "bench_sim.json")
    ap.add_argument("--quick", action="store_true", help="skip the full dataset")
    ap.add_argument("--profile", default="default", help="dataset profile to time")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="dataset processes")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated s per record run")
    ap.add_argument("--repeats", type=int, default=2, help="record runs per case (best counts)")
    args = ap.parse_args(argv)

    import cv2

    from vinet_lightning.config import conf_path

    cv2.setNumThreads(1)  # as in the dataset workers: one core per process
    machine = dict(cpus=os.cpu_count(), python=platform.python_version())
    out: dict = {"machine": {**machine, "platform": platform.platform()}}
    out.update(
        load_avg_before=bc.loadavg(), started=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    )
    cases = [("field_grass", True, "wander"), ("field_grass", False, "wander"),
             ("transition", True, "wander"), ("field_mulch", False, "excite")]  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="bench_sim_") as tmp:
        out["record"] = []
        for world, camera, driver in cases:
            r = bench_record(Path(tmp), world, args.duration, camera, driver, args.repeats)
            out["record"].append(r)
            bc.show(f"record {world} {driver} camera {camera}", r)
    out["parts"] = bench_parts()
    bc.show("parts", out["parts"])
    if not args.quick:
        out["dataset"] = bench_dataset(args.profile, args.workers)
        bc.show("dataset", out["dataset"])
    out["load_avg_after"] = bc.loadavg()
    print(f"load average before {out['load_avg_before']}, after {out['load_avg_after']}")
    sim_conf = [conf_path("sim", "terrains.yaml"), conf_path("sim", "robot.yaml")]
    bc.write(args.out, out, args=args, seed=0, data=sim_conf)
    return 0


if __name__ == "__main__":
    sys.exit(main())
