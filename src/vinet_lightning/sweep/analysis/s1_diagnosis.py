"""Why does every model score below the majority on the sampled catalog s1? (issue 18)

The coupling study extension (sweeps/coupling_ext.yaml, study ``coupling_ext``) trained five
models on catalog s1 (conf/terrains/sampled_s1.yaml, labels conf/labels/sampled_s1_eq1.yaml);
on the unknown terrains all of them score far below the majority-class baseline. This script
gathers the evidence, in three parts:

1. plumbing, per s1 dataset (and paper/rho1 for comparison): the datamodule's class order
   against the label table's ``classes`` and the catalog's known terrains; each unknown
   terrain's test target against its label-table entry; the majority baseline recomputed from
   the test targets against the one every MLflow run of that condition logged; the class and
   terrain order every run logged; each run's navigation confusion against its terrain
   confusion folded by the label map; the IMU vibration of each terrain's camera samples
   (median per-window std of the vertical acceleration) against its material's roughness level
   (do the logs hold the physics their names say?);
2. the labels: per unknown terrain the known controllers' RMSEs ranked, the margin (runner-up
   over best), the winner of each reference; rerun in the simulator with the shipped
   controllers (out/sampled_s1/controllers) on the known and unknown terrains (does it
   reproduce the table? eq. (1)'s premise: does each known terrain's own controller track it
   best?), with a second simulator seed (the run-to-run spread that more seeds per reference
   would average), and with controllers refitted from other excitation seeds (``nav fit
   --seed``: the spread of the fit itself); nearest known terrains by structure (namesake), by
   roughness level (what the IMU feels), by the sim's physical parameters, and by the tracking
   fingerprint (log RMSE of every controller on the terrain);
3. the models: per condition x model (pooled over seeds) the known class each unknown terrain's
   samples go to most, the accuracy against the eq. (1) labels (reproduces the logged figure)
   and against the alternative maps of part 2, the accuracy when any controller within 10 % /
   25 % of the best counts as right, and the regret of the models against the constant
   (majority) predictor's.

Part 2's simulator reruns are a navigation experiment (nav fit + nav label), above the study
analyses: ``python -m vinet_lightning.nav.label_spread`` writes them, ``--reuse-sim`` reads them
(or an earlier result of this analysis); ``--no-sim`` leaves them out.

Reads registry/mlflow.db read-only (sqlite ``mode=ro``) and the runs' artifacts; writes nothing
but ``--out``.

    python -m vinet_lightning.nav.label_spread --out bench/results/s1_label_spread.json
    python -m vinet_lightning.sweep.analysis s1-diagnosis --out bench/results/s1_diagnosis.json \\
        --reuse-sim bench/results/s1_label_spread.json
"""

from __future__ import annotations

import argparse
import json
import math
import sqlite3
import time
from pathlib import Path

import numpy as np

from vinet_lightning.config import conf_path
from vinet_lightning.data.labels import load_label_table
from vinet_lightning.errors import UserError
from vinet_lightning.lit.nav_metrics import navigation_regret
from vinet_lightning.provenance import write_result
from vinet_lightning.sweep.analysis.diagnosis import nearest_known, physical_vector, zscore
from vinet_lightning.terrains import load_catalog

__all__ = [
    "accuracy_remapped",
    "accuracy_under",
    "add_arguments",
    "check_datamodule",
    "constant_predictors",
    "diverged_references",
    "fold_semantic",
    "label_analysis",
    "margin",
    "model_analysis",
    "nearest",
    "pooled",
    "ranked",
    "run",
    "tolerant_accuracy",
]
S1 = {
    "s1/rho1": "out/coupling/s1_rho1",
    "s1/rho0": "out/coupling/s1_rho0",
    "s1/permuted": "out/coupling/s1_permuted",
}
S1_CATALOG, S1_TABLE = "sampled_s1", "sampled_s1_eq1"
PAPER = {"paper/rho1": "out/coupling/paper_rho1"}
PAPER_CATALOG, PAPER_TABLE = "paper_material", "sim_eq1_material"
STUDIES = {"sweep-coupling_ext": "s1/", "sweep-coupling": "paper/rho1"}
TOLERANCES = (1.10, 1.25)
DIVERGED_M = 0.1  # a tracking RMSE above this (40x the controllers' own 2-3 mm) lost the track


