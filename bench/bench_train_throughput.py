"""Training throughput: the Lightning loop (VINetModule + Trainer) against a bare PyTorch loop.

Same network (the ``cpu_smoke`` VINet: mobilenetv3_small_050, 128 x 128 patches, 60 x 8 IMU, d = 256),
same loss (CE + inter CE + eq. (6) MSE), same Adam, same pre-made batches in memory (no data
loading in either), on this CPU. Steady-state samples/s after a warm-up, the two loops alternated
``--rounds`` times (order swapped each round); the median of each is compared (ratio =
Lightning / bare; aim >= 0.95), per wall second and per CPU second of this process (the CPU
figure is the one to trust on a shared machine: other processes' load barely moves it).

    python bench/bench_train_throughput.py [--batches 12 --batch-size 32 --rounds 3]

Writes bench/results/train_throughput.json. Other processes on the CPU slow both loops alike;
the load average is recorded.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import lightning.pytorch as pl
import torch

from vinet_lightning.lit.losses import LossConfig, vinet_loss
from vinet_lightning.lit.module import VINetModule
from vinet_lightning.models.config import VINetConfig
from vinet_lightning.provenance import write_result

RESULTS = Path(__file__).resolve().parent / "results" / "train_throughput.json"


def make_batches(n: int, bs: int, cfg: VINetConfig) -> list[dict[str, torch.Tensor]]:
    g = torch.Generator().manual_seed(0)
    out = []
    for i in range(n):
        label = torch.randint(0, cfg.num_classes, (bs,), generator=g)
        out.append(
            {
                "image": torch.rand(bs, 3, cfg.patch_size, cfg.patch_size, generator=g),
                "imu": torch.randn(bs, cfg.window, cfg.imu_dims, generator=g),
                "label": label,
                "semantic": label.clone(),
                "index": torch.arange(i * bs, (i + 1) * bs),
            }
        )
    return out


def bare_loop(cfg: VINetConfig, batches: list, warmup: int) -> tuple[float, float]:
    """Samples per wall second and per CPU second of a hand-written loop over ``batches``
    (after ``warmup`` batches)."""
    torch.manual_seed(0)
    module = VINetModule(cfg)  # same parameters/initialisation as the Lightning run
    net, loss_cfg = module.net, LossConfig()
    net.train()
    opt = torch.optim.Adam([p for p in net.parameters() if p.requires_grad], lr=3e-4)
    t0, c0, seen = 0.0, 0.0, 0
    for i, batch in enumerate(batches):
        if i == warmup:
            t0, c0, seen = time.perf_counter(), time.process_time(), 0
        opt.zero_grad(set_to_none=True)
        out = net.forward_all(batch["image"], batch["imu"])
        loss = vinet_loss(out, batch["label"], loss_cfg)["loss"]
        loss.backward()
        opt.step()
        seen += batch["label"].shape[0]
    return seen / (time.perf_counter() - t0), seen / (time.process_time() - c0)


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
    """Samples per wall and per CPU second of ``Trainer.fit`` over the same batches (no
    validation, no checkpointing; the module logs its loss terms and accuracy as in training)."""
    torch.manual_seed(0)
    module = VINetModule(cfg)
    timer = _Timer(warmup)
    trainer = pl.Trainer(
        max_epochs=1,
        accelerator="cpu",
        devices=1,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        limit_val_batches=0,
        num_sanity_val_steps=0,
        callbacks=[timer],
    )
    loader = torch.utils.data.DataLoader(batches, batch_size=None, shuffle=False)
    trainer.fit(module, train_dataloaders=loader)
    return timer.seen / (timer.t1 - timer.t0), timer.seen / (timer.c1 - timer.c0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batches", type=int, default=12)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--backbone", default="mobilenetv3_small_050")
    ap.add_argument("--out", default=str(RESULTS))
    a = ap.parse_args(argv)
    import warnings

    warnings.filterwarnings("ignore")
    cfg = VINetConfig(backbone=a.backbone)
    batches = make_batches(a.batches, a.batch_size, cfg)
    load0 = os.getloadavg()
    bare, lit = [], []
    for r in range(a.rounds):
        # alternate which loop goes first, so warm caches favour neither
        order = [("bare", bare_loop, bare), ("lightning", lightning_loop, lit)]
        for _name, fn, acc in order if r % 2 == 0 else order[::-1]:
            acc.append(fn(cfg, batches, a.warmup))
        print(
            f"round {r}: bare {bare[-1][0]:.1f} samples/s ({bare[-1][1]:.1f}/CPU s), "
            f"lightning {lit[-1][0]:.1f} samples/s ({lit[-1][1]:.1f}/CPU s)"
        )
    b, l_ = statistics.median(x[0] for x in bare), statistics.median(x[0] for x in lit)
    bc, lc = statistics.median(x[1] for x in bare), statistics.median(x[1] for x in lit)
    res = {
        "command": " ".join(["python", *sys.argv]),
        "network": {
            "backbone": a.backbone,
            "patch": cfg.patch_size,
            "imu": [cfg.window, cfg.imu_dims],
        },
        "batch_size": a.batch_size,
        "timed_batches_per_round": a.batches - a.warmup,
        "bare_samples_per_s": [round(x[0], 2) for x in bare],
        "lightning_samples_per_s": [round(x[0], 2) for x in lit],
        "bare_samples_per_cpu_s": [round(x[1], 2) for x in bare],
        "lightning_samples_per_cpu_s": [round(x[1], 2) for x in lit],
        "ratio_lightning_over_bare_wall": round(l_ / b, 4),
        "ratio_lightning_over_bare_cpu": round(lc / bc, 4),
        "torch_threads": torch.get_num_threads(),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs",
        "loadavg_before_after": [round(x, 2) for x in (*load0[:1], *os.getloadavg()[:1])],
    }
    print(json.dumps(res, indent=1))
    write_result(a.out, res, args=a, seed=0)
    print(f"ratio lightning/bare = {l_ / b:.3f} wall, {lc / bc:.3f} CPU time  (wrote {a.out})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
