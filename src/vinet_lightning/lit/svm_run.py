"""`python -m vinet_lightning svm --config ...`: the SVM-PCA baseline on the same data, metrics, MLflow."""

from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from vinet_lightning.errors import UserError
from vinet_lightning.lit.metrics import (
    confusion_matrix,
    save_confusion_png,
    summarize_confusion,
    test_summary,
)
from vinet_lightning.lit.mlflow_logging import git_commit, log_artifact, publish_test_artifacts
from vinet_lightning.lit.nav_metrics import nav_test_metrics
from vinet_lightning.models.svm_pca import SVMPCAConfig, build_svm_pca, imu_window_features

__all__ = ["collect_windows", "evaluate_svm", "run_svm"]


def collect_windows(loader: Any, desc: str) -> dict[str, np.ndarray]:
    """IMU windows, labels and semantic indices of every batch of ``loader`` (numpy)."""
    parts: dict[str, list[np.ndarray]] = {"imu": [], "label": [], "semantic": []}
    for batch in tqdm(loader, desc=desc, leave=False):
        for key in parts:
            parts[key].append(batch[key].cpu().numpy())
    if not parts["label"]:
        raise UserError(f"data: the {desc} split is empty; the SVM baseline has nothing to use")
    return {k: np.concatenate(v) for k, v in parts.items()}


def evaluate_svm(
    train: dict[str, np.ndarray],
    splits: dict[str, dict[str, np.ndarray]],
    class_names: list[str],
    terrain_names: list[str],
    cfg: SVMPCAConfig,
    evidence: dict | None = None,
) -> dict[str, dict]:
    """Fit on ``train`` and report each split with the metrics VINetModule logs; the test
    split also with the majority baseline and (given the label table's eq. (1) ``evidence``)
    the navigation regret (lit/nav_metrics.py), under ``nav``."""
    model = build_svm_pca(cfg).fit(imu_window_features(train["imu"], cfg.fft_bands), train["label"])
    n, k = len(class_names), len(terrain_names)
    out: dict[str, dict] = {}
    for name, data in splits.items():
        pred = model.predict(imu_window_features(data["imu"], cfg.fft_bands))
        cm = confusion_matrix(pred, data["label"], n)
        if name == "test":
            sem = confusion_matrix(pred, data["semantic"], k, n)
            hits = np.zeros((k, 2), dtype=np.int64)
            np.add.at(hits[:, 0], data["semantic"], (pred == data["label"]).astype(np.int64))
            np.add.at(hits[:, 1], data["semantic"], 1)
            out[name] = {**test_summary(cm, sem, hits, class_names, terrain_names), "hits": hits}
            out[name]["nav"] = nav_test_metrics(cm, sem, class_names, terrain_names, evidence or {})
        else:
            out[name] = {**summarize_confusion(cm), "confusion": cm.tolist()}
    return out


def _metrics(stage: str, res: dict, class_names: list[str]) -> dict[str, float]:
    m = {f"{stage}/acc": res["acc"], f"{stage}/balanced_acc": res["balanced_acc"]}
    for name, v in zip(class_names, res["per_class"]):
        if not np.isnan(v):
            m[f"{stage}/acc/{name}"] = v
    for t, v in res.get("per_terrain", {}).items():
        m[f"{stage}/acc_terrain/{t}"] = v
    for key in ("acc_unknown", "acc_known"):
        if key in res:
            m[f"{stage}/{key}"] = res[key]
    for key, v in res.get("nav", {}).items():  # majority baseline, regret (as VINetModule)
        m[f"{stage}/{key}"] = float(v)
    return m


def run_svm(args: list[str]) -> dict[str, dict]:
    """Parse the same configs as ``fit``, train the SVM-PCA on the train split's IMU windows,
    evaluate val and test, log to the same MLflow experiment (run ``<exp>-svm_pca-...``)."""
    from vinet_lightning.lit.cli import VINetCLI, cli

    class SVMCLI(VINetCLI):
        model_label = "svm_pca"

        def add_arguments_to_parser(self, parser: Any) -> None:
            parser.add_class_arguments(SVMPCAConfig, "svm")

    torch.set_num_threads(max(1, min(2, torch.get_num_threads())))
    c = cli(args, run=False, cli_class=SVMCLI)
    cfg = SVMPCAConfig(**c.config["svm"].as_dict())
    dm, trainer = c.datamodule, c.trainer
    dm.prepare_data()
    dm.setup("fit")
    dm.setup("test")
    class_names = list(dm.class_names)
    terrain_names = list(getattr(dm, "terrain_names", class_names))
    t0 = time.perf_counter()
    train = collect_windows(dm.train_dataloader(), "train")
    splits = {"val": collect_windows(dm.val_dataloader(), "val")}
    splits["test"] = collect_windows(dm.test_dataloader(), "test")
    table = getattr(dm, "_table", None)  # its label table: eq. (1) evidence for the regret
    evidence = dict(getattr(table, "evidence", None) or {})
    results = evaluate_svm(train, splits, class_names, terrain_names, cfg, evidence)
    logger = trainer.logger
    out_dir = Path(trainer.default_root_dir) / "svm_pca"
    out_dir.mkdir(parents=True, exist_ok=True)
    if logger is not None:
        logger.log_hyperparams({"model": "svm_pca", **asdict(cfg), "imu_channels": dm.imu_channels})
        metrics = {}
        for stage, res in results.items():
            metrics.update(_metrics(stage, res, class_names))
        logger.log_metrics(metrics, step=0)
        from lightning.pytorch.loggers import MLFlowLogger

        if isinstance(logger, MLFlowLogger):
            client, run = logger.experiment, logger.run_id
            client.set_tag(run, "git_commit", git_commit())
            client.set_tag(run, "data_fingerprint", str(getattr(dm, "fingerprint", "unknown")))
            client.set_tag(run, "label_table", str(getattr(dm, "label_table", "unknown")))
        path = save_confusion_png(
            out_dir / "val_confusion.png",
            results["val"]["confusion"],
            class_names,
            class_names,
            "SVM-PCA val (known terrains)",
        )
        log_artifact(logger, path, "figures")
        test = {k: v for k, v in results["test"].items() if k not in ("hits", "nav")}
        publish_test_artifacts(logger, out_dir, test, results["test"]["hits"])
        logger.finalize("success")
    val, test = results["val"], results["test"]
    line = f"svm_pca: val acc {val['acc']:.4f} (balanced {val['balanced_acc']:.4f}); "
    line += f"test acc {test['acc']:.4f} (balanced {test['balanced_acc']:.4f})"
    if "acc_unknown" in test:
        line += f", unknown terrains {test['acc_unknown']:.4f}"
    if "majority_baseline" in test.get("nav", {}):
        line += f" (majority {test['nav']['majority_baseline']:.4f})"
    print(f"{line}  [{time.perf_counter() - t0:.1f} s]")
    return results
