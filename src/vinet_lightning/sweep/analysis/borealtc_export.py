"""The nested BorealTC protocol's sweep studies as the fold records the BorealTC report reads.

The studies of a refit spec (``select:``, sweeps/borealtc_nested.yaml), of its choosing spec
(sweeps/borealtc_nested_inner.yaml) and optionally of the SVM-PCA spec (sweeps/borealtc_svm.yaml)
become one JSON per completed trial under ``OUT/runs/``, in the format of the earlier bench
script's records (so the committed folders and new studies go through one report): the test
confusion matrix (the trial's ``test_results.json``), the split's window counts, the data
fingerprint and the model's settings (its best checkpoint), the candidate's hyper-parameters (the
choice's config fragments) and, for the refit, the choice with its inner-fold accuracies.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import TrialState

from vinet_lightning.artifacts.checkpoint_dict import datamodule_state, read_checkpoint_dict
from vinet_lightning.atomic import atomic_write_json
from vinet_lightning.config import load_yaml, repo_root
from vinet_lightning.errors import UserError
from vinet_lightning.provenance import flatten
from vinet_lightning.sweep.selection import choose
from vinet_lightning.sweep.spec import Choice, SweepSpec, load_spec
from vinet_lightning.sweep.storage import open_storage, resolve_url

__all__ = ["candidate_hparams", "export_studies", "trial_record"]

#: CLI keys of a candidate -> the record's (and the report's) names of them
NAMES = {
    "trainer.max_epochs": "epochs",
    "model.net.spectral_filters": "filters",
    "model.net.spectral_blocks": "blocks",
    "model.lr": "lr",
    "model.lr_decay": "lr_decay",
    "model.weight_decay": "weight_decay",
    "model.net.imu_hidden": "imu_hidden",
    "model.net.attn_dim": "attn_dim",
    "model.net.shared_dim": "shared_dim",
    "model.loss.label_smoothing": "label_smoothing",
    "data.init_args.batch_size": "batch",
}
ENCODERS = {"spectral": "spectral", "attention": "imu"}  # imu_encoder -> the report's model
SETTINGS = {(100.0, 170): "protocol", (30.0, 60): "vinet"}  # (IMU rate, window) -> setting


def candidate_hparams(option: Choice) -> dict[str, Any]:
    """A choice option's settings (its config fragments, then its ``set``), by record name."""
    keys: dict[str, Any] = {}
    for f in option.config:
        p = Path(f) if Path(f).is_file() else repo_root() / f
        keys.update(flatten(load_yaml(p) or {}))
    keys.update(option.set)
    return {NAMES.get(k, k): v for k, v in keys.items()}


def _trial_dir(t: optuna.trial.FrozenTrial) -> Path:
    log = Path(t.user_attrs.get("log", ""))
    for d in (log.parent, repo_root() / log.parent):
        if d.is_dir():
            return d
    raise UserError(f"trial {t.number}: its folder {log.parent} is gone (needed for its results)")


def _checkpoint(d: Path) -> dict[str, Any]:
    paths = sorted((d / "checkpoints").glob("best*.ckpt")) or sorted(d.glob("**/*.ckpt"))
    if not paths:
        return {}
    return read_checkpoint_dict(paths[0], "trial checkpoint")


def trial_record(t: optuna.trial.FrozenTrial) -> dict[str, Any]:
    """What one completed trial's folder says: test confusion, split, model and data."""
    d = _trial_dir(t)
    found = [p for p in (d / "figures" / "test_results.json", d / "svm_pca" / "test_results.json")]
    found = [p for p in found if p.is_file()]
    if not found:
        raise UserError(f"trial {t.number}: no test_results.json in {d} (was it tested?)")
    res = json.loads(found[0].read_text(encoding="utf-8"))
    cm = res["confusion"]
    rec: dict[str, Any] = {
        "class_names": list(res["class_names"]),
        "confusion": cm,
        "acc": float(res["acc"]),
        "test_windows": int(sum(map(sum, cm))),
        "val_acc": float((t.user_attrs.get("metrics") or {}).get("val/acc", -1.0)),
    }
    times = t.user_attrs.get("times") or {}
    if "end" in times and "process_start" in times:
        rec["wall_s"] = round(float(times["end"]) - float(times["process_start"]), 1)
    ck = _checkpoint(d)
    dm = datamodule_state(ck) or {}
    if dm:
        prep = dm.get("prep") or {}
        rate, window = float(prep.get("imu_rate_hz", 0)), int(prep.get("window", 0))
        rec["setting"] = SETTINGS.get((rate, window), f"{rate:g}Hz_D{window}")
        rec["channels"] = int(dm["imu_channels"])
        rec["train_windows"] = len(dm["split"].get("train", []))
        rec["val_windows"] = len(dm["split"].get("val", []))
        rec["data_fingerprint"] = dm.get("fingerprint")
        split = dm.get("split_spec") or {}
        rec["split_seed"], rec["val_fraction"] = split.get("seed"), split.get("val_fraction")
        rec["best_epoch"] = int(ck.get("epoch", -1))
        hp = ck.get("hyper_parameters") or {}
        net = hp.get("net") or {}
        rec["model"] = ENCODERS.get(net.get("imu_encoder"), net.get("imu_encoder"))
        rec["encoder"] = net.get("imu_encoder")
        rec.update({k: hp.get(k) for k in ("lr", "lr_decay", "weight_decay")})
        rec.update({k: net.get(k) for k in ("imu_hidden", "attn_dim", "shared_dim", "dropout")})
        rec["filters"], rec["blocks"] = net.get("spectral_filters"), net.get("spectral_blocks")
        rec["label_smoothing"] = (hp.get("loss") or {}).get("label_smoothing")
        if rate:
            rec["spectral_frame_s"] = round(net.get("spectral_frame", 0) / rate, 4)
            rec["spectral_hop_s"] = round(net.get("spectral_hop", 0) / rate, 4)
    return rec


