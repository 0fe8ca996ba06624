"""Register a training run (or a checkpoint) as a version of a registered model, with its
controllers.

A version is an MLflow 3 logged model (pyfunc flavour, :mod:`.pyfunc_model`) whose artifacts
are the weights-only copy of the checkpoint (no optimizer state; tag ``checkpoint_sha256`` names
the run's full checkpoint, ``weights_sha256`` the copy), its ModelDescription (``spec.json``:
terrain catalog, class names, navigation-label map, normalisation, preprocessing), its origin
and the controllers' summary (``vinet.json``), the run's resolved config and the controller
bundle; its tags carry the run's metrics, data fingerprint, git commit and, for a sweep trial,
study and trial.

All-or-nothing: every check (run, checkpoint, controllers, duplicates) runs before the store is
touched; the artifacts are complete before the version exists (it is created last, with its
tags, in one call); a failure or Ctrl-C after that removes what this call made. Concurrent
calls on one local store are serialised by a lock file beside the database; on a server a
duplicate made by a concurrent call is detected after creation and withdrawn.
"""

from __future__ import annotations

import contextlib
import json
import re
import shutil
import tempfile
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.errors import UserError
from vinet_lightning.hashing import sha256_file
from vinet_lightning.registry.bundle_checks import BundleInfo, check_bundle, copy_bundle
from vinet_lightning.registry.model_record import ModelRecord, read_model_checkpoint
from vinet_lightning.registry.store import Store, mlflow_errors

__all__ = ["DEFAULT_NAME", "Registered", "register"]

DEFAULT_NAME = "vinet"
REGISTRY_EXPERIMENT = "registry"  # hosts versions registered from a bare checkpoint
#: run artifacts tried, in order, for the checkpoint (VINetMLFlowLogger logs best and last)
CHECKPOINT_ARTIFACTS = ("best/best.ckpt", "last/last.ckpt")
#: run metrics recorded as version tags (training losses stay in the run)
_TAG_METRICS = ("val/", "test/")
MODEL_DESCRIPTION = (
    "VINet terrain classifier (vinet_lightning) with its per-terrain GP + NMPC controllers. "
    "Each version holds the checkpoint, its model description (spec.json: terrain catalog, class "
    "names, navigation-label map, normalisation, preprocessing), its origin (vinet.json), the "
    "resolved training config and the controller bundle (artifacts/controllers/TERRAIN/). Load "
    "it with "
    "mlflow.pyfunc.load_model('models:/{name}@champion')."
)


@dataclass
class Registered:
    """What :func:`register` made."""

    name: str
    version: str
    model_id: str
    run_id: str | None
    record: ModelRecord
    bundle: BundleInfo | None
    tags: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0


def _say(progress: Callable[[str], None] | None, msg: str) -> None:
    if progress:
        progress(msg)


def _run_checkpoint(store: Store, run_id: str, dst: Path) -> Path:
    """Download the run's checkpoint artifact (best, else last) to ``dst``."""
    client = store.client
    with mlflow_errors(f"--run {run_id}: artifacts", store.uri):
        for path in CHECKPOINT_ARTIFACTS:
            folder = path.rsplit("/", 1)[0]
            names = {a.path for a in client.list_artifacts(run_id, folder)}
            if path in names:
                return Path(client.download_artifacts(run_id, path, str(dst)))
        top = [a.path for a in client.list_artifacts(run_id)]
    raise UserError(
        f"--run {run_id}: the run has no checkpoint artifact ({' or '.join(CHECKPOINT_ARTIFACTS)};"
        f" it has: {', '.join(top) or 'nothing'}) — it did not finish training with the MLflow "
        "logger's log_model; pass the file with --ckpt FILE"
    )


def _run_configs(store: Store, run_id: str, dst: Path) -> list[Path]:
    """The run's resolved configs (``config_<stage>.yaml``, logged by LogConfigToMLflow)."""
    names = [a.path for a in store.client.list_artifacts(run_id) if not a.is_dir]
    wanted = sorted(n for n in names if n.startswith("config") and n.endswith((".yaml", ".yml")))
    return [Path(store.client.download_artifacts(run_id, n, str(dst))) for n in wanted]


