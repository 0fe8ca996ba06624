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

import vinet_lightning.provenance  # noqa: F401  (records the commit at the run's start)

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "sweeps" / "results" / "borealtc"
PUBLISHED = {"CNN (paper)": 93.96, "Mamba (paper)": 93.51, "SVM (paper)": 78.04}
PEER = 94.52  # BorealTC's cnn_train.py on this copy, its protocol (pooled)
AIMS = {"protocol": 95.5, "by_log": 90.0}  # issue 19.8: published protocol, whole runs held out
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
OUTER_FOLDS = 5  # the protocols' k-fold
PREP = {"protocol": "conf/data/borealtc.yaml", "vinet": "conf/data/borealtc_vinet.yaml"}
ENCODER = {"imu": "attention", "spectral": "spectral"}  # --model -> VINetConfig.imu_encoder


def _datamodule(
    args: argparse.Namespace,
    protocol: str,
    setting: str,
    channels: int,
    fold: int,
    sources: list[str] | None = None,
    folds: int = OUTER_FOLDS,
):
    """The fold's datamodule; ``sources`` (default: the protocol's logs) and ``folds`` for the
    inner folds of a training split. The split's seed is ``--split-seed``: fixed, so that the
    training seeds of one fold see the same folds."""
    from vinet_lightning.data import VINetDataModule

    if sources is None:
        sources = [str(args.parts if protocol == "protocol" else args.runs)]
    return VINetDataModule(
        sources=sources,
        terrains="borealtc",
        split="by_log",
        topics="borealtc",
        modality="imu",
        imu_channels=channels,
        batch_size=args.batch,
        num_workers=0,
        prep_config=str(ROOT / PREP[setting]),
        cache_dir=str(args.cache),
        folds=folds,
        fold=fold,
        val_fraction=args.val_fraction,
        seed=args.split_seed,
        prepare_workers=args.workers,
    )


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
    from vinet_lightning.preprocess.settings import load_prep_config

    prep = load_prep_config(ROOT / PREP[setting])  # the setting's rate (Hz) and window D
    rate = prep.imu_rate_hz
    net = VINetConfig(
        num_classes=len(dm.class_names),
        modality="imu",
        imu_dims=channels,
        window=prep.window,
        dropout=args.dropout,
        imu_hidden=args.imu_hidden,
        attn_dim=args.attn_dim,
        shared_dim=args.shared_dim,
        imu_encoder=encoder,
        spectral_frame=round(args.spectral_frame_s * rate),
        spectral_hop=round(args.spectral_hop_s * rate),
        spectral_filters=args.filters,
        spectral_blocks=args.blocks,
    )
    loss = LossConfig(shared_embedding=False, label_smoothing=args.label_smoothing)
    model = VINetModule(
        net=net, loss=loss, lr=args.lr, lr_decay=args.lr_decay, weight_decay=args.weight_decay
    )
    best = {"acc": -1.0, "state": None, "epoch": -1}

    class KeepBest(pl.Callback):
        def on_validation_end(self, trainer, pl_module) -> None:  # after the module's epoch end
            acc = float(pl_module.val_results.get("acc", -1.0)) if pl_module.val_results else -1
            if not trainer.sanity_checking:
                print(f"  epoch {trainer.current_epoch}: val acc {acc:.4f}", flush=True)
            if not trainer.sanity_checking and acc > best["acc"]:
                best.update(
                    acc=acc,
                    epoch=trainer.current_epoch,
                    state={k: v.clone() for k, v in pl_module.state_dict().items()},
                )

    trainer = pl.Trainer(
        max_epochs=args.epochs,
        accelerator="cpu",
        devices=1,
        logger=False,
        enable_checkpointing=False,
        enable_model_summary=False,
        num_sanity_val_steps=0,
        enable_progress_bar=args.progress,
        callbacks=[KeepBest()],
        default_root_dir=str(args.cache / "trainer"),
    )
    trainer.fit(model, datamodule=dm)
    if best["state"] is not None:
        model.load_state_dict(best["state"])
    model.eval()
    preds, labels = [], []
    with torch.no_grad():
        for batch in dm.test_dataloader():
            preds.append(model(batch["image"], batch["imu"]).argmax(1).numpy())
            labels.append(batch["label"].numpy())
    return {
        "pred": np.concatenate(preds),
        "label": np.concatenate(labels),
        "best_epoch": best["epoch"],
        "val_acc": best["acc"],
    }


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
        dm = _datamodule(args, protocol, setting, channels, fold)
        out = _fit_and_test(args, dm, protocol, setting, model, channels, fold)
        _write(dest, out, args, dm)
        print(
            f"{name}: test acc {out['acc']:.4f} on {out['test_windows']} windows, best epoch "
            f"{out['best_epoch']}, {out['wall_s']} s",
            flush=True,
        )


