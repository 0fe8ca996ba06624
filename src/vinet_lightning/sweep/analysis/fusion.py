"""Why the fused head follows the image (issue 18): the predictions F1-F3 of
sweeps/coupling_fusion.yaml judged on 95 % intervals of per-seed differences.

Reads the pooled outcome of the coupling studies (``coupling-gain --spec coupling coupling_ext
coupling_s2 coupling_fusion``) and the modality-reliance results of the fused checkpoints
(``modality-reliance``), nothing else; writes ``fusion.json`` and
``fusion.md``:

- F1: VINet pre-trained (spectral IMU) with modality dropout minus without, unknown-terrain
  accuracy per seed, at rho 1 and rho 0 of each catalog;
- F2: the dropout model's G = acc - max(acc(IMU spectral), acc(image pre-trained)) at rho 1;
- F3: what silencing the IMU costs (acc as trained - acc with F_imu zeroed), dropout minus
  without, per seed.

    python -m vinet_lightning.sweep.analysis coupling-fusion \\
        --gain sweeps/results/coupling-all/gain.json \\
        --reliance bench/results/modality_reliance_coupling_paper.json \\
                   bench/results/modality_reliance_coupling_s2.json \\
        --out sweeps/results/coupling-all/fusion.json
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

from vinet_lightning.errors import UserError
from vinet_lightning.provenance import write_result
from vinet_lightning.sweep.analysis.intervals import difference, fmt, interval, side

__all__ = ["add_arguments", "f1", "f2", "f3", "markdown", "run"]

DROP, PLAIN = "vinet_pre_spectral_mdrop", "vinet_pre_spectral"
CELLS = [(cat, cond) for cat in ("paper", "s2") for cond in ("rho1", "rho0")]


def _seeded(seeds: dict) -> dict:
    """seed -> test/acc_unknown of a ``gain.json`` model entry (seed keys are JSON strings)."""
    return {int(s): m["test/acc_unknown"] for s, m in seeds.items() if "test/acc_unknown" in m}


def _interval(values: dict[int, float]) -> dict:
    seeds = sorted(values)
    return {**interval([values[s] for s in seeds]), "seeds": seeds}


def _verdict(diffs: list[dict]) -> str:
    if not diffs:
        return "undecided (not run)"
    sides = [side(d) for d in diffs]
    if any(s is None for s in sides):
        return "undecided (fewer than two paired seeds)"
    if all(s == 1 for s in sides):
        return "confirmed"
    if any(s == -1 for s in sides):
        return "refuted"
    return "undecided (on par)"


def f1(trials: dict) -> dict:
    out = {}
    for cat, cond in CELLS:
        models = trials.get(cat, {}).get(cond, {})
        if DROP in models and PLAIN in models:
            out[f"{cat}/{cond}"] = difference(
                _interval(_seeded(models[DROP])), _interval(_seeded(models[PLAIN]))
            )
    return out


def f2(summary: dict) -> dict:
    return {
        f"{cat}/rho1": summary[cat]["rho1"]["gains"][DROP]
        for cat in ("paper", "s2")
        if DROP in summary.get(cat, {}).get("rho1", {}).get("gains", {})
    }


def _cell_of(row: dict) -> tuple[str, str, int] | None:
    """(catalog/condition, model, seed) of a modality-reliance row, from its sources and label."""
    m = re.search(r"out/coupling/([a-z0-9]+)_(rho[0-9.]+|permuted|authored)$", row["sources"])
    seed = re.search(r"data\.init_args\.seed=(\d+)", row["label"])
    if not m or not seed:
        return None
    model = DROP if "modality_dropout.yaml" in row["label"] else PLAIN
    return f"{m[1]}/{m[2]}", model, int(seed[1])


def f3(rows: list[dict]) -> dict:
    cost: dict[str, dict[str, dict[int, float]]] = {}
    for r in rows:
        cell = _cell_of(r)
        if cell:
            cond, model, seed = cell
            cost.setdefault(cond, {}).setdefault(model, {})[seed] = r["both"] - r["imu_silenced"]
    out = {}
    for cond, models in sorted(cost.items()):
        if DROP in models and PLAIN in models:
            out[cond] = {
                "cost_with_dropout": _interval(models[DROP]),
                "cost_without": _interval(models[PLAIN]),
                "difference": difference(_interval(models[DROP]), _interval(models[PLAIN])),
            }
    return out


def markdown(res: dict, gain_path: str, reliance: list[str]) -> list[str]:
    md = [
        "# Why the fused head follows the image: F1-F3 of sweeps/coupling_fusion.yaml",
        "",
        f"From `{gain_path}` and `{'`, `'.join(reliance)}` (`python -m vinet_lightning.sweep.analysis coupling-fusion`);"
        " 95 % t-intervals of per-seed differences (a seed sets the split and the initialisation).",
        "",
    ]
    d1 = res["F1"]
    md.append(
        f"- F1 (modality dropout raises VINet pre-trained (spectral IMU) on the unknown terrains, "
        f"per seed, at rho 1 and 0 on both catalogs): {_verdict(list(d1.values()))} — "
        + ", ".join(f"{c} {fmt(d)}" for c, d in d1.items())
        + "."
    )
    d2 = res["F2"]
    reach = ["reaches 0" if d["mean"] + d["ci95"] >= 0 else "below 0" for d in d2.values()]
    verdict2 = (
        "undecided (not run)"
        if not reach
        else "confirmed"
        if all(r == "reaches 0" for r in reach)
        else "refuted"
    )
    md.append(
        f"- F2 (with dropout, G at rho 1 reaches 0 or above on both catalogs): {verdict2} — "
        + ", ".join(f"{c} G {fmt(d)} ({r})" for (c, d), r in zip(d2.items(), reach))
        + "."
    )
    d3 = res["F3"]
    md.append(
        "- F3 (silencing the IMU costs the dropout model more than the model without): "
        f"{_verdict([x['difference'] for x in d3.values()])} — "
        + ", ".join(
            f"{c}: cost {fmt(x['cost_with_dropout'])} with dropout, "
            f"{fmt(x['cost_without'])} without, difference {fmt(x['difference'])}"
            for c, x in d3.items()
        )
        + "."
    )
    return md


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The flags of ``coupling-fusion``."""
    ap.add_argument("--gain", default="sweeps/results/coupling-all/gain.json")
    ap.add_argument("--reliance", nargs="+", default=[])
    ap.add_argument("--out", default="sweeps/results/coupling-all/fusion.json")


def _read(path: str) -> dict:
    """A result file with provenance; anything else is one clear error naming the file."""
    try:
        body = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise UserError(f"{path}: cannot read a result file ({exc})") from None
    if "provenance" not in body:
        raise UserError(f"{path}: not a bench result (no provenance)")
    return body


def run(args: argparse.Namespace) -> int:
    """Judge F1-F3 from the pooled gain and the reliance rows; write fusion.json and fusion.md."""
    gain = _read(args.gain)
    for key in ("trials", "summary"):
        if key not in gain:
            raise UserError(
                f"{args.gain}: no {key!r}; write it with "
                "`python -m vinet_lightning.sweep.analysis coupling-gain`"
            )
    rows = [r for p in args.reliance for r in _read(p).get("rows", [])]
    res = {"F1": f1(gain["trials"]), "F2": f2(gain["summary"]), "F3": f3(rows)}
    out = Path(args.out)
    write_result(out, res, args=args, data=[args.gain, *args.reliance])
    md = markdown(res, args.gain, args.reliance)
    out.with_suffix(".md").write_text("\n".join(md) + "\n", encoding="utf-8")
    print("\n".join(md[4:]))
    print(f"wrote {out}, {out.with_suffix('.md').name}")
    return 0