def _config_from_checkpoint(ckpt: Path, dst: Path) -> Path:
    """A config for a bare checkpoint: its model and datamodule hyper-parameters."""
    import torch
    import yaml

    raw = torch.load(ckpt, map_location="cpu", weights_only=True)
    data = {
        "note": "derived from the checkpoint's hyper-parameters (registered without its run)",
        "model": raw.get("hyper_parameters") or {},
        "data": raw.get("datamodule_hyper_parameters") or {},
    }
    path = dst / "config_from_checkpoint.yaml"
    path.write_text(yaml.safe_dump(json.loads(json.dumps(data, default=str)), sort_keys=False))
    return path


def _metrics(run) -> dict[str, float]:
    return {
        k: float(v)
        for k, v in sorted(run.data.metrics.items())
        if k.startswith(_TAG_METRICS) and "loss" not in k
    }


def _tags(
    rec: ModelRecord, run, bundle: BundleInfo | None, extra: dict[str, str]
) -> dict[str, str]:
    rt = run.data.tags if run is not None else {}
    origin = rec.origin
    tags = {
        "checkpoint_sha256": origin.checkpoint_sha256,
        "run_id": run.info.run_id if run is not None else "none",
        "data_fingerprint": str(origin.data_fingerprint or rt.get("data_fingerprint", "unknown")),
        "git_commit": rt.get("git_commit", "unknown"),
        "terrain_catalog": str(rec.model.catalog.get("name")),
        "catalog_source": origin.catalog_source,
        "classes": ",".join(rec.model.class_names),
        "controllers": ",".join(bundle.terrains) if bundle else "none",
    }
    if origin.label_table:
        tags["label_table"] = origin.label_table
    for key in ("optuna.study", "optuna.trial", "optuna.storage"):
        if key in rt:
            tags[key] = rt[key]
    if run is not None:
        tags.update({f"metric.{k}": f"{v:.6g}" for k, v in _metrics(run).items()})
    if bundle:
        tags.update({f"tracking_rmse.{t}": f"{v:.6g}" for t, v in bundle.tracking_rmse.items()})
    tags.update(extra)
    return {k: str(v)[:5000] for k, v in tags.items()}


def _description(rec: ModelRecord, run, bundle: BundleInfo | None) -> str:
    model = rec.model
    lines = [
        f"**classes** {', '.join(model.class_names)} (catalog `{model.catalog.get('name')}`)",
        f"**controllers** {', '.join(bundle.terrains) if bundle else 'none'}"
        + (" (artifacts/controllers/)" if bundle else ""),
    ]
    if run is not None:
        m = _metrics(run)
        keys = [
            k for k in ("test/acc_unknown", "test/acc", "val/acc", "val/balanced_acc") if k in m
        ]
        if keys:
            lines.append("**metrics** " + ", ".join(f"{k} {m[k]:.3f}" for k in keys))
        lines.append(f"**run** {run.info.run_name or run.info.run_id}")
    return "  \n".join(lines)


def _versions_with(store: Store, name: str, sha: str) -> list[str]:
    from mlflow.exceptions import MlflowException

    try:
        found = store.client.search_model_versions(f"name = '{name}'")
    except MlflowException:
        return []
    return sorted((v.version for v in found if v.tags.get("checkpoint_sha256") == sha), key=int)


@contextlib.contextmanager
def _register_lock(store: Store, name: str, timeout_s: float = 120.0) -> Iterator[None]:
    """Serialise registrations of ``name`` on a local store (a lock file beside the db)."""
    db = store.db_path()
    if db is None:
        yield
        return
    import fcntl

    path = db.parent / f".register-{name}.lock"
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as fh:
        t0 = time.monotonic()
        while True:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except OSError:
                if time.monotonic() - t0 > timeout_s:
                    raise UserError(
                        f"another `register` of {name!r} on {store.uri} has held {path} for "
                        f"{timeout_s:.0f} s; wait for it to finish and retry"
                    ) from None
                time.sleep(0.1)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _pip_requirements() -> list[str]:
    import lightning
    import mlflow
    import numpy
    import timm
    import torch

    import vinet_lightning

    return [
        f"vinet_lightning=={vinet_lightning.__version__}",
        f"torch=={torch.__version__.split('+')[0]}",
        f"lightning=={lightning.__version__}",
        f"timm=={timm.__version__}",
        f"mlflow=={mlflow.__version__}",
        f"numpy=={numpy.__version__}",
    ]