# ---------------------------------------------------------------------------------------------
# pure helpers (tested in tests/sweep/analysis/test_s1_diagnosis.py)
# ---------------------------------------------------------------------------------------------


def ranked(per_ctl: dict[str, dict]) -> list[tuple[str, float]]:
    """(controller, overall RMSE) of one terrain's evidence, best first."""
    return sorted(((c, float(e["overall"])) for c, e in per_ctl.items()), key=lambda x: x[1])


def margin(per_ctl: dict[str, dict]) -> float:
    """Runner-up's RMSE over the best one's (1.0: a tie; eq. (1)'s label is arbitrary)."""
    r = ranked(per_ctl)
    return r[1][1] / r[0][1]


def accuracy_under(sem, terrain_names, class_names, label_map: dict[str, str]) -> float:
    """Accuracy of a terrain -> predicted-class count matrix against ``label_map`` (terrains it
    lacks are left out); NaN when no sample is covered."""
    sem = np.asarray(sem, dtype=float)
    hit = tot = 0.0
    for i, t in enumerate(terrain_names):
        if t in label_map and sem[i].sum() > 0:
            hit += sem[i, list(class_names).index(label_map[t])]
            tot += sem[i].sum()
    return hit / tot if tot else math.nan


def accuracy_remapped(sem, terrain_names, class_names, label_map, remap: dict[str, str]) -> float:
    """Accuracy when a prediction of class c counts as ``remap[c]`` (e.g. a known class whose own
    terrain another class's controller tracks best, counted as that class)."""
    cn = list(class_names)
    sem = np.asarray(sem, dtype=float)
    merged = np.zeros_like(sem)
    for j, c in enumerate(cn):
        merged[:, cn.index(remap.get(c, c))] += sem[:, j]
    return accuracy_under(merged, terrain_names, cn, label_map)


def tolerant_accuracy(sem, terrain_names, class_names, evidence, tol: float) -> float:
    """Share of samples whose predicted controller tracks their terrain within ``tol`` x the
    best one's RMSE (eq. (1) with a margin: every near-tied controller counts as right)."""
    sem = np.asarray(sem, dtype=float)
    hit = tot = 0.0
    for i, t in enumerate(terrain_names):
        if t not in evidence or sem[i].sum() == 0:
            continue
        rmse = np.array([float(evidence[t][c]["overall"]) for c in class_names])
        hit += sem[i][rmse <= tol * rmse.min()].sum()
        tot += sem[i].sum()
    return hit / tot if tot else math.nan


def fold_semantic(sem, terrain_names, class_names, label_map: dict[str, str]) -> np.ndarray:
    """The navigation confusion (rows: label class) that a terrain confusion implies."""
    sem = np.asarray(sem)
    cm = np.zeros((len(class_names), len(class_names)), dtype=np.int64)
    for i, t in enumerate(terrain_names):
        if t in label_map:
            cm[list(class_names).index(label_map[t])] += sem[i].astype(np.int64)
    return cm


def nearest(vectors: dict[str, np.ndarray], t: str, known) -> str:
    """The known terrain nearest to ``t`` (Euclidean, vectors z-scored over all of them)."""
    return nearest_known(zscore(vectors), t, list(known))[0]


def modal(row) -> int:
    return int(np.argmax(np.asarray(row)))


# ---------------------------------------------------------------------------------------------
# inputs
# ---------------------------------------------------------------------------------------------