def _fit_and_test(
    args, dm, protocol: str, setting: str, model: str, channels: int, fold: int
) -> dict:
    """Train ``model`` on the datamodule's train split (the best val epoch), test it: the
    fold's record (confusion matrix, accuracy, every hyper-parameter)."""
    t0 = time.perf_counter()
    dm.prepare_data()
    dm.setup("fit")
    t_data = time.perf_counter() - t0
    if model == "svm":
        res = _svm(dm)
    else:
        res = _train_imu(args, dm, channels, setting, ENCODER[model])
    cm = _confusion(res["pred"], res["label"], len(dm.class_names))
    return {
        "protocol": protocol,
        "setting": setting,
        "model": model,
        "channels": channels,
        "fold": fold,
        "class_names": list(dm.class_names),
        "tag": args.tag,
        "seed": args.seed,
        "split_seed": args.split_seed,
        "val_fraction": args.val_fraction,
        "confusion": cm.tolist(),
        "acc": float(np.trace(cm) / max(cm.sum(), 1)),
        "test_windows": int(cm.sum()),
        "train_windows": len(dm.split_rows["train"]),
        "val_windows": len(dm.split_rows["val"]),
        "best_epoch": res["best_epoch"],
        "val_acc": res["val_acc"],
        "epochs": args.epochs if model in ENCODER else None,
        "lr": args.lr,
        "lr_decay": args.lr_decay,
        "weight_decay": args.weight_decay,
        "imu_hidden": args.imu_hidden,
        "attn_dim": args.attn_dim,
        "shared_dim": args.shared_dim,
        "label_smoothing": args.label_smoothing,
        "batch": args.batch,
        "encoder": ENCODER.get(model, ""),
        "dropout": args.dropout,
        "spectral_frame_s": args.spectral_frame_s,
        "spectral_hop_s": args.spectral_hop_s,
        "filters": args.filters,
        "blocks": args.blocks,
        "data_s": round(t_data, 1),
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def _write(dest: Path, out: dict, args: argparse.Namespace, dm) -> None:
    """A fold's result file, atomically, with its provenance (the data: the cache's fingerprint
    of exactly these logs under this preprocessing)."""
    from vinet_lightning.provenance import write_result

    write_result(dest, out, args=args, seed=args.seed, data=dm.cache)


def _candidates(specs: list[str]) -> dict[str, dict]:
    """``NAME:key=value,key=value`` -> {NAME: {key: value}} (keys: hyper-parameters of ``run``)."""
    out = {}
    for spec in specs:
        name, _, body = spec.partition(":")
        if not name or not body:
            raise SystemExit(f"--candidates {spec!r}: expected NAME:key=value[,key=value...]")
        hp = {}
        for item in body.split(","):
            key, _, val = item.partition("=")
            key = key.strip().replace("-", "_")
            if key not in HPARAMS or not val:
                raise SystemExit(
                    f"--candidates {spec!r}: {key!r} is not one of {', '.join(HPARAMS)}"
                )
            hp[key] = type(_DEFAULTS[key])(val) if key in _DEFAULTS else val
        out[name] = hp
    return out


def _with(args: argparse.Namespace, **changes) -> argparse.Namespace:
    return argparse.Namespace(**{**vars(args), **changes})


def _logs_of(dm, split_names: tuple[str, ...]) -> list[str]:
    """The logs holding the samples of ``split_names`` (their order in the cache)."""
    ends = np.cumsum([int(e.meta["samples"]) for e in dm.entries])
    rows = np.concatenate([dm.split_rows[s] for s in split_names])
    ids = np.unique(np.searchsorted(ends, rows, side="right"))
    return [str(dm.entries[i].log) for i in ids]


def cmd_nested(args: argparse.Namespace) -> int:
    """Nested protocol: per outer fold, pick the hyper-parameters on inner folds of its training
    logs only, then train the pick with every seed and test it on the outer fold."""
    import torch

    torch.set_num_threads(args.threads)
    cands = _candidates(args.candidates)
    runs_dir = args.out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    for protocol in args.protocol:
        for fold in args.folds:
            base = f"{protocol}_{args.setting}_{args.model}_c{args.channels}_nested_f{fold}"
            common = {"candidates": cands, "inner_folds": args.inner_folds}
            outer = _datamodule(args, protocol, args.setting, args.channels, fold)
            choice = _choose(args, protocol, fold, base, outer, cands, runs_dir)
            for seed in args.seeds:
                dest = runs_dir / f"{base}_s{seed}.json"
                if dest.exists() and not args.force:
                    print(f"{dest.stem}: done already")
                    continue
                a = _with(args, seed=seed, tag="nested", **cands[choice["chosen"]])
                out = _fit_and_test(
                    a, outer, protocol, args.setting, args.model, args.channels, fold
                )
                out.update(
                    common, kind="outer", chosen=choice["chosen"], inner_acc=choice["inner_acc"]
                )
                _write(dest, out, a, outer)
                print(
                    f"{dest.stem}: {choice['chosen']}, test acc {out['acc']:.4f} on "
                    f"{out['test_windows']} windows, {out['wall_s']} s",
                    flush=True,
                )
    return 0


def _choose(args, protocol: str, fold: int, base: str, outer, cands: dict, runs_dir: Path) -> dict:
    """The candidate with the best mean accuracy over the inner folds of the outer fold's
    training logs (train + val; its test logs are never read); resumable per inner run."""
    outer.prepare_data()
    outer.setup("fit")
    logs = _logs_of(outer, ("train", "val"))
    held_out = set(_logs_of(outer, ("test",)))
    assert not held_out & set(logs), "an outer test log among the inner folds"
    acc: dict[str, list[float]] = {}
    for name, hp in cands.items():
        for j in range(args.inner_folds):
            dest = runs_dir / f"{base}_inner{j}_{name}.json"
            if dest.exists() and not args.force:
                acc.setdefault(name, []).append(json.loads(dest.read_text())["acc"])
                continue
            a = _with(args, seed=args.split_seed, tag=f"inner_{name}", **hp)
            inner = _datamodule(
                a, protocol, args.setting, args.channels, j, sources=logs, folds=args.inner_folds
            )
            out = _fit_and_test(a, inner, protocol, args.setting, args.model, args.channels, j)
            out.update(
                kind="inner",
                outer_fold=fold,
                candidate=name,
                inner_folds=args.inner_folds,
                candidates=cands,
            )
            _write(dest, out, a, inner)
            acc.setdefault(name, []).append(out["acc"])
            print(f"{dest.stem}: inner acc {out['acc']:.4f}, {out['wall_s']} s", flush=True)
    means = {n: float(np.mean(v)) for n, v in acc.items()}
    chosen = max(cands, key=lambda n: means[n])  # ties: the first listed
    from vinet_lightning.provenance import write_result

    body = {
        "chosen": chosen,
        "inner_mean_acc": means,
        "inner_acc": acc,
        "candidates": cands,
        "inner_logs": logs,
        "outer_test_logs": sorted(held_out),
    }
    dest = args.out / "choices" / f"{base}.json"
    old = json.loads(dest.read_text()) if dest.is_file() else {}
    if {k: old.get(k) for k in body} != body or args.force:  # a resume keeps the first record
        write_result(dest, body, args=args, seed=args.split_seed, data=outer.cache)
    print(
        f"{base}: inner mean acc "
        + ", ".join(f"{n} {m:.4f}" for n, m in means.items())
        + f" -> {chosen}",
        flush=True,
    )
    return {"chosen": chosen, "inner_acc": acc}


def _check_row(name: str, rs: list[dict], vary: tuple[str, ...], inner: list[dict]) -> None:
    """Refuse (one UserError naming the row, the members and the setting) a row whose folds /
    seeds were run with different settings: all keys but the results, the fold, the seed and
    ``vary`` (a nested row's candidate hyper-parameters, which may differ between folds only).
    Also refused: members on different data (the cache fingerprint of their provenance: logs,
    preprocessing and sample code; a member without provenance counts as ``none recorded``),
    seeds of one fold that disagree on anything but the seed (the chosen candidate, the split's
    window counts), a member whose hyper-parameters are not those of the candidate it names, and
    a nested fold whose choice is not the best mean accuracy of its inner-fold results."""
    from vinet_lightning.errors import UserError
    from vinet_lightning.provenance import require_same_settings

    results = {
        "confusion",
        "acc",
        "test_windows",
        "train_windows",
        "val_windows",
        "best_epoch",
        "val_acc",
        "data_s",
        "wall_s",
        "fold",
        "seed",
        "provenance",
        "inner_acc",
        "class_names",
    }

    def member(r: dict) -> str:
        return f"fold {r['fold']} seed {r.get('seed', '?')}"

    require_same_settings(
        name,
        {member(r): {k: v for k, v in r.items() if k not in results and k not in vary} for r in rs},
    )
    data = {}
    for r in rs:
        fp = ((r.get("provenance") or {}).get("data") or {}).get("fingerprint")
        data[member(r)] = {"data fingerprint": fp or "none recorded"}
    require_same_settings(name, data)
    split = ("test_windows", "train_windows", "val_windows", "class_names")
    by_fold: dict[int, list[dict]] = {}
    for r in rs:
        by_fold.setdefault(r["fold"], []).append(r)
    for fold, members in sorted(by_fold.items()):
        if len(members) > 1:  # the seeds of a fold: the same choice, the same split
            require_same_settings(
                f"{name} fold {fold}",
                {
                    member(r): {k: v for k, v in r.items() if k not in results or k in split}
                    for r in members
                },
            )
    for r in rs:
        if "chosen" not in r:
            continue
        cands = r.get("candidates") or {}
        hp = cands.get(r["chosen"])
        if hp is None:
            raise UserError(
                f"row {name!r}: {member(r)} names the candidate {r['chosen']!r}, which is not "
                f"one of its candidates ({', '.join(cands) or 'none'}); rerun that fold"
            )
        wrong = [f"{k} {r.get(k)!r} (candidate: {v!r})" for k, v in hp.items() if r.get(k) != v]
        if wrong:
            raise UserError(
                f"row {name!r}: {member(r)} ran with {', '.join(wrong)}, not the settings of "
                f"its chosen candidate {r['chosen']!r}; rerun that fold"
            )
    for fold, members in sorted(by_fold.items()):
        r = members[0]
        if "chosen" not in r:
            continue
        k = r.get("inner_folds")
        got: dict[str, dict[int, float]] = {}
        for i in inner:
            if i.get("outer_fold") == fold and all(
                i.get(x) == r.get(x) for x in ("protocol", "setting", "model", "channels")
            ):
                got.setdefault(i["candidate"], {})[i["fold"]] = i["acc"]
        lacking = [
            f"{c} inner {j}"
            for c in r["candidates"]
            for j in range(k or 0)
            if j not in got.get(c, {})
        ]
        if not k or lacking:
            raise UserError(
                f"row {name!r}: fold {fold} chose {r['chosen']!r} but its inner-fold results "
                f"are incomplete (missing: {', '.join(lacking) or 'inner_folds not recorded'}); "
                "the choice cannot be checked: rerun `nested` for that fold (it is resumable)"
            )
        means = {c: float(np.mean([got[c][j] for j in range(k)])) for c in r["candidates"]}
        best = max(r["candidates"], key=lambda c: means[c])  # ties: the first listed, as _choose
        if best != r["chosen"]:
            raise UserError(
                f"row {name!r}: fold {fold} ran {r['chosen']!r}, but its inner folds choose "
                f"{best!r} (mean inner acc "
                + ", ".join(f"{c} {m:.4f}" for c, m in means.items())
                + "); rerun the fold's seeds with the inner folds' choice"
            )


def versus_peer(mean: float, std: float, peer: float = PEER) -> str:
    """``on par`` when the peer's figure lies within mean ± std, else above / below."""
    if abs(mean - peer) <= std:
        return f"on par with the peer's {peer:.2f} % (difference {mean - peer:+.2f} within ± {std:.2f})"
    word = "above" if mean > peer else "below"
    return f"{word} the peer's {peer:.2f} % (difference {mean - peer:+.2f}, spread ± {std:.2f})"


def aim_status(protocol: str, mean: float, std: float, n_folds: int) -> str:
    """The issue's aim for ``protocol`` (AIMS) against the row's mean over seeds x folds: met /
    not met once all outer folds are done, else not decided."""
    aim = AIMS[protocol]
    if n_folds < OUTER_FOLDS:
        return f"aim ≥ {aim:.1f} %: not decided ({n_folds} of {OUTER_FOLDS} outer folds done)"
    word = "met" if mean >= aim else "not met"
    return f"aim ≥ {aim:.1f} %: {word} (mean {mean:.2f}, spread ± {std:.2f})"


def _nested_section(rows: list[dict]) -> list[str]:
    """The nested rows explained: per outer fold the candidate its inner folds chose, the spread
    over seeds and folds, and the comparison with the peer."""
    out = []
    for r in (r for r in rows if r.get("chosen")):
        fs = r["fold_mean_std"]
        n_folds = len(fs["fold_means"])
        partial = (
            f"partial: {n_folds} of {OUTER_FOLDS} outer folds done, so the spread is "
            f"not a {OUTER_FOLDS}-fold spread and no comparison with the peer is made"
            if n_folds < OUTER_FOLDS
            else ""
        )
        out += [
            "",
            f"## Nested protocol: {r['protocol']} / {r['setting']} / {r['model']} / "
            f"{r['channels']} channels",
            "",
            "Hyper-parameters chosen per outer fold on inner folds of its training logs only "
            "(the outer test logs are never read for the choice); the choice is then trained "
            f"with seeds {r['seeds']} and tested on the outer fold. Candidates: "
            + ", ".join(f"`{n}` {hp}" for n, hp in (r["hparams_candidates"] or {}).items())
            + ".",
            "",
            f"- mean ± std over all {len(r['fold_acc'])} (fold, seed) runs: "
            f"**{r['mean']:.2f} ± {r['std']:.2f}** (pooled {r['pooled']:.2f}); "
            f"{partial or versus_peer(r['mean'], r['std'])}"
            if r["protocol"] == "protocol"
            else f"- mean ± std over all {len(r['fold_acc'])} (fold, seed) runs: "
            f"**{r['mean']:.2f} ± {r['std']:.2f}** (pooled {r['pooled']:.2f}); no public figure "
            "holds whole runs out" + (f"; {partial}" if partial else ""),
            f"- {aim_status(r['protocol'], r['mean'], r['std'], n_folds)}",
            f"- per fold (mean over seeds): {fs['fold_means']} (folds {fs['folds']}, seeds "
            f"done per fold {fs['seeds_per_fold']}); std over folds "
            f"{fs['std_over_folds']:.2f}, mean std over seeds {fs['mean_std_over_seeds']:.2f}",
            "- chosen per fold: " + ", ".join(f"fold {k}: `{v}`" for k, v in r["chosen"].items()),
            "- inner accuracies: "
            + "; ".join(
                f"fold {i['outer_fold']} inner {i['fold']} `{i['candidate']}` {100 * i['acc']:.2f}"
                for i in sorted(
                    r["inner"], key=lambda i: (i["outer_fold"], i["candidate"], i["fold"])
                )
            ),
            f"- commits: {', '.join(c[:10] for c in r['provenance'])} (every fold file holds its "
            "provenance: commit, dirty flag, time, load, seed, arguments, data fingerprint)",
        ]
    return out


def _fold_spread(rs: list[dict]) -> dict:
    """Mean ± std (over folds) of the per-fold mean over seeds, and the mean std over seeds."""
    by_fold: dict[int, list[float]] = {}
    for r in rs:
        by_fold.setdefault(r["fold"], []).append(r["acc"] * 100)
    means = np.array([np.mean(v) for v in by_fold.values()])
    seed_std = [np.std(v, ddof=1) for v in by_fold.values() if len(v) > 1]
    return {
        "fold_means": means.round(2).tolist(),
        "mean": float(means.mean()),
        "folds": sorted(by_fold),
        "seeds_per_fold": [len(by_fold[f]) for f in sorted(by_fold)],
        "std_over_folds": float(means.std(ddof=1)) if len(means) > 1 else 0.0,
        "mean_std_over_seeds": float(np.mean(seed_std)) if seed_std else 0.0,
    }


def _pr(cm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    tp = np.diag(cm).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return tp / cm.sum(0), tp / cm.sum(1)


def cmd_report(args: argparse.Namespace) -> int:
    from vinet_lightning.atomic import atomic_write_text
    from vinet_lightning.lit.metrics import save_confusion_png

    groups: dict[tuple, list[dict]] = {}
    inner: list[dict] = []
    for f in sorted((args.out / "runs").glob("*.json")):
        r = json.loads(f.read_text())
        if r.get("kind") == "inner":  # the model selection of a nested row
            inner.append(r)
            continue
        key = (r["protocol"], r["setting"], r["model"], r["channels"], r.get("tag", ""))
        groups.setdefault(key, []).append(r)
    rows, table = [], []
    label = {6: "IMU", 8: "IMU + wheel vel.", 10: "IMU + wheel vel. + currents"}
    for key in sorted(groups):
        rs = sorted(groups[key], key=lambda r: (r["fold"], r.get("seed", 0)))
        # a nested row's folds may pick different candidates; nothing else may differ
        vary = tuple({k for r in rs for c in r.get("candidates", {}).values() for k in c})
        _check_row("/".join(map(str, key)), rs, (*vary, "chosen"), inner)
        cm = np.sum([np.asarray(r["confusion"]) for r in rs], axis=0)
        accs = np.array([r["acc"] for r in rs]) * 100
        prec, rec = _pr(cm)
        names = rs[0]["class_names"]
        item = {
            "protocol": key[0],
            "setting": key[1],
            "model": key[2],
            "channels": key[3],
            "tag": key[4],
            "hparams": {k: rs[0].get(k) for k in HPARAMS},
            "folds": [r["fold"] for r in rs],
            "fold_acc": accs.round(2).tolist(),
            "mean": float(accs.mean()),
            "std": float(accs.std(ddof=1)) if len(accs) > 1 else 0.0,
            "pooled": float(np.trace(cm) / cm.sum() * 100),
            "test_windows": int(cm.sum()),
            "precision": dict(zip(names, (prec * 100).round(2).tolist())),
            "recall": dict(zip(names, (rec * 100).round(2).tolist())),
            "confusion": cm.tolist(),
            "wall_s": float(sum(r["wall_s"] for r in rs)),
            "seeds": sorted({r.get("seed", 0) for r in rs}),
            "chosen": {r["fold"]: r["chosen"] for r in rs if "chosen" in r},
            "provenance": sorted({(r.get("provenance") or {}).get("commit") or "none" for r in rs}),
        }
        if item["chosen"]:
            item["hparams_candidates"] = rs[0].get("candidates")
            item["fold_mean_std"] = _fold_spread(rs)
            item["inner"] = [
                {k: r[k] for k in ("outer_fold", "fold", "candidate", "acc")}
                for r in inner
                if r["protocol"] == key[0]
                and r["setting"] == key[1]
                and r["model"] == key[2]
                and r["channels"] == key[3]
            ]
        rows.append(item)
        stem = f"confusion_{key[0]}_{key[1]}_{key[2]}_c{key[3]}" + (f"_{key[4]}" if key[4] else "")
        save_confusion_png(
            args.out / f"{stem}.png",
            cm,
            names,
            names,
            f"{key[0]}/{key[1]} {key[2]} {key[3]} ch, {len(rs)} folds",
        )
        model = {
            "imu": "IMU branch (attention)",
            "spectral": "IMU branch (spectral)",
            "svm": "SVM-PCA",
        }[key[2]]
        if key[4]:
            model += f" ({key[4]})"
        per_fold = [sum(r["fold"] == f for r in rs) for f in sorted({r["fold"] for r in rs})]
        n_folds, n_seeds = len(per_fold), len(item["seeds"])
        if n_seeds > 1 and len(set(per_fold)) == 1:
            members = f"{n_folds} × {n_seeds} seeds"
        elif n_seeds > 1:  # folds with fewer seeds done than others: said, not hidden
            members = f"{n_folds} ({len(rs)} runs; seeds per fold {'/'.join(map(str, per_fold))})"
        else:
            members = f"{n_folds}"
        if item["chosen"]:
            model += " picked per fold: " + ", ".join(
                f"{v}" for _, v in sorted(item["chosen"].items())
            )
        table.append(
            f"| {key[0]} | {key[1]} | {model} | {label[key[3]]} | {members} | "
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
    nested = _nested_section(rows)
    atomic_write_text(args.out / "results.md", "\n".join(head + table + nested + ref) + "\n")
    from vinet_lightning.provenance import write_result

    write_result(
        args.out / "results.json",
        {"rows": rows, "published": PUBLISHED, "peer_this_copy": PEER},
        args=args,
    )
    print("\n".join(head[-2:] + table))
    return 0


def cmd_import(args: argparse.Namespace) -> int:
    """Time the import of the whole dataset (both layouts) and the cache build of the partitions;
    print the figures and write bench/results/borealtc_import.json."""
    import tempfile

    from vinet_lightning.data.cache import build_cache
    from vinet_lightning.logs.importers.borealtc import import_borealtc
    from vinet_lightning.preprocess.settings import load_prep_config
    from vinet_lightning.provenance import write_result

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
        cfg = load_prep_config(
            ROOT / PREP["protocol"], cache_dir=str(Path(tmp) / "cache"), workers=args.workers
        )
        t0 = time.perf_counter()
        cs = build_cache([str(Path(tmp) / "parts")], cfg, progress=False)
        out["cache_partitions_s"] = round(time.perf_counter() - t0, 2)
        out["windows"] = int(sum(int(e.meta["samples"]) for e in cs.entries))
    for k, v in out.items():
        print(f"{k:>22}: {v}")
    write_result(ROOT / "bench" / "results" / "borealtc_import.json", out, args=args, data=args.src)
    return 0


def _train_args(r: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The data and training options shared by ``run`` and ``nested``."""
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
    r.add_argument(
        "--split-seed",
        type=int,
        default=0,
        help="seed of the fold assignment (fixed across training seeds)",
    )
    r.add_argument("--threads", type=int, default=1)
    r.add_argument("--workers", type=int, default=1, help="cache-building processes")
    r.add_argument("--progress", action="store_true")
    r.add_argument("--force", action="store_true", help="rerun folds that have a result")
    r.add_argument("--folds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    return r


_DEFAULTS = vars(_train_args(argparse.ArgumentParser()).parse_args([]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = ap.add_subparsers(dest="cmd")
    b = sub.add_parser("import", help="time the import and cache build (the default)")
    b.add_argument("--src", type=Path, default=ROOT.parent / "shared" / "data" / "borealtc")
    b.add_argument("--workers", type=int, default=2)
    r = _train_args(sub.add_parser("run", help="train and test some folds (resumable)"))
    r.add_argument("--protocol", nargs="+", choices=["protocol", "by_log"], default=["protocol"])
    r.add_argument("--setting", nargs="+", choices=["protocol", "vinet"], default=["protocol"])
    r.add_argument(
        "--model",
        nargs="+",
        choices=["spectral", "imu", "svm"],
        default=["spectral"],
        help="spectral: IMU branch with the spectral encoder; imu: with the paper's "
        "attention encoder (eq. 2-3); svm: SVM-PCA",
    )
    r.add_argument("--channels", nargs="+", type=int, choices=[6, 8, 10], default=[10])
    r.add_argument("--seed", type=int, default=0, help="training seed")
    r.add_argument("--tag", default="", help="names a hyper-parameter variant (its own row)")
    r.add_argument("--out", type=Path, default=OUT)
    n = _train_args(
        sub.add_parser(
            "nested",
            help="hyper-parameters chosen on inner folds of each training split, then "
            "every seed on the outer fold (resumable)",
        )
    )
    n.add_argument("--protocol", nargs="+", choices=["protocol", "by_log"], default=["protocol"])
    n.add_argument("--setting", choices=["protocol", "vinet"], default="protocol")
    n.add_argument("--model", choices=["spectral", "imu"], default="spectral")
    n.add_argument("--channels", type=int, choices=[6, 8, 10], default=10)
    n.add_argument(
        "--candidates",
        nargs="+",
        default=["f16e8:filters=16,epochs=8", "f32e12:filters=32,epochs=12"],
        help="NAME:key=value,... hyper-parameter candidates (default: %(default)s)",
    )
    n.add_argument(
        "--inner-folds",
        type=int,
        default=2,
        help="folds over the outer training logs that choose the candidate",
    )
    n.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="training seeds")
    n.add_argument("--out", type=Path, default=ROOT / "sweeps" / "results" / "borealtc-nested")
    p = sub.add_parser("report", help="tables and confusion matrices from the fold results")
    p.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    os.environ.setdefault("JSONARGPARSE_DEPRECATION_WARNINGS", "off")
    import warnings

    warnings.filterwarnings("ignore", message=".*does not have many workers.*")
    if args.cmd is None:  # `make bench`: the timing of the import
        args = ap.parse_args(["import"])
    if args.cmd == "nested":
        args.tag, args.seed = "nested", args.seeds[0]
    cmds = {"run": cmd_run, "nested": cmd_nested, "report": cmd_report, "import": cmd_import}
    from vinet_lightning.errors import UserError

    try:
        return cmds[args.cmd](args)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
