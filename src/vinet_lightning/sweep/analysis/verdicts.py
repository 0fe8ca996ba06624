"""The coupling study's predictions P1-P5 (written in sweeps/coupling.yaml before the study ran),
judged in one place for whichever conditions ran, by the trained sweep (coupling_gain.py) and
the frozen-feature variant (frozen.py) alike.

A *condition* is one dataset of one catalog: ``authored``, ``permuted`` or ``rho<r>``. Its
summary holds the per-seed unknown-terrain accuracies of each model (``acc[model]``, seeds in
the same order for every model, since a seed sets the same split for each; ``seeds[model]``
names them where known) and the fusion gain G = acc(fusion) - max(acc(IMU), acc(image)) per
seed with a 95 % t-interval (``seeds`` in it where known). The verdicts stand on intervals
(intervals.py), never on means alone: a difference whose interval holds 0 counts as on par, a
G whose interval straddles P1's band as undecided.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from vinet_lightning.sweep.analysis.intervals import difference, fmt, in_band, interval, side

__all__ = ["BAND", "predictions", "rho_of"]

#: P1's band: |G| below it is "about 0"
BAND = 0.05
#: a difference's interval against 0, in the verdicts' words
_SIDE = {1: "above 0", -1: "below 0", 0: "on par", None: "one seed, no interval"}


def rho_of(condition: str) -> float | None:
    """0.5 for ``rho0.5`` / ``paper_rho0.5`` / ``s1/rho0.5``; None for authored or permuted."""
    m = re.search(r"rho([0-9.]*[0-9])", condition)
    return float(m.group(1)) if m else None


def _how(diffs: Sequence[dict]) -> str:
    """How the differences ``diffs`` were formed, for a verdict's closing parenthesis."""
    if all(d.get("paired") for d in diffs):
        return "95 % t-intervals of the per-seed differences"
    return (
        "95 % intervals; differences per seed where the seeds pair, else means subtracted and "
        "half-widths added in quadrature"
    )


def predictions(
    catalogs: dict[str, dict[str, dict]],
    *,
    who: str,
    imu: str = "imu",
    pretrain: tuple[str, str] | None = None,
) -> list[str]:
    """P1-P5 of sweeps/coupling.yaml judged on ``catalogs``: catalog -> condition -> summary
    (``gain``: an :func:`interval` or None; ``acc``: model -> per-seed accuracies; optional
    ``seeds``: model -> the seeds of ``acc``).

    ``who`` names the fusion the gains are of; ``pretrain`` = (pre-trained, scratch) model names
    for P3 (None: not run).
    """
    out = [
        "Judged on 95 % intervals (vinet_lightning.sweep.analysis.verdicts), not on means: a difference whose "
        f"interval holds 0 is on par; a G whose interval straddles P1's band ±{BAND} leaves P1 "
        "undecided.",
        "",
    ]
    for cat, conds in catalogs.items():
        g = {c: s.get("gain") for c, s in conds.items()}
        by_rho = {rho_of(c): v for c, v in g.items() if rho_of(c) is not None and v}
        perm = next((v for c, v in g.items() if "permuted" in c and v), None)
        auth = next((v for c, v in g.items() if "authored" in c and v), None)
        out += [f"### Catalog {cat} ({who})", ""]
        out.append(_p1(by_rho.get(0.0), perm))
        out.append(_p2(by_rho))
        out.append(_p3(conds, pretrain))
        out.append(_p4(conds, imu))
        out.append(_p5(auth, by_rho.get(0.0), by_rho.get(1.0)))
        out.append("")
    return out


def _p1(rho0: dict | None, perm: dict | None) -> str:
    head = f"- P1 (|G| < {BAND} under permuted and at rho 0)"
    cases = [("rho 0", rho0), ("permuted", perm)]
    ran = [(k, v, in_band(v, BAND)) for k, v in cases if v]
    where = {"inside": "inside", "outside": "outside", "straddles": "straddles", None: "one seed"}
    parts = ", ".join(
        f"G({k}) {fmt(v)}" + (f" ({where[in_band(v, BAND)]} ±{BAND})" if v else "")
        for k, v in cases
    )
    if not ran:
        return f"{head}: undecided (not run) — {parts}."
    states = [s for _, _, s in ran]
    if "outside" in states:
        verdict = "refuted"
    elif all(s == "inside" for s in states):
        verdict = "confirmed"
    elif "straddles" in states:
        n = states.count("straddles")
        verdict = f"undecided (the interval{'s' * (n > 1)} straddle{'s' * (n == 1)} the band)"
    else:
        verdict = "undecided (one seed: no interval)"
    if len(ran) < len(cases):
        verdict += " for " + ", ".join(k for k, _, _ in ran) + "; the rest not run"
    return f"{head}: {verdict} — {parts}."


