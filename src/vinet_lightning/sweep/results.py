"""The study's results as the paper's table: Markdown, LaTeX and CSV (mean ± std over seeds).

Rows are the spec's ``table.rows`` parameters in the spec's order, optional ``table.cols``
parameters spread into columns; each cell holds mean ± std of the completed seeds, how many seeds
completed of those planned, and the paper's own number beside each of its rows. A search sweep
(TPE) gets its best trials instead.
"""

from __future__ import annotations

import csv
import io
import json
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import TrialState

from vinet_lightning.atomic import atomic_write_text
from vinet_lightning.sweep.row_checks import check_rows, write_provenance
from vinet_lightning.sweep.spec import SweepSpec

__all__ = ["Row", "collect_rows", "render_tables", "write_tables"]


@dataclass
class Row:
    """One table row × column group: its parameters and the metric values of its seeds."""

    params: dict[str, Any]
    planned: int
    values: dict[str, list[float]] = field(default_factory=dict)
    failed: int = 0
    pruned: int = 0
    paper: float | None = None

    @property
    def done(self) -> int:
        """Completed seeds."""
        return max((len(v) for v in self.values.values()), default=0)


def _paper_for(spec: SweepSpec, params: dict[str, Any]) -> float | None:
    for entry in spec.table.paper:
        if all(str(params.get(k)) == str(v) for k, v in entry["where"].items()):
            return entry["value"]
    return None


def collect_rows(study: optuna.Study, spec: SweepSpec) -> list[Row]:
    """Group the study's trials by cell (seeds together), in the spec's order."""
    rows: dict[str, Row] = {}
    for cell in spec.cells():
        row = rows.setdefault(cell.group, Row(dict(cell.params), 0))
        row.planned += 1
    for row in rows.values():
        row.paper = _paper_for(spec, row.params)
        row.values = {m: [] for m in _metrics(spec)}
    for t in study.get_trials(deepcopy=False):
        group = t.user_attrs.get("group")
        row = rows.get(group)
        if row is None:
            continue
        if t.state == TrialState.COMPLETE:
            metrics = t.user_attrs.get("metrics") or {}
            for m in _metrics(spec):
                if m in metrics:
                    row.values[m].append(float(metrics[m]))
        elif t.state == TrialState.FAIL and t.user_attrs.get("fail_kind") != "interrupted":
            row.failed += 1  # an interrupted trial (Ctrl-C) is rerun, not a failure of the cell
        elif t.state == TrialState.PRUNED:
            row.pruned += 1
    return list(rows.values())


#: shown beside every test accuracy: what a constant answer scores, balanced accuracy, and the
#: navigation regret of the chosen controllers (lit/nav_metrics.py)
BASELINE_METRICS = ("test/majority_baseline", "test/balanced_acc", "test/regret")


def _metrics(spec: SweepSpec) -> tuple[str, ...]:
    """The spec's table metrics, then the baselines whenever a test accuracy is among them."""
    own = tuple(spec.table.metrics)
    if not any(m.startswith("test/acc") for m in own):
        return own
    return own + tuple(m for m in BASELINE_METRICS if m not in own)


def _fmt_value(v: Any, latex: bool) -> str:
    if v is None:
        return "–" if not latex else "-"
    if v is True or v == "true":
        return r"\checkmark" if latex else "✓"
    if v is False or v == "false":
        return r"$\times$" if latex else "✗"
    return str(v).replace("_", r"\_") if latex else str(v)


def _mean_std(values: list[float]) -> tuple[float | None, float | None]:
    if not values:
        return None, None
    mean = statistics.fmean(values)
    return mean, (statistics.stdev(values) if len(values) > 1 else None)


def _fmt_cell(values: list[float], latex: bool) -> str:
    mean, std = _mean_std(values)
    if mean is None:
        return "–" if not latex else "-"
    if std is None:
        return f"{mean:.3f}"
    return f"{mean:.3f} $\\pm$ {std:.3f}" if latex else f"{mean:.3f} ± {std:.3f}"


