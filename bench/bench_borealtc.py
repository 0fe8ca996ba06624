"""BorealTC through our pipeline: the IMU branch and SVM-PCA over 5 folds of two protocols.

Protocols (both are the datamodule's ``by_log`` split, grouped and stratified by terrain, with
normalisation statistics from the training logs only):

- ``protocol``: the published one. Logs are the importer's 5 s partitions
  (``data import borealtc --partition-s 5``), so the folds are stratified 5-fold CV over
  partitions and every 1.7 s window (stride 0.1 s) lies inside one partition. Partitions of one
  run fall into train and test, as in the paper (its normalisation also saw test data; ours not).
- ``by_log``: whole runs held out (``data import borealtc`` logs): the accuracy on a new run.

Settings: ``protocol`` (IMU 100 Hz, D = 170 = 1.7 s; conf/data/borealtc.yaml) and ``vinet``
(30 Hz, D = 60; conf/data/borealtc_vinet.yaml). Variants: IMU channels 6 (IMU), 8 (+ wheel
velocities), 10 (+ motor currents). Each (protocol, setting, model, channels, fold) result is a
JSON file under ``OUT/runs/`` (a rerun skips those that exist: resumable); ``report`` writes
``OUT/results.md``, ``OUT/results.json`` and confusion-matrix PNGs.

    python bench/bench_borealtc.py run --protocol protocol by_log --channels 10 8 6 --model imu svm
    python bench/bench_borealtc.py report
    python bench/bench_borealtc.py          # (import) time the import and cache build
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "sweeps" / "results" / "borealtc"
PUBLISHED = {"CNN (paper)": 93.96, "Mamba (paper)": 93.51, "SVM (paper)": 78.04}
PEER = 94.52  # BorealTC's cnn_train.py on this copy, its protocol (pooled)
CLASSES = ("ASPHALT", "FLOORING", "ICE", "SANDY_LOAM", "SNOW")
HPARAMS = (
    "epochs",
    "lr",
    "lr_decay",
    "weight_decay",
    "batch",
    "imu_hidden",
    "attn_dim",
    "shared_dim",
    "label_smoothing",
    "encoder",
    "spectral_frame_s",
    "spectral_hop_s",
    "filters",
    "blocks",
)
PREP = {"protocol": "conf/data/borealtc.yaml", "vinet": "conf/data/borealtc_vinet.yaml"}
ENCODER = {"imu": "attention", "spectral": "spectral"}  # --model -> VINetConfig.imu_encoder


def _datamodule(args: argparse.Namespace, protocol: str, setting: str, channels: int, fold: int):
    from vinet_lightning.data import VINetDataModule

    sources = args.parts if protocol == "protocol" else args.runs
    return VINetDataModule(
        sources=str(sources), terrains="borealtc", split="by_log", topics="borealtc",
        modality="imu", imu_channels=channels, batch_size=args.batch, num_workers=0,
        prep_config=str(ROOT / PREP[setting]), cache_dir=str(args.cache), folds=5, fold=fold,
        val_fraction=args.val_fraction, seed=args.seed, prepare_workers=args.workers,
    )  # fmt: skip


def _confusion(pred: np.ndarray, label: np.ndarray, n: int) -> np.ndarray:
    cm = np.zeros((n, n), dtype=np.int64)
    np.add.at(cm, (label, pred), 1)
    return cm


def _train_imu(args, dm, channels: int, setting: str, encoder: str) -> dict:
    import lightning.pytorch as pl
    import torch

    from vinet_lightning.lit.losses import LossConfig
    from vinet_lightning.lit.module import VINetModule
    from vinet_lightning.models.config import VINetConfig

    pl.seed_everything(args.seed, verbose=False)
    from vinet_lightning.data.settings import load_prep_config

    prep = load_prep_config(ROOT / PREP[setting])  # the setting's rate (Hz) and window D
    rate = prep.imu_rate_hz
    net = VINetConfig(num_classes=len(dm.class_names), modality="imu", imu_dims=channels,
                      window=prep.window, dropout=args.dropout, imu_hidden=args.imu_hidden,
                      attn_dim=args.attn_dim, shared_dim=args.shared_dim,
                      imu_encoder=encoder,
                      spectral_frame=round(args.spectral_frame_s * rate),
                      spectral_hop=round(args.spectral_hop_s * rate),
                      spectral_filters=args.filters, spectral_blocks=args.blocks)  # fmt: skip
    loss = LossConfig(shared_embedding=False, label_smoothing=args.label_smoothing)
    model = VINetModule(net=net, loss=loss, lr=args.lr, lr_decay=args.lr_decay,
                        weight_decay=args.weight_decay)  # fmt: skip
    best = {"acc": -1.0, "state": None, "epoch": -1}

    class KeepBest(pl.Callback):
        def on_validation_end(self, trainer, pl_module) -> None:  # after the module's epoch end
            acc = float(pl_module.val_results.get("acc", -1.0)) if pl_module.val_results else -1
            if not trainer.sanity_checking:
                print(f"  epoch {trainer.current_epoch}: val acc {acc:.4f}", flush=True)
            if not trainer.sanity_checking and acc > best["acc"]:
                best.update(acc=acc, epoch=trainer.current_epoch,
                            state={k: v.clone() for k, v in pl_module.state_dict().items()})  # fmt: skip

    trainer = pl.Trainer(
        max_epochs=args.epochs, accelerator="cpu", devices=1, logger=False,
        enable_checkpointing=False, enable_model_summary=False, num_sanity_val_steps=0,
        enable_progress_bar=args.progress, callbacks=[KeepBest()],
        default_root_dir=str(args.cache / "trainer"),
    )  # fmt: skip
    trainer.fit(model, datamodule=dm)
    if best["state"] is not None:
        model.load_state_dict(best["state"])
    model.eval()
    preds, labels = [], []
    with torch.no_grad():
        for batch in dm.test_dataloader():
            preds.append(model(batch["image"], batch["imu"]).argmax(1).numpy())
            labels.append(batch["label"].numpy())
    return {"pred": np.concatenate(preds), "label": np.concatenate(labels),
            "best_epoch": best["epoch"], "val_acc": best["acc"]}  # fmt: skip


def _svm(dm) -> dict:
    from vinet_lightning.lit.svm_run import collect_windows
    from vinet_lightning.models.svm_pca import SVMPCAConfig, build_svm_pca, imu_window_features

    cfg = SVMPCAConfig()
    train = collect_windows(dm.train_dataloader(), "train")
    test = collect_windows(dm.test_dataloader(), "test")
    model = build_svm_pca(cfg).fit(imu_window_features(train["imu"], cfg.fft_bands), train["label"])
    pred = model.predict(imu_window_features(test["imu"], cfg.fft_bands))
    return {"pred": np.asarray(pred), "label": test["label"], "best_epoch": -1, "val_acc": -1.0}


def cmd_run(args: argparse.Namespace) -> int:
    """Every (protocol, setting, model, channels) cell of the arguments, fold by fold."""
    import itertools

    import torch

    torch.set_num_threads(args.threads)
    for protocol, setting, model, channels in itertools.product(
        args.protocol, args.setting, args.model, args.channels
    ):
        if model == "svm" and channels != max(args.channels):
            continue  # SVM-PCA: one row, on the richest input
        _run_cell(args, protocol, setting, model, channels)
    return 0


def _run_cell(args: argparse.Namespace, protocol: str, setting: str, model: str, channels: int):
    runs_dir = args.out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    for fold in args.folds:
        tag = f"_{args.tag}" if args.tag else ""
        name = f"{protocol}_{setting}_{model}_c{channels}{tag}_f{fold}"
        dest = runs_dir / f"{name}.json"
        if dest.exists() and not args.force:
            print(f"{name}: done already ({dest})")
            continue
        t0 = time.perf_counter()
        dm = _datamodule(args, protocol, setting, channels, fold)
        dm.prepare_data()
        dm.setup("fit")
        t_data = time.perf_counter() - t0
        if model == "svm":
            res = _svm(dm)
        else:
            res = _train_imu(args, dm, channels, setting, ENCODER[model])
        cm = _confusion(res["pred"], res["label"], len(dm.class_names))
        out = {
            "protocol": protocol, "setting": setting, "model": model,
            "channels": channels, "fold": fold, "class_names": list(dm.class_names),
            "tag": args.tag,
            "confusion": cm.tolist(), "acc": float(np.trace(cm) / max(cm.sum(), 1)),
            "test_windows": int(cm.sum()), "train_windows": len(dm.split_rows["train"]),
            "val_windows": len(dm.split_rows["val"]), "best_epoch": res["best_epoch"],
            "val_acc": res["val_acc"],
            "epochs": args.epochs if model in ENCODER else None, "lr": args.lr,
            "lr_decay": args.lr_decay, "weight_decay": args.weight_decay,
            "imu_hidden": args.imu_hidden, "attn_dim": args.attn_dim,
            "shared_dim": args.shared_dim, "label_smoothing": args.label_smoothing,
            "batch": args.batch, "encoder": ENCODER.get(model, ""),
            "spectral_frame_s": args.spectral_frame_s, "spectral_hop_s": args.spectral_hop_s,
            "filters": args.filters, "blocks": args.blocks, "data_s": round(t_data, 1),
            "wall_s": round(time.perf_counter() - t0, 1),
        }  # fmt: skip
        from vinet_lightning.atomic import atomic_write_json

        atomic_write_json(dest, out)
        print(f"{name}: test acc {out['acc']:.4f} on {out['test_windows']} windows, best epoch "
              f"{out['best_epoch']}, {out['wall_s']} s", flush=True)  # fmt: skip


def _pr(cm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    tp = np.diag(cm).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return tp / cm.sum(0), tp / cm.sum(1)


def cmd_report(args: argparse.Namespace) -> int:
    from vinet_lightning.atomic import atomic_write_json, atomic_write_text
    from vinet_lightning.lit.metrics import save_confusion_png

    groups: dict[tuple, list[dict]] = {}
    for f in sorted((args.out / "runs").glob("*.json")):
        r = json.loads(f.read_text())
        key = (r["protocol"], r["setting"], r["model"], r["channels"], r.get("tag", ""))
        groups.setdefault(key, []).append(r)
    rows, table = [], []
    label = {6: "IMU", 8: "IMU + wheel vel.", 10: "IMU + wheel vel. + currents"}
    for key in sorted(groups):
        rs = sorted(groups[key], key=lambda r: r["fold"])
        cm = np.sum([np.asarray(r["confusion"]) for r in rs], axis=0)
        accs = np.array([r["acc"] for r in rs]) * 100
        prec, rec = _pr(cm)
        names = rs[0]["class_names"]
        item = {
            "protocol": key[0], "setting": key[1], "model": key[2], "channels": key[3],
            "tag": key[4], "hparams": {k: rs[0].get(k) for k in HPARAMS},
            "folds": [r["fold"] for r in rs], "fold_acc": accs.round(2).tolist(),
            "mean": float(accs.mean()), "std": float(accs.std(ddof=1)) if len(accs) > 1 else 0.0,
            "pooled": float(np.trace(cm) / cm.sum() * 100), "test_windows": int(cm.sum()),
            "precision": dict(zip(names, (prec * 100).round(2).tolist())),
            "recall": dict(zip(names, (rec * 100).round(2).tolist())),
            "confusion": cm.tolist(), "wall_s": float(sum(r["wall_s"] for r in rs)),
        }  # fmt: skip
        rows.append(item)
        stem = f"confusion_{key[0]}_{key[1]}_{key[2]}_c{key[3]}" + (f"_{key[4]}" if key[4] else "")
        save_confusion_png(args.out / f"{stem}.png", cm, names, names,
                           f"{key[0]}/{key[1]} {key[2]} {key[3]} ch, {len(rs)} folds")  # fmt: skip
        model = {"imu": "IMU branch (attention)", "spectral": "IMU branch (spectral)",
                 "svm": "SVM-PCA"}[key[2]]  # fmt: skip
        if key[4]:
            model += f" ({key[4]})"
        table.append(
            f"| {key[0]} | {key[1]} | {model} | {label[key[3]]} | {len(rs)} | "
            f"{item['mean']:.2f} ± {item['std']:.2f} | {item['pooled']:.2f} | "
            f"{item['test_windows']} | "
            + " / ".join(f"{item['precision'][c]:.1f}" for c in names)
            + " | "
            + " / ".join(f"{item['recall'][c]:.1f}" for c in names)
            + f" | {item['wall_s']:.0f} |"
        )
    head = [
        "# BorealTC through the vinet_lightning pipeline",
        "",
        "Written by `python bench/bench_borealtc.py report` (`make borealtc`). Accuracy in %: "
        "mean ± std over folds, and pooled over all test windows of the folds. Precision and "
        f"recall per class in the order {' / '.join(CLASSES)}. Wall time: training and testing "
        "all folds of the row on a shared 2-core CPU.",
        "",
        "Protocols: `protocol` = the published one (5 s partitions, stratified 5-fold CV over "
        "partitions, windows inside a partition; our normalisation statistics come from the "
        "training folds only); `by_log` = whole runs held out (grouped, stratified 5-fold), the "
        "accuracy to expect on a new run. Settings: `protocol` = IMU 100 Hz, 1.7 s windows "
        "(D = 170), stride 0.1 s, wheel data held; `vinet` = 30 Hz, D = 60 (2 s), stride 0.1 s. "
        "IMU branch (spectral): the spectral encoder (`imu_encoder: spectral`, "
        "models/imu_spectral.py: log amplitude spectra of 0.4 s Hamming frames every 0.2 s per "
        "channel, BN, 2 blocks of 3x3 conv with 32 maps, linear to d = 256), the FC head, CE, "
        "Adam lr 1e-3 decayed 0.85 per epoch, 12 epochs, batch 128. IMU branch (attention): the "
        "paper's encoder (eq. 2-3: attn_dim 64, hidden 32, d = 256, f_s = 5/6), "
        "otherwise the same. Both test the epoch with the best val accuracy; a tagged row names "
        "its change (`paper_lr_24ep`: lr 3e-4, decay 0.95, 24 epochs; `f16e8`: 16 maps, "
        "8 epochs). Every hyper-parameter of a row is in results.json. SVM-PCA: "
        "`models.svm_pca` defaults on the same windows.",
        "",
        "| protocol | setting | model | channels | folds | acc mean ± std | pooled | test windows "
        "| precision | recall | wall s |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    ref = [
        "",
        "## Reference figures",
        "",
        "| source | data | protocol | accuracy |",
        "|---|---|---|---|",
        *[f"| {k} | full release | published | {v:.2f} |" for k, v in PUBLISHED.items()],
        f"| BorealTC `cnn_train.py` (CNN baseline) measured on this copy | this copy | published "
        f"| {PEER:.2f} pooled (fold mean 94.53, std 1.82; 18,056 test windows) |",
        "",
        "This copy lacks four recordings of the release (FLOORING 04 and 06, ICE 01, MIXED), so "
        "the paper's figures are not on the same data; the peer figure is.",
        "",
        "## How our `protocol` differs from the published one",
        "",
        "- Same units: 899 partitions of 5 s (ASPHALT 111, FLOORING 216, ICE 165, SANDY_LOAM 126, "
        "SNOW 281, as the peer's loader counts), dealt into 5 folds stratified by terrain "
        "(the datamodule's `by_log` over one log per partition).",
        "- 10 % of the training partitions are held out for model selection (best epoch by val "
        "accuracy), so a model trains on about 72 % of the data, not 80 %.",
        "- Windows end every 0.1 s inside a partition: about 32 per partition (28,795 in all; the "
        "peer run tested 18,056), IMU linearly interpolated at 100 Hz, wheel data held.",
        "- Normalisation statistics come from the training partitions only (the published "
        "protocol's include test data).",
        "- The spectral rows are closest to the peer's CNN (Hamming spectrograms of 0.4 s frames, "
        "overlap 0.2 s, 3x3 convolutions), but computed inside our IMU branch on the normalised "
        "window, with log compression, batch norm instead of min-max scaling, 12 epochs "
        "instead of early stopping over up to 150, and batch 128 instead of 10. The attention rows "
        "are the paper's IMU branch (attention over time steps, eq. 2-3, then linear layers).",
    ]
    atomic_write_text(args.out / "results.md", "\n".join(head + table + ref) + "\n")
    atomic_write_json(args.out / "results.json", {"rows": rows, "published": PUBLISHED,
                                                   "peer_this_copy": PEER})  # fmt: skip
    print("\n".join(head[-2:] + table))
    return 0


def cmd_import(args: argparse.Namespace) -> int:
    """Time the import of the whole dataset (both layouts) and the cache build of the partitions;
    print the figures and write bench/results/borealtc_import.json."""
    import tempfile

    from vinet_lightning.atomic import atomic_write_json
    from vinet_lightning.data.cache import build_cache
    from vinet_lightning.data.importers.borealtc import import_borealtc
    from vinet_lightning.data.settings import load_prep_config

    if not args.src.is_dir():
        print(f"bench_borealtc: no dataset at {args.src}; nothing to time")
        return 0
    out: dict = {"src": str(args.src)}
    with tempfile.TemporaryDirectory() as tmp:
        res = import_borealtc(args.src, Path(tmp) / "runs", progress=False)
        out["import_runs_s"] = round(res.seconds, 2)
        out["runs"] = res.runs
        res = import_borealtc(args.src, Path(tmp) / "parts", partition_s=5.0, progress=False)
        out["import_partitions_s"] = round(res.seconds, 2)
        out["partitions"] = len(res.written)
        cfg = load_prep_config(ROOT / PREP["protocol"], cache_dir=str(Path(tmp) / "cache"),
                               workers=args.workers)  # fmt: skip
        t0 = time.perf_counter()
        cs = build_cache([str(Path(tmp) / "parts")], cfg, progress=False)
        out["cache_partitions_s"] = round(time.perf_counter() - t0, 2)
        out["windows"] = int(sum(int(e.meta["samples"]) for e in cs.entries))
    for k, v in out.items():
        print(f"{k:>22}: {v}")
    atomic_write_json(ROOT / "bench" / "results" / "borealtc_import.json", out)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = ap.add_subparsers(dest="cmd")
    b = sub.add_parser("import", help="time the import and cache build (the default)")
    b.add_argument("--src", type=Path, default=ROOT.parent / "shared" / "data" / "borealtc")
    b.add_argument("--workers", type=int, default=2)
    r = sub.add_parser("run", help="train and test some folds (resumable)")
    r.add_argument("--protocol", nargs="+", choices=["protocol", "by_log"], default=["protocol"])
    r.add_argument("--setting", nargs="+", choices=["protocol", "vinet"], default=["protocol"])
    r.add_argument("--model", nargs="+", choices=["spectral", "imu", "svm"], default=["spectral"],
                   help="spectral: IMU branch with the spectral encoder; imu: with the paper's "
                   "attention encoder (eq. 2-3); svm: SVM-PCA")  # fmt: skip
    r.add_argument("--channels", nargs="+", type=int, choices=[6, 8, 10], default=[10])
    r.add_argument("--folds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    r.add_argument("--runs", type=Path, default=ROOT / "out" / "borealtc" / "runs")
    r.add_argument("--parts", type=Path, default=ROOT / "out" / "borealtc" / "partitions")
    r.add_argument("--cache", type=Path, default=ROOT / "cache" / "borealtc")
    r.add_argument("--epochs", type=int, default=12)
    r.add_argument("--batch", type=int, default=128)
    r.add_argument("--lr", type=float, default=1e-3)
    r.add_argument("--lr-decay", type=float, default=0.85)
    r.add_argument("--weight-decay", type=float, default=0.0)
    r.add_argument("--dropout", type=float, default=0.2)
    r.add_argument("--imu-hidden", type=int, default=32)
    r.add_argument("--attn-dim", type=int, default=64)
    r.add_argument("--shared-dim", type=int, default=256)
    r.add_argument("--label-smoothing", type=float, default=0.0)
    r.add_argument("--spectral-frame-s", type=float, default=0.4, help="spectral frame (s)")
    r.add_argument("--spectral-hop-s", type=float, default=0.2, help="spectral hop (s)")
    r.add_argument("--filters", type=int, default=32, help="spectral encoder feature maps")
    r.add_argument("--blocks", type=int, default=2, help="spectral encoder conv blocks")
    r.add_argument("--val-fraction", type=float, default=0.1)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--threads", type=int, default=1)
    r.add_argument("--workers", type=int, default=1, help="cache-building processes")
    r.add_argument("--progress", action="store_true")
    r.add_argument("--force", action="store_true", help="rerun folds that have a result")
    r.add_argument("--tag", default="", help="names a hyper-parameter variant (its own row)")
    r.add_argument("--out", type=Path, default=OUT)
    p = sub.add_parser("report", help="tables and confusion matrices from the fold results")
    p.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    os.environ.setdefault("JSONARGPARSE_DEPRECATION_WARNINGS", "off")
    import warnings

    warnings.filterwarnings("ignore", message=".*does not have many workers.*")
    if args.cmd is None:  # `make bench`: the timing of the import
        args = ap.parse_args(["import"])
    return {"run": cmd_run, "report": cmd_report, "import": cmd_import}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
