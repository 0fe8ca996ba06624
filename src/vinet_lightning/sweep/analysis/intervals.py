"""Paired 95 % intervals over seeds, the arithmetic every study verdict stands on.

A seed sets the same split (and initialisation) in every model and condition of a catalog, so
two series of per-seed values are compared seed by seed where the seeds pair; otherwise their
means are subtracted and their half-widths added in quadrature. An interval is a dict
``{"values", "mean", "ci95"}`` (``ci95`` NaN for fewer than two values), with ``seeds`` where
the seeds are known.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["difference", "fmt", "gain", "in_band", "interval", "paired", "side", "t95"]

#: two-sided 95 % Student t quantiles by sample size (n - 1 degrees of freedom)
_T95 = {2: 12.706, 3: 4.303, 4: 3.182, 5: 2.776, 6: 2.571, 7: 2.447, 8: 2.365, 9: 2.306}


def t95(n: int) -> float:
    """The 95 % t quantile for a mean of ``n`` values (NaN for one value)."""
    if n < 2:
        return math.nan
    if n in _T95:
        return _T95[n]
    from scipy.stats import t as student_t  # beyond the table only: scipy.stats takes 1 s

    return float(student_t.ppf(0.975, n - 1))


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


def difference(a: dict, b: dict) -> dict:
    """``a - b`` of two :func:`interval` s of per-seed values, with ``paired`` saying how: per
    seed over the seeds both name (``seeds``), or position by position where neither names
    them and the counts agree; otherwise (fewer than two common seeds) means subtracted and
    half-widths added in quadrature."""
    sa, sb = a.get("seeds"), b.get("seeds")
    if sa is not None and sb is not None:
        va, vb = dict(zip(sa, a["values"])), dict(zip(sb, b["values"]))
        common = [s for s in sa if s in vb]
        pairs = ([va[s] for s in common], [vb[s] for s in common])
    elif sa is None and sb is None and len(a["values"]) == len(b["values"]):
        common, pairs = None, (a["values"], b["values"])
    else:
        pairs = ([], [])
    if len(pairs[0]) >= 2:
        d = paired(*pairs)
        d["paired"] = True
        if common is not None:
            d["seeds"] = common
        return d
    return {
        "values": [],
        "mean": a["mean"] - b["mean"],
        "ci95": math.hypot(a["ci95"], b["ci95"]),  # NaN when either is
        "paired": False,
    }


def side(x: dict, ref: float = 0.0) -> int | None:
    """+1 where the whole 95 % interval of ``x`` lies above ``ref``, -1 below it, 0 where it
    holds ``ref`` (on par); None without an interval (one seed)."""
    ci = x["ci95"]
    if not math.isfinite(ci):
        return None
    if x["mean"] - ci > ref:
        return 1
    if x["mean"] + ci < ref:
        return -1
    return 0


def in_band(x: dict, half: float) -> str | None:
    """Where the 95 % interval of ``x`` lies against the band (-half, half): ``inside`` (all of
    it), ``outside`` (none of it: |x| >= half across the interval) or ``straddles``; None
    without an interval."""
    ci = x["ci95"]
    if not math.isfinite(ci):
        return None
    lo, hi = x["mean"] - ci, x["mean"] + ci
    if -half < lo and hi < half:
        return "inside"
    if lo >= half or hi <= -half:
        return "outside"
    return "straddles"


def gain(acc: dict[str, Sequence[float]], fusion: str, imu: str, image: str) -> dict | None:
    """G per seed: ``fusion`` minus the better branch of the same seed; None without them."""
    if not all(acc.get(m) for m in (fusion, imu, image)):
        return None
    n = min(len(acc[m]) for m in (fusion, imu, image))
    return interval([acc[fusion][i] - max(acc[imu][i], acc[image][i]) for i in range(n)])


def fmt(x: dict | None) -> str:
    """``+0.123 ± 0.045`` (no half-width for one seed), ``not run`` for None."""
    if not x:
        return "not run"
    ci = x["ci95"]
    return f"{x['mean']:+.3f} ± {ci:.3f}" if math.isfinite(ci) else f"{x['mean']:+.3f}"