def _columns(spec: SweepSpec, rows: list[Row]) -> tuple[list[tuple], list[tuple]]:
    """(row keys, col keys) in first-appearance order."""
    rkeys, ckeys = [], []
    for r in rows:
        rk = tuple(r.params.get(p) for p in spec.table.rows)
        ck = tuple(r.params.get(p) for p in spec.table.cols)
        if rk not in rkeys:
            rkeys.append(rk)
        if ck not in ckeys:
            ckeys.append(ck)
    return rkeys, ckeys


_BASELINE_LABELS = {
    "test/majority_baseline": "majority baseline",
    "test/balanced_acc": "balanced acc",
    "test/regret": "nav regret",
}


def _label(spec: SweepSpec, name: str) -> str:
    return spec.table.labels.get(name, _BASELINE_LABELS.get(name, name.rsplit(".", 1)[-1]))


def _grid_table(spec: SweepSpec, rows: list[Row], latex: bool) -> list[list[str]]:
    rkeys, ckeys = _columns(spec, rows)
    lookup = {
        (
            tuple(r.params.get(p) for p in spec.table.rows),
            tuple(r.params.get(p) for p in spec.table.cols),
        ): r
        for r in rows
    }
    has_paper = bool(spec.table.paper)
    header = [_label(spec, p) for p in spec.table.rows]
    for ck in ckeys:
        suffix = ""
        if spec.table.cols:
            suffix = (
                " ("
                + ", ".join(
                    f"{_label(spec, p)} {_fmt_value(v, latex)}" for p, v in zip(spec.table.cols, ck)
                )
                + ")"
            )
        header += [f"{_label(spec, m)}{suffix}" for m in _metrics(spec)]
        header.append(f"seeds{suffix}")
        if has_paper:
            header.append(f"{spec.table.paper_label}{suffix}")
    out = [header]
    for rk in rkeys:
        line = [_fmt_value(v, latex) for v in rk]
        for ck in ckeys:
            r = lookup.get((rk, ck))
            if r is None:
                line += ["–"] * (len(_metrics(spec)) + 1 + has_paper)
                continue
            line += [_fmt_cell(r.values[m], latex) for m in _metrics(spec)]
            extra = []
            if r.failed:
                extra.append(f"{r.failed} failed")
            if r.pruned:
                extra.append(f"{r.pruned} pruned")
            line.append(f"{r.done}/{r.planned}" + (f" ({', '.join(extra)})" if extra else ""))
            if has_paper:
                line.append("–" if r.paper is None else f"{r.paper:.4f}")
        out.append(line)
    return out


def _search_table(study: optuna.Study, spec: SweepSpec, latex: bool, top: int = 10):
    done = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    done.sort(key=lambda t: t.value, reverse=spec.direction == "maximize")
    params = list(spec.search)
    header = [
        "trial",
        *[_label(spec, p) for p in params],
        *[_label(spec, m) for m in _metrics(spec)],
    ]
    out = [header]
    for t in done[:top]:
        metrics = t.user_attrs.get("metrics") or {}
        line = [str(t.number)]
        for p in params:
            v = t.params.get(p)
            line.append(f"{v:.3g}" if isinstance(v, float) else _fmt_value(v, latex))
        line += [f"{metrics[m]:.4f}" if m in metrics else "–" for m in _metrics(spec)]
        out.append(line)
    return out


def _markdown(spec: SweepSpec, table: list[list[str]], study_name: str, counts: str) -> str:
    lines = [f"# {study_name}", ""]
    if spec.table.caption or spec.description:
        lines += [spec.table.caption or spec.description, ""]
    lines += [
        "| " + " | ".join(table[0]) + " |",
        "|" + "|".join("---" for _ in table[0]) + "|",
        *("| " + " | ".join(r) + " |" for r in table[1:]),
        "",
        f"Mean ± std over the completed seeds; objective {spec.metric} ({spec.direction}). "
        f"Trials: {counts}.",
        "",
    ]
    return "\n".join(lines)


