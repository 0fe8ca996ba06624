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
import shutil
import sys
import tempfile
import time
from pathlib import Path

import _common as bc


def bench_record(
    tmp: Path, world: str, duration_s: float, camera: bool, driver: str, repeats: int
) -> dict:
    """Best-of-``repeats`` wall time of one ``record`` call (the process is already warm)."""
    from vinet_lightning.sim import record

    walls = []
    for i in range(repeats):
        t0 = time.perf_counter()
        res = record(
            world,
            tmp / f"{world}_{i}.mcap",
            duration_s=duration_s,
            seed=i,
            driver=driver,
            camera=camera,
            force=True,
        )
        walls.append(time.perf_counter() - t0)
    best = min(walls)
    size = (tmp / f"{world}_0.mcap").stat().st_size
    return {
        "world": world,
        "driver": driver,
        "camera": camera,
        "sim_s": duration_s,
        "frames": res.frames,
        "wall_s": [round(w, 3) for w in walls],
        "sim_s_per_wall_s": round(duration_s / best, 2),
        "mb_per_sim_min": round(size / 1e6 * 60 / duration_s, 2),
    }


def bench_parts(duration_s: float = 30.0) -> dict:
    """Physics-only closed loop, the IMU model, one frame's render and JPEG encode."""
    import cv2
    import numpy as np

    from vinet_lightning.sim import Simulator, WanderDriver, load_robot, load_world, rollout
    from vinet_lightning.sim.camera import GroundRenderer
    from vinet_lightning.sim.imu import make_profiles, simulate_imu
    from vinet_lightning.sim.simulator import HISTORY_FIELDS
    from vinet_lightning.sim.texture import make_texture

    robot = load_robot()
    world = load_world("field_grass")
    t0 = time.perf_counter()
    rollout(world, WanderDriver(robot, world.bounds, seed=0), duration_s)
    physics = time.perf_counter() - t0

    sim = Simulator(world, robot=robot, seed=0, camera=False)
    ro = sim.run(WanderDriver(robot, world.bounds, seed=0), duration_s, keep_history=True)
    hist = {k: ro.history[:, i] for i, k in enumerate(HISTORY_FIELDS)}
    t0 = time.perf_counter()
    simulate_imu(
        hist, world, robot, make_profiles(world, robot, sim.rngs["profile"]), sim.rngs["imu"]
    )
    imu = time.perf_counter() - t0

    rng = np.random.default_rng
    t0 = time.perf_counter()
    tex = make_texture(
        world.terrains[0].visual, robot.texture.tile_px, robot.texture.resolution_m, rng(0)
    )
    texture = time.perf_counter() - t0
    r = GroundRenderer(world, robot, rng(0), rng(1), rng(2), textures={"grass": tex})
    n = 20
    t0 = time.perf_counter()
    frames = [r.render(0.2 * k, 0.05 * k, 0.0, 0.0, 0.4) for k in range(n)]
    render = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for f in frames:
        cv2.imencode(".jpg", f, [cv2.IMWRITE_JPEG_QUALITY, robot.camera.jpeg_quality])
    encode = (time.perf_counter() - t0) / n
    return {
        "physics_only_sim_s_per_wall_s": round(duration_s / physics, 1),
        "imu_model_sim_s_per_wall_s": round(duration_s / imu, 1),
        "texture_s_grass": round(texture, 3),
        "frame_render_ms": round(1e3 * render, 2),
        "frame_jpeg_ms": round(1e3 * encode, 2),
        "frame_px": [robot.camera.width, robot.camera.height],
    }


def bench_dataset(profile: str, workers: int) -> dict:
    """Wall time of ``record_dataset(profile)`` into a temporary folder (removed afterwards)."""
    from vinet_lightning.sim import record_dataset

    tmp = Path(tempfile.mkdtemp(prefix="bench_sim_ds_"))
    try:
        cpu0 = bc.cpu_s()
        t0 = time.perf_counter()
        manifest = record_dataset(profile, tmp / "ds", workers=workers, progress=True)
        wall = time.perf_counter() - t0
        cpu = bc.cpu_s() - cpu0
        size = sum(p.stat().st_size for p in (tmp / "ds").rglob("*.mcap"))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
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
    ap.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="worker processes for the dataset"
    )
    ap.add_argument("--duration", type=float, default=20.0, help="simulated s per record run")
    ap.add_argument("--repeats", type=int, default=2, help="record runs per case (best counts)")
    args = ap.parse_args(argv)

    import cv2

    from vinet_lightning.config import conf_path

    cv2.setNumThreads(1)  # as in the dataset workers: one core per process
    out: dict = {
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "platform": platform.platform(),
        },
        "load_avg_before": bc.loadavg(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    tmp = Path(tempfile.mkdtemp(prefix="bench_sim_"))
    try:
        cases = [
            ("field_grass", True, "wander"),
            ("field_grass", False, "wander"),
            ("transition", True, "wander"),
            ("field_mulch", False, "excite"),
        ]
        out["record"] = []
        for world, camera, driver in cases:
            r = bench_record(tmp, world, args.duration, camera, driver, args.repeats)
            out["record"].append(r)
            bc.show(f"record {world} {driver} camera {camera}", r)
        parts = bench_parts()
        out["parts"] = parts
        bc.show("parts", parts)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if not args.quick:
        ds = bench_dataset(args.profile, args.workers)
        out["dataset"] = ds
        bc.show("dataset", ds)
    out["load_avg_after"] = bc.loadavg()
    print(f"load average before {out['load_avg_before']}, after {out['load_avg_after']}")
    sim_conf = [conf_path("sim", "terrains.yaml"), conf_path("sim", "robot.yaml")]
    bc.write(args.out, out, args=args, seed=0, data=sim_conf)
    return 0


if __name__ == "__main__":
    sys.exit(main())
