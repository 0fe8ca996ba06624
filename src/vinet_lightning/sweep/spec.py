"""A sweep spec (``sweeps/<name>.yaml``): what to train, over which parameters, and the table.

A spec names the training CLI's own ``--config`` fragments and keys; each trial is one training
through that CLI. Parameters are either CLI keys (``model.net.shared_dim: [256, 512]``) or named
*choices* whose options bundle config fragments, CLI settings and the command (``svm`` for the
SVM-PCA baseline), so a table row such as "IMU branch" is one label. ``grid`` is a product of
parameters, or a list of products (their union) when the table's rows are not a full product;
``search`` holds distributions for a sampler (TPE) instead.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from vinet_lightning.config import repo_root
from vinet_lightning.errors import ConfigError

__all__ = [
    "Cell",
    "Choice",
    "Distribution",
    "SweepSpec",
    "TableSpec",
    "cli_value",
    "find_spec",
    "load_spec",
]

SEED_KEY = "seed_everything"
SPLIT_SEED_KEY = "data.init_args.seed"
COMMANDS = ("fit", "svm")
PRUNERS = ("none", "median", "percentile", "threshold", "successive_halving", "hyperband")
_TOP_KEYS = {
    "description",
    "base",
    "profile",
    "fixed",
    "choices",
    "grid",
    "search",
    "seeds",
    "objective",
    "intermediate",
    "sampler",
    "pruner",
    "retries",
    "heartbeat",
    "table",
    "experiment",
}


@dataclass(frozen=True)
class Choice:
    """One option of a named choice: config fragments, CLI settings, the command it runs."""

    config: tuple[str, ...] = ()
    set: dict[str, Any] = field(default_factory=dict)
    command: str = "fit"


@dataclass(frozen=True)
class Distribution:
    """A search dimension for a sampler: ``float``/``int`` in [low, high] or ``categorical``."""

    kind: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    step: float | None = None
    choices: tuple[Any, ...] = ()


@dataclass(frozen=True)
class TableSpec:
    """How the results table looks: row and column parameters, the metrics of each cell, and the
    paper's own number for the rows it has (``paper``: list of ``{where: {param: value}, value}``)."""

    rows: tuple[str, ...]
    cols: tuple[str, ...] = ()
    metrics: tuple[str, ...] = ()
    labels: dict[str, str] = field(default_factory=dict)
    paper: tuple[dict[str, Any], ...] = ()
    paper_label: str = "paper"
    caption: str = ""


