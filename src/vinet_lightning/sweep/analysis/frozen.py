"""The coupling study's cheap variant (issue 18): frozen pre-trained features, linear heads.

Per coupling dataset (sim dataset --profile coupling, out/coupling/<name>) and seed, the cls5
split of the project's datamodule (train/val on the known terrains, test on the unknown ones
against the simulator's eq. (1) labels; the seed sets the block assignment) gives:

- ``image (frozen Lite0, linear head)``: EfficientNet-Lite0 with ImageNet weights
  (``lite0_pypi``), global-average-pooled features of the datamodule's patches (computed once per
  sample, cached by its global index), a multinomial logistic regression;
- ``IMU (SVM-PCA features, linear head)``: the SVM-PCA baseline's window features
  (models/svm_pca.imu_window_features), a logistic regression;
- ``fusion (frozen Lite0 + IMU, linear head)``: both feature sets standardised and concatenated,
  a logistic regression. This is a late fusion, not VINet (no attention, no shared embedding).

The regularisation C of every head is chosen on the validation split (known terrains) from a
fixed grid; test data are never used for a choice. Reported per cell: val acc (known), unknown
acc, its majority baseline, balanced accuracy and navigation regret (lit/nav_metrics.py), and the
fusion gain G = acc(fusion) - max(acc(IMU), acc(image)) per seed with a 95 % t-interval.

    python -m vinet_lightning.sweep.analysis coupling-frozen --datasets paper_rho0 paper_rho1 \\
        --out sweeps/results/coupling-frozen/frozen.json

``--rejudge frozen.json`` rewrites only the md from a result file (no features, no heads), after a
change of the verdicts in verdicts.py.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from vinet_lightning.atomic import atomic_write_json
from vinet_lightning.errors import UserError
from vinet_lightning.lit.metrics import confusion_matrix
from vinet_lightning.lit.nav_metrics import balanced_accuracy, nav_test_metrics
from vinet_lightning.provenance import provenance, write_result
from vinet_lightning.sweep.analysis.gain_plot import plot_gain
from vinet_lightning.sweep.analysis.intervals import gain
from vinet_lightning.sweep.analysis.verdicts import predictions

__all__ = ["add_arguments", "rejudge", "run", "run_cell"]

# dataset name prefix -> (catalog, label table)
CATALOGS = {
    "paper_rho": ("paper_material", "sim_eq1_material"),
    "paper_": ("paper", "sim_eq1"),
}
C_GRID = (0.01, 0.1, 1.0)
MODELS = ("imu", "image", "fusion")


def _catalog_of(name: str) -> tuple[str, str]:
    for prefix, v in CATALOGS.items():
        if name.startswith(prefix):
            return v
    raise UserError(f"{name}: no catalog known for this dataset name ({', '.join(CATALOGS)})")


def _collect(loader) -> dict[str, np.ndarray]:
    parts: dict[str, list] = {"image": [], "imu": [], "label": [], "semantic": [], "index": []}
    for b in loader:
        for k in parts:
            parts[k].append(b[k].cpu().numpy())
    return {k: np.concatenate(v) for k, v in parts.items()}


def _lite0_pooled():
    import torch

    from vinet_lightning.models.backbone import create_backbone
    from vinet_lightning.models.image_branch import IMAGENET_MEAN, IMAGENET_STD

    net = create_backbone("efficientnet_lite0", "lite0_pypi").eval()
    mean = torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1)
    std = torch.tensor(IMAGENET_STD).view(1, 3, 1, 1)

    def feats(images: np.ndarray) -> np.ndarray:
        out = []
        with torch.no_grad():
            for i in range(0, len(images), 64):
                x = torch.from_numpy(images[i : i + 64]).float() / 255.0
                out.append(net.forward_features((x - mean) / std).mean((2, 3)).numpy())
        return np.concatenate(out)

    return feats


def _fit_head(xtr, ytr, xva, yva):
    """Logistic regression on standardised features; C chosen on val accuracy."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    best = None
    for c in C_GRID:
        m = make_pipeline(StandardScaler(), LogisticRegression(C=c, max_iter=2000))
        m.fit(xtr, ytr)
        acc = float(np.mean(m.predict(xva) == yva))
        if best is None or acc > best[0]:
            best = (acc, c, m)
    return best


