"""The coupling study's outcome (issue 18): fusion gain of the *trained* models of
sweeps/coupling.yaml against the coupling of look and mechanics, and the spec's predictions.

Reads the study's completed trials (``make sweep SWEEP=coupling``), groups them by catalog
(the part of ``condition`` before ``/``), condition and model, and writes per condition × model
mean ± std over seeds of val acc (known terrains), unknown-terrain accuracy, its majority
baseline, balanced accuracy and navigation regret; the fusion gain
G = acc(VINet) - max(acc(IMU), acc(image pre-trained)) per seed (a seed sets the same split for
every model of a condition) with a 95 % t-interval, for VINet pre-trained and VINet scratch;
the predictions P1-P5 judged (verdicts.py); a plot of G against rho (gain_plot.py).

    python -m vinet_lightning.sweep.analysis coupling-gain --out sweeps/results/coupling/gain.json
    python -m vinet_lightning.sweep.analysis coupling-gain --spec coupling coupling_ext \\
        coupling_s2 --out sweeps/results/coupling-all/gain.json  # every catalog in one table
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from vinet_lightning.errors import UserError
from vinet_lightning.provenance import write_result
from vinet_lightning.sweep.analysis.gain_plot import plot_gain
from vinet_lightning.sweep.analysis.intervals import fmt, gain
from vinet_lightning.sweep.analysis.verdicts import predictions
from vinet_lightning.sweep.spec import load_spec

__all__ = ["add_arguments", "collect", "merge", "render", "run", "summarise"]

METRICS = (
    ("val/acc", "val acc (known)"),
    ("test/acc_unknown", "acc (unknown)"),
    ("test/majority_baseline", "majority"),
    ("test/balanced_acc", "balanced acc"),
    ("test/regret", "nav regret"),
)
#: fusion model -> the (IMU, image) branches its gain is measured against, and its label
FUSIONS = {
    "vinet_pre": ("imu", "image_pre"),
    "vinet": ("imu", "image_pre"),
    # the spectral-IMU models of sweeps/coupling_ext.yaml and coupling_fusion.yaml
    "vinet_pre_spectral": ("imu_spectral", "image_pre"),
    "vinet_pre_spectral_mdrop": ("imu_spectral", "image_pre"),
    "vinet_16ep": ("imu", "image_pre"),  # sweeps/coupling_scratch.yaml
}
LABELS = {
    "vinet_pre": "VINet pre-trained",
    "vinet": "VINet scratch",
    "vinet_pre_spectral": "VINet pre-trained, spectral IMU",
    "vinet_pre_spectral_mdrop": "VINet pre-trained, spectral IMU, modality dropout",
    "vinet_16ep": "VINet scratch, 16 epochs",
}


def collect(study, spec) -> dict[str, dict[str, dict[str, dict[int, dict]]]]:
    """catalog -> condition -> model -> seed -> metrics, from the study's completed trials."""
    from optuna.trial import TrialState

    out: dict = {}
    for t in study.get_trials(deepcopy=False):
        if t.state != TrialState.COMPLETE or "cell" not in t.user_attrs:
            continue
        cell = json.loads(t.user_attrs["cell"])
        params = cell["params"]
        cat, _, cond = str(params["condition"]).partition("/")
        model = str(params["model"])
        metrics = t.user_attrs.get("metrics") or {}
        out.setdefault(cat, {}).setdefault(cond, {}).setdefault(model, {})[int(cell["seed"])] = {
            k: float(v) for k, v in metrics.items()
        }
    return out


def summarise(res: dict) -> dict[str, dict[str, dict]]:
    """The verdicts' catalogs (verdicts.predictions): per condition the per-seed unknown
    accuracies (seeds that every model of the condition completed, in order) and G of each
    fusion."""
    cats: dict[str, dict[str, dict]] = {}
    for cat, conds in res.items():
        for cond, models in conds.items():
            acc = {
                m: {s: v["test/acc_unknown"] for s, v in seeds.items()}
                for m, seeds in models.items()
            }
            entry = {
                "acc": {m: [a[s] for s in sorted(a)] for m, a in acc.items()},
                "seeds": {m: sorted(a) for m, a in acc.items()},
                "gains": {},
            }
            for fusion, (imu, image) in FUSIONS.items():
                common = sorted(
                    set(acc.get(fusion, {})) & set(acc.get(imu, {})) & set(acc.get(image, {}))
                )
                if common:
                    entry["gains"][fusion] = gain(
                        {m: [acc[m][s] for s in common] for m in (fusion, imu, image)},
                        fusion,
                        imu,
                        image,
                    )
                    entry["gains"][fusion]["seeds"] = common
            entry["gain"] = entry["gains"].get("vinet_pre")
            cats.setdefault(cat, {})[cond] = entry
    return cats


def _ms(values: list[float]) -> str:
    if not values:
        return "–"
    return (
        f"{np.mean(values):.3f} ± {np.std(values, ddof=1):.3f}"
        if len(values) > 1
        else f"{values[0]:.3f}"
    )


