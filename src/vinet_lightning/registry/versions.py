"""Model versions by reference (``vinet@champion``, ``vinet/3``): look-up, metrics, listing,
and :func:`fetch_version`, which gives other parts (deploy) a version's files locally."""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from vinet_lightning.errors import UserError
from vinet_lightning.registry.model_record import ModelRecord, read_version_record
from vinet_lightning.registry.store import Store, mlflow_errors, open_store

__all__ = [
    "FetchedVersion",
    "fetch_version",
    "format_list",
    "format_show",
    "get_version",
    "logged_model_id",
    "parse_ref",
    "ui_paths",
    "version_metrics",
    "version_record",
]


def parse_ref(ref: str, version: str | None = None) -> tuple[str, str | None, str | None]:
    """(name, version, alias) of ``NAME@ALIAS``, ``NAME/VERSION``, ``NAME@VERSION``,
    ``models:/…`` or ``NAME`` + ``version``; version None: the newest (``latest``)."""
    ref = ref.removeprefix("models:/")
    if version is not None:
        return ref, (None if str(version) == "latest" else str(version)), None
    if "@" in ref:
        name, tail = ref.split("@", 1)
        return (name, tail, None) if tail.isdigit() else (name, None, tail)
    if "/" in ref:
        name, tail = ref.rsplit("/", 1)
        if tail.isdigit() or tail == "latest":
            return name, None if tail == "latest" else tail, None
    return ref, None, None


def get_version(store: Store, ref: str, version: str | None = None):
    """The ModelVersion ``ref`` names (an alias, a number, or the newest of the model)."""
    name, number, alias = parse_ref(ref, version)
    client = store.client
    with mlflow_errors(f"registered model {name!r}", store.uri):
        client.get_registered_model(name)
    with mlflow_errors(f"{ref}", store.uri):
        if alias is not None:
            rm = client.get_registered_model(name)
            if alias not in (rm.aliases or {}):
                have = ", ".join(f"{a}→{v}" for a, v in sorted((rm.aliases or {}).items()))
                raise UserError(
                    f"{name}@{alias}: no such alias (aliases: {have or 'none'}); promote a "
                    f"version with `python -m vinet_lightning.registry promote {name} N "
                    f"--alias {alias}`"
                )
            return client.get_model_version_by_alias(name, alias)
        if number is None:
            found = client.search_model_versions(f"name = '{name}'")
            if not found:
                raise UserError(f"registered model {name!r} has no version yet")
            return max(found, key=lambda v: int(v.version))
        return client.get_model_version(name, number)


def version_metrics(store: Store, mv) -> dict[str, float]:
    """The run's metrics (live), else the ``metric.*`` tags recorded at registration."""
    out = {k[len("metric.") :]: float(v) for k, v in mv.tags.items() if k.startswith("metric.")}
    if mv.run_id:
        try:
            out.update(
                {k: float(v) for k, v in store.client.get_run(mv.run_id).data.metrics.items()}
            )
        except Exception:  # the run was deleted: the tags remain
            pass
    return out


def logged_model_id(mv) -> str | None:
    """The MLflow 3 logged model behind a version (``models:/m-…`` source)."""
    if getattr(mv, "model_id", None):
        return mv.model_id
    src = str(mv.source or "")
    return src[len("models:/") :] if src.startswith("models:/m-") else None


def ui_paths(store: Store, mv) -> dict[str, str]:
    """Paths (after the UI's base URL) of the version's pages: model, version, artifacts."""
    out = {"model": f"#/models/{mv.name}", "version": f"#/models/{mv.name}/versions/{mv.version}"}
    mid = logged_model_id(mv)
    if mid:
        with mlflow_errors(f"logged model {mid}", store.uri):
            exp = store.client.get_logged_model(mid).experiment_id
        out["artifacts"] = f"#/experiments/{exp}/models/{mid}/artifacts"
    return out


def _storage(store: Store, mv) -> str:
    with mlflow_errors(f"{mv.name}/{mv.version}", store.uri):
        return store.client.get_model_version_download_uri(mv.name, mv.version)


def _download(store: Store, uri: str, dst: str) -> Path:
    import mlflow

    with mlflow_errors(uri, store.uri):
        mlflow.set_tracking_uri(store.uri)
        return Path(
            mlflow.artifacts.download_artifacts(
                artifact_uri=uri, dst_path=dst, tracking_uri=store.uri
            )
        )


def version_record(store: Store, mv) -> ModelRecord:
    """The version's model description (``spec.json``) and origin (``vinet.json``), without its
    checkpoint; a version registered before is migrated (:func:`read_version_record`)."""
    base = _storage(store, mv).rstrip("/") + "/artifacts/"
    with tempfile.TemporaryDirectory() as tmp:
        _download(store, base + "vinet.json", tmp)
        try:
            _download(store, base + "spec.json", tmp)
        except (UserError, FileNotFoundError):  # a version from before spec.json: its card
            pass  # alone describes it (read_version_record migrates it)
        return read_version_record(tmp)


@dataclass(frozen=True)
class FetchedVersion:
    """A version's files on local disk (see :func:`fetch_version`)."""

    name: str
    version: str
    run_id: str | None
    aliases: list[str]
    root: Path
    checkpoint: Path
    controllers: Path | None
    record: ModelRecord


