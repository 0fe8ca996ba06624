"""Why does the look not predict the navigation class in the material world? (issue 18)

For the paper-like material catalog (``paper_material``, labels ``sim_eq1_material``) and each
unknown terrain, this script lists side by side:

- the eq. (1) label (best controller) with its margin: the runner-up's tracking RMSE over the
  best one's (a margin near 1 is a near-tie, where a "wrong" class costs little);
- the nearest known terrain in *material* space (structure one-hot, log element size,
  looseness, plant cover, moisture, polish; the nuisances hue and brightness left out), in
  *physical-parameter* space (the sim Physical: rolling resistance, slip, slip gain, turning
  resistance, ICR expansion, deadband, log roughness level, compliance, vibration slip), in
  *texture-parameter* space (family one-hot, mean colour, log scale, variation), each z-scored
  over the catalog's classified terrains, with the regret of choosing it;
- the nearest known class in frozen EfficientNet-Lite0 feature space (ImageNet weights, the
  probe's patches: probe.py), with the z-scored Euclidean and the cosine metric,
  with the look fixed per terrain (``appearance: fixed``) and varied per log (``per_log``), and
  the share of every unknown terrain's patches each known class attracts;
- for the Euclidean metric, the distance of each known centroid from the known terrains' mean
  (a centroid close to the mean attracts samples far from every class: "hubness").

    python -m vinet_lightning.sweep.analysis coupling-diagnosis \\
        --out sweeps/results/coupling_probe/diagnosis.json
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from vinet_lightning.data.labels import load_label_table
from vinet_lightning.errors import UserError
from vinet_lightning.lit.nav_metrics import choice_regret
from vinet_lightning.provenance import write_result
from vinet_lightning.sweep.analysis.probe import lite0, nearest_centroid, patches
from vinet_lightning.terrains import load_catalog

__all__ = [
    "add_arguments",
    "centroid_analysis",
    "lite0_features",
    "material_vector",
    "nearest_known",
    "physical_vector",
    "run",
    "texture_vector",
    "zscore",
]

CATALOG, TABLE = "paper_material", "sim_eq1_material"


def zscore(rows: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each row's vector z-scored over all rows (a constant coordinate is left unscaled)."""
    x = np.stack(list(rows.values()))
    mu, sd = x.mean(0), x.std(0)
    sd[sd < 1e-9] = 1.0
    return {k: (v - mu) / sd for k, v in rows.items()}


def material_vector(m, structures) -> np.ndarray:
    one = [1.0 if m.structure == s else 0.0 for s in structures]
    return np.r_[one, np.log(m.element_size_m), m.looseness, m.cover, m.moisture, m.polish]


def physical_vector(p) -> np.ndarray:
    return np.r_[
        p.rolling_resistance,
        p.slip,
        p.slip_gain,
        p.turning_resistance,
        p.icr_expansion,
        p.deadband,
        np.log(p.roughness.level),
        p.compliance,
        p.vibration_slip,
    ]


def texture_vector(v, families) -> np.ndarray:
    one = [1.0 if v.family == f else 0.0 for f in families]
    col = np.asarray(v.colors, dtype=float).mean(0) / 255.0
    return np.r_[one, col, np.log(v.scale_m), v.variation]


def nearest_known(z: dict[str, np.ndarray], t: str, known: list[str]) -> tuple[str, float]:
    """The terrain of ``known`` nearest to ``t`` in ``z`` (Euclidean), and its distance."""
    d = {k: float(np.linalg.norm(z[t] - z[k])) for k in known}
    k = min(d, key=d.get)
    return k, d[k]


def _spearman(a: np.ndarray, b: np.ndarray) -> float:
    ra, rb = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
    return float(np.corrcoef(ra, rb)[0, 1])


def _terrains(spec, appearance: str) -> dict:
    """The log's terrains; ``neutral``: every material's nuisances (hue_deg, brightness) set to
    0 and 1 before its look is derived (a diagnostic: does the nuisance drive the features?)."""
    from dataclasses import replace

    from vinet_lightning.sim.dataset import log_terrains
    from vinet_lightning.sim.material import material_visual, mixed_material

    out = log_terrains(spec)
    if appearance == "neutral":
        for n in spec.pool:
            m = replace(out[n].material, hue_deg=0.0, brightness=1.0)
            look = replace(
                mixed_material(m, spec.rho, spec.profile_seed, n), hue_deg=0.0, brightness=1.0
            )
            out[n] = replace(out[n], visual=material_visual(look))
    return out