def mlflow_runs(db: Path) -> list[dict]:
    """The coupling studies' runs (condition, model, seed, metrics, test_results.json)."""
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    out = []
    try:
        exps = dict(con.execute("select name, experiment_id from experiments").fetchall())
        for name, prefix in STUDIES.items():
            if name not in exps:
                continue
            for rid, uri in con.execute(
                "select run_uuid, artifact_uri from runs where experiment_id=? and "
                "status='FINISHED'",
                (exps[name],),
            ).fetchall():
                tags = dict(
                    con.execute("select key, value from tags where run_uuid=?", (rid,)).fetchall()
                )
                cond = tags.get("sweep.param.condition", "")
                if not cond.startswith(prefix):
                    continue
                path = Path(uri.removeprefix("file://")) / "results" / "test_results.json"
                if not path.is_file():
                    continue
                metrics = dict(
                    con.execute(
                        "select key, value from latest_metrics where run_uuid=?", (rid,)
                    ).fetchall()
                )
                res = json.loads(path.read_text())  # json accepts the NaN mlflow writes
                label_map = path.parent.parent / "data" / "label_map.json"
                out.append(
                    {
                        "run": rid,
                        "study": name,
                        "condition": cond,
                        "model": tags.get("sweep.param.model", ""),
                        "seed": int(tags.get("sweep.param.seed", -1)),
                        "label_table": tags.get("label_table"),
                        "metrics": metrics,
                        "results": res,
                        "label_map": json.loads(label_map.read_text())["label_map"]
                        if label_map.is_file()
                        else None,
                    }
                )
    finally:
        con.close()
    return out


def terrain_info(names) -> dict[str, dict]:
    """Structure, roughness level and physical vector of each (material) sim terrain."""
    from vinet_lightning.sim.terrain import load_terrains  # after parsing: the simulator

    terr = load_terrains()
    out = {}
    for n in names:
        t = terr[n]
        p = t.physical
        out[n] = {
            "structure": t.material.structure if t.material is not None else None,
            "log_roughness": float(np.log(p.roughness.level)),
            "physical": physical_vector(p),
        }
    return out


# ---------------------------------------------------------------------------------------------
# part 1: plumbing
# ---------------------------------------------------------------------------------------------


def check_datamodule(source: str, catalog: str, table_name: str, runs: list[dict]) -> dict:
    """The datamodule's view of one dataset against the label table and the logged runs."""
    from scipy.stats import spearmanr

    from vinet_lightning.data import VINetDataModule  # after parsing: torch

    table = load_label_table(table_name)
    dm = VINetDataModule(
        sources=source,
        terrains=catalog,
        label_table=table_name,
        modality="both",
        imu_channels=8,
        num_workers=0,
        batch_size=32,
    )
    dm.setup("test")
    rows = dm.split_rows["test"]
    target, sem = dm._labels[rows], dm._semantic[rows]
    per_terrain = {}
    wrong = []
    for s in np.unique(sem):
        t = dm.terrain_names[int(s)]
        got = sorted({dm.class_names[int(c)] for c in target[sem == s]})
        per_terrain[t] = {"samples": int((sem == s).sum()), "targets": got}
        if got != [table.labels[t]]:
            wrong.append(t)
    support = np.bincount(target, minlength=len(dm.class_names))
    majority = float(support.max() / support.sum())
    # logs hold the physics their names say: IMU vibration against the material's roughness
    vib: dict[str, list[np.ndarray]] = {}
    for e in dm.entries:
        idx = np.load(e.dir / "index.npy")
        if not len(idx):
            continue
        imu = np.load(e.dir / "imu.npy", mmap_mode="r")
        cam = idx["img"] >= 0
        for t in np.unique(idx["terrain"][cam].astype(str)):
            m = cam & (idx["terrain"].astype(str) == t)
            vib.setdefault(t, []).append(np.asarray(imu[m])[:, :, 2].std(1))
    info = terrain_info(sorted(vib))
    med = {t: float(np.median(np.concatenate(v))) for t, v in sorted(vib.items())}
    rho = spearmanr([info[t]["log_roughness"] for t in med], list(med.values()))
    cond_runs = [r for r in runs if r["results"]["terrain_names"] and r["source"] == source]
    logged_major = sorted(
        {round(r["metrics"]["test/majority_baseline"], 6) for r in cond_runs if r["metrics"]}
    )
    order_ok = all(
        r["results"]["class_names"] == dm.class_names
        and r["results"]["terrain_names"] == dm.terrain_names
        for r in cond_runs
    )
    fold_ok = all(
        fold_semantic(
            r["results"]["semantic_confusion"], dm.terrain_names, dm.class_names, table.labels
        ).tolist()
        == r["results"]["confusion"]
        for r in cond_runs
    )
    map_ok = all(r["label_map"] in (None, table.labels) for r in cond_runs)
    support_ok = all(r["results"]["support"] == support.tolist() for r in cond_runs)
    return {
        "source": source,
        "catalog": catalog,
        "label_table": table.source_path,
        "catalog_known": list(dm.catalog.known),
        "table_classes": list(table.classes),
        "datamodule_classes": list(dm.class_names),
        "class_order_equal": list(dm.catalog.known) == list(table.classes) == dm.class_names,
        "test_terrains": per_terrain,
        "test_targets_are_table_labels": not wrong,
        "test_targets_wrong": wrong,
        "test_support": dict(zip(dm.class_names, support.tolist())),
        "majority_recomputed": majority,
        "majority_logged": logged_major,
        "runs_checked": len(cond_runs),
        "runs_class_and_terrain_order_equal": order_ok,
        "runs_confusion_equals_folded_terrain_confusion": fold_ok,
        "runs_label_map_equals_table": map_ok,
        "runs_support_equal": support_ok,
        "imu_vibration_median": med,
        "imu_vibration_vs_log_roughness_spearman": float(rho.statistic),
        "imu_vibration_vs_log_roughness_p": float(rho.pvalue),
    }


