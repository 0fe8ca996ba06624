"""Training throughput of the product's loop: ``Trainer.fit`` of VINetModule (the ``cpu_smoke``
VINet: mobilenetv3_small_050, 128 x 128 patches, 60 x 8 IMU, d = 256; CE + inter CE + eq. (6)
MSE, Adam) over pre-made batches in memory (no data loading), on this CPU. Steady-state
samples per wall second and per CPU second of this process after a warm-up, ``--rounds`` times,
and their medians (the CPU figure is the one to trust on a shared machine).

    python bench/bench_train_throughput.py [--batches 12 --batch-size 32 --rounds 3]

Writes bench/results/train_throughput.json, with the load average before and after.
"""

from __future__ import annotations

import statistics
import sys
import time
import warnings

import lightning.pytorch as pl
import torch

import _common as bc
from vinet_lightning.lit.module import VINetModule
from vinet_lightning.models.config import VINetConfig


def make_batches(n: int, bs: int, cfg: VINetConfig) -> list[dict[str, torch.Tensor]]:
    g = torch.Generator().manual_seed(0)
    out = []
    for i in range(n):
        label = torch.randint(0, cfg.num_classes, (bs,), generator=g)
        image = torch.rand(bs, 3, cfg.patch_size, cfg.patch_size, generator=g)
        imu = torch.randn(bs, cfg.window, cfg.imu_dims, generator=g)
        index = torch.arange(i * bs, (i + 1) * bs)
        out.append(dict(image=image, imu=imu, label=label, semantic=label.clone(), index=index))
    return out


class _Timer(pl.Callback):
    def __init__(self, warmup: int) -> None:
        self.warmup, self.seen = warmup, 0
        self.t0 = self.t1 = self.c0 = self.c1 = 0.0

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx) -> None:
        if batch_idx == self.warmup:
            self.t0, self.c0, self.seen = time.perf_counter(), time.process_time(), 0

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        if batch_idx >= self.warmup:
            self.seen += batch["label"].shape[0]
            self.t1, self.c1 = time.perf_counter(), time.process_time()


def lightning_loop(cfg: VINetConfig, batches: list, warmup: int) -> tuple[float, float]:
    """Samples per wall and per CPU second of ``Trainer.fit`` over ``batches`` (no validation,
    no checkpointing; the module logs its loss terms and accuracy as in training)."""
    torch.manual_seed(0)
    timer = _Timer(warmup)
    quiet = dict(logger=False, enable_checkpointing=False, enable_progress_bar=False)
    quiet.update(enable_model_summary=False, limit_val_batches=0, num_sanity_val_steps=0)
    trainer = pl.Trainer(max_epochs=1, accelerator="cpu", devices=1, callbacks=[timer], **quiet)
    loader = torch.utils.data.DataLoader(batches, batch_size=None, shuffle=False)
    trainer.fit(VINetModule(cfg), train_dataloaders=loader)
    return timer.seen / (timer.t1 - timer.t0), timer.seen / (timer.c1 - timer.c0)


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, bc.RESULTS / "train_throughput.json")
    ap.add_argument("--batches", type=int, default=12)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--backbone", default="mobilenetv3_small_050")
    a = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    cfg = VINetConfig(backbone=a.backbone)
    batches = make_batches(a.batches, a.batch_size, cfg)
    load0, runs = bc.loadavg(), []
    for r in range(a.rounds):
        runs.append(lightning_loop(cfg, batches, a.warmup))
        print(f"round {r}: {runs[-1][0]:.1f} samples/s ({runs[-1][1]:.1f}/CPU s)")
    res = {
        "command": bc.command(),
        "network": {
            "backbone": a.backbone,
            "patch": cfg.patch_size,
            "imu": [cfg.window, cfg.imu_dims],
        },
        "batch_size": a.batch_size,
        "timed_batches_per_round": a.batches - a.warmup,
        "lightning_samples_per_s": [round(x[0], 2) for x in runs],
        "lightning_samples_per_cpu_s": [round(x[1], 2) for x in runs],
        "median_samples_per_s": round(statistics.median(x[0] for x in runs), 2),
        "median_samples_per_cpu_s": round(statistics.median(x[1] for x in runs), 2),
        "torch_threads": torch.get_num_threads(),
        "loadavg_before_after": [*load0[:1], *bc.loadavg()[:1]],
    }
    bc.show("median", {k: res[k] for k in ("median_samples_per_s", "median_samples_per_cpu_s")})
    bc.write(a.out, res, args=a, seed=0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