def _p2(by_rho: dict[float, dict]) -> str:
    head = "- P2 (G(1) > G(0.5) > G(0))"
    if not all(by_rho.get(r) for r in (0.0, 0.5, 1.0)):
        return f"{head}: undecided (not every rho ran)."
    steps = [
        (f"G({hi:g}) - G({lo:g})", difference(by_rho[hi], by_rho[lo]))
        for hi, lo in ((1.0, 0.5), (0.5, 0.0))
    ]
    sides = [side(d) for _, d in steps]
    word = {1: "rises", -1: "falls", 0: "on par", None: "one seed, no interval"}
    if -1 in sides:
        verdict = "refuted (" + ", ".join(n for (n, _), s in zip(steps, sides) if s == -1)
        verdict += " < 0, its interval excluding 0)"
    elif all(s == 1 for s in sides):
        verdict = "confirmed"
    else:
        verdict = (
            "undecided ("
            + ", ".join(f"{n} {word[s]}" for (n, _), s in zip(steps, sides) if s != 1)
            + ")"
        )
    return (
        f"{head}: {verdict} — G(1) {fmt(by_rho[1.0])}, G(0.5) {fmt(by_rho[0.5])}, "
        f"G(0) {fmt(by_rho[0.0])}; "
        + ", ".join(f"{n} {fmt(d)} ({word[s]})" for (n, d), s in zip(steps, sides))
        + f" ({_how([d for _, d in steps])})."
    )


def _series(s: dict, model: str) -> dict:
    """A condition's per-seed accuracies of ``model`` as an interval, its seeds where known."""
    x = interval(s["acc"][model])
    seeds = s.get("seeds", {}).get(model)
    if seeds is not None:
        x["seeds"] = list(seeds)
    return x


def _p3(conds: dict[str, dict], pretrain: tuple[str, str] | None) -> str:
    head = "- P3 (pre-training helps only where rho > 0"
    if pretrain is None:
        return f"{head}): undecided — no scratch cells ran."
    pre, scratch = pretrain
    diffs = {}
    for c, s in conds.items():
        acc = s.get("acc", {})
        if acc.get(pre) and acc.get(scratch):
            diffs[c] = difference(_series(s, pre), _series(s, scratch))
    if not diffs:
        return f"{head}): undecided (not run)."
    linked = [c for c in diffs if (rho_of(c) or 0.0) > 0.0]
    unlinked = [c for c in diffs if c not in linked and "authored" not in c]
    sides = {c: side(d) for c, d in diffs.items()}
    # refuted: it hurts where it should help, or makes a difference where it should make none
    hurts = [c for c in linked if sides[c] == -1]
    moves = [c for c in unlinked if sides[c] in (1, -1)]
    if hurts or moves:
        why = []
        if hurts:
            why.append("it hurts where rho > 0: " + ", ".join(f"{c} below 0" for c in hurts))
        if moves:
            why.append(
                "it makes a difference at rho 0 / permuted: "
                + ", ".join(f"{c} {_SIDE[sides[c]]}" for c in moves)
            )
        verdict = "refuted (" + "; ".join(why) + ")"
    elif linked and all(sides[c] == 1 for c in linked) and all(sides[c] == 0 for c in unlinked):
        verdict = "confirmed"
    else:
        open_ = [c for c in linked + unlinked if sides[c] != (1 if c in linked else 0)]
        verdict = (
            "undecided ("
            + (", ".join(f"{c} {_SIDE[sides[c]]}" for c in open_) or "no rho > 0 ran")
            + ")"
        )
    parts = ", ".join(f"{c} {fmt(d)} ({_SIDE[sides[c]]})" for c, d in diffs.items())
    return (
        f"{head}; {pre} - {scratch} per seed): {verdict} — {parts} ({_how(list(diffs.values()))})."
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
        + f" (spread {spread:.3f} {'within' if same else 'beyond'} the largest seed std "
        f"{noise:.3f}: {'on par' if same else 'not on par'})."
    )


def _p5(auth: dict | None, rho0: dict | None, rho1: dict | None) -> str:
    head = "- P5 (authored between rho 0 and rho 1)"
    if not (auth and rho0 and rho1):
        return f"{head}: undecided (not run)."
    ends = {"G(0)": rho0, "G(1)": rho1}
    d = {k: difference(auth, v) for k, v in ends.items()}
    lo, hi = sorted(ends, key=lambda k: ends[k]["mean"])
    s_lo, s_hi = side(d[lo]), side(d[hi])
    if s_lo == -1 or s_hi == 1:
        beyond = f"below {lo}" if s_lo == -1 else f"above {hi}"
        verdict = f"refuted (authored {beyond}, beyond the intervals)"
    elif s_lo == 1 and s_hi == -1:
        verdict = "confirmed (between, beyond the intervals of both ends)"
    else:
        par = [k for k, s in ((lo, s_lo), (hi, s_hi)) if s == 0]
        verdict = (
            f"undecided (on par with {' and '.join(sorted(par))})"
            if par
            else "undecided (one seed: no interval)"
        )
    return (
        f"{head}: {verdict} — G(authored) {fmt(auth)}, G(0) {fmt(rho0)}, G(1) {fmt(rho1)}; "
        + ", ".join(f"G(authored) - {k} {fmt(x)} ({_SIDE[side(x)]})" for k, x in d.items())
        + f" ({_how(list(d.values()))})."
    )