def _stage(
    rec: ModelRecord, weights: Path, configs: list[Path], bundle: BundleInfo | None, tmp: Path
) -> dict[str, str]:
    """Lay out the version's artifacts under ``tmp``: {artifact name: local path}; the model is
    the weights-only copy of the checkpoint (:func:`weights_only_checkpoint`), its description
    (``spec.json``, once) and its origin with the controllers' summary (``vinet.json``)."""
    from vinet_lightning.atomic import atomic_write_json

    s = tmp / "stage"
    (s / "config").mkdir(parents=True)
    shutil.copy2(weights, s / "model.ckpt")
    atomic_write_json(s / "spec.json", rec.model.to_dict())
    for c in configs:
        shutil.copy2(c, s / "config" / c.name)
    summary = bundle.summary() | {"root": str(bundle.root)} if bundle else None
    atomic_write_json(s / "vinet.json", replace(rec, controllers=summary).version_json())
    arts = {
        "checkpoint": s / "model.ckpt",
        "config": s / "config",
        "origin": s / "vinet.json",
        "spec": s / "spec.json",
    }
    if bundle:
        arts["controllers"] = copy_bundle(bundle, s / "controllers", rec.model)
    return {k: str(v) for k, v in arts.items()}


def _smoke_predict(ckpt: Path, model: ModelDescription) -> None:
    """Rebuild the network as the pyfunc will and run one batch: a version that cannot
    predict is never registered."""
    import numpy as np

    from vinet_lightning.registry.pyfunc_model import VINetPyfunc

    m = VINetPyfunc().load(str(ckpt))
    p, d = m.spec.patch_px, m.spec.window
    batch = {
        "image": np.zeros((2, 3, p, p), np.uint8),
        "imu": np.tile(np.asarray(model.imu_mean, np.float32), (2, d, 1)),
    }
    try:
        out = m.predict(None, batch)
    except Exception as exc:
        msg = " ".join(str(exc).split())[:240]
        raise UserError(f"checkpoint {ckpt}: the model does not predict ({msg})") from None
    if not set(out["class"]) <= set(model.class_names):
        raise UserError(f"checkpoint {ckpt}: predictions outside its classes")


