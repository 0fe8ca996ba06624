"""Inference latency, batch 1 (128 x 128 patch + 60 x 8 IMU window): eager against TorchScript,
and the backbone's share of it, for the paper's VINet (EfficientNet-B0) and the cpu_smoke one.

    python bench/bench_train_latency.py [--iters 60 --threads 1]

Median and p90 over ``--iters`` calls after a warm-up, under ``torch.inference_mode``. The
backbone share = median of ``backbone.forward_features`` alone / median of the whole eager model.
Writes bench/results/train_latency.json. Other processes on the CPU inflate every figure; the
load average is recorded.
"""

from __future__ import annotations

import os
import platform
import sys
import warnings

import torch

import _common as bc
from vinet_lightning.models.config import VINetConfig
from vinet_lightning.models.vinet import VINet


def _time(fn, iters: int, warmup: int = 5) -> dict[str, float]:
    with torch.inference_mode():
        return bc.ms(bc.repeat(fn, iters, warmup=warmup), ("median", "p90"), 3)


def bench(backbone: str, iters: int) -> dict:
    torch.manual_seed(0)
    cfg = VINetConfig(backbone=backbone)
    net = VINet(cfg).eval()
    image = torch.rand(1, 3, cfg.patch_size, cfg.patch_size)
    imu = torch.randn(1, cfg.window, cfg.imu_dims)
    scripted = torch.jit.script(net)
    with torch.inference_mode():
        err = float((scripted(image, imu) - net(image, imu)).abs().max())
    bb = net.image_branch.backbone
    x = (image - net.image_branch.mean) / net.image_branch.std
    eager = _time(lambda: net(image, imu), iters)
    script = _time(lambda: scripted(image, imu), iters)
    backbone_t = _time(lambda: bb.forward_features(x), iters)
    imu_t = _time(lambda: net.imu_branch(imu), iters)
    return {
        "backbone": backbone,
        "eager": eager,
        "torchscript": script,
        "speedup_torchscript": round(eager["median_ms"] / script["median_ms"], 3),
        "backbone_forward_features": backbone_t,
        "backbone_share_of_eager": round(backbone_t["median_ms"] / eager["median_ms"], 3),
        "imu_branch": imu_t,
        "max_abs_diff_script_vs_eager": err,
        "parameters": sum(p.numel() for p in net.parameters()),
    }


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, bc.RESULTS / "train_latency.json")
    ap.add_argument("--iters", type=int, default=50)
    ap.add_argument("--threads", type=int, default=1, help="torch intra-op threads (1: steadiest)")
    ap.add_argument("--backbones", default="efficientnet_b0,mobilenetv3_small_050")
    a = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    torch.set_num_threads(a.threads)
    load0 = bc.loadavg()[:1]
    rows = [bench(name, a.iters) for name in a.backbones.split(",")]
    for r in rows:  # the timed parts by their medians (ms)
        bc.show(
            r["backbone"], {k: v["median_ms"] if isinstance(v, dict) else v for k, v in r.items()}
        )
    res = {
        "command": bc.command(),
        "input": "batch 1: image 1x3x128x128, imu 1x60x8",
        "torch_threads": a.threads,
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "loadavg_before_after": [*load0, *bc.loadavg()[:1]],
        "results": rows,
    }
    bc.write(a.out, res, args=a, seed=0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