def lite0_features(cat, appearance: str, rho: float, args) -> dict[str, list[np.ndarray]]:
    """Lite0 features of every classified terrain's patches, one array per log (the probe's
    drive, render and crop)."""
    from vinet_lightning.sim.dataset import LogSpec  # after parsing: the simulator
    from vinet_lightning.sim.recorder import make_driver
    from vinet_lightning.sim.robot import load_robot
    from vinet_lightning.sim.simulator import Simulator
    from vinet_lightning.sim.world import load_world

    robot, features = load_robot(), lite0()
    pool = tuple(cat.classified)
    out: dict[str, list[np.ndarray]] = {t: [] for t in pool}
    for ti, terrain in enumerate(pool):
        for k in range(args.logs):
            seed = args.seed + 1000 * k + ti
            look = "fixed" if appearance == "neutral" else appearance
            spec = LogSpec(
                f"{terrain}_{k}",
                f"field_{terrain}",
                "perception",
                seed,
                args.duration,
                "wander",
                True,
                False,
                "material",
                rho,
                look,
                args.seed,
                pool,
            )
            world = load_world(spec.world, terrains=_terrains(spec, appearance))
            sim = Simulator(world, robot=robot, seed=seed)
            ro = sim.run(
                make_driver("wander", robot, world, seed), args.duration, keep_history=True
            )
            out[terrain].append(features(patches(sim, world, robot, ro, args.frames)))
    return out


