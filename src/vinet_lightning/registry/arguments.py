"""Command line of the model registry: register, promote, list and show model versions."""

from __future__ import annotations

import argparse

__all__ = ["EPILOG", "build_parser"]

EPILOG = """examples:
  python -m vinet_lightning.registry register --run RUN_ID --controllers out/demo/controllers
  python -m vinet_lightning.registry register --ckpt runs/cls5/checkpoints/best.ckpt --controllers DIR
  python -m vinet_lightning.registry register --study cls5_backbones --best --controllers DIR
  python -m vinet_lightning.registry promote vinet 3 --alias champion
  python -m vinet_lightning.registry promote vinet latest --alias champion --else-alias candidate
  python -m vinet_lightning.registry list
  python -m vinet_lightning.registry show vinet@champion

The store: --tracking-uri, else $MLFLOW_TRACKING_URI, else sqlite:///registry/mlflow.db (artifacts
in registry/artifacts/). A team shares one `mlflow server --backend-store-uri postgresql://…`:
pass its http:// URL. In Python: mlflow.pyfunc.load_model("models:/vinet@champion").predict(
{"image": uint8 (B, 3, 128, 128), "imu": float32 (B, 60, C)}) -> class and prob_<class> columns."""


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m vinet_lightning.registry``."""
    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.registry",
        description="Registered VINet models: a version = checkpoint + config + terrain catalog "
        "+ normalisation + the controller of every navigation class; aliases (champion, "
        "candidate) are guarded by a declarative policy (registry/policy.yaml).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "--tracking-uri",
        metavar="URI",
        help="MLflow store (default $MLFLOW_TRACKING_URI or sqlite:///registry/mlflow.db)",
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser(
        "register",
        help="make a model version from a run, checkpoint or sweep",
        description="Register a training run (its checkpoint artifact), a "
        "checkpoint file, or a sweep's best trial as a new version, with the "
        "controller bundle; refuses a bundle that lacks a class the model "
        "predicts or was fitted for another terrain catalog.",
    )
    src = r.add_mutually_exclusive_group()
    src.add_argument(
        "--run",
        metavar="RUN_ID",
        help="MLflow run id of a training (`python -m vinet_lightning fit`)",
    )
    src.add_argument(
        "--study", metavar="NAME", help="Optuna study name (with --best): its best trial's run"
    )
    r.add_argument(
        "--ckpt", metavar="FILE", help="checkpoint file (alone, or the --run's own file)"
    )
    r.add_argument("--best", action="store_true", help="with --study: the best trial")
    r.add_argument(
        "--storage",
        metavar="URL",
        help="Optuna storage URL (default $OPTUNA_STORAGE or sqlite:///registry/optuna.db)",
    )
    r.add_argument(
        "--controllers",
        metavar="DIR",
        help="controller bundle (python -m vinet_lightning.nav fit "
        "--out DIR): one vinet_controller/1 directory per navigation class",
    )
    r.add_argument("--name", default="vinet", help="registered model name (default vinet)")
    p = sub.add_parser(
        "promote",
        help="set an alias on a version, if the policy allows it",
        description="Check the version against the policy's rules for the alias "
        "(printed), then set the alias; --force records an override.",
    )
    p.add_argument("name", help="registered model name, e.g. vinet")
    p.add_argument("version", help="version number, or latest (the newest)")
    p.add_argument("--alias", required=True, help="champion, candidate, …")
    p.add_argument("--policy", metavar="FILE", help="policy YAML (default registry/policy.yaml)")
    p.add_argument(
        "--force",
        action="store_true",
        help="promote although rules fail (recorded as tag promote.forced.<alias>)",
    )
    p.add_argument(
        "--else-alias",
        metavar="ALIAS",
        help="if the policy refuses --alias (a failing rule), give the version this alias "
        "instead, under its own rules (e.g. candidate), and say so",
    )
    p.add_argument(
        "--ref-out",
        metavar="FILE",
        help="write the reference of the alias set (NAME@ALIAS) to FILE, for the commands "
        "that follow (the demo's deploy)",
    )
    ls = sub.add_parser("list", help="versions with metrics and aliases")
    ls.add_argument("name", nargs="?", help="one registered model (default: all)")
    sh = sub.add_parser("show", help="one version with its controllers")
    sh.add_argument("ref", help="NAME@ALIAS, NAME/VERSION or NAME (newest)")
    return ap
