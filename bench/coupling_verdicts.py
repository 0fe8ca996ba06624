"""The coupling study's arithmetic, shared by its two benches (bench_coupling_frozen.py: frozen
features and linear heads; bench_coupling_gain.py: the trained sweep, sweeps/coupling.yaml).

A *condition* is one dataset of one catalog: ``authored``, ``permuted`` or ``rho<r>``. Its
summary holds the per-seed unknown-terrain accuracies of each model (``acc[model]``, seeds in
the same order for every model, since a seed sets the same split for each) and the fusion gain
G = acc(fusion) - max(acc(IMU), acc(image)) per seed with a 95 % t-interval. The predictions
P1-P5 written in sweeps/coupling.yaml before the study ran are judged here, in one place, for
whichever conditions ran; a difference inside its interval counts as on par.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

#: two-sided 95 % Student t quantiles by sample size (n - 1 degrees of freedom)
_T95 = {2: 12.706, 3: 4.303, 4: 3.182, 5: 2.776, 6: 2.571, 7: 2.447, 8: 2.365, 9: 2.306}


def t95(n: int) -> float:
    """The 95 % t quantile for a mean of ``n`` values (NaN for one value)."""
    if n < 2:
        return math.nan
    return _T95.get(n, 1.96)


def interval(values: Sequence[float]) -> dict:
    """Mean and 95 % t half-width of ``values`` (``ci95`` NaN for fewer than two)."""
    v = [float(x) for x in values]
    k = len(v)
    sd = float(np.std(v, ddof=1)) if k > 1 else math.nan
    return {
        "values": v,
        "mean": float(np.mean(v)) if v else math.nan,
        "ci95": t95(k) * sd / math.sqrt(k) if k > 1 else math.nan,
    }


def paired(a: Sequence[float], b: Sequence[float]) -> dict:
    """Per-seed differences a - b with their interval (the seeds pair the same split)."""
    return interval([x - y for x, y in zip(a, b)])


def gain(acc: dict[str, Sequence[float]], fusion: str, imu: str, image: str) -> dict | None:
    """G per seed: ``fusion`` minus the better branch of the same seed; None without them."""
    if not all(acc.get(m) for m in (fusion, imu, image)):
        return None
    n = min(len(acc[m]) for m in (fusion, imu, image))
    return interval([acc[fusion][i] - max(acc[imu][i], acc[image][i]) for i in range(n)])


def rho_of(condition: str) -> float | None:
    """0.5 for ``rho0.5`` / ``paper_rho0.5`` / ``s1/rho0.5``; None for authored or permuted."""
    m = re.search(r"rho([0-9.]*[0-9])", condition)
    return float(m.group(1)) if m else None


def fmt(x: dict | None) -> str:
    if not x:
        return "not run"
    ci = x["ci95"]
    return f"{x['mean']:+.3f} ± {ci:.3f}" if math.isfinite(ci) else f"{x['mean']:+.3f}"


def _zero_inside(x: dict) -> bool:
    ci = x["ci95"] if math.isfinite(x["ci95"]) else 0.0
    return abs(x["mean"]) <= ci


def predictions(
    catalogs: dict[str, dict[str, dict]],
    *,
    who: str,
    imu: str = "imu",
    pretrain: tuple[str, str] | None = None,
) -> list[str]:
    """P1-P5 of sweeps/coupling.yaml judged on ``catalogs``: catalog -> condition -> summary
    (``gain``: an :func:`interval` or None; ``acc``: model -> per-seed accuracies).

    ``who`` names the fusion the gains are of; ``pretrain`` = (pre-trained, scratch) model names
    for P3 (None: not run).
    """
    out = []
    for cat, conds in catalogs.items():
        g = {c: s.get("gain") for c, s in conds.items()}
        by_rho = {rho_of(c): v for c, v in g.items() if rho_of(c) is not None and v}
        perm = next((v for c, v in g.items() if "permuted" in c and v), None)
        auth = next((v for c, v in g.items() if "authored" in c and v), None)
        out.append(f"### Catalog {cat} ({who})")
        out.append("")
        cases = [("rho 0", by_rho.get(0.0)), ("permuted", perm)]
        ran = [(k, v) for k, v in cases if v]
        verdict = "undecided (not run)"
        if ran:
            verdict = "confirmed" if all(abs(v["mean"]) < 0.05 for _, v in ran) else "refuted"
            if len(ran) < len(cases):
                verdict += " for " + ", ".join(k for k, _ in ran) + "; the rest not run"
        out.append(
            f"- P1 (|G| < 0.05 under permuted and at rho 0): {verdict} — G(rho 0) "
            f"{fmt(by_rho.get(0.0))}, G(permuted) {fmt(perm)}."
        )
        if all(by_rho.get(r) for r in (0.0, 0.5, 1.0)):
            a, b, c = (by_rho[r]["mean"] for r in (1.0, 0.5, 0.0))
            verdict = "confirmed" if a > b > c else "refuted"
            out.append(
                f"- P2 (G(1) > G(0.5) > G(0)): {verdict} — G(1) {fmt(by_rho[1.0])}, "
                f"G(0.5) {fmt(by_rho[0.5])}, G(0) {fmt(by_rho[0.0])} (95 % intervals over "
                "seeds; differences inside them are on par)."
            )
        else:
            out.append("- P2: undecided (not every rho ran).")
        out.append(_p3(conds, pretrain))
        out.append(_p4(conds, imu))
        if auth and by_rho.get(0.0) and by_rho.get(1.0):
            lo, hi = sorted((by_rho[0.0]["mean"], by_rho[1.0]["mean"]))
            verdict = "confirmed" if lo <= auth["mean"] <= hi else "refuted"
            out.append(
                f"- P5 (authored between rho 0 and rho 1): {verdict} — G(authored) "
                f"{fmt(auth)}, G(0) {fmt(by_rho[0.0])}, G(1) {fmt(by_rho[1.0])}."
            )
        else:
            out.append("- P5 (authored between rho 0 and rho 1): undecided (not run).")
        out.append("")
    return out


def _p3(conds: dict[str, dict], pretrain: tuple[str, str] | None) -> str:
    if pretrain is None:
        return "- P3 (pre-training helps only where rho > 0): undecided — no scratch cells ran."
    pre, scratch = pretrain
    diffs = {}
    for c, s in conds.items():
        acc = s.get("acc", {})
        if acc.get(pre) and acc.get(scratch):
            diffs[c] = paired(acc[pre], acc[scratch])
    if not diffs:
        return "- P3 (pre-training helps only where rho > 0): undecided (not run)."
    linked = {c: d for c, d in diffs.items() if (rho_of(c) or 0.0) > 0.0}
    unlinked = {c: d for c, d in diffs.items() if c not in linked and "authored" not in c}
    ok = all(d["mean"] > 0 and not _zero_inside(d) for d in linked.values()) and all(
        _zero_inside(d) for d in unlinked.values()
    )
    parts = ", ".join(f"{c} {fmt(d)}" for c, d in diffs.items())
    return (
        f"- P3 (pre-training helps only where rho > 0; {pre} - {scratch} per seed): "
        f"{'confirmed' if ok else 'refuted'} — {parts}."
    )


def _p4(conds: dict[str, dict], imu: str) -> str:
    accs = {c: s["acc"][imu] for c, s in conds.items() if s.get("acc", {}).get(imu)}
    if len(accs) < 2:
        return "- P4: undecided (fewer than two conditions of one catalog ran)."
    means = {c: float(np.mean(v)) for c, v in accs.items()}
    spread = max(means.values()) - min(means.values())
    noise = max(float(np.std(v)) for v in accs.values())
    same = spread <= max(noise, 1e-9)
    return (
        f"- P4 (IMU the same in every condition of a catalog): "
        f"{'confirmed' if same else 'refuted'} — {imu} unknown acc "
        + ", ".join(f"{c} {v:.3f}" for c, v in means.items())
        + f" (spread {spread:.3f}, largest seed std {noise:.3f})."
    )


def plot_gain(series: dict[str, dict[str, dict | None]], path: Path, title: str) -> None:
    """G against rho with 95 % intervals, one colour per series (a catalog × fusion); authored
    and permuted as points left of rho 0."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.6, 3.4))
    drawn = False
    for k, (name, conds) in enumerate(series.items()):
        color = f"C{k}"
        line = []
        for c, g in conds.items():
            if not g:
                continue
            ci = g["ci95"] if math.isfinite(g["ci95"]) else 0.0
            rho = rho_of(c)
            x = rho if rho is not None else (-0.25 if "permuted" in c else -0.15)
            x += 0.015 * k  # series side by side
            ax.errorbar([x], [g["mean"]], yerr=[ci], fmt="o", color=color, capsize=3)
            if rho is not None:
                line.append((x, g["mean"]))
            else:
                ax.annotate(
                    "perm." if "permuted" in c else "auth.",
                    (x, g["mean"]),
                    textcoords="offset points",
                    xytext=(3, 3),
                    fontsize=7,
                    color=color,
                )
            drawn = True
        if line:
            xs, ys = zip(*sorted(line))
            ax.plot(xs, ys, "-", color=color, lw=1, label=name)
    if not drawn:
        plt.close(fig)
        return
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("rho (material coupling); left: authored / permuted")
    ax.set_ylabel("G = acc(fusion) - max(IMU, image)")
    ax.set_title(title, fontsize=8)
    if any(ax.get_legend_handles_labels()[1]):
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
