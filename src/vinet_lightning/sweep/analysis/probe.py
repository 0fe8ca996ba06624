"""Training-free check of the coupling conditions: can the look or the IMU say how an unknown
terrain drives, before any network is trained?

Per condition (authored, permuted, material rho 0 / 0.5 / 1; every terrain's appearance varied
per log), each classified terrain of the catalog is driven by the wander driver for a few logs.
Features: frozen EfficientNet-Lite0 (ImageNet weights, global-average-pooled) of camera patches
(the centre of the lower image half, resized to 128 px), and simple IMU statistics of 2 s windows
(std and mean |first difference| of the 6 IMU channels, the slope of yaw rate on the PWM
difference). The known terrains' features give one centroid per navigation class; each unknown
terrain's samples go to the nearest centroid (z-scored with the known terrains' statistics) and
are scored against the simulator's own eq. (1) labels (authored terrains: conf/labels/sim_eq1.yaml;
material terrains m_*: --labels-material). The majority-class baseline of the same unknown
samples is printed beside each accuracy.

    python -m vinet_lightning.sweep.analysis coupling-probe --out sweeps/results/coupling_probe/probe.json
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from vinet_lightning.data.labels import load_label_table
from vinet_lightning.provenance import write_result
from vinet_lightning.terrains import load_catalog

__all__ = ["add_arguments", "lite0", "nearest_centroid", "patches", "run"]

CONDITIONS = {
    "authored": ("authored", 1.0, "paper", "sim_eq1"),
    "permuted": ("permuted", 1.0, "paper", "sim_eq1"),
    "material_rho0": ("material", 0.0, "paper_material", None),
    "material_rho0.5": ("material", 0.5, "paper_material", None),
    "material_rho1": ("material", 1.0, "paper_material", None),
}


def _imu_features(imu, ro, window_s: float) -> np.ndarray:
    t, acc, gyr = imu.t, imu.accel, imu.gyro
    feats = []
    dpwm = np.interp(t, ro.t, ro.pwm[:, 1] - ro.pwm[:, 0])
    for t0 in np.arange(t[0] + 1.0, t[-1] - window_s, window_s):
        m = (t >= t0) & (t < t0 + window_s)
        x = np.c_[acc[m], gyr[m]]
        d = dpwm[m]
        slope = float(np.polyfit(d, gyr[m, 2], 1)[0]) if np.ptp(d) > 0.05 else 0.0
        feats.append(np.r_[x.std(0), np.abs(np.diff(x, axis=0)).mean(0), slope])
    return np.asarray(feats)


def patches(sim, world, robot, ro, n: int) -> np.ndarray:
    """``n`` camera patches of a run: the centre of the lower image half, resized to 128 px."""
    import cv2

    from vinet_lightning.sim.camera import GroundRenderer

    rend = GroundRenderer(
        world, robot, sim.rngs["texture"], sim.rngs["lighting"], sim.rngs["camera"]
    )
    h = ro.history
    idx = np.linspace(len(h) * 0.1, len(h) - 1, n).astype(int)
    out = []
    for i in idx:
        t, x, y, yaw, v = h[i, 0], h[i, 1], h[i, 2], h[i, 3], h[i, 4]
        img = rend.render(t, x, y, yaw, v)
        hh, ww = img.shape[:2]
        s = hh // 2
        crop = img[hh - s :, (ww - s) // 2 : (ww + s) // 2]
        out.append(cv2.resize(crop, (128, 128), interpolation=cv2.INTER_AREA))
    return np.asarray(out)


def lite0():
    """Frozen EfficientNet-Lite0 (ImageNet weights): patches (N, H, W, 3) -> pooled features."""
    import torch  # after parsing: --help needs no torch

    from vinet_lightning.models.backbone import create_backbone

    net = create_backbone("efficientnet_lite0", "lite0_pypi").eval()
    mean = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
    std = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)

    def feats(patches: np.ndarray) -> np.ndarray:
        x = torch.from_numpy(patches).permute(0, 3, 1, 2).float() / 255.0
        with torch.no_grad():
            f = net.forward_features((x - mean) / std)
        return f.mean((2, 3)).numpy()

    return feats


def nearest_centroid(
    train: dict, test: dict, labels: dict, classes: list[str], metric: str = "euclidean"
) -> dict:
    """``euclidean``: z-scored features, Euclidean distance; ``cosine``: features centred on the
    known terrains' mean and scaled to unit length, centroids likewise (largest dot product)."""
    xs = np.concatenate([train[c] for c in classes])
    mu, sd = xs.mean(0), xs.std(0) + 1e-6
    if metric == "cosine":
        sd = np.ones_like(sd)

    def unit(z):
        return z / (np.linalg.norm(z, axis=-1, keepdims=True) + 1e-9) if metric == "cosine" else z

    cents = unit(np.stack([unit((train[c] - mu) / sd).mean(0) for c in classes]))
    hits = n = 0
    per, truth = {}, []
    for t, x in test.items():
        z = unit((x - mu) / sd)
        pred = np.argmin(((z[:, None, :] - cents[None]) ** 2).sum(-1), axis=1)
        y = classes.index(labels[t])
        per[t] = {
            "label": labels[t],
            "acc": float(np.mean(pred == y)),
            "predicted": {classes[k]: int(np.sum(pred == k)) for k in set(pred.tolist())},
        }
        hits += int(np.sum(pred == y))
        n += len(pred)
        truth += [y] * len(pred)
    counts = np.bincount(truth, minlength=len(classes))
    return {"acc": hits / n, "majority": float(counts.max() / n), "samples": n, "per_terrain": per}


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The flags of ``coupling-probe``."""
    ap.add_argument("--conditions", nargs="+", default=list(CONDITIONS), choices=list(CONDITIONS))
    ap.add_argument("--logs", type=int, default=3, help="logs per terrain")
    ap.add_argument("--duration", type=float, default=12.0, help="seconds per log")
    ap.add_argument("--frames", type=int, default=10, help="camera patches per log")
    ap.add_argument("--window", type=float, default=2.0, help="IMU window (s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--metric",
        choices=["euclidean", "cosine"],
        default="euclidean",
        help="nearest-centroid distance (see nearest_centroid)",
    )
    ap.add_argument(
        "--labels-material",
        default="sim_eq1_material",
        help="eq. (1) table of the material terrains (nav label on paper_material)",
    )
    ap.add_argument("--out", default="sweeps/results/coupling_probe/probe.json")


def run(args: argparse.Namespace) -> int:
    """Drive, render and featurise every condition; score the nearest centroids; write."""
    # after parsing: the simulator and torch take seconds to import, --help needs neither
    from vinet_lightning.sim.dataset import LogSpec, log_terrains
    from vinet_lightning.sim.imu import make_profiles, simulate_imu
    from vinet_lightning.sim.recorder import make_driver
    from vinet_lightning.sim.robot import load_robot
    from vinet_lightning.sim.simulator import HISTORY_FIELDS, Simulator
    from vinet_lightning.sim.world import load_world

    t0 = time.perf_counter()
    robot, features = load_robot(), lite0()
    imu_cache: dict[tuple[str, int], np.ndarray] = {}
    results = {}
    print(f"{'condition':<16} {'features':<8} {'unknown acc':>11} {'majority':>9} {'known acc':>9}")
    for cond in args.conditions:
        coupling, rho, cat_name, table = CONDITIONS[cond]
        cat = load_catalog(cat_name)
        labels = load_label_table(table or args.labels_material)
        pool = tuple(cat.classified)
        img: dict[str, list] = {t: [] for t in pool}
        imu: dict[str, list] = {t: [] for t in pool}
        for ti, terrain in enumerate(pool):
            for k in range(args.logs):
                seed = args.seed + 1000 * k + ti
                spec = LogSpec(
                    f"{terrain}_{k}",
                    f"field_{terrain}",
                    "perception",
                    seed,
                    args.duration,
                    "wander",
                    True,
                    True,
                    coupling,
                    rho,
                    "per_log",
                    args.seed,
                    pool,
                )
                world = load_world(spec.world, terrains=log_terrains(spec))
                sim = Simulator(world, robot=robot, seed=seed)
                ro = sim.run(
                    make_driver("wander", robot, world, seed), args.duration, keep_history=True
                )
                img[terrain].append(features(patches(sim, world, robot, ro, args.frames)))
                key = (terrain, seed)
                if key not in imu_cache:  # the IMU does not depend on the look
                    hist = {f: ro.history[:, i] for i, f in enumerate(HISTORY_FIELDS)}
                    data = simulate_imu(
                        hist,
                        world,
                        robot,
                        make_profiles(world, robot, sim.rngs["profile"]),
                        sim.rngs["imu"],
                    )
                    imu_cache[key] = _imu_features(data, ro, args.window)
                imu[terrain].append(imu_cache[key])
        res = {}
        for name, feats in (("lite0", img), ("imu", imu)):
            known = list(cat.known)
            train = {t: np.concatenate(feats[t]) for t in known}
            test = {t: np.concatenate(feats[t]) for t in cat.unknown}
            r = nearest_centroid(train, test, labels.labels, known, args.metric)
            # known terrains: centroids from all but the last log, tested on the last one
            tr = {t: np.concatenate(feats[t][:-1]) for t in known}
            te = {t: feats[t][-1] for t in known}
            r["known_acc"] = nearest_centroid(tr, te, {t: t for t in known}, known, args.metric)[
                "acc"
            ]
            res[name] = r
            print(
                f"{cond:<16} {name:<8} {r['acc']:>11.3f} {r['majority']:>9.3f} {r['known_acc']:>9.3f}"
            )
        results[cond] = {
            "coupling": coupling,
            "rho": rho,
            "catalog": cat_name,
            "label_table": labels.source_path,
            **res,
        }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    body = {
        "conditions": results,
        "seconds": round(time.perf_counter() - t0, 1),
        "settings": {
            "logs": args.logs,
            "duration_s": args.duration,
            "frames": args.frames,
            "window_s": args.window,
            "appearance": "per_log",
            "metric": args.metric,
        },
    }
    write_result(out, body, args=args, seed=args.seed)
    md = [
        "| condition | features | unknown acc | majority baseline | known acc (held-out log) |",
        "|---|---|---|---|---|",
    ]
    for cond, r in results.items():
        for name in ("lite0", "imu"):
            md.append(
                f"| {cond} | {name} | {r[name]['acc']:.3f} | {r[name]['majority']:.3f} | "
                f"{r[name]['known_acc']:.3f} |"
            )
    out.with_suffix(".md").write_text(
        "# Coupling probe (nearest class centroid, no training)\n\n"
        f"`python -m vinet_lightning.sweep.analysis coupling-probe` ({body['settings']}); unknown terrains scored "
        "against the simulator's eq. (1) labels.\n\n" + "\n".join(md) + "\n"
    )
    print(f"wrote {out} and {out.with_suffix('.md')} ({body['seconds']} s)")
    return 0