# ---------------------------------------------------------------------------------------------
# part 2: the labels in the simulator
# ---------------------------------------------------------------------------------------------


def _reference_winners(run: dict, terrain: str, known, references) -> list[str]:
    """The controller with the least RMSE on each reference (on ``terrain``)."""
    pr = run["per_reference"][terrain]
    return [min(known, key=lambda c: pr[c][ref]["overall"]) for ref in references]


def pooled(by_ref: dict[str, dict], references) -> float:
    """RMSE pooled over the samples of ``references`` (as ``tracking.pool``)."""
    n = sum(by_ref[r]["samples"] for r in references)
    return math.sqrt(sum(by_ref[r]["overall"] ** 2 * by_ref[r]["samples"] for r in references) / n)


def diverged_references(run: dict, references) -> list[str]:
    """References on which some controller lost the track on some terrain (RMSE > DIVERGED_M)."""
    return [
        r
        for r in references
        if any(
            by[r]["overall"] > DIVERGED_M
            for per in run["per_reference"].values()
            for by in per.values()
        )
    ]


def labels_of(evidence: dict, terrains) -> dict[str, str]:
    return {t: ranked(evidence[t])[0][0] for t in terrains}


def label_analysis(table, cat, sim: dict | None) -> dict:
    """Margins, per-reference winners, premise, spreads and alternative label maps."""
    known, unknown = list(cat.known), list(cat.unknown)
    info = terrain_info(known + unknown)
    ev = table.evidence
    per: dict[str, dict] = {}
    alt: dict[str, dict[str, str]] = {"eq1": {t: table.labels[t] for t in unknown}}
    structures = [info[k]["structure"] for k in known]
    if None not in structures and len(set(structures)) == len(structures):
        # the known terrain of the same structure (s1: every known structure is unique)
        by_structure = dict(zip(structures, known))
        alt["namesake"] = {
            t: by_structure[info[t]["structure"]]
            for t in unknown
            if info[t]["structure"] in by_structure
        }
    rough = {t: np.array([info[t]["log_roughness"]]) for t in known + unknown}
    phys = {t: info[t]["physical"] for t in known + unknown}
    alt["roughness_nn"] = {t: nearest(rough, t, known) for t in unknown}
    alt["physical_nn"] = {t: nearest(phys, t, known) for t in unknown}
    for t in unknown:
        r = ranked(ev[t])
        per[t] = {
            "label": table.labels[t],
            "ranked_mm": [[c, round(1e3 * v, 3)] for c, v in r],
            "margin": round(r[1][1] / r[0][1], 3),
            "structure": info[t]["structure"],
        }
    out: dict = {"per_terrain": per, "alternative_maps": alt}
    out["label_classes_used"] = sorted(set(table.labels[t] for t in unknown))
    out["classes_never_a_label"] = [k for k in known if k not in out["label_classes_used"]]
    if sim is None:
        return out
    shipped = sim["shipped"]["evidence"]
    diffs = [
        abs(shipped[t][c]["overall"] - float(ev[t][c]["overall"])) for t in unknown for c in known
    ]
    out["rerun_reproduces_table_max_abs_mm"] = round(1e3 * max(diffs), 6)
    s1 = sim["shipped_seed1"]["evidence"]
    rel = [abs(s1[t][c]["overall"] / shipped[t][c]["overall"] - 1) for t in unknown for c in known]
    out["sim_seed_spread_max_rel"] = float(max(rel))
    out["sim_seed_labels_equal"] = labels_of(s1, unknown) == labels_of(shipped, unknown)
    prem = {}
    for k in known:
        r = ranked(shipped[k])
        own = dict(r)[k]
        prem[k] = {
            "best": r[0][0],
            "own_rank": [c for c, _ in r].index(k) + 1,
            "own_over_best": round(own / r[0][1], 3),
            "ranked_mm": [[c, round(1e3 * v, 3)] for c, v in r],
            "references_own_wins": sum(
                w == k for w in _reference_winners(sim["shipped"], k, known, sim["references"])
            ),
        }
    out["premise_known"] = prem
    out["premise_fails"] = [k for k, v in prem.items() if v["best"] != k]
    fp = {t: np.log([shipped[t][c]["overall"] for c in known]) for t in known + unknown}
    alt["fingerprint_nn"] = {
        t: min(known, key=lambda k: float(np.linalg.norm(fp[t] - fp[k]))) for t in unknown
    }
    for t in unknown:
        winners = _reference_winners(sim["shipped"], t, known, sim["references"])
        per[t]["reference_winners"] = dict(zip(sim["references"], winners))
        per[t]["references_label_wins"] = sum(
            w == table.labels[t] for w in per[t]["reference_winners"].values()
        )
    refits = {}
    for key, val in sim.items():
        if not key.startswith("refit_seed"):
            continue
        e = val["evidence"]
        lost = diverged_references(val, sim["references"])
        keep = [r for r in sim["references"] if r not in lost]
        # pooled over the references no controller lost (all of them when none was lost)
        ek = {
            t: {c: {"overall": pooled(by, keep)} for c, by in per.items()}
            for t, per in val["per_reference"].items()
        }
        lab = labels_of(ek, unknown)
        alt[key] = lab
        refits[key] = {
            "diverged_references": lost,
            "own_terrain_rmse_mm": {k: round(1e3 * e[k][k]["overall"], 3) for k in known},
            "labels_all_references": labels_of(e, unknown),
            "labels": lab,
            "labels_from": keep,
            "agree_with_table": sum(lab[t] == table.labels[t] for t in unknown),
            "margins": {t: round(margin(ek[t]), 3) for t in unknown},
            "premise_fails": [k for k in known if ranked(ek[k])[0][0] != k],
            "fit_s": val["fit_s"],
        }
    out["refits"] = refits
    stable = {
        t: len({table.labels[t], *(r["labels"][t] for r in refits.values())}) == 1 for t in unknown
    }
    out["label_stable_over_fits"] = stable
    return out