@dataclass(frozen=True)
class Cell:
    """One grid cell: parameter values (choice labels or CLI values) and a seed."""

    params: dict[str, Any]
    seed: int

    @property
    def key(self) -> str:
        """A stable identity of the cell in the study (user attr ``cell``)."""
        return json.dumps({"params": self.params, "seed": self.seed}, sort_keys=True)

    @property
    def group(self) -> str:
        """The cell without its seed: the unit the table averages over."""
        return json.dumps(self.params, sort_keys=True)


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, schema-checked spec (keys are checked against the CLI by ``validate``)."""

    name: str
    path: Path
    description: str
    base: tuple[str, ...]
    profile: str | None
    fixed: dict[str, Any]
    choices: dict[str, dict[str, Choice]]
    grid: tuple[dict[str, tuple[Any, ...]], ...]
    search: dict[str, Distribution]
    seeds: tuple[int, ...]
    metric: str
    direction: str
    intermediate: str | None
    sampler: dict[str, Any]
    pruner: dict[str, Any]
    retries: int
    heartbeat_interval: int
    grace_period: int
    table: TableSpec
    experiment: str

    @property
    def is_grid(self) -> bool:
        """True for a grid sweep (cells enqueued), False for a sampled search."""
        return bool(self.grid)

    @property
    def n_trials(self) -> int:
        """Trials the study runs: every cell once (grid) or the sampler's budget."""
        return len(self.cells()) if self.is_grid else int(self.sampler.get("n_trials", 20))

    def cells(self) -> list[Cell]:
        """Every grid cell × seed, in spec order (the table's row order)."""
        out: list[Cell] = []
        seen: set[str] = set()
        for block in self.grid:
            names = list(block)
            for combo in itertools.product(*(block[n] for n in names)):
                params = dict(zip(names, combo))
                for seed in self.seeds:
                    cell = Cell(params, seed)
                    if cell.key not in seen:
                        seen.add(cell.key)
                        out.append(cell)
        return out

    def param_names(self) -> list[str]:
        """Every parameter of the grid (in first-appearance order) or of the search."""
        names: list[str] = []
        for block in self.grid:
            names += [n for n in block if n not in names]
        return names or list(self.search)

    def configs_for(self, params: dict[str, Any], profile: str | None) -> list[str]:
        """The ``--config`` files of a trial: base, profile, then each choice's fragments."""
        files = list(self.base)
        if profile:
            files.append(str(Path("conf/profile") / f"{profile}.yaml"))
        for name, value in params.items():
            if name in self.choices:
                files += list(self.choices[name][str(value)].config)
        return files

    def settings_for(self, params: dict[str, Any], seed: int | None) -> dict[str, Any]:
        """CLI key → value of a trial: fixed, then choices' settings, then CLI-key parameters."""
        out = dict(self.fixed)
        for name, value in params.items():
            if name in self.choices:
                out.update(self.choices[name][str(value)].set)
            else:
                out[name] = value
        if seed is not None:
            out[SEED_KEY] = seed
            out.setdefault(SPLIT_SEED_KEY, seed)  # seeds vary the split's blocks, not only init
        return out

    def command_for(self, params: dict[str, Any]) -> str:
        """``fit`` or ``svm``: a choice option may switch the command (the SVM-PCA row)."""
        for name, value in params.items():
            if name in self.choices and self.choices[name][str(value)].command != "fit":
                return self.choices[name][str(value)].command
        return "fit"

    def fingerprint(self, profile: str | None) -> str:
        """A hash of what the trials run (a study refuses a different spec under its name)."""
        blob = json.dumps(
            {
                "base": self.base,
                "profile": profile,
                "fixed": self.fixed,
                "choices": {
                    k: {o: [c.config, c.set, c.command] for o, c in v.items()}
                    for k, v in self.choices.items()
                },
                "search": {k: vars(d) for k, d in self.search.items()},
                "metric": self.metric,
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


def cli_value(value: Any) -> str:
    """A value as the CLI takes it on the command line (``true``, ``0.1``, JSON for lists)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


def find_spec(name_or_path: str) -> Path:
    """``smoke`` → ``sweeps/smoke.yaml`` (in the cwd, else the checkout); a path stays a path."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.is_file():
        if not p.is_file():
            raise ConfigError(f"sweep spec {p}: no such file")
        return p
    for root in (Path.cwd(), repo_root()):
        cand = root / "sweeps" / f"{name_or_path}.yaml"
        if cand.is_file():
            return cand
    known = sorted(q.stem for q in (repo_root() / "sweeps").glob("*.yaml"))
    raise ConfigError(f"sweep spec {name_or_path!r}: no sweeps/{name_or_path}.yaml; known: {known}")


def _err(path: Path, where: str, msg: str) -> ConfigError:
    return ConfigError(f"{path}: {where}: {msg}")


def _as_list(path: Path, where: str, value: Any) -> list[Any]:
    if value is None:
        return []
    if not isinstance(value, list):
        raise _err(path, where, f"expected a list, got {value!r}")
    return value


def _choices(path: Path, raw: Any) -> dict[str, dict[str, Choice]]:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise _err(path, "choices", "expected a mapping param -> {label: option}")
    out: dict[str, dict[str, Choice]] = {}
    for name, options in raw.items():
        if not isinstance(options, dict) or not options:
            raise _err(path, f"choices.{name}", "expected a non-empty mapping label -> option")
        out[name] = {}
        for label, opt in options.items():
            opt = opt or {}
            where = f"choices.{name}.{label}"
            if not isinstance(opt, dict) or set(opt) - {"config", "set", "command"}:
                raise _err(path, where, "an option has only config: [...], set: {...}, command:")
            command = opt.get("command", "fit")
            if command not in COMMANDS:
                raise _err(path, f"{where}.command", f"{command!r} is not one of {COMMANDS}")
            config = opt.get("config") or []
            config = [config] if isinstance(config, str) else _as_list(path, where, config)
            settings = opt.get("set") or {}
            if not isinstance(settings, dict):
                raise _err(path, f"{where}.set", "expected a mapping CLI key -> value")
            out[name][str(label)] = Choice(tuple(map(str, config)), dict(settings), command)
    return out


def _grid(path: Path, raw: Any, choices: dict) -> tuple[dict[str, tuple[Any, ...]], ...]:
    if raw is None:
        return ()
    blocks = raw if isinstance(raw, list) else [raw]
    if not blocks:
        raise _err(path, "grid", "empty grid: give at least one parameter with values")
    out = []
    for i, block in enumerate(blocks):
        where = f"grid[{i}]" if isinstance(raw, list) else "grid"
        if not isinstance(block, dict) or not block:
            raise _err(path, where, "empty grid: expected a mapping parameter -> [values]")
        parsed = {}
        for name, values in block.items():
            values = values if isinstance(values, list) else [values]
            if not values:
                raise _err(path, f"{where}.{name}", "empty grid: give at least one value")
            if name in choices:
                bad = [v for v in values if str(v) not in choices[name]]
                if bad:
                    raise _err(
                        path, f"{where}.{name}", f"{bad} not among choices {list(choices[name])}"
                    )
                values = [str(v) for v in values]
            for v in values:
                if isinstance(v, (list, dict)):
                    raise _err(path, f"{where}.{name}", f"{v!r}: use a choice for compound values")
            parsed[str(name)] = tuple(values)
        out.append(parsed)
    return tuple(out)


def _search(path: Path, raw: Any) -> dict[str, Distribution]:
    if raw is None:
        return {}
    if not isinstance(raw, dict) or not raw:
        raise _err(path, "search", "expected a mapping CLI key -> distribution")
    out = {}
    for name, d in raw.items():
        where = f"search.{name}"
        if not isinstance(d, dict) or d.get("type") not in ("float", "int", "categorical"):
            raise _err(path, where, "expected {type: float|int|categorical, ...}")
        if d["type"] == "categorical":
            choices = d.get("choices") or []
            if not choices:
                raise _err(path, where, "empty choices")
            out[name] = Distribution("categorical", choices=tuple(choices))
            continue
        try:
            low, high = float(d["low"]), float(d["high"])
        except (KeyError, TypeError, ValueError):
            raise _err(path, where, "needs numeric low and high") from None
        if not low < high:
            raise _err(path, where, f"empty range: low {low} >= high {high}")
        log = bool(d.get("log", False))
        if log and low <= 0:
            raise _err(path, where, "log: true needs low > 0")
        step = d.get("step")
        out[name] = Distribution(d["type"], low, high, log, None if step is None else float(step))
    return out


def _table(path: Path, raw: Any, params: list[str]) -> TableSpec:
    raw = raw or {}
    if not isinstance(raw, dict):
        raise _err(path, "table", "expected a mapping")
    rows = tuple(raw.get("rows") or [])
    cols = tuple(raw.get("cols") or [])
    for name in rows + cols:
        if name not in params:
            raise _err(path, "table", f"{name!r} is not a parameter of the sweep ({params})")
    if not rows and not cols:
        rows = tuple(p for p in params)
    paper = []
    for i, entry in enumerate(raw.get("paper") or []):
        if not isinstance(entry, dict) or "value" not in entry or "where" not in entry:
            raise _err(path, f"table.paper[{i}]", "expected {where: {param: value}, value: x}")
        paper.append({"where": dict(entry["where"]), "value": float(entry["value"])})
    return TableSpec(
        rows=rows,
        cols=cols,
        metrics=tuple(raw.get("metrics") or []),
        labels={str(k): str(v) for k, v in (raw.get("labels") or {}).items()},
        paper=tuple(paper),
        paper_label=str(raw.get("paper_label", "paper")),
        caption=str(raw.get("caption", "")),
    )


def load_spec(name_or_path: str | Path) -> SweepSpec:
    """Read and schema-check a spec (``smoke`` or ``sweeps/smoke.yaml``); ConfigError if wrong."""
    path = find_spec(str(name_or_path))
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: expected a mapping at the top")
    unknown = set(raw) - _TOP_KEYS
    if unknown:
        raise ConfigError(f"{path}: unknown keys {sorted(unknown)}; known: {sorted(_TOP_KEYS)}")
    base = tuple(str(b) for b in _as_list(path, "base", raw.get("base")))
    if not base:
        raise _err(
            path, "base", "give the training --config fragments (e.g. conf/experiment/cls5.yaml)"
        )
    choices = _choices(path, raw.get("choices"))
    grid = _grid(path, raw.get("grid"), choices)
    search = _search(path, raw.get("search"))
    if bool(grid) == bool(search):
        raise _err(path, "grid/search", "give exactly one of grid (cells) or search (a sampler)")
    for name in search:
        if name in choices:
            raise _err(path, f"search.{name}", "choices are for grid sweeps")
    seeds = tuple(int(s) for s in _as_list(path, "seeds", raw.get("seeds", [0])))
    if not seeds:
        raise _err(path, "seeds", "give at least one seed")
    obj = raw.get("objective") or {}
    if not isinstance(obj, dict) or not obj.get("metric"):
        raise _err(path, "objective", "expected {metric: val/acc, direction: maximize}")
    direction = str(obj.get("direction", "maximize"))
    if direction not in ("maximize", "minimize"):
        raise _err(path, "objective.direction", f"{direction!r}: maximize or minimize")
    pruner = raw.get("pruner") or {"type": "none"}
    pruner = {"type": pruner} if isinstance(pruner, str) else dict(pruner)
    if pruner.get("type") not in PRUNERS:
        raise _err(path, "pruner.type", f"{pruner.get('type')!r} is not one of {PRUNERS}")
    sampler = raw.get("sampler") or {"type": "grid" if grid else "tpe"}
    sampler = {"type": sampler} if isinstance(sampler, str) else dict(sampler)
    if grid and sampler.get("type") != "grid":
        raise _err(path, "sampler", "a grid sweep uses sampler: grid (cells are enqueued)")
    if search and sampler.get("type") not in ("tpe", "random"):
        raise _err(path, "sampler.type", "tpe or random for a search")
    hb = raw.get("heartbeat") or {}
    interval = int(hb.get("interval", 10))
    grace = int(hb.get("grace", 3 * interval))
    if interval <= 0 or grace <= interval:
        raise _err(path, "heartbeat", "interval > 0 and grace > interval (seconds)")
    params = [n for b in grid for n in b] or list(search)
    fixed = raw.get("fixed") or {}
    if not isinstance(fixed, dict):
        raise _err(path, "fixed", "expected a mapping CLI key -> value")
    metric = str(obj["metric"])
    table = _table(path, raw.get("table"), list(dict.fromkeys(params)))
    if not table.metrics:
        table = TableSpec(**{**vars(table), "metrics": (metric,)})
    profile = raw.get("profile")
    return SweepSpec(
        name=path.stem,
        path=path,
        description=str(raw.get("description", "")).strip(),
        base=base,
        profile=None if profile in (None, "", "none") else str(profile),
        fixed={str(k): v for k, v in fixed.items()},
        choices=choices,
        grid=grid,
        search=search,
        seeds=seeds,
        metric=metric,
        direction=direction,
        intermediate=raw.get("intermediate"),
        sampler=sampler,
        pruner=pruner,
        retries=int(raw.get("retries", 1)),
        heartbeat_interval=interval,
        grace_period=grace,
        table=table,
        experiment=str(raw.get("experiment") or f"sweep-{path.stem}"),
    )
