"""Optuna studies over the training CLI: run, follow and tabulate a sweep spec.

SPEC is a name in sweeps/ (smoke, ablation_cls5) or a path to a spec YAML. The study is named
after it (--study to choose), lives in --storage (default sqlite:///registry/optuna.db;
postgresql://user:pw@host/db for many machines: run the same `run` command on each) and logs
every trial as an MLflow child run ($MLFLOW_TRACKING_URI, default sqlite:///registry/mlflow.db).
"""

from __future__ import annotations

import argparse
import os

__all__ = ["EPILOG", "build_parser"]

EPILOG = """examples:
  python -m vinet_lightning.sweep run smoke                       # 4 tiny trainings, a table
  python -m vinet_lightning.sweep run ablation_cls5 --profile cpu_smoke --workers 2
  python -m vinet_lightning.sweep status ablation_cls5 --profile cpu_smoke
  python -m vinet_lightning.sweep table ablation_cls5 --profile cpu_smoke
  python -m vinet_lightning.sweep prune ablation_cls5 --profile cpu_smoke --keep-top 3
  # many machines: one PostgreSQL for the study, one MLflow server; on every machine:
  MLFLOW_TRACKING_URI=http://mlflow-host:5000 python -m vinet_lightning.sweep run \\
      cls5_comparison --storage postgresql://sweep:secret@db-host/optuna --no-table
"""


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m vinet_lightning.sweep``; its help is this module's docstring."""
    p = argparse.ArgumentParser(
        prog="python -m vinet_lightning.sweep",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp: argparse.ArgumentParser) -> None:
        sp.add_argument(
            "spec", help="a spec in sweeps/ (smoke, cls5_comparison, ...) or a YAML path"
        )
        sp.add_argument(
            "--storage",
            default=os.environ.get("OPTUNA_STORAGE"),
            help="Optuna RDB URL (default $OPTUNA_STORAGE or sqlite:///registry/optuna.db)",
        )
        sp.add_argument("--study", help="study name (default: the spec's file stem)")
        sp.add_argument(
            "--profile",
            help="conf/profile/<name>.yaml after the spec's base configs (default: the spec's; "
            "another profile names the study <spec>-<profile>); 'none' for no profile",
        )

    r = sub.add_parser("run", help="run trials until the study is done (join it from any machine)")
    common(r)
    r.add_argument("--workers", type=int, default=1, help="parallel trainings on this machine")
    r.add_argument(
        "--results", default="sweeps/results", help="tables and plots go to RESULTS/<study>/"
    )
    r.add_argument(
        "--runs", default="runs/sweeps", help="trial folders (checkpoints, logs): RUNS/<study>/"
    )
    r.add_argument("--no-table", action="store_true", help="do not render the table at the end")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--check", action="store_true", help="only validate the spec and the storage")
    r.add_argument(
        "--force",
        action="store_true",
        help="start even when the disk estimate exceeds the free space (or cannot be made)",
    )
    s = sub.add_parser("status", help="trials per state, failures with their reasons, running ones")
    common(s)
    pr = sub.add_parser(
        "prune", help="delete the weights of every trial but the K best (metrics and runs stay)"
    )
    common(pr)
    pr.add_argument(
        "--keep-top",
        type=int,
        required=True,
        metavar="K",
        help="trials whose weights stay, best first by the spec's objective; a registered "
        "version's weights are never deleted (the prune is refused)",
    )
    t = sub.add_parser("table", help="render the table and plots of the study now")
    common(t)
    t.add_argument(
        "--results", default="sweeps/results", help="RESULTS/<study>/ (default sweeps/results)"
    )
    return p