# ---------------------------------------------------------------------------------------------
# part 3: the models
# ---------------------------------------------------------------------------------------------


def model_analysis(runs, table, alt: dict[str, dict[str, str]], premise=None) -> dict:
    """Per condition x model: pooled terrain confusion, modal class, accuracies, regret; with
    ``premise`` (known class -> the controller that tracks its own terrain best) also the
    accuracy when each prediction counts as that controller."""
    cells: dict[tuple[str, str], dict] = {}
    for r in runs:
        key = (r["condition"], r["model"])
        res = r["results"]
        c = cells.setdefault(
            key,
            {
                "sem": np.zeros_like(np.asarray(res["semantic_confusion"])),
                "acc": [],
                "seeds": [],
                "class_names": res["class_names"],
                "terrain_names": res["terrain_names"],
            },
        )
        c["sem"] = c["sem"] + np.asarray(res["semantic_confusion"])
        c["acc"].append(float(r["metrics"]["test/acc_unknown"]))
        c["seeds"].append(r["seed"])
    out = {}
    never = [c for c in table.classes if c not in set(alt["eq1"].values())]
    for (cond, model), c in sorted(cells.items()):
        sem, cn, tn = c["sem"], c["class_names"], c["terrain_names"]
        unknown = [t for t in tn if t in alt["eq1"]]
        row = {
            "seeds": sorted(c["seeds"]),
            "logged_acc_mean": float(np.mean(c["acc"])),
            "modal_class": {t: cn[modal(sem[tn.index(t)])] for t in unknown},
            "share_to_label": {
                t: round(
                    float(sem[tn.index(t), cn.index(alt["eq1"][t])] / sem[tn.index(t)].sum()), 3
                )
                for t in unknown
            },
            "acc_under": {
                name: round(accuracy_under(sem, tn, cn, m), 4) for name, m in alt.items()
            },
            "tolerant_acc": {
                f"{tol:.2f}": round(tolerant_accuracy(sem, tn, cn, table.evidence, tol), 4)
                for tol in TOLERANCES
            },
            "regret": round(navigation_regret(sem, cn, tn, table.evidence)["regret"], 4),
            "share_to_never_labels": round(
                float(
                    sum(sem[tn.index(t), cn.index(c)] for t in unknown for c in never)
                    / sum(sem[tn.index(t)].sum() for t in unknown)
                ),
                4,
            ),
        }
        if premise:
            row["acc_premise_remap"] = round(accuracy_remapped(sem, tn, cn, alt["eq1"], premise), 4)
        for name, m in alt.items():
            if name != "eq1":
                row.setdefault("modal_agrees_with", {})[name] = sum(
                    row["modal_class"][t] == m.get(t) for t in unknown
                )
        out[f"{cond}|{model}"] = row
    return out


