"""VINet against its baselines (IMU-only, image-only, SVM-PCA) on the same data and splits.

For each network: ``fit`` (cls5 experiment + a profile), then ``validate`` and ``test`` of the best
checkpoint, all through ``python -m vinet_lightning``'s CLI (one MLflow run per model, in the
``cls5`` experiment); the SVM-PCA through ``python -m vinet_lightning svm`` on the same datamodule.
Accuracy on known terrains = val split (eq. 7); on unknown terrains = the cls5 test split against
the navigation labels of the label table. Prints a table; writes JSON to
``bench/results/train_baselines.json``.

    python -m vinet_lightning.sweep.analysis baselines --data out/sim_default   # cpu_smoke profile
    python -m vinet_lightning.sweep.analysis baselines --data out/sim_default --profile paper \\
        --models vinet
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

from vinet_lightning.config import conf_path
from vinet_lightning.provenance import write_result

__all__ = ["add_arguments", "run", "run_network"]

MODELS = {
    "vinet": [],
    "imu_only": ["--config", str(conf_path("model", "imu_only.yaml"))],
    "image_only": ["--config", str(conf_path("model", "image_only.yaml"))],
}


def _row(val: dict, test: dict, seconds: float, extra: dict | None = None) -> dict:
    return {
        "val_acc_known": val.get("acc"),
        "val_balanced_acc": val.get("balanced_acc"),
        "test_acc_unknown_nav": test.get("acc_unknown", test.get("acc")),
        "test_balanced_acc": test.get("balanced_acc"),
        "test_per_terrain": test.get("per_terrain"),
        "val_samples": int(sum(val.get("support", []))),
        "test_samples": int(sum(test.get("support", []))),
        "seconds": round(seconds, 1),
        **(extra or {}),
    }


def run_network(name: str, base: list[str], root: Path) -> dict:
    """fit → validate(best) → test(best) of one network; the metrics of the best checkpoint."""
    from vinet_lightning.lit.cli import cli  # after parsing: --help needs no Lightning

    t0 = time.perf_counter()
    args = [*base, *MODELS[name], "--trainer.default_root_dir", str(root / name)]
    fit = cli(["fit", *args])
    best = fit.trainer.checkpoint_callback.best_model_path
    fit_s = time.perf_counter() - t0
    val = cli(["validate", *args, "--ckpt_path", best]).model.val_results
    test = cli(["test", *args, "--ckpt_path", best]).model.test_results
    net = fit.model.net_config
    extra = {
        "fit_seconds": round(fit_s, 1),
        "epochs": fit.trainer.current_epoch,
        "backbone": net.backbone if net.uses_image else None,
        "pretrained": net.pretrained if net.uses_image else None,
        "imu_dims": net.imu_dims if net.uses_imu else None,
        "train_samples": len(fit.datamodule.split_rows["train"])
        if hasattr(fit.datamodule, "split_rows")
        else None,
        "best_checkpoint": best,
    }
    return _row(val, test, time.perf_counter() - t0, extra)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The flags of ``baselines`` (any other argument goes to the training CLI)."""
    ap.add_argument("--data", default="out/sim_default", help="folder of the simulated logs")
    ap.add_argument("--profile", default="cpu_smoke", help="conf/profile/<name>.yaml")
    ap.add_argument("--models", default="vinet,imu_only,image_only,svm_pca")
    ap.add_argument("--root", default="runs/baselines", help="run folders (checkpoints, figures)")
    ap.add_argument("--out", default="bench/results/train_baselines.json")


def run(a: argparse.Namespace) -> int:
    """Train and score every model of ``--models``; print the table and write the JSON.
    ``a.extra``: the arguments the parser did not know, passed to the CLI (e.g.
    ``--trainer.max_epochs=8``)."""
    os.environ.setdefault("JSONARGPARSE_DEPRECATION_WARNINGS", "off")
    import torch  # after parsing: --help needs no torch

    from vinet_lightning.lit.mlflow_logging import git_commit
    from vinet_lightning.lit.svm_run import run_svm

    torch.set_num_threads(max(1, min(os.cpu_count() or 1, torch.get_num_threads())))
    base = [
        "--config",
        str(conf_path("experiment", "cls5.yaml")),
        "--config",
        str(conf_path("profile", f"{a.profile}.yaml")),
        "--data.init_args.sources",
        a.data,
        "--trainer.enable_progress_bar",
        "false",
        *a.extra,
    ]
    results: dict[str, dict] = {}
    for name in a.models.split(","):
        if name == "svm_pca":
            t0 = time.perf_counter()
            res = run_svm(base)
            results[name] = _row(res["val"], res["test"], time.perf_counter() - t0)
        else:
            results[name] = run_network(name, base, Path(a.root))
        print(
            f"== {name}: {json.dumps({k: v for k, v in results[name].items() if k != 'test_per_terrain'})}"
        )
    print(f"\n{'model':<12}{'known (val) acc':>17}{'unknown (test, nav) acc':>26}{'time s':>9}")
    for name, r in results.items():
        print(
            f"{name:<12}{r['val_acc_known']:>17.4f}{r['test_acc_unknown_nav']:>26.4f}{r['seconds']:>9.1f}"
        )
    write_result(
        a.out,
        {
            "command": " ".join([Path(sys.executable).name, *sys.argv]),
            "data": a.data,
            "profile": a.profile,
            "overrides": a.extra,
            "git_commit": git_commit(),
            "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
            f"torch threads {torch.get_num_threads()}",
            "results": results,
        },
        args=a,
        data=a.data,
    )
    print(f"wrote {a.out}")
    return 0
