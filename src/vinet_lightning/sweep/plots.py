"""PNG plots of a study: the objective per parameter (grid), learning curves (the intermediate
metric per epoch, mean ± std over seeds of each cell), the table's first metric per row beside the
paper's number and the test set's majority baseline (grid specs with ``table.paper``),
optimisation history and parameter importance (search)."""

from __future__ import annotations

import statistics
import warnings
from pathlib import Path

import optuna
from optuna.trial import TrialState

from vinet_lightning.sweep.results import collect_rows
from vinet_lightning.sweep.spec import SweepSpec

__all__ = ["versus_paper", "write_plots"]


def _save(fig, path: Path) -> Path:
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    tmp.replace(path)
    return path


def _per_parameter(study: optuna.Study, spec: SweepSpec, out_dir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    paths = []
    for metric in dict.fromkeys([spec.metric, *spec.table.metrics]):
        for p in spec.param_names():
            values = list(dict.fromkeys(str(t.params[p]) for t in done if p in t.params))
            if len(values) < 2:
                continue
            series: dict[str, dict[str, list[float]]] = {}
            for t in done:
                m = (t.user_attrs.get("metrics") or {}).get(metric)
                if p not in t.params or m is None:
                    continue
                others = ", ".join(
                    f"{k.rsplit('.', 1)[-1]}={v}"
                    for k, v in t.params.items()
                    if k not in (p, "seed")
                )
                series.setdefault(others or "all", {}).setdefault(str(t.params[p]), []).append(m)
            fig, ax = plt.subplots(figsize=(6.5, 4))
            xs = range(len(values))
            for name, by_value in series.items():
                mean = [
                    statistics.fmean(by_value[v]) if v in by_value else float("nan") for v in values
                ]
                std = [
                    statistics.stdev(by_value[v]) if len(by_value.get(v, [])) > 1 else 0.0
                    for v in values
                ]
                ax.errorbar(list(xs), mean, yerr=std, marker="o", capsize=3, label=name)
            ax.set_xticks(list(xs), values, rotation=20)
            ax.set_xlabel(spec.table.labels.get(p, p))
            ax.set_ylabel(metric)
            ax.set_title(f"{study.study_name}: {metric} per {p.rsplit('.', 1)[-1]} (mean ± std)")
            if 1 < len(series) <= 12:
                ax.legend(fontsize=7)
            ax.grid(alpha=0.3)
            safe = f"{metric}_by_{p}".replace("/", "_")
            paths.append(_save(fig, out_dir / f"{safe}.png"))
            plt.close(fig)
    return paths


def _learning_curves(study: optuna.Study, spec: SweepSpec, out_dir: Path) -> list[Path]:
    """``learning_curves.png``: the intermediate metric per epoch of every completed trial, one
    line per cell (mean over its seeds, a band of ± std): whether the budget has converged."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells: dict[str, list[dict[int, float]]] = {}
    for t in study.get_trials(deepcopy=False):
        if t.state != TrialState.COMPLETE or not t.intermediate_values:
            continue
        name = ", ".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in t.params.items() if k != "seed")
        cells.setdefault(name or "all", []).append(dict(t.intermediate_values))
    if not cells:
        return []
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for name, curves in sorted(cells.items()):
        steps = sorted(set().union(*curves))
        mean = [statistics.fmean(c[s] for c in curves if s in c) for s in steps]
        std = [
            statistics.stdev([c[s] for c in curves if s in c])
            if sum(s in c for c in curves) > 1
            else 0.0
            for s in steps
        ]
        line = ax.plot(steps, mean, marker=".", label=f"{name} (n={len(curves)})")[0]
        lo = [m - d for m, d in zip(mean, std)]
        hi = [m + d for m, d in zip(mean, std)]
        ax.fill_between(steps, lo, hi, color=line.get_color(), alpha=0.15)
    ax.set_xlabel("epoch")
    ax.set_ylabel(spec.intermediate or spec.metric)
    ax.set_title(f"{study.study_name}: learning curves (mean ± std over seeds)")
    ax.grid(alpha=0.3)
    if len(cells) <= 20:
        ax.legend(fontsize=6, loc="best")
    path = _save(fig, out_dir / "learning_curves.png")
    plt.close(fig)
    return [path]


def versus_paper(study: optuna.Study, spec: SweepSpec) -> list[dict]:
    """Per table row with results: its label, the first table metric's mean and std over seeds,
    the paper's number (None where the paper has none) and the mean majority baseline of the
    row's test sets (None unless the metric is a test metric). Empty without ``table.paper``."""
    if not spec.table.paper or not spec.table.metrics:
        return []
    metric = spec.table.metrics[0]
    out = []
    for r in collect_rows(study, spec):
        v = r.values.get(metric)
        if not v:
            continue
        base = r.values.get("test/majority_baseline") if metric.startswith("test/") else None
        out.append(
            {
                "label": ", ".join(
                    f"{r.params[k]:.3g}" if isinstance(r.params[k], float) else str(r.params[k])
                    for k in spec.table.rows
                    if r.params.get(k) is not None
                ),
                "mean": statistics.fmean(v),
                "std": statistics.stdev(v) if len(v) > 1 else 0.0,
                "paper": r.paper,
                "majority": statistics.fmean(base) if base else None,
            }
        )
    return out


def _versus_paper(study: optuna.Study, spec: SweepSpec, out_dir: Path) -> list[Path]:
    """``vs_paper.png``: :func:`versus_paper` drawn — ours as bars (± std), the paper's number
    as a marker, the majority baseline as a tick: the figure to read beside the paper's table."""
    points = versus_paper(study, spec)
    if not points:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metric = spec.table.metrics[0]
    xs = list(range(len(points)))
    fig, ax = plt.subplots(figsize=(max(5.0, 0.55 * len(points) + 2.5), 4.2))
    ax.bar(
        xs,
        [p["mean"] for p in points],
        yerr=[p["std"] for p in points],
        capsize=3,
        color="C0",
        alpha=0.8,
        label="ours (mean ± std over seeds)",
    )
    for key, style, label in (
        ("paper", dict(marker="D", color="C3", ls=""), spec.table.paper_label),
        ("majority", dict(marker="_", color="k", ls="", markersize=18, mew=2), "majority baseline"),
    ):
        pts = [(x, p[key]) for x, p in zip(xs, points) if p[key] is not None]
        if pts:
            ax.plot(*zip(*pts), label=label, **style)
    ax.set_xticks(xs, [p["label"] for p in points], rotation=35, ha="right", fontsize=7)
    ax.set_xlabel(
        ", ".join(spec.table.labels.get(k, k.rsplit(".", 1)[-1]) for k in spec.table.rows)
    )
    ax.set_ylabel(spec.table.labels.get(metric, metric))
    ax.set_ylim(0, 1)
    ax.set_title(f"{study.study_name}: {metric} beside the paper", fontsize=9)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    path = _save(fig, out_dir / "vs_paper.png")
    plt.close(fig)
    return [path]


def _search_plots(study: optuna.Study, out_dir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.visualization import matplotlib as ovm

    paths = []
    done = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # optuna.visualization.matplotlib is "experimental"
        if done:
            ax = ovm.plot_optimization_history(study)
            paths.append(_save(ax.figure, out_dir / "history.png"))
            plt.close(ax.figure)
        if len(done) >= 2:
            try:
                ax = ovm.plot_param_importances(study)
                paths.append(_save(ax.figure, out_dir / "importance.png"))
                plt.close(ax.figure)
            except (ValueError, RuntimeError, ZeroDivisionError):
                pass  # every completed trial has the same value: no importance to show
    return paths


def write_plots(study: optuna.Study, spec: SweepSpec, out_dir: Path) -> list[Path]:
    """Write the study's PNGs into ``out_dir``; return their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = _per_parameter(study, spec, out_dir)
    paths += _learning_curves(study, spec, out_dir)
    if spec.is_grid:
        paths += _versus_paper(study, spec, out_dir)
    if not spec.is_grid:
        paths += _search_plots(study, out_dir)
    return paths