def render(
    res: dict, cats: dict, planned: int, study: str = "coupling", spec: str = "sweeps/coupling.yaml"
) -> list[str]:
    md = [
        f"# Coupling study: trained models ({spec})",
        "",
        f"`python -m vinet_lightning.sweep.analysis coupling-gain` (gain.json) on the study(ies) `{study}`; mean ± std "
        "over seeds (a seed sets the split and the initialisation); test on the unknown "
        "terrains against the simulator's own eq. (1) labels.",
        "",
        "| catalog | condition | model | " + " | ".join(h for _, h in METRICS) + " | seeds |",
        "|---|---|---|" + "---|" * len(METRICS) + "---|",
    ]
    for cat, conds in res.items():
        for cond, models in conds.items():
            for model, seeds in models.items():
                cells = [_ms([v[k] for v in seeds.values() if k in v]) for k, _ in METRICS]
                md.append(
                    f"| {cat} | {cond} | {model} | "
                    + " | ".join(cells)
                    + f" | {len(seeds)}/{planned} |"
                )
    shown = [f for f in FUSIONS if f in ("vinet_pre", "vinet") or _ran(cats, f)]
    md += [
        "",
        "| catalog | condition | " + " | ".join(f"G({LABELS[f]})" for f in shown) + " | seeds |",
        "|---|---|" + "---|" * len(shown) + "---|",
    ]
    for cat, conds in cats.items():
        for cond, e in conds.items():
            g = e["gains"]
            n = max((len(x["values"]) for x in g.values()), default=0)
            md.append(
                f"| {cat} | {cond} | " + " | ".join(fmt(g.get(f)) for f in shown) + f" | {n} |"
            )
    md += [
        "",
        "G = acc(VINet) - max(acc(IMU), acc(image pre-trained)) per seed, mean ± 95 % t half-width "
        "(for the spectral-IMU VINets the IMU branch is the spectral one); differences inside the "
        "interval are on par.",
        "",
        "## Predictions (written in sweeps/coupling.yaml before the study ran) beside the outcome",
        "",
        *predictions(cats, who="VINet pre-trained", pretrain=("vinet_pre", "vinet")),
    ]
    return md


def _ran(cats: dict, fusion: str) -> bool:
    return any(fusion in e["gains"] for conds in cats.values() for e in conds.values())


def _shown(path) -> str:
    """``path`` relative to the working directory where it lies under it (as in the md)."""
    p = Path(path).resolve()
    try:
        return p.relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return str(path)


def merge(into: dict, res: dict, study: str, owners: dict) -> None:
    """Add ``res`` (``collect``'s nesting) to ``into``; a cell (catalog, condition, model, seed)
    that two studies both completed is refused, naming both."""
    for cat, conds in res.items():
        for cond, models in conds.items():
            for model, seeds in models.items():
                for seed, metrics in seeds.items():
                    key = (cat, cond, model, seed)
                    if key in owners:
                        raise UserError(
                            f"{cat}/{cond} {model} seed {seed} is in both studies "
                            f"{owners[key]!r} and {study!r}; pass specs whose cells differ"
                        )
                    owners[key] = study
                    into.setdefault(cat, {}).setdefault(cond, {}).setdefault(model, {})[seed] = (
                        metrics
                    )


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The flags of ``coupling-gain``."""
    ap.add_argument(
        "--spec",
        nargs="+",
        default=["coupling"],
        help="sweep spec(s) (names in sweeps/ or paths); several: their studies' cells pooled "
        "by catalog and condition (e.g. coupling coupling_ext coupling_s2)",
    )
    ap.add_argument("--study", default=None, help="study name (one spec; default: its stem)")
    ap.add_argument("--storage", default="sqlite:///registry/optuna.db", help="Optuna storage URL")
    ap.add_argument("--out", default="sweeps/results/coupling/gain.json")


def run(args: argparse.Namespace) -> int:
    """Pool the studies' completed trials, write gain.json, gain.md and gain.png."""
    if args.study and len(args.spec) > 1:
        raise UserError(
            "--study names the study of one spec; with several specs each study is its stem"
        )
    import optuna  # after parsing: --help needs no Optuna

    t0 = time.perf_counter()
    res: dict = {}
    owners: dict = {}
    studies: dict[str, object] = {}
    planned = 0
    sources: set[str] = set()
    shown = []
    for spec_name in args.spec:
        spec = load_spec(spec_name)
        name = args.study or Path(spec.path).stem
        try:
            study = optuna.load_study(study_name=name, storage=args.storage)
        except KeyError:
            raise UserError(
                f"{args.storage}: no study {name!r}; run `make sweep SWEEP={name}` first"
            ) from None
        merge(res, collect(study, spec), name, owners)
        studies[name] = study.user_attrs.get("spec_fingerprint")
        planned = max(planned, len(spec.seeds))
        sources |= {
            c.set.get("data.init_args.sources") for c in spec.choices.get("condition", {}).values()
        } - {None}
        shown.append(_shown(spec.path))
    return _write(args, res, studies, planned, sorted(sources), shown, t0)


def _write(args, res, studies, planned, sources, shown, t0) -> int:
    cats = summarise(res)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    names = list(studies)
    one = len(names) == 1
    write_result(
        out,
        {
            "study": names[0] if one else names,
            "trials": res,
            "summary": cats,
            "seconds": round(time.perf_counter() - t0, 1),
        },
        args=args,
        data=[p for p in sources if Path(p).exists()],
        spec_fingerprint=studies[names[0]] if one else studies,
    )
    out.with_suffix(".md").write_text(
        "\n".join(render(res, cats, planned, ", ".join(names), ", ".join(shown))) + "\n",
        encoding="utf-8",
    )
    series = {}
    for cat, conds in cats.items():
        for fusion, label in LABELS.items():
            s = {c: e["gains"].get(fusion) for c, e in conds.items()}
            if any(s.values()):
                series[f"{cat}: {label}"] = s
    plot_gain(series, out.with_name("gain.png"), "Fusion gain on unknown terrains (trained VINet)")
    done = sum(len(s) for conds in res.values() for m in conds.values() for s in m.values())
    print(f"wrote {out}, {out.with_suffix('.md').name}, gain.png: {done} completed trials")
    for cat, conds in cats.items():
        for cond, e in conds.items():
            gains = ", ".join(f"G({f}) {fmt(g)}" for f, g in e["gains"].items())
            print(f"  {cat}/{cond}: {gains or 'no fusion with both branches'}")
    return 0
