"""Cached loading speed: samples per second through the DataLoader, 0 and 2 workers.

Builds (or reuses) the cache of a dataset, sets up VINetDataModule (cls5, batch 128, 8 IMU
channels) and times full passes over the training split, after one warm-up pass (page cache,
worker start). Issue 3 aims at >= 20,000 samples/s so that a GPU never waits on data.

    python bench/bench_data_loading.py out/sim_default

Prints the figures and writes bench/results/data_loading.json.
"""

from __future__ import annotations

import os
import sys
import time

import _common as bc


def _rate(dm, workers: int, min_samples: int) -> dict:
    import torch

    dm.num_workers = workers
    loader = dm.train_dataloader()  # what training gets: VINetLoader, shuffled batches
    for _ in loader:  # warm-up pass
        pass
    n, t0 = 0, time.perf_counter()
    while n < min_samples:
        for b in loader:
            n += len(b["label"])
            assert b["image"].shape[1:] == (3, dm.prep.patch.size_px, dm.prep.patch.size_px)
            assert b["image"].dtype == torch.uint8  # converted on the training device
    dt = time.perf_counter() - t0
    return {
        "workers": workers,
        "samples": n,
        "seconds": round(dt, 3),
        "samples_per_s": round(n / dt, 1),
    }


def main() -> int:
    ap = bc.parser(__doc__, "bench/results/data_loading.json")
    ap.add_argument("dataset", nargs="?", default="out/sim_default")
    ap.add_argument("--batch-size", type=int, default=128)
    ap.add_argument("--min-samples", type=int, default=40_000, help="samples timed per setting")
    ap.add_argument("--workers", type=int, nargs="+", default=[0, 2])
    args = ap.parse_args()

    import torch

    from vinet_lightning.data.datamodule import VINetDataModule

    torch.set_num_threads(1)
    dm = VINetDataModule(args.dataset, split="cls5", batch_size=args.batch_size, num_workers=0)
    dm.setup("fit")
    n_train = len(dm.split_rows["train"])
    runs = [_rate(dm, w, args.min_samples) for w in args.workers]
    res = {
        "dataset": args.dataset,
        "train_samples": n_train,
        "batch_size": args.batch_size,
        "cpu_count": os.cpu_count(),
        "load_avg_1min": os.getloadavg()[0],
        "runs": runs,
        "aim_samples_per_s": 20_000,
        "command": bc.command(),
    }
    print(f"{args.dataset}: {n_train} training samples, batch {args.batch_size}")
    for r in runs:
        bc.show(f"  {r['workers']} workers", r)
    bc.write(args.out, res, args=args, seed=0, data=dm.cache)
    return 0


if __name__ == "__main__":
    sys.exit(main())