def centroid_analysis(feats, known, unknown, labels, ev, metric: str) -> dict:
    """The probe's nearest centroids on ``feats`` with the hubness and regret figures."""
    train = {t: np.concatenate(feats[t]) for t in known}
    test = {t: np.concatenate(feats[t]) for t in unknown}
    r = nearest_centroid(train, test, labels, known, metric)
    tr = {t: np.concatenate(feats[t][:-1]) for t in known}
    te = {t: feats[t][-1] for t in known}
    r["known_acc"] = nearest_centroid(tr, te, {t: t for t in known}, known, metric)["acc"]
    xs = np.concatenate([train[c] for c in known])
    mu, sd = xs.mean(0), xs.std(0) + 1e-6
    r["centroid_norm_z"] = {c: float(np.linalg.norm(((train[c] - mu) / sd).mean(0))) for c in known}
    r["sample_norm_z"] = {
        t: float(np.linalg.norm((x - mu) / sd, axis=1).mean()) for t, x in {**train, **test}.items()
    }
    reg, n = 0.0, 0
    for t, p in r["per_terrain"].items():
        for c, cnt in p["predicted"].items():
            reg += cnt * choice_regret(ev[t], c)
            n += cnt
    r["regret"] = reg / n
    # nearest known class of each unknown terrain's mean feature (one vote per terrain)
    nearest = {}
    for t in unknown:
        z = (test[t].mean(0) - mu) / sd
        cents = {c: ((train[c] - mu) / sd).mean(0) for c in known}
        if metric == "cosine":
            z = (test[t].mean(0) - mu) / np.linalg.norm(test[t].mean(0) - mu)
            cents = {c: (v := train[c].mean(0) - mu) / np.linalg.norm(v) for c in known}
        nearest[t] = min(known, key=lambda c: float(np.linalg.norm(z - cents[c])))
    r["nearest_of_mean"] = nearest
    return r


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The flags of ``coupling-diagnosis``."""
    ap.add_argument("--logs", type=int, default=3, help="logs per terrain (Lite0 part)")
    ap.add_argument("--duration", type=float, default=6.0, help="seconds per log")
    ap.add_argument("--frames", type=int, default=6, help="camera patches per log")
    ap.add_argument("--rho", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-lite0", action="store_true", help="parameter spaces only")
    ap.add_argument(
        "--appearances",
        nargs="+",
        default=["fixed", "per_log"],
        choices=["fixed", "per_log", "neutral"],
        help="looks for the Lite0 part (neutral: nuisances hue/brightness off)",
    )
    ap.add_argument("--out", default="sweeps/results/coupling_probe/diagnosis.json")


def run(args: argparse.Namespace) -> int:
    """The parameter spaces (and, unless --no-lite0, the Lite0 part); write json and md."""
    from vinet_lightning.sim.material import STRUCTURES  # after parsing: the simulator
    from vinet_lightning.sim.terrain import load_terrains

    t0 = time.perf_counter()
    cat, table = load_catalog(CATALOG), load_label_table(TABLE)
    sim = load_terrains()
    known, unknown = list(cat.known), list(cat.unknown)
    pool = list(cat.classified)
    if list(table.classes) != known:  # the class order the probe and the data module rely on
        raise UserError(f"{table.source_path}: classes {table.classes} != catalog known {known}")
    families = sorted({sim[t].visual.family for t in pool})
    spaces = {
        "material": zscore({t: material_vector(sim[t].material, STRUCTURES) for t in pool}),
        "physical": zscore({t: physical_vector(sim[t].physical) for t in pool}),
        "texture": zscore({t: texture_vector(sim[t].visual, families) for t in pool}),
    }
    rows = {}
    for t in unknown:
        ev = table.evidence[t]
        rm = sorted((float(e["overall"]), c) for c, e in ev.items())
        row = {
            "label": table.labels[t],
            "rmse": {c: float(e["overall"]) for c, e in ev.items()},
            "runner_up": rm[1][1],
            "margin": rm[1][0] / rm[0][0],
        }
        if rm[0][1] != table.labels[t]:
            raise UserError(f"{table.source_path}: label of {t} is not its best controller")
        for name, z in spaces.items():
            k, d = nearest_known(z, t, known)
            row[name] = {"nearest": k, "distance": d, "regret": choice_regret(ev, k)}
        rows[t] = row
    # does distance in one space predict distance in another? (pairs of classified terrains)
    iu = np.triu_indices(len(pool), 1)

    def pdist(z):
        x = np.stack([z[t] for t in pool])
        return np.linalg.norm(x[:, None] - x[None], axis=-1)[iu]

    rank = {
        f"{a}~{b}": _spearman(pdist(spaces[a]), pdist(spaces[b]))
        for a, b in (("material", "physical"), ("material", "texture"), ("texture", "physical"))
    }
    body = {
        "catalog": CATALOG,
        "label_table": table.source_path,
        "unknown": rows,
        "rank_correlation_pairwise_distances": rank,
    }
    acc = {
        n: float(np.mean([rows[t][n]["nearest"] == rows[t]["label"] for t in unknown]))
        for n in spaces
    }
    body["nearest_is_label"] = acc
    lite = {}
    if not args.no_lite0:
        for appearance in args.appearances:
            feats = lite0_features(cat, appearance, args.rho, args)
            fx = {t: np.concatenate(f).mean(0) for t, f in feats.items()}
            rank[f"lite0_{appearance}~physical"] = _spearman(
                pdist(zscore(fx)), pdist(spaces["physical"])
            )
            rank[f"lite0_{appearance}~texture"] = _spearman(
                pdist(zscore(fx)), pdist(spaces["texture"])
            )
            for metric in ("euclidean", "cosine"):
                r = centroid_analysis(feats, known, unknown, table.labels, table.evidence, metric)
                lite[f"{appearance}/{metric}"] = r
                print(
                    f"lite0 {appearance:<8} {metric:<9} unknown acc {r['acc']:.3f} "
                    f"(majority {r['majority']:.3f}) regret {r['regret']:.3f} "
                    f"known acc {r['known_acc']:.3f}"
                )
        body["lite0"] = lite
    body["seconds"] = round(time.perf_counter() - t0, 1)
    body["settings"] = {
        "logs": args.logs,
        "duration_s": args.duration,
        "frames": args.frames,
        "rho": args.rho,
        "seed": args.seed,
        "appearances": args.appearances,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_result(out, body, args=args, seed=args.seed)
    out.with_suffix(".md").write_text(_markdown(body, known, unknown))
    print(f"wrote {out} and {out.with_suffix('.md')} ({body['seconds']} s)")
    return 0


def _short(n: str) -> str:
    return n.removeprefix("m_")


def _markdown(body: dict, known: list[str], unknown: list[str]) -> str:
    rows = body["unknown"]
    lite = body.get("lite0", {})
    md = [
        "# Coupling diagnosis: paper-like material catalog (no training)",
        "",
        f"`python -m vinet_lightning.sweep.analysis coupling-diagnosis` ({body['settings']}); "
        "labels "
        f"{body['label_table']}. Nearest known terrain per space (regret of choosing it: its "
        "controller's tracking RMSE over the best one's, minus 1). Lite0 columns: the class most "
        "of the terrain's patches go to (nearest class centroid), rho "
        f"{body['settings']['rho']}.",
        "",
    ]
    lcols = list(lite)
    head = ["unknown", "eq.(1) label", "margin (2nd/best)", "material", "physical", "texture"]
    head += [f"Lite0 {c}" for c in lcols]
    md += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for t in unknown:
        r = rows[t]
        cells = [_short(t), _short(r["label"]), f"{r['margin']:.2f} ({_short(r['runner_up'])})"]
        for s in ("material", "physical", "texture"):
            mark = "" if r[s]["nearest"] == r["label"] else " ✗"
            cells.append(f"{_short(r[s]['nearest'])} ({r[s]['regret']:.2f}){mark}")
        for c in lcols:
            p = lite[c]["per_terrain"][t]["predicted"]
            top = max(p, key=p.get)
            n = sum(p.values())
            cells.append(f"{_short(top)} {p[top]}/{n}" + ("" if top == r["label"] else " ✗"))
        md.append("| " + " | ".join(cells) + " |")
    md += [
        "",
        "Nearest is the eq. (1) label (share of the 6 unknown terrains): "
        + ", ".join(f"{k} {v:.2f}" for k, v in body["nearest_is_label"].items()),
        "",
    ]
    if lite:
        md += [
            "| Lite0 appearance/metric | unknown acc | majority | regret | known acc (held-out "
            "log) | centroid distance from the known mean (z) |",
            "|---|---|---|---|---|---|",
        ]
        for c, r in lite.items():
            cn = ", ".join(f"{_short(k)} {v:.1f}" for k, v in r["centroid_norm_z"].items())
            md.append(
                f"| {c} | {r['acc']:.3f} | {r['majority']:.3f} | {r['regret']:.3f} | "
                f"{r['known_acc']:.3f} | {cn} |"
            )
        md.append("")
    md += [
        "Rank correlation of pairwise distances between spaces: "
        + ", ".join(f"{k} {v:.2f}" for k, v in body["rank_correlation_pairwise_distances"].items()),
        "",
    ]
    return "\n".join(md)
