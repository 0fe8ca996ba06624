"""Can the 30 Hz-resampled IMU tell the simulated terrains apart? (SIM-NOTES: terrains must
differ below 15 Hz at driving speeds.)

Per terrain, a wandering drive (0.2-0.6 m/s) is simulated for two seeds; the IMU is resampled
to 30 Hz with data/'s anti-aliased resampler and cut into 2 s windows (60 samples, as VINet's
IMU branch sees them). Printed: the rms per channel below 12 Hz and above 15 Hz, and the
accuracy of a nearest-centroid classifier on the log-std of the six channels (trained on seed 1,
tested on seed 2) over the 5 known terrains and over all 12, at 30 Hz and at the native 200 Hz.

    python -m vinet_lightning.sweep.analysis imu-bands [--seconds 60]

Writes bench/results/bench_sim_imu_bands.json.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from vinet_lightning.config import conf_path
from vinet_lightning.provenance import write_result

__all__ = ["add_arguments", "band_rms", "features", "nearest_centroid", "run", "windows"]

#: relative to the working directory (the repository root), as every other result path
RESULTS = Path("bench") / "results" / "bench_sim_imu_bands.json"
CHANNELS = ("ax", "ay", "az", "gx", "gy", "gz")


def simulate(terrain: str, seed: int, seconds: float):
    """IMU times (N,), values (N, 6) and the mean |v| of a wandering drive on a field."""
    from vinet_lightning.sim.drivers import WanderDriver  # after parsing: the simulator
    from vinet_lightning.sim.imu import make_profiles, simulate_imu
    from vinet_lightning.sim.simulator import HISTORY_FIELDS, Simulator

    sim = Simulator(terrain, seed=seed, camera=False)
    ro = sim.run(WanderDriver(sim.robot, sim.world.bounds, seed=seed), seconds, keep_history=True)
    hist = {k: ro.history[:, i] for i, k in enumerate(HISTORY_FIELDS)}
    profiles = make_profiles(sim.world, sim.robot, sim.rngs["profile"])
    imu = simulate_imu(hist, sim.world, sim.robot, profiles, sim.rngs["imu"])
    return imu.t, np.c_[imu.accel, imu.gyro], float(np.abs(ro.twist[:, 0]).mean())


def windows(t: np.ndarray, x: np.ndarray, rate: float, length: int = 60) -> np.ndarray:
    """(M, length, 6) windows at ``rate`` Hz, one per second (data/'s resampler)."""
    from vinet_lightning.preprocess.resample import ImuResampler  # scipy.signal: 3 s to import

    rs = ImuResampler(t, x, rate, 0.1)
    starts = np.arange(2.0, t[-1] - length / rate - 0.1, 1.0)
    w, ok = rs.sample(starts[:, None] + np.arange(length) / rate)
    return w[ok]


def features(w: np.ndarray) -> np.ndarray:
    """log std per channel of each window: (M, 6)."""
    return np.log((w - w.mean(1, keepdims=True)).std(1) + 1e-6)


def band_rms(x: np.ndarray, rate: float, lo: float, hi: float) -> np.ndarray:
    """rms per channel of the content between lo and hi Hz (Welch PSD)."""
    from scipy import signal

    f, p = signal.welch(x - x.mean(0), fs=rate, nperseg=512, axis=0)
    keep = (f >= lo) & (f < hi)
    return np.sqrt(p[keep].sum(0) * (f[1] - f[0]))


def nearest_centroid(train: dict, test: dict, names: list[str]) -> tuple[float, dict]:
    """Mean per-class accuracy and, per class, the classes it is mistaken for."""
    cents = {t: train[t].mean(0) for t in names}
    sd = np.concatenate([train[t] for t in names]).std(0)
    acc, confused = {}, {}
    for t in names:
        x = test[t]
        d = np.stack([np.linalg.norm((x - cents[k]) / sd, axis=1) for k in names], 1)
        pred = np.asarray(names)[d.argmin(1)]
        acc[t] = round(float((pred == t).mean()), 3)
        vals, cnt = np.unique(pred[pred != t], return_counts=True)
        confused[t] = {str(v): int(c) for v, c in zip(vals, cnt) if c >= 0.1 * len(pred)}
    return round(float(np.mean(list(acc.values()))), 3), {"per_class": acc, "confused": confused}


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The flags of ``imu-bands``."""
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per drive")
    ap.add_argument("--out", default=str(RESULTS), help="JSON output")


def run(args: argparse.Namespace) -> int:
    """Simulate every terrain twice, print the bands and the classifier; write the JSON."""
    from vinet_lightning.sim.terrain import load_terrains
    from vinet_lightning.terrains import default_catalog

    t0 = time.perf_counter()
    names = list(load_terrains())
    feats: dict[float, dict[int, dict[str, np.ndarray]]] = {
        30.0: {1: {}, 2: {}},
        200.0: {1: {}, 2: {}},
    }
    bands = {}
    print(f"{'terrain':17s} {'|v|':>5s}  rms < 12 Hz: " + " ".join(f"{c:>6s}" for c in CHANNELS)
          + "   rms 15-100 Hz: az, gy")  # fmt: skip
    for name in names:
        for seed in (1, 2):
            t, x, speed = simulate(name, seed, args.seconds)
            for rate in feats:
                feats[rate][seed][name] = features(windows(t, x, rate))
            if seed == 1:
                low, high = (
                    band_rms(x[400:], 200.0, 0.5, 12.0),
                    band_rms(x[400:], 200.0, 15.0, 100.0),
                )
                bands[name] = {
                    "mean_speed": round(speed, 3),
                    "rms_below_12hz": dict(zip(CHANNELS, np.round(low, 5).tolist())),
                    "rms_15_100hz": dict(zip(CHANNELS, np.round(high, 5).tolist())),
                }
                print(f"{name:17s} {speed:5.2f}  " + " ".join(f"{v:6.4f}" for v in low)
                      + f"   {high[2]:.4f} {high[4]:.4f}")  # fmt: skip
    out = {"seconds_per_drive": args.seconds, "bands": bands, "classifier": {}}
    for label, subset in (("known", list(default_catalog().known)), ("all", names)):
        for rate in feats:
            acc, detail = nearest_centroid(feats[rate][1], feats[rate][2], subset)
            out["classifier"][f"{label}_{rate:.0f}hz"] = {
                "accuracy": acc,
                "chance": round(1 / len(subset), 3),
                **detail,
            }
            print(
                f"nearest centroid, {label} ({len(subset)}), IMU at {rate:.0f} Hz: {acc:.3f} "
                f"(chance {1 / len(subset):.3f}); confused: "
                + ", ".join(f"{k}->{'/'.join(v)}" for k, v in detail["confused"].items() if v)
            )
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    sim_conf = [conf_path("sim", "terrains.yaml"), conf_path("sim", "robot.yaml")]
    write_result(args.out, out, args=args, seed=[1, 2], data=sim_conf)
    print(f"wrote {args.out} ({out['wall_s']} s)")
    return 0
