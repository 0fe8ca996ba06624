"""BorealTC fold results: the tables, confusion matrices and the nested protocol's account.

``python -m vinet_lightning.sweep.analysis borealtc [--out DIR]`` reads the fold records
``DIR/runs/*.json`` (one per protocol, setting, model, channels, tag, fold and seed; ``kind:
inner`` for the nested protocol's model selection) and writes ``DIR/results.md``,
``DIR/results.json`` and a confusion PNG per row. Every row is checked first: its members must
share their settings and data, the seeds of one fold their choice and split, and a nested fold
its inner folds' choice (one UserError naming the row and the member otherwise).

``--export`` first turns the sweep studies of the nested protocol (sweeps/borealtc_nested_inner.yaml,
sweeps/borealtc_nested.yaml, and the SVM-PCA rows of sweeps/borealtc_svm.yaml) into such records
(sweep/analysis/borealtc_export.py), so that the committed folders (records of the earlier bench
script) and new studies are reported by the same code.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from vinet_lightning.atomic import atomic_write_text
from vinet_lightning.config import repo_root
from vinet_lightning.errors import UserError
from vinet_lightning.lit.metrics import save_confusion_png, summarize_confusion
from vinet_lightning.provenance import require_same_settings, write_result
from vinet_lightning.sweep.analysis.borealtc_export import export_studies

__all__ = ["add_arguments", "aim_status", "report", "run", "versus_peer"]

OUT = Path("sweeps") / "results" / "borealtc-nested"  # the committed nested rows (bench script)
EXPORT_OUT = Path("sweeps") / "results" / "borealtc_nested"  # the refit study's results folder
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


def _check_row(name: str, rs: list[dict], vary: tuple[str, ...], inner: list[dict]) -> None:
    """Refuse (one UserError naming the row, the members and the setting) a row whose folds /
    seeds were run with different settings: all keys but the results, the fold, the seed and
    ``vary`` (a nested row's candidate hyper-parameters, which may differ between folds only).
    Also refused: members on different data (the cache fingerprint of their provenance: logs,
    preprocessing and sample code; a member without provenance counts as ``none recorded``),
    seeds of one fold that disagree on anything but the seed (the chosen candidate, the split's
    window counts), a member whose hyper-parameters are not those of the candidate it names, and
    a nested fold whose choice is not the best mean accuracy of its inner-fold results."""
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


def _precision_recall(cm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per class: precision (the recall of the transposed matrix) and recall (rows = truth)."""
    recall = summarize_confusion(cm)["per_class"]
    precision = summarize_confusion(np.asarray(cm).T)["per_class"]
    return np.asarray(precision, dtype=float), np.asarray(recall, dtype=float)


def report(out: Path, args: argparse.Namespace | None = None) -> list[dict]:
    """Read ``out/runs/*.json``, check every row, write ``out/results.md``, ``results.json`` and
    a confusion PNG per row; return the rows (UserError naming a row whose members disagree)."""
    groups: dict[tuple, list[dict]] = {}
    inner: list[dict] = []
    for f in sorted((out / "runs").glob("*.json")):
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
        prec, rec = _precision_recall(cm)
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
            out / f"{stem}.png",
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
        "Written by `python -m vinet_lightning.sweep.analysis borealtc` (`make borealtc`). Accuracy in %: "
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
    atomic_write_text(out / "results.md", "\n".join(head + table + nested + ref) + "\n")
    write_result(
        out / "results.json",
        {"rows": rows, "published": PUBLISHED, "peer_this_copy": PEER},
        args=args,
    )
    print("\n".join(head[-2:] + table))
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m vinet_lightning.sweep.analysis borealtc``."""
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"the folder of runs/*.json fold records; results.md/json and PNGs go there "
        f"(default {OUT}, with --export {EXPORT_OUT}; sweeps/results/borealtc for the "
        "fixed-grid rows)",
    )
    parser.add_argument(
        "--export",
        action="store_true",
        help="first write the fold records of the nested protocol's sweep studies into OUT/runs",
    )
    parser.add_argument(
        "--storage", default=None, help="Optuna storage of the studies (for --export)"
    )
    parser.add_argument(
        "--refit",
        default="borealtc_nested",
        help="refit spec (--export; its select: names the inner spec)",
    )
    parser.add_argument("--svm", default="borealtc_svm", help="SVM-PCA spec (--export; '' none)")


def run(args: argparse.Namespace) -> int:
    """Export the studies when asked, then write the report of ``args.out``."""
    out = args.out or (EXPORT_OUT if args.export else OUT)
    out = out if out.is_absolute() or out.exists() or args.export else repo_root() / out
    if args.export:
        n = export_studies(out, args.storage, args.refit, args.svm or None)
        print(f"borealtc: {n} fold records exported into {out / 'runs'}")
    if not (out / "runs").is_dir():
        raise UserError(f"borealtc: no fold records in {out / 'runs'} (run the sweeps, --export)")
    report(out, args)
    return 0