def fetch_version(
    ref: str, dst: str | Path | None = None, tracking_uri: str | None = None
) -> FetchedVersion:
    """Download version ``ref`` (``vinet@champion``, ``vinet/3``) into ``dst`` (a new temp
    folder by default): the MLflow model directory, whose ``artifacts/`` hold ``model.ckpt``,
    ``controllers/<terrain>/``, ``spec.json`` and ``vinet.json`` (read back as ``record``)."""
    store = open_store(tracking_uri)
    mv = get_version(store, ref)
    dst = Path(dst) if dst else Path(tempfile.mkdtemp(prefix=f"{mv.name}-{mv.version}-"))
    dst.mkdir(parents=True, exist_ok=True)
    root = _download(store, _storage(store, mv), str(dst))
    arts = root / "artifacts"
    ckpt = arts / "model.ckpt"
    if not ckpt.is_file():
        raise UserError(
            f"{mv.name}/{mv.version}: no artifacts/model.ckpt in {root}; the version "
            "was not made by `python -m vinet_lightning.registry register`"
        )
    record = read_version_record(arts)
    ctl = arts / "controllers"
    return FetchedVersion(
        mv.name,
        str(mv.version),
        mv.run_id,
        list(mv.aliases or []),
        root,
        ckpt,
        ctl if ctl.is_dir() else None,
        record,
    )


_LIST_METRICS = ("test/acc_unknown", "test/acc", "val/acc", "val/balanced_acc")


def format_list(store: Store, name: str | None = None) -> str:
    """A table of every version of ``name`` (or of every registered model)."""
    client = store.client
    with mlflow_errors("list", store.uri):
        models = [client.get_registered_model(name)] if name else client.search_registered_models()
    if not models:
        return f"no registered model in {store.uri} (register one: registry register --run ID)"
    lines = []
    for rm in models:
        with mlflow_errors(f"registered model {rm.name!r}", store.uri):
            versions = sorted(
                client.search_model_versions(f"name = '{rm.name}'"), key=lambda v: int(v.version)
            )
        aliases: dict[str, list[str]] = {}
        for a, v in (rm.aliases or {}).items():
            aliases.setdefault(str(v), []).append(a)
        lines.append(f"{rm.name}: {len(versions)} version(s) in {store.uri}")
        head = ["version", "aliases", "registered", "run", *_LIST_METRICS, "controllers"]
        rows = [head]
        for mv in versions:
            m = version_metrics(store, mv)
            ctl = mv.tags.get("controllers", "none")
            rows.append(
                [
                    str(mv.version),
                    ",".join(sorted(aliases.get(str(mv.version), []))) or "-",
                    time.strftime("%Y-%m-%d %H:%M", time.localtime(mv.creation_timestamp / 1000)),
                    (mv.run_id or "-")[:8],
                    *[f"{m[k]:.3f}" if k in m else "-" for k in _LIST_METRICS],
                    "none" if ctl == "none" else f"{len(ctl.split(','))} ({ctl})",
                ]
            )
        widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
        lines += ["  " + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    return "\n".join(lines)


def format_show(store: Store, ref: str) -> str:
    """One version: aliases, source run, metrics, its model description, and its controllers."""
    mv = get_version(store, ref)
    rec = version_record(store, mv)
    model = rec.model
    m = version_metrics(store, mv)
    cat = model.catalog
    out = [
        f"{mv.name} version {mv.version}"
        + (f"  aliases: {', '.join(sorted(mv.aliases))}" if mv.aliases else "  (no alias)"),
        f"  source      {mv.source}  (run {mv.run_id or 'none'})",
        f"  artifacts   {_storage(store, mv)}",
        "  in the UI   " + "  ".join(f"{k}: {v}" for k, v in ui_paths(store, mv).items()),
        f"  classes     {', '.join(model.class_names)}",
        f"  catalog     {cat.get('name')} (known {', '.join(cat.get('known', []))}; unknown "
        f"{', '.join(cat.get('unknown', [])) or '-'})  [{rec.origin.catalog_source}]",
        f"  label map   {json.dumps(dict(model.label_map))}",
        f"  imu norm    {model.imu_channels} channels, mean/std from the train split",
        f"  data        fingerprint {mv.tags.get('data_fingerprint')}, git "
        f"{mv.tags.get('git_commit')}",
    ]
    if "optuna.study" in mv.tags:
        out.append(
            f"  sweep       study {mv.tags['optuna.study']}, trial {mv.tags.get('optuna.trial')}"
        )
    forced = {k: v for k, v in mv.tags.items() if k.startswith("promote.forced.")}
    for k, v in sorted(forced.items()):
        out.append(f"  FORCED      {k[len('promote.forced.') :]}: {v}")
    keys = [k for k in _LIST_METRICS if k in m] + sorted(
        k for k in m if k.startswith(("test/acc_terrain/", "val/acc/"))
    )
    if keys:
        out.append("  metrics     " + ", ".join(f"{k} {m[k]:.3f}" for k in keys))
    ctl = rec.controllers
    if not ctl:
        out.append("  controllers none (register with --controllers DIR)")
    else:
        rmse = ctl.get("tracking_rmse") or {}
        out.append(
            f"  controllers {len(ctl['terrains'])} (catalog {ctl.get('catalog')}), in "
            "artifacts/controllers/:"
        )
        for t in ctl["terrains"]:
            r = f"tracking RMSE {rmse[t]:.4f} m" if t in rmse else "tracking RMSE not measured"
            n = (ctl.get("sha256_verified") or {}).get(t, 0)
            out.append(f"    {t:<16} vinet_controller/1, {r}, {n} file(s) sha256-verified")
    return "\n".join(out)
