"""A sweep spec (``sweeps/<name>.yaml``): what to train, over which parameters, and the table.

A spec names the training CLI's own ``--config`` fragments and keys; each trial is one training
through that CLI. Parameters are either CLI keys (``model.net.shared_dim: [256, 512]``) or named
*choices* whose options bundle config fragments, CLI settings and the command (``svm`` for the
SVM-PCA baseline), so a table row such as "IMU branch" is one label. ``grid`` is a product of
parameters, or a list of products (their union) when the table's rows are not a full product;
``search`` holds distributions for a sampler (TPE) instead. ``select`` makes a refit spec: one
choice of its cells is taken from another (grid) spec's study, per combination of the ``by``
parameters, as the option with the best mean ``metric`` there (inner folds choose, the refit
tests on the outer fold; sweep/selection.py).
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from vinet_lightning.config import from_dict, load_yaml, repo_root
from vinet_lightning.errors import ConfigError
from vinet_lightning.hashing import sha256_file

__all__ = [
    "CODE_PACKAGES",
    "FINGERPRINT_FIELDS",
    "FINGERPRINT_VERSION",
    "Cell",
    "Choice",
    "Distribution",
    "Selection",
    "SweepSpec",
    "TableSpec",
    "cli_value",
    "code_fingerprint",
    "find_spec",
    "load_spec",
]

SEED_KEY = "seed_everything"
SPLIT_SEED_KEY = "data.init_args.seed"
COMMANDS = ("fit", "svm")
PRUNERS = ("none", "median", "percentile", "threshold", "successive_halving", "hyperband")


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
class Selection:
    """``select:`` of a refit spec: its choice ``choice`` is, per value combination of ``by``,
    the option of that choice with the best mean ``metric`` over the cells of spec ``spec``'s
    study that share those values (the choice's options, and those of ``by`` choices the refit
    spec does not define, come from that spec)."""

    spec: str
    choice: str
    by: tuple[str, ...]
    metric: str
    direction: str = "maximize"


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
    select: Selection | None = None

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

    def with_selection(self, chosen: dict[str, str] | None) -> SweepSpec:
        """A refit spec with its selected choice filled in: per ``by`` combination of each grid
        block (key: :meth:`selection_key`), the option ``chosen`` names, or with ``chosen`` None
        every option (the plan that validation parses). A spec without ``select``: itself."""
        if self.select is None:
            return self
        sel = self.select
        options = tuple(self.choices[sel.choice])
        blocks = []
        for block in self.grid:
            rest = {k: v for k, v in block.items() if k not in sel.by}
            for combo in itertools.product(*(block[b] for b in sel.by)):
                where = dict(zip(sel.by, combo))
                pick = options if chosen is None else (chosen[self.selection_key(where)],)
                blocks.append({**{b: (v,) for b, v in where.items()}, **rest, sel.choice: pick})
        return replace(self, grid=tuple(blocks))

    def selection_key(self, where: dict[str, Any]) -> str:
        """The identity of one ``by`` combination (``where``: by-parameter -> value)."""
        assert self.select is not None
        return json.dumps({b: where[b] for b in self.select.by}, sort_keys=True)

    def selection_combos(self) -> list[dict[str, Any]]:
        """Every ``by`` combination of the grid, in spec order (each once)."""
        assert self.select is not None
        out, seen = [], set()
        for block in self.grid:
            for combo in itertools.product(*(block[b] for b in self.select.by)):
                where = dict(zip(self.select.by, combo))
                if self.selection_key(where) not in seen:
                    seen.add(self.selection_key(where))
                    out.append(where)
        return out

    def fingerprint_fields(self, profile: str | None) -> dict[str, str]:
        """Per field of the study's identity, a digest of what the trials run
        (:data:`FINGERPRINT_FIELDS`): the spec's own fields, the grid and seeds, the contents of
        every ``--config`` file a trial may take (``configs``) and the training code (``code``:
        :func:`code_fingerprint`). A study stores them, so a refusal names what changed."""
        fields: dict[str, Any] = {
            "base": self.base,
            "profile": profile,
            "fixed": self.fixed,
            "choices": {
                k: {o: [c.config, c.set, c.command] for o, c in v.items()}
                for k, v in self.choices.items()
            },
            "grid": [{k: list(v) for k, v in block.items()} for block in self.grid],
            "search": {k: vars(d) for k, d in self.search.items()},
            "seeds": list(self.seeds),
            "metric": [self.metric, self.direction],
            "select": vars(self.select) if self.select else None,
            "configs": self.config_digests(profile),
            "code": code_fingerprint(),
        }
        return {k: _digest(v) for k, v in fields.items()}

    def config_digests(self, profile: str | None) -> dict[str, str]:
        """sha256 of every ``--config`` file the trials may take (base, profile, every choice
        option's fragments); ``missing`` for one that does not exist (validation names it)."""
        files = list(self.configs_for({}, profile))
        for options in self.choices.values():
            for choice in options.values():
                files += [f for f in choice.config if f not in files]
        out = {}
        for f in files:
            p = Path(f) if Path(f).is_file() else repo_root() / f
            out[f] = sha256_file(p) if p.is_file() else "missing"
        return out

    def fingerprint(self, profile: str | None) -> str:
        """A hash of what the trials run (a study refuses a different one under its name)."""
        return _digest(self.fingerprint_fields(profile))[:16]


#: version of :meth:`SweepSpec.fingerprint` (a study's ``fingerprint_version`` user attr); the
#: studies made before it (spec fields only, no grid, seeds, configs or code) have none
FINGERPRINT_VERSION = 2
FINGERPRINT_FIELDS = (
    "base",
    "profile",
    "fixed",
    "choices",
    "grid",
    "search",
    "seeds",
    "metric",
    "select",
    "configs",
    "code",
)
#: the packages whose code decides what a trial computes (``code`` of the fingerprint)
CODE_PACKAGES = ("models", "lit", "data", "preprocess")


def _digest(value: Any) -> str:
    blob = json.dumps(value, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


@functools.lru_cache(maxsize=4)
def code_fingerprint(pkg_dir: Path | None = None) -> str:
    """sha256 over every ``.py`` file of :data:`CODE_PACKAGES` (sorted relative path and the
    file's sha256) of the package in ``pkg_dir`` (default: this one); once per process."""
    pkg = Path(pkg_dir) if pkg_dir else Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    files = sorted(f for name in CODE_PACKAGES for f in (pkg / name).rglob("*.py"))
    for f in files:
        h.update(f"{f.relative_to(pkg).as_posix()}\0{sha256_file(f)}\n".encode())
    return h.hexdigest()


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


# -- the file as written: read through config.from_dict (unknown fields, types: one error naming
# the file and the field); what the fields mean together is checked in load_spec below


@dataclass(frozen=True)
class _OptionFile:
    """One option of a choice: ``{config: [...], set: {...}, command: fit|svm}``."""

    config: str | list[str] | None = None
    set: dict[str, Any] | None = None
    command: str = "fit"


@dataclass(frozen=True)
class _DistributionFile:
    """A search dimension: ``{type: float|int|categorical, low, high, log, step, choices}``."""

    type: Literal["float", "int", "categorical"]
    low: float | str | None = None  # YAML reads 1e-3 (no dot) as a string
    high: float | str | None = None
    log: bool = False
    step: float | None = None
    choices: list[Any] | None = None


@dataclass(frozen=True)
class _ObjectiveFile:
    metric: str
    direction: Literal["maximize", "minimize"] = "maximize"


@dataclass(frozen=True)
class _HeartbeatFile:
    interval: int = 10
    grace: int | None = None  # default: 3 intervals


@dataclass(frozen=True)
class _PaperFile:
    where: dict[str, Any]
    value: float


@dataclass(frozen=True)
class _TableFile:
    rows: list[str] | None = None
    cols: list[str] | None = None
    metrics: list[str] | None = None
    labels: dict[str, Any] | None = None
    paper: list[_PaperFile] | None = None
    paper_label: str = "paper"
    caption: str = ""


@dataclass(frozen=True)
class _SelectFile:
    spec: str
    choice: str
    by: list[str]
    metric: str
    direction: Literal["maximize", "minimize"] = "maximize"


@dataclass(frozen=True)
class _SpecFile:
    """The top level of ``sweeps/<name>.yaml`` (see the module docstring)."""

    base: list[str] | None = None
    description: str | None = None
    profile: str | None = None
    fixed: dict[str, Any] | None = None
    choices: dict[str, dict[str, _OptionFile | None]] | None = None
    grid: list[dict[str, Any]] | dict[str, Any] | None = None
    search: dict[str, _DistributionFile] | None = None
    seeds: list[int] = field(default_factory=lambda: [0])
    objective: _ObjectiveFile | None = None
    intermediate: str | None = None
    sampler: str | dict[str, Any] | None = None
    pruner: str | dict[str, Any] | None = None
    retries: int = 1
    heartbeat: _HeartbeatFile | None = None
    table: _TableFile | None = None
    experiment: str | None = None
    select: _SelectFile | None = None


def _err(path: Path, where: str, msg: str) -> ConfigError:
    return ConfigError(f"{path}: {where}: {msg}")


def _read(path: Path) -> _SpecFile:
    """The file through ``from_dict``; its errors read ``<file>: <field>: <what is wrong>``."""
    raw = load_yaml(path)
    raw = {} if raw is None else raw
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: expected a mapping at the top")
    try:
        return from_dict(_SpecFile, raw, str(path))
    except ConfigError as exc:
        msg = str(exc)
        head = f"{path}."
        raise ConfigError(f"{path}: {msg[len(head) :]}" if msg.startswith(head) else msg) from None


def _choices(path: Path, raw: dict[str, dict[str, _OptionFile | None]] | None) -> dict:
    out: dict[str, dict[str, Choice]] = {}
    for name, options in (raw or {}).items():
        if not options:
            raise _err(path, f"choices.{name}", "expected a non-empty mapping label -> option")
        out[name] = {}
        for label, opt in options.items():
            opt = opt or _OptionFile()
            if opt.command not in COMMANDS:
                raise _err(
                    path,
                    f"choices.{name}.{label}.command",
                    f"{opt.command!r} is not one of {COMMANDS}",
                )
            config = [opt.config] if isinstance(opt.config, str) else opt.config or []
            out[name][str(label)] = Choice(tuple(config), dict(opt.set or {}), opt.command)
    return out


def _grid(
    path: Path, raw: list[dict[str, Any]] | dict[str, Any] | None, choices: dict
) -> tuple[dict[str, tuple[Any, ...]], ...]:
    if raw is None:
        return ()
    blocks = raw if isinstance(raw, list) else [raw]
    if not blocks:
        raise _err(path, "grid", "empty grid: give at least one parameter with values")
    out = []
    for i, block in enumerate(blocks):
        where = f"grid[{i}]" if isinstance(raw, list) else "grid"
        if not block:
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


def _search(path: Path, raw: dict[str, _DistributionFile] | None) -> dict[str, Distribution]:
    if raw is None:
        return {}
    if not raw:
        raise _err(path, "search", "expected a mapping CLI key -> distribution")
    out = {}
    for name, d in raw.items():
        where = f"search.{name}"
        if d.type == "categorical":
            if not d.choices:
                raise _err(path, where, "empty choices")
            out[name] = Distribution("categorical", choices=tuple(d.choices))
            continue
        try:
            low, high = float(d.low), float(d.high)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise _err(path, where, "needs numeric low and high") from None
        if not low < high:
            raise _err(path, where, f"empty range: low {low} >= high {high}")
        if d.log and low <= 0:
            raise _err(path, where, "log: true needs low > 0")
        out[name] = Distribution(d.type, low, high, d.log, d.step)
    return out


def _table(path: Path, raw: _TableFile | None, params: list[str]) -> TableSpec:
    raw = raw or _TableFile()
    rows = tuple(raw.rows or [])
    cols = tuple(raw.cols or [])
    for name in rows + cols:
        if name not in params:
            raise _err(path, "table", f"{name!r} is not a parameter of the sweep ({params})")
    if not rows and not cols:
        rows = tuple(p for p in params)
    return TableSpec(
        rows=rows,
        cols=cols,
        metrics=tuple(raw.metrics or []),
        labels={str(k): str(v) for k, v in (raw.labels or {}).items()},
        paper=tuple({"where": dict(e.where), "value": e.value} for e in raw.paper or []),
        paper_label=raw.paper_label,
        caption=raw.caption,
    )


def _named(raw: str | dict[str, Any] | None, default: str) -> dict[str, Any]:
    """``sampler``/``pruner``: a type name or ``{type: ..., <its options>}``."""
    return {"type": raw} if isinstance(raw, str) else dict(raw or {"type": default})


def load_spec(name_or_path: str | Path) -> SweepSpec:
    """Read and schema-check a spec (``smoke`` or ``sweeps/smoke.yaml``); ConfigError if wrong."""
    path = find_spec(str(name_or_path))
    raw = _read(path)
    base = tuple(raw.base or ())
    if not base:
        raise _err(
            path, "base", "give the training --config fragments (e.g. conf/experiment/cls5.yaml)"
        )
    choices = _choices(path, raw.choices)
    select = _select(path, raw.select, choices)
    grid = _grid(path, raw.grid, choices)
    search = _search(path, raw.search)
    if bool(grid) == bool(search):
        raise _err(path, "grid/search", "give exactly one of grid (cells) or search (a sampler)")
    for name in search:
        if name in choices:
            raise _err(path, f"search.{name}", "choices are for grid sweeps")
    seeds = tuple(raw.seeds)
    if not seeds:
        raise _err(path, "seeds", "give at least one seed")
    if raw.objective is None:
        raise _err(path, "objective", "expected {metric: val/acc, direction: maximize}")
    pruner = _named(raw.pruner, "none")
    if pruner.get("type") not in PRUNERS:
        raise _err(path, "pruner.type", f"{pruner.get('type')!r} is not one of {PRUNERS}")
    sampler = _named(raw.sampler, "grid" if grid else "tpe")
    if grid and sampler.get("type") != "grid":
        raise _err(path, "sampler", "a grid sweep uses sampler: grid (cells are enqueued)")
    if search and sampler.get("type") not in ("tpe", "random"):
        raise _err(path, "sampler.type", "tpe or random for a search")
    hb = raw.heartbeat or _HeartbeatFile()
    interval = hb.interval
    grace = 3 * interval if hb.grace is None else hb.grace
    if interval <= 0 or grace <= interval:
        raise _err(path, "heartbeat", "interval > 0 and grace > interval (seconds)")
    params = [n for b in grid for n in b] or list(search)
    if select is not None:
        if not grid:
            raise _err(path, "select", "a refit spec is a grid sweep (give grid:)")
        bad = [b for b in select.by if any(b not in block for block in grid)]
        if select.choice in params or bad:
            raise _err(
                path,
                "select",
                f"every grid block names the by parameters {list(select.by)} and not the "
                f"selected choice {select.choice!r} (it is filled in from {select.spec})",
            )
        params.append(select.choice)
    metric = raw.objective.metric
    table = _table(path, raw.table, list(dict.fromkeys(params)))
    if not table.metrics:
        table = TableSpec(**{**vars(table), "metrics": (metric,)})
    return SweepSpec(
        name=path.stem,
        path=path,
        description=(raw.description or "").strip(),
        base=base,
        profile=None if raw.profile in (None, "", "none") else raw.profile,
        fixed={str(k): v for k, v in (raw.fixed or {}).items()},
        choices=choices,
        grid=grid,
        search=search,
        seeds=seeds,
        metric=metric,
        direction=raw.objective.direction,
        intermediate=raw.intermediate,
        sampler=sampler,
        pruner=pruner,
        retries=raw.retries,
        heartbeat_interval=interval,
        grace_period=grace,
        table=table,
        experiment=raw.experiment or f"sweep-{path.stem}",
        select=select,
    )


def _select(path: Path, raw: _SelectFile | None, choices: dict) -> Selection | None:
    """``select:``: the choosing spec's own choices (the selected one and the ``by`` ones this
    spec does not define) join this spec's; one defined in both must be the same."""
    if raw is None:
        return None
    if not raw.by:
        raise _err(path, "select.by", "name the parameters the choice is made per (e.g. fold)")
    other = load_spec(raw.spec)
    if other.select is not None or not other.is_grid:
        raise _err(path, "select.spec", f"{raw.spec}: the choosing spec is a plain grid spec")
    if raw.choice not in other.choices:
        raise _err(
            path,
            "select.choice",
            f"{raw.choice!r} is not a choice of {other.path} ({list(other.choices)})",
        )
    for name in (raw.choice, *raw.by):
        if name not in other.choices:
            continue
        if name in choices and choices[name] != other.choices[name]:
            raise _err(
                path, f"choices.{name}", f"differs from {other.path}'s (they must mean the same)"
            )
        choices[name] = other.choices[name]
    return Selection(raw.spec, raw.choice, tuple(raw.by), raw.metric, raw.direction)