def _cells(study: optuna.Study) -> list[tuple[optuna.trial.FrozenTrial, dict, int]]:
    out, seen = [], set()
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        key = t.user_attrs.get("cell")
        if key and key not in seen:
            seen.add(key)
            cell = json.loads(key)
            out.append((t, cell["params"], int(cell["seed"])))
    return out


def _load(storage: Any, spec: SweepSpec) -> optuna.Study:
    try:
        return optuna.load_study(study_name=spec.name, storage=storage)
    except KeyError:
        raise UserError(
            f"no study {spec.name!r} to export; run it: python -m vinet_lightning.sweep run "
            f"{spec.name}"
        ) from None


def _exported(path: Path) -> bool:
    try:
        return "exported_from" in (json.loads(path.read_text()).get("provenance") or {})
    except (OSError, ValueError):
        return False


def _write(runs: Path, name: str, rec: dict[str, Any]) -> None:
    fp = rec.pop("data_fingerprint", None)
    rec["provenance"] = {"data": {"fingerprint": fp}, "exported_from": rec.pop("study")}
    atomic_write_json(runs / f"{name}.json", rec)


def export_studies(
    out: Path, storage: str | None, refit_name: str, svm_name: str | None = None
) -> int:
    """Write the fold records of the refit study, its choosing study and the SVM study (when
    named) into ``out/runs``; returns how many. The refit's choices are recomputed (and must be
    those its trials ran: the report checks them against the inner records)."""
    st = open_storage(resolve_url(storage))
    refit = load_spec(refit_name)
    if refit.select is None:
        raise UserError(f"{refit.path}: not a refit spec (no select:)")
    inner = load_spec(refit.select.spec)
    sel = refit.select
    cands = {o: candidate_hparams(c) for o, c in inner.choices[sel.choice].items()}
    inner_study, refit_study = _load(st, inner), _load(st, refit)
    picks = choose(refit, inner, inner_study)
    k = int(inner.fixed.get("data.init_args.inner_folds", 0))
    accs: dict[str, dict[str, list[float]]] = {}  # by-combination -> candidate -> inner accs
    runs = out / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    kept = [f.name for f in sorted(runs.glob("*.json")) if not _exported(f)]
    if kept:
        raise UserError(
            f"{runs} holds fold records that no export wrote ({', '.join(kept[:3])}, ...: the "
            "committed results of the earlier bench script?); export into another --out"
        )
    n = 0
    for t, params, seed in _cells(inner_study):
        rec = trial_record(t)
        cand = params[sel.choice]
        rec.update(
            protocol=params.get("protocol"),
            kind="inner",
            outer_fold=params.get("data.init_args.fold"),
            fold=params.get("data.init_args.inner_fold"),
            candidate=cand,
            candidates=cands,
            inner_folds=k,
            seed=seed,
            tag=f"inner_{cand}",
            study=inner_study.study_name,
            **cands[cand],
        )
        where = {b: params.get(b) for b in sel.by}
        accs.setdefault(refit.selection_key(where), {}).setdefault(cand, []).append(rec["acc"])
        name = (
            f"{rec['protocol']}_{rec.get('setting')}_{rec.get('model')}_c{rec.get('channels')}_"
            f"nested_f{rec['outer_fold']}_inner{rec['fold']}_{cand}"
        )
        _write(runs, name, rec)
        n += 1
    for t, params, seed in _cells(refit_study):
        rec = trial_record(t)
        key = refit.selection_key({b: params[b] for b in sel.by})
        cand = params[sel.choice]
        if picks[key]["chosen"] != cand:
            raise UserError(
                f"{refit_study.study_name} trial {t.number}: ran {cand!r}, but the inner folds "
                f"of {picks[key]['where']} now choose {picks[key]['chosen']!r}; rerun the refit"
            )
        rec.update(
            protocol=params.get("protocol"),
            kind="outer",
            fold=params.get("data.init_args.fold"),
            seed=seed,
            tag="nested",
            chosen=cand,
            candidates=cands,
            inner_folds=k,
            inner_acc=accs.get(key, {}),
            study=refit_study.study_name,
            **cands[cand],
        )
        name = (
            f"{rec['protocol']}_{rec.get('setting')}_{rec.get('model')}_c{rec.get('channels')}_"
            f"nested_f{rec['fold']}_s{seed}"
        )
        _write(runs, name, rec)
        n += 1
    if svm_name:
        svm = load_spec(svm_name)
        for t, params, seed in _cells(_load(st, svm)):
            rec = trial_record(t)
            rec.update(
                protocol=params.get("protocol"),
                fold=params.get("data.init_args.fold"),
                seed=seed,
                model="svm",
                tag="",
                best_epoch=-1,
                study=svm.name,
            )
            rec.setdefault("channels", params.get("channels", 10))
            rec.setdefault("setting", "protocol")
            name = f"{rec['protocol']}_{rec['setting']}_svm_c{rec['channels']}_f{rec['fold']}"
            _write(runs, name, rec)
            n += 1
    return n
