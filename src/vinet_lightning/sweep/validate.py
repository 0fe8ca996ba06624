"""Check a spec before any trial runs: files, CLI keys (the real training parser), metrics, data.

Every distinct trial command line of the spec is parsed by the training CLI's own ``fit`` parser
(built by :func:`vinet_lightning.lit.cli.build_parser_state`, nothing instantiated), so a key the
CLI does not have, a value of the wrong type or a missing ``--config`` file is one error naming
the spec, the cell and the parser's message.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path
from typing import Any

from vinet_lightning.errors import ConfigError
from vinet_lightning.sweep.spec import SweepSpec

__all__ = ["KNOWN_METRICS", "check_metric", "parse_trial_lines", "validate_spec"]

#: what a training logs (VINetModule, the SVM-PCA run): ``stage/name`` patterns
KNOWN_METRICS = (
    r"train/(loss|loss_ce|loss_ce_img|loss_ce_imu|loss_mse|acc)",
    r"(val|test)/(loss|acc|balanced_acc)",
    r"(val|test)/acc/[\w.-]+",
    r"test/acc_terrain/[\w.-]+",
    r"test/acc_(unknown|known)",
)
_EPOCH_METRICS = re.compile(r"(train|val)/.*")


def check_metric(spec: SweepSpec, where: str, metric: str) -> None:
    """ConfigError unless ``metric`` is one the training logs."""
    if not any(re.fullmatch(p, metric) for p in KNOWN_METRICS):
        raise ConfigError(
            f"{spec.path}: {where}: {metric!r} is not a metric the training logs; it logs "
            "train/loss, train/acc, val/acc, val/balanced_acc, val/loss, val/acc/<class>, "
            "test/acc, test/balanced_acc, test/acc_unknown, test/acc_known, test/acc/<class>, "
            "test/acc_terrain/<terrain>"
        )


def _trial_lines(spec: SweepSpec, profile: str | None) -> list[tuple[str, list[str]]]:
    """(where, args) of every distinct trial command line (search: both ends of each range)."""
    from vinet_lightning.sweep.worker import trial_args

    managed = {
        "trainer.default_root_dir": "runs/sweeps/check",
        "trainer.logger.init_args.run_id": "0" * 32,
        "trainer.logger.init_args.experiment_name": spec.experiment,
        "trainer.enable_progress_bar": False,
    }
    out, seen = [], set()
    if spec.is_grid:
        for cell in spec.cells():
            if cell.seed != spec.seeds[0]:  # a seed changes no key: parse each cell once
                continue
            args = trial_args(spec, profile, cell.params, cell.seed, managed)
            key = (spec.command_for(cell.params), tuple(args))
            if key not in seen:
                seen.add(key)
                out.append((f"cell {cell.params} seed {cell.seed}", args))
    else:
        for end in ("low", "high"):
            params: dict[str, Any] = {}
            for name, d in spec.search.items():
                if d.kind == "categorical":
                    params[name] = d.choices[0 if end == "low" else -1]
                else:
                    v = getattr(d, end)
                    params[name] = int(v) if d.kind == "int" else v
            out.append((f"search at its {end} ends", trial_args(spec, profile, params, 0, managed)))
    return out


def _sources_missing(ns: Any) -> list[str]:
    try:
        sources = ns["data"]["init_args"]["sources"]
    except (KeyError, TypeError, AttributeError):
        return []
    items = sources if isinstance(sources, (list, tuple)) else [sources]
    return [
        str(s)
        for s in items
        if isinstance(s, str) and not any(c in s for c in "*?[") and not Path(s).exists()
    ]


@functools.lru_cache(maxsize=1)
def _parser() -> Any:
    """The training CLI's ``fit`` parser: a trial line is ``fit`` and its arguments, all of which
    the subcommand's parser takes (the same errors as through the whole CLI's parser, without
    its subcommand dispatch, which more than doubled the cost of a parse)."""
    from vinet_lightning.lit.cli import build_parser_state

    return build_parser_state()[1]["_subcommand_parsers"]["fit"]


def parse_trial_lines(spec: SweepSpec, profile: str | None) -> list[tuple[str, Any]]:
    """(where, parsed configuration) of every distinct trial command line (nothing
    instantiated)."""
    parser = _parser()
    return [(where, parser.parse_args(args)) for where, args in _trial_lines(spec, profile)]


def validate_spec(spec: SweepSpec, profile: str | None, check_data: bool = True) -> int:
    """Raise one ConfigError for the first problem; return the number of command lines parsed."""
    from vinet_lightning.lit.cli import parse_check

    for where, metric in [("objective.metric", spec.metric)] + [
        ("table.metrics", m) for m in spec.table.metrics
    ]:
        check_metric(spec, where, metric)
    if spec.intermediate:
        check_metric(spec, "intermediate", spec.intermediate)
        if not _EPOCH_METRICS.fullmatch(spec.intermediate):
            raise ConfigError(
                f"{spec.path}: intermediate: {spec.intermediate!r} is not logged per epoch; "
                "use a train/ or val/ metric (val/acc)"
            )
    if spec.pruner.get("type", "none") != "none" and not spec.intermediate:
        raise ConfigError(f"{spec.path}: pruner: pruning needs intermediate: (e.g. val/acc)")
    if profile:
        path = Path("conf/profile") / f"{profile}.yaml"
        from vinet_lightning.config import repo_root

        if not path.exists() and not (repo_root() / path).exists():
            known = sorted(p.stem for p in (repo_root() / "conf/profile").glob("*.yaml"))
            raise ConfigError(f"profile {profile!r}: no {path}; known: {known}")
    rows = spec.table.rows + spec.table.cols
    for i, entry in enumerate(spec.table.paper):
        bad = [k for k in entry["where"] if k not in rows]
        if bad:
            raise ConfigError(
                f"{spec.path}: table.paper[{i}]: {bad} are not table rows/cols {list(rows)}"
            )
    parser = _parser()
    lines = _trial_lines(spec, profile)
    missing_data: set[str] = set()
    for where, args in lines:
        # the SVM baseline takes the same configs as fit (plus its own svm.* keys)
        msg = parse_check(parser, args)
        if msg:
            raise ConfigError(f"{spec.path}: {where}: the training CLI refuses it: {msg}")
        if check_data:
            missing_data.update(_sources_missing(parser.parse_args(args)))
    if missing_data:
        raise ConfigError(
            f"{spec.path}: data.init_args.sources {sorted(missing_data)} does not exist. Record "
            "the simulated dataset first (python -m vinet_lightning.sim dataset --profile default "
            "--out out/sim_default --workers 2, about 4 min; or make train), or point the spec's "
            "fixed: data.init_args.sources at your logs"
        )
    return len(lines)