def _latex(spec: SweepSpec, table: list[list[str]], study_name: str) -> str:
    cols = "l" * len(table[0])
    esc = [c.replace("_", r"\_").replace("%", r"\%") for c in table[0]]
    body = [" & ".join(r) + r" \\" for r in table[1:]]
    caption = (spec.table.caption or spec.description or study_name).replace("_", r"\_")
    return "\n".join(
        [
            r"\begin{table}[t]",
            r"\centering",
            f"\\begin{{tabular}}{{{cols}}}",
            r"\toprule",
            " & ".join(f"\\textbf{{{c}}}" for c in esc) + r" \\",
            r"\midrule",
            *body,
            r"\bottomrule",
            r"\end{tabular}",
            f"\\caption{{{caption} (mean $\\pm$ std over seeds)}}",
            f"\\label{{tab:sweep_{study_name.replace('_', '-')}}}",
            r"\end{table}",
            "",
        ]
    )


def _csv(spec: SweepSpec, study: optuna.Study, rows: list[Row]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    if not spec.is_grid:
        w.writerow(["trial", "state", *spec.search, *_metrics(spec)])
        for t in study.get_trials(deepcopy=False):
            m = t.user_attrs.get("metrics") or {}
            w.writerow(
                [
                    t.number,
                    t.state.name,
                    *(t.params.get(p) for p in spec.search),
                    *(m.get(k) for k in _metrics(spec)),
                ]
            )
        return buf.getvalue()
    names = list(dict.fromkeys(p for r in rows for p in r.params))
    head = [*names, "seeds_done", "seeds_planned", "failed", "pruned"]
    for m in _metrics(spec):
        head += [f"{m}_mean", f"{m}_std", f"{m}_values"]
    w.writerow([*head, "paper"])
    for r in rows:
        line: list[Any] = [r.params.get(p, "") for p in names]
        line += [r.done, r.planned, r.failed, r.pruned]
        for m in _metrics(spec):
            mean, std = _mean_std(r.values[m])
            line += [
                "" if mean is None else f"{mean:.6f}",
                "" if std is None else f"{std:.6f}",
                json.dumps([round(v, 6) for v in r.values[m]]),
            ]
        w.writerow([*line, "" if r.paper is None else r.paper])
    return buf.getvalue()


def _counts(study: optuna.Study) -> str:
    from collections import Counter

    c = Counter(t.state.name.lower() for t in study.get_trials(deepcopy=False))
    return ", ".join(f"{v} {k}" for k, v in sorted(c.items())) or "none"


def render_tables(study: optuna.Study, spec: SweepSpec) -> dict[str, str]:
    """``{"table.md": ..., "table.tex": ..., "table.csv": ...}`` for the study now."""
    rows = collect_rows(study, spec) if spec.is_grid else []
    md_rows = _grid_table(spec, rows, False) if spec.is_grid else _search_table(study, spec, False)
    tex_rows = _grid_table(spec, rows, True) if spec.is_grid else _search_table(study, spec, True)
    return {
        "table.md": _markdown(spec, md_rows, study.study_name, _counts(study)),
        "table.tex": _latex(spec, tex_rows, study.study_name),
        "table.csv": _csv(spec, study, rows),
    }


def write_tables(study: optuna.Study, spec: SweepSpec, out_dir: Path) -> list[Path]:
    """Write the three tables into ``out_dir`` atomically, with ``provenance.json``; return
    their paths. A row whose seeds ran with different settings is refused (UserError)."""
    check_rows(study, spec)
    paths = [write_provenance(study, spec, out_dir)]
    for name, text in render_tables(study, spec).items():
        paths.append(atomic_write_text(out_dir / name, text))
    return paths