def run_cell(name: str, seed: int, lite0, feat_cache: dict, args) -> dict:
    from vinet_lightning.data.datamodule import VINetDataModule  # after parsing: torch
    from vinet_lightning.models.svm_pca import imu_window_features

    catalog, table = _catalog_of(name)
    dm = VINetDataModule(
        sources=str(Path(args.root) / name),
        terrains=catalog,
        split="known_unknown",
        label_table=table,
        modality="both",
        imu_channels=8,
        batch_size=256,
        num_workers=0,
        seed=seed,
    )
    dm.prepare_data()
    dm.setup("fit")
    dm.setup("test")
    data = {s: _collect(getattr(dm, f"{s}_dataloader")()) for s in ("train", "val", "test")}
    for d in data.values():  # Lite0 features once per sample (its global row)
        todo = [i for i, g in enumerate(d["index"]) if int(g) not in feat_cache]
        if todo:
            f = lite0(d["image"][todo])
            for i, v in zip(todo, f):
                feat_cache[int(d["index"][i])] = v
        d["lite0"] = np.stack([feat_cache[int(g)] for g in d["index"]])
        d["imu_f"] = imu_window_features(d["imu"], 4)
        d.pop("image")
    classes, terrains = list(dm.class_names), list(dm.terrain_names)
    evidence = dict(getattr(getattr(dm, "_table", None), "evidence", None) or {})
    unknown = {terrains.index(t) for t in dm.catalog.unknown if t in terrains}
    te = data["test"]
    mask = np.isin(te["semantic"], sorted(unknown))
    n = len(classes)
    out = {
        "samples": {s: len(d["label"]) for s, d in data.items()},
        "unknown_samples": int(mask.sum()),
    }
    for model in MODELS:

        def x(d, model=model):
            if model == "imu":
                return d["imu_f"]
            if model == "image":
                return d["lite0"]
            return np.c_[d["lite0"], d["imu_f"]]

        val_acc, c, head = _fit_head(
            x(data["train"]), data["train"]["label"], x(data["val"]), data["val"]["label"]
        )
        pred = head.predict(x(te)[mask])
        y, sem = te["label"][mask], te["semantic"][mask]
        cm = confusion_matrix(pred, y, n)
        semcm = confusion_matrix(pred, sem, len(terrains), n)
        nav = nav_test_metrics(cm, semcm, classes, terrains, evidence)
        out[model] = {
            "val_acc": val_acc,
            "C": c,
            "acc_unknown": float(np.mean(pred == y)),
            "balanced_acc": balanced_accuracy(cm),
            **nav,
            "per_terrain": {
                terrains[t]: {classes[k]: int(semcm[t, k]) for k in range(n) if semcm[t, k]}
                for t in sorted(unknown)
            },
        }
    return out


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The flags of ``coupling-frozen``."""
    ap.add_argument("--datasets", nargs="*", default=[], help="folders under --root")
    ap.add_argument("--root", default="out/coupling")
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--out", default="sweeps/results/coupling-frozen/frozen.json")
    ap.add_argument(
        "--merge",
        nargs="*",
        default=[],
        help="earlier result files of this script: their datasets are taken as they "
        "are (listed first), only --datasets are computed",
    )
    ap.add_argument(
        "--rejudge",
        metavar="JSON",
        type=Path,
        help="rewrite this result file's md (its verdicts) from the file alone, computing "
        "nothing; its provenance is kept and the re-judge's added",
    )


def run(args: argparse.Namespace) -> int:
    """Fit the heads per dataset and seed (or only re-judge a result file); write the files."""
    if args.rejudge is not None:
        if args.datasets or args.merge:
            raise UserError("--rejudge takes no --datasets or --merge")
        rejudge(args.rejudge)
        print(f"re-judged {args.rejudge} -> {args.rejudge.with_suffix('.md')}")
        return 0

    t0 = time.perf_counter()
    lite0 = _lite0_pooled() if args.datasets else None
    out = Path(args.out)
    res: dict = {}
    for path in args.merge:
        res.update(json.loads(Path(path).read_text())["results"])
    for name in args.datasets:
        cache: dict = {}
        res[name] = {}
        for seed in args.seeds:
            r = run_cell(name, seed, lite0, cache, args)
            res[name][str(seed)] = r
            print(
                f"{name} seed {seed}: "
                + ", ".join(
                    f"{m} {r[m]['acc_unknown']:.3f} (val {r[m]['val_acc']:.3f})" for m in MODELS
                )
                + f"; majority {r['imu']['majority_baseline']:.3f}",
                flush=True,
            )
        seeds = [r for k, r in res[name].items() if k != "gain"]
        res[name]["gain"] = gain(
            {m: [r[m]["acc_unknown"] for r in seeds] for m in MODELS}, "fusion", "imu", "image"
        )
        _write(out, res, args, t0)
    if not args.datasets:
        _write(out, res, args, t0)
    print(f"wrote {out} ({time.perf_counter() - t0:.0f} s)")
    return 0


def _write(out: Path, res: dict, args, t0: float) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    body = {
        "results": res,
        "seconds": round(time.perf_counter() - t0, 1),
        "models": {
            "imu": "IMU (SVM-PCA features, linear head)",
            "image": "image pre-trained (frozen Lite0, linear head)",
            "fusion": "fusion (frozen Lite0 + IMU features, linear head; not VINet)",
        },
        "c_grid": list(C_GRID),
    }
    write_result(out, body, args=args)
    out.with_suffix(".md").write_text("\n".join(_markdown(out, body)) + "\n")
    _plot_gain(res, out.with_name(out.stem + "_gain.png"))


def rejudge(path: Path) -> None:
    """Rewrite ``path``'s md (tables and verdicts) from the committed result file, computing
    nothing: the results and their provenance stay as they are; the re-judge's own provenance
    is added under ``rejudged`` (one entry per re-judge) and named in the md."""
    try:
        body = json.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(f"{path}: no such result file (--rejudge)") from None
    except json.JSONDecodeError as exc:
        raise UserError(f"{path}: not JSON (--rejudge): {exc}") from None
    missing = [k for k in ("results", "models") if not isinstance(body, dict) or k not in body]
    if missing:
        raise UserError(
            f"{path}: not a result file of coupling-frozen (--rejudge): "
            f"no {' or '.join(repr(k) for k in missing)}"
        )
    body.setdefault("rejudged", []).append(
        provenance(
            args={"rejudge": str(path)},
            results_of=(body.get("provenance") or {}).get("commit"),
        )
    )
    atomic_write_json(path, body)
    path.with_suffix(".md").write_text("\n".join(_markdown(path, body)) + "\n")


def _markdown(out: Path, body: dict) -> list[str]:
    res = body["results"]
    md = [
        "# Coupling study, frozen-feature variant (no VINet training)",
        "",
        f"`python -m vinet_lightning.sweep.analysis coupling-frozen` ({out.name}); heads' C chosen on val; "
        "mean ± std over seeds (the seed sets the split).",
        "",
    ]
    for r in body.get("rejudged", []):
        md += [
            f"Verdicts re-judged from {out.name} at commit {str(r.get('commit'))[:12]} "
            f"({r.get('time_utc')}; `--rejudge`, nothing recomputed); the results are of commit "
            f"{str(r.get('results_of'))[:12]} (provenance in {out.name}).",
            "",
        ]
    md += [
        "| dataset | model | val acc (known) | acc (unknown) | majority | balanced acc | "
        "nav regret |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in res.items():
        seeds = [v for k, v in r.items() if k != "gain"]
        for m in MODELS:

            def ms(key, m=m, seeds=seeds):
                v = [s[m][key] for s in seeds if key in s[m]]
                return f"{np.mean(v):.3f} ± {np.std(v):.3f}" if v else "–"

            md.append(
                f"| {name} | {body['models'][m]} | {ms('val_acc')} | {ms('acc_unknown')} | "
                f"{ms('majority_baseline')} | {ms('balanced_acc')} | {ms('regret')} |"
            )
    md += [
        "",
        "| dataset | G = acc(fusion) - max(acc(IMU), acc(image)) | 95 % interval | seeds |",
        "|---|---|---|---|",
    ]
    for name, r in res.items():
        if "gain" in r:
            g = r["gain"]
            md.append(f"| {name} | {g['mean']:+.3f} | ± {g['ci95']:.3f} | {len(g['values'])} |")
    md += ["", *_predictions(res)]
    return md


def _catalogs(res: dict) -> dict[str, dict[str, dict]]:
    """This variant's results as the verdicts' catalogs: family (``paper`` of paper_rho1,
    paper_authored) -> condition -> per-seed accuracies and gain."""
    out: dict[str, dict[str, dict]] = {}
    for name, r in res.items():
        ids = [int(k) for k in r if k != "gain"]  # the order run() computed the gain in
        seeds = [r[str(k)] for k in ids]
        g = r.get("gain")
        out.setdefault(name.split("_")[0], {})[name] = {
            "gain": {**g, "seeds": ids} if g and len(g["values"]) == len(ids) else g,
            "acc": {m: [s[m]["acc_unknown"] for s in seeds if m in s] for m in MODELS},
            "seeds": {m: [k for k, s in zip(ids, seeds) if m in s] for m in MODELS},
        }
    return out


def _predictions(res: dict) -> list[str]:
    """sweeps/coupling.yaml's predictions P1-P5 beside what this variant measured (the
    predictions are about VINet; here the fusion is a linear head on frozen features)."""
    return [
        "## Predictions of sweeps/coupling.yaml beside this variant's outcome",
        "",
        "The predictions speak of VINet pre-trained; these rows use the frozen-feature linear "
        "heads above, so they test the same question with a different fusion.",
        "",
        *predictions(_catalogs(res), who="frozen Lite0 + IMU features, linear head"),
    ]


def _plot_gain(res: dict, path: Path) -> None:
    """G against rho with 95 % intervals over seeds; authored and permuted at the left."""
    series = {
        f"{cat} (linear heads)": {c: s["gain"] for c, s in conds.items()}
        for cat, conds in _catalogs(res).items()
    }
    plot_gain(series, path, "Fusion gain on unknown terrains (frozen Lite0, linear heads)")