def constant_predictors(run: dict, table) -> dict:
    """Accuracy, tolerant accuracy and regret of predicting one class for every test sample of
    ``run``'s test set (the majority baseline is the best constant's accuracy)."""
    res = run["results"]
    cn, tn = res["class_names"], res["terrain_names"]
    counts = np.asarray(res["semantic_confusion"]).sum(1)
    out = {}
    for j, c in enumerate(cn):
        sem = np.zeros((len(tn), len(cn)))
        sem[:, j] = counts
        out[c] = {
            "acc": round(accuracy_under(sem, tn, cn, table.labels), 4),
            "tolerant_acc": {
                f"{tol:.2f}": round(tolerant_accuracy(sem, tn, cn, table.evidence, tol), 4)
                for tol in TOLERANCES
            },
            "regret": round(navigation_regret(sem, cn, tn, table.evidence)["regret"], 4),
        }
    return out


# ---------------------------------------------------------------------------------------------


def _short(n: str) -> str:
    return n.split("_")[1] if n.startswith("s1_") else n.removeprefix("m_")


def report(body: dict) -> None:
    """The figures on stdout."""
    print("\n== 1. plumbing")
    for cond, p in body["plumbing"].items():
        print(
            f"{cond:12s} class order equal {p['class_order_equal']}; test targets = table "
            f"labels {p['test_targets_are_table_labels']}; majority {p['majority_recomputed']:.4f}"
            f" (logged {p['majority_logged']}); {p['runs_checked']} runs: order "
            f"{p['runs_class_and_terrain_order_equal']}, confusion = folded "
            f"{p['runs_confusion_equals_folded_terrain_confusion']}, label map "
            f"{p['runs_label_map_equals_table']}, support {p['runs_support_equal']}; IMU vibration"
            f" vs log roughness Spearman {p['imu_vibration_vs_log_roughness_spearman']:.2f} "
            f"(p {p['imu_vibration_vs_log_roughness_p']:.3f})"
        )
    la = body["labels"]["s1"]
    print("\n== 2. labels (s1): RMSE mm ranked, margin = runner-up / best")
    for t, v in la["per_terrain"].items():
        rk = " ".join(f"{_short(c)}:{x:.2f}" for c, x in v["ranked_mm"])
        wins = v.get("references_label_wins", "?")
        print(
            f"  {_short(t)} ({v['structure']:22s}) label {_short(v['label'])} margin "
            f"{v['margin']:.2f}  refs won by label {wins}/6  [{rk}]"
        )
    print(f"  classes never a label: {[_short(c) for c in la['classes_never_a_label']]}")
    if "premise_known" in la:
        print(
            f"  rerun reproduces the table: max |diff| {la['rerun_reproduces_table_max_abs_mm']} mm;"
            f" sim seed 0 vs 1: max rel diff {la['sim_seed_spread_max_rel']:.2e}, labels equal "
            f"{la['sim_seed_labels_equal']}"
        )
        for k, v in la["premise_known"].items():
            print(
                f"  premise on {_short(k)}: best {_short(v['best'])}, own rank {v['own_rank']}, "
                f"own/best {v['own_over_best']:.3f}, own wins {v['references_own_wins']}/6 refs"
            )
        for key, r in la["refits"].items():
            print(
                f"  {key}: lost the track on {r['diverged_references']}; own-terrain RMSE mm "
                f"{ {_short(k): v for k, v in r['own_terrain_rmse_mm'].items()} }; labels (all refs) "
                f"{[_short(x) for x in r['labels_all_references'].values()]}; labels (refs kept) "
                f"{[_short(x) for x in r['labels'].values()]} agree {r['agree_with_table']}/6; "
                f"margins {list(r['margins'].values())}; premise fails "
                f"{[_short(x) for x in r['premise_fails']]}"
            )
        print(f"  label stable over fits: {la['label_stable_over_fits']}")
    print("  alternative maps (unknown u0..u5):")
    for name, m in la["alternative_maps"].items():
        print(f"    {name:14s} {[_short(x) for x in m.values()]}")
    pl = body["labels"]["paper"]
    print(
        f"  paper_material margins: "
        f"{ {_short(t): v['margin'] for t, v in pl['per_terrain'].items()} }; classes never a "
        f"label {[_short(c) for c in pl['classes_never_a_label']]}"
    )
    print(
        "\n== 3. models (pooled over seeds): acc vs eq1 / namesake / roughness_nn / physical_nn;"
        " tolerant 1.10 / 1.25; regret; modal classes u0..u5"
    )
    for key, m in body["models"].items():
        a = m["acc_under"]
        print(
            f"  {key:28s} {a['eq1']:.3f} / {a.get('namesake', math.nan):.3f} / "
            f"{a['roughness_nn']:.3f} / {a['physical_nn']:.3f}; tol {m['tolerant_acc']['1.10']:.3f}"
            f" / {m['tolerant_acc']['1.25']:.3f}; regret {m['regret']:.2f}; to never-labels "
            f"{m['share_to_never_labels']:.2f}; premise remap "
            f"{m.get('acc_premise_remap', math.nan):.3f}; "
            f"{[_short(x) for x in m['modal_class'].values()]}"
        )
    for cat, consts in body["constants"].items():
        print(
            f"  constant predictors ({cat}): "
            + "; ".join(
                f"{_short(c)} acc {v['acc']:.3f} tol1.10 {v['tolerant_acc']['1.10']:.3f} regret "
                f"{v['regret']:.2f}"
                for c, v in consts.items()
            )
        )


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``s1-diagnosis``."""
    p.add_argument("--out", default="bench/results/s1_diagnosis.json")
    p.add_argument("--mlflow-db", default="registry/mlflow.db", help="read only")
    p.add_argument(
        "--controllers",
        default="out/sampled_s1/controllers",
        help="the shipped controllers (recorded in the provenance; the reruns of part 2: "
        "python -m vinet_lightning.nav.label_spread --controllers)",
    )
    p.add_argument(
        "--fit-seeds",
        nargs="*",
        type=int,
        default=[1, 2],
        help="excitation seeds of the refitted controllers (nav fit --seed; for nav.label_spread)",
    )
    p.add_argument("--fit-duration", type=float, default=80.0, help="nav fit's default 80 s")
    p.add_argument("--no-sim", action="store_true", help="skip part 2's simulator runs")
    p.add_argument(
        "--reuse-sim",
        default=None,
        help="take part 2's simulator runs from a result file of nav.label_spread or of this "
        "analysis",
    )


def _simulator(args: argparse.Namespace) -> dict | None:
    """Part 2's simulator runs: from ``--reuse-sim``, none with ``--no-sim``."""
    if args.no_sim:
        return None
    if not args.reuse_sim:
        seeds = " ".join(str(s) for s in args.fit_seeds)
        raise UserError(
            "s1-diagnosis: part 2's simulator reruns are a navigation experiment; run "
            f"`python -m vinet_lightning.nav.label_spread --controllers {args.controllers} "
            f"--fit-seeds {seeds} --fit-duration {args.fit_duration:g} --out SIM.json` and pass "
            "--reuse-sim SIM.json (or --no-sim to leave part 2's reruns out)"
        )
    path = Path(args.reuse_sim)
    try:
        return json.loads(path.read_text())["simulator"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as exc:
        raise UserError(
            f"--reuse-sim {path}: not a result file with a 'simulator' part ({exc!r})"
        ) from None


def run(args: argparse.Namespace) -> int:
    """Parts 1-3 from the MLflow store, the label tables and the simulator runs; write --out."""
    sim = _simulator(args)
    t_start = time.time()
    db = Path(args.mlflow_db).resolve()
    runs = mlflow_runs(db)
    sources = {**S1, **PAPER}
    for r in runs:
        r["source"] = sources.get(r["condition"])
    if not any(r["condition"].startswith("s1/") for r in runs):
        raise UserError(f"{db}: no finished coupling_ext runs of catalog s1 with test results")
    s1_runs = [r for r in runs if r["condition"].startswith("s1/")]
    paper_runs = [r for r in runs if r["condition"] == "paper/rho1"]
    body: dict = {"runs": {f"{r['condition']}|{r['model']}|{r['seed']}": r["run"] for r in runs}}

    body["plumbing"] = {
        cond: check_datamodule(src, S1_CATALOG, S1_TABLE, s1_runs) for cond, src in S1.items()
    }
    body["plumbing"].update(
        {
            cond: check_datamodule(src, PAPER_CATALOG, PAPER_TABLE, paper_runs)
            for cond, src in PAPER.items()
        }
    )

    cat, table = load_catalog(S1_CATALOG), load_label_table(S1_TABLE)
    body["simulator"] = sim
    body["labels"] = {"s1": label_analysis(table, cat, sim)}
    pcat, ptable = load_catalog(PAPER_CATALOG), load_label_table(PAPER_TABLE)
    body["labels"]["paper"] = label_analysis(ptable, pcat, None)
    alt = body["labels"]["s1"]["alternative_maps"]
    prem = body["labels"]["s1"].get("premise_known")
    remap = {k: v["best"] for k, v in prem.items()} if prem else None
    body["models"] = model_analysis(s1_runs, table, alt, remap)
    body["models"].update(
        model_analysis(paper_runs, ptable, body["labels"]["paper"]["alternative_maps"])
    )
    body["constants"] = {}
    for cond in [*S1, *PAPER]:
        first = next(r for r in runs if r["condition"] == cond)
        body["constants"][cond] = constant_predictors(first, table if cond in S1 else ptable)
    body["wall_s"] = round(time.time() - t_start, 1)
    report(body)
    data = [
        conf_path("labels", "sampled_s1_eq1.yaml"),
        conf_path("sim", "sampled", "sampled_s1.yaml"),
        conf_path("labels", "sim_eq1_material.yaml"),
        Path(args.controllers).resolve() / "controllers.json",
        *[Path(s).resolve() / "dataset.json" for s in sources.values()],
    ]
    write_result(args.out, body, args=args, data=[str(d) for d in data])
    print(f"\nwrote {args.out} ({body['wall_s']:.0f} s)")
    return 0