def register(
    store: Store,
    *,
    run_id: str | None = None,
    ckpt: str | Path | None = None,
    controllers: str | Path | None = None,
    name: str = DEFAULT_NAME,
    extra_tags: dict[str, str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> Registered:
    """Make a version of ``name`` from a run (``run_id``) and/or a checkpoint file, with the
    controller bundle ``controllers``. One UserError for anything a user can get wrong; the
    store is unchanged when it fails (see the module docstring)."""
    if not run_id and not ckpt:
        raise UserError("register: pass --run RUN_ID, --ckpt FILE or --study NAME --best")
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}", name):
        raise UserError(f"--name {name!r}: letters, digits, '_', '.', '-' (e.g. vinet)")
    t0 = time.perf_counter()
    client = store.client
    with tempfile.TemporaryDirectory(prefix="vinet-register-") as tmp_s:
        tmp = Path(tmp_s)
        run = None
        if run_id:
            with mlflow_errors(f"--run {run_id}", store.uri):
                run = client.get_run(run_id)
        if ckpt is None:
            _say(progress, f"downloading the checkpoint of run {run_id}")
            ckpt_path = _run_checkpoint(store, run_id, tmp / "download")
        else:
            ckpt_path = Path(ckpt)
        _say(progress, f"reading {ckpt_path.name}")
        rec = read_model_checkpoint(ckpt_path)
        written_by = rec.origin.mlflow_run_id
        if run is not None and written_by and written_by != run.info.run_id:
            raise UserError(
                f"--ckpt {ckpt_path} was written by run {written_by}, not --run "
                f"{run.info.run_id}; pass the matching pair (or only one of them)"
            )
        if run is None and written_by:
            with contextlib.suppress(Exception):  # a run of another store: registered without it
                run = client.get_run(written_by)
        bundle = None
        if controllers is not None:
            _say(progress, f"checking the controllers in {controllers}")
            bundle = check_bundle(controllers, rec.model)
        from vinet_lightning.lit.checkpoint import weights_only_checkpoint

        _say(progress, "writing its weights-only copy (no optimizer state)")
        weights = tmp / "weights" / "model.ckpt"
        weights_only_checkpoint(ckpt_path, weights)
        _say(progress, "checking that the model predicts")
        _smoke_predict(weights, rec.model)
        configs = []
        if run is not None:
            with mlflow_errors(f"run {run.info.run_id}: config artifacts", store.uri):
                configs = _run_configs(store, run.info.run_id, tmp / "cfg")
        if not configs:
            configs = [_config_from_checkpoint(ckpt_path, tmp)]
        arts = _stage(rec, weights, configs, bundle, tmp)
        tags = _tags(rec, run, bundle, extra_tags or {})
        tags["weights_sha256"] = sha256_file(weights)
        tags["pairing"] = rec.model.pairing
        sha = rec.origin.checkpoint_sha256
        with _register_lock(store, name):
            dup = _versions_with(store, name, sha)
            if dup:
                raise UserError(
                    f"this checkpoint (sha256 {sha[:12]}…) is already version "
                    f"{dup[0]} of {name!r}; promote that version, or train anew"
                )
            _say(progress, f"uploading the version's artifacts to {store.uri}")
            made = _create(store, name, rec, run, bundle, arts, tags)
    made.seconds = time.perf_counter() - t0
    return made


def _create(store: Store, name: str, rec: ModelRecord, run, bundle, arts, tags) -> Registered:
    """The store writes: logged model + artifacts, then the version; undone on any failure."""
    import mlflow
    from mlflow.entities import LoggedModelStatus
    from mlflow.exceptions import MlflowException

    from vinet_lightning.registry import model_code
    from vinet_lightning.registry.pyfunc_model import model_signature

    client = store.client
    sha = rec.origin.checkpoint_sha256
    mlflow.set_tracking_uri(store.uri)
    mlflow.set_registry_uri(store.uri)
    run_id = run.info.run_id if run is not None else None
    exp_id = run.info.experiment_id if run is not None else store.experiment_id(REGISTRY_EXPERIMENT)
    model_id = version = None
    created_model = False
    try:
        with mlflow_errors(f"register {name}", store.uri):
            lm = client.create_logged_model(
                exp_id,
                name=name,
                source_run_id=run_id,
                model_type="vinet",
                tags={"checkpoint_sha256": sha, "registered_model": name},
            )
            model_id = lm.model_id
            with warnings.catch_warnings():  # no input example: the signature is given
                warnings.simplefilter("ignore", UserWarning)
                mlflow.pyfunc.log_model(
                    name=name,
                    python_model=model_code.__file__,
                    artifacts=arts,
                    signature=model_signature(rec.model),
                    pip_requirements=_pip_requirements(),
                    model_id=model_id,
                )
            client.finalize_logged_model(model_id, LoggedModelStatus.READY)
            try:
                client.create_registered_model(
                    name, description=MODEL_DESCRIPTION.format(name=name)
                )
                created_model = True
            except MlflowException as exc:
                if exc.error_code != "RESOURCE_ALREADY_EXISTS":
                    raise
            mv = client.create_model_version(
                name,
                f"models:/{model_id}",
                run_id=run_id,
                tags=tags,
                description=_description(rec, run, bundle),
                model_id=model_id,
            )
            version = mv.version
            # the logged model's page links to its version (what mlflow.register_model does)
            link = [{"name": name, "version": str(version)}]
            client.set_logged_model_tags(model_id, {"mlflow.modelVersions": json.dumps(link)})
            dup = _versions_with(store, name, sha)
            if dup and dup[0] != version:
                raise UserError(
                    f"a concurrent `register` made version {dup[0]} of {name!r} from this "
                    "checkpoint meanwhile; this call withdrew its own version"
                )
        if run_id is not None:
            with contextlib.suppress(Exception):  # the run page links to its models (UI only)
                from mlflow.entities import LoggedModelOutput

                client.log_outputs(run_id, [LoggedModelOutput(model_id, step=0)])
    except BaseException:
        _undo(store, name, model_id, version, created_model)
        raise
    return Registered(name, str(version), model_id, run_id, rec, bundle, tags)


def _undo(store: Store, name: str, model_id, version, created_model: bool) -> None:
    client = store.client
    with contextlib.suppress(Exception):
        if version is not None:
            client.delete_model_version(name, version)
    with contextlib.suppress(Exception):
        if created_model and not client.search_model_versions(f"name = '{name}'"):
            client.delete_registered_model(name)
    with contextlib.suppress(Exception):
        if model_id is not None:
            client.delete_logged_model(model_id)
