"""The promotion policy: what a model version needs before it may take an alias.

Declarative YAML (``registry/policy.yaml``), one entry per alias; an alias the policy does not
name has no rule. Each entry may hold::

    champion:
      metrics_min:            # run metric >= value (test/acc_unknown: the unknown terrains,
        test/acc_unknown: 0.6 #   scored against their navigation labels)
      metrics_max: {}         # run metric <= value
      metrics_min_over:       # run metric > another run metric of the same run (the model
        test/acc_unknown: test/majority_baseline  # beats always answering the commonest class)
      per_class_min:          # <metric>/<class> >= value for every class the model predicts
        val/acc: 0.5
      tracking_rmse_max_m: 0.05   # each controller's tracking RMSE on its own terrain
      controllers_required: true  # a version without controllers cannot take the alias

``promote`` prints every rule with the version's value and refuses on the first failing one
(all are printed); a rule that names a metric the run lacks is an error of its own (a
``metrics_min_over`` rule names which of its two metrics is missing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.config import load_yaml, repo_root
from vinet_lightning.errors import ConfigError

__all__ = ["AliasPolicy", "Check", "Policy", "default_policy_path", "evaluate", "load_policy"]

_KEYS = ("metrics_min", "metrics_max", "metrics_min_over", "per_class_min",
         "tracking_rmse_max_m", "controllers_required", "description")  # fmt: skip


@dataclass(frozen=True)
class AliasPolicy:
    """The rules of one alias (see the module docstring)."""

    metrics_min: dict[str, float] = field(default_factory=dict)
    metrics_max: dict[str, float] = field(default_factory=dict)
    per_class_min: dict[str, float] = field(default_factory=dict)
    tracking_rmse_max_m: float | None = None
    controllers_required: bool = False
    description: str = ""
    metrics_min_over: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Policy:
    """Rules per alias, and the file they came from."""

    aliases: dict[str, AliasPolicy]
    source: str


@dataclass(frozen=True)
class Check:
    """One rule applied to one version: ``ok`` is None when the value is missing."""

    rule: str
    value: str
    ok: bool | None
    why: str = ""

    def line(self) -> str:
        """``[ ok ] rule: value`` for the terminal."""
        mark = {True: " ok ", False: "FAIL", None: "MISS"}[self.ok]
        return f"  [{mark}] {self.rule}: {self.value}" + (f" ({self.why})" if self.why else "")


def default_policy_path() -> Path:
    """``registry/policy.yaml`` of the checkout."""
    return repo_root() / "registry" / "policy.yaml"


def _numbers(value: Any, where: str) -> dict[str, float]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: a mapping metric -> number")
    out = {}
    for k, v in value.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"{where}.{k}: {v!r} is not a finite number")
        out[str(k)] = float(v)
    return out


def _metric_pairs(value: Any, where: str) -> dict[str, str]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: a mapping run metric -> the run metric it must exceed")
    out = {}
    for k, v in value.items():
        if not isinstance(v, str) or not v or v == k:
            raise ConfigError(
                f"{where}.{k}: {v!r} is not another metric's name (e.g. test/majority_baseline)"
            )
        out[str(k)] = v
    return out


def load_policy(path: str | Path | None = None) -> Policy:
    """Read a policy file (default ``registry/policy.yaml``); ConfigError naming the field."""
    path = Path(path) if path else default_policy_path()
    if not path.is_file():
        raise ConfigError(f"policy {path}: no such file (pass --policy FILE)")
    data = load_yaml(path) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a policy maps alias -> rules (e.g. champion: {{...}})")
    data = data.get("aliases", data) if isinstance(data.get("aliases"), dict) else data
    aliases = {}
    for alias, rules in data.items():
        where = f"{path}: {alias}"
        rules = rules or {}
        if not isinstance(rules, dict):
            raise ConfigError(f"{where}: rules are a mapping ({', '.join(_KEYS)})")
        extra = sorted(set(rules) - set(_KEYS))
        if extra:
            raise ConfigError(
                f"{where}: unknown rule(s) {', '.join(extra)}; valid: {', '.join(_KEYS)}"
            )
        rmse = rules.get("tracking_rmse_max_m")
        if rmse is not None and (isinstance(rmse, bool) or not isinstance(rmse, (int, float))):
            raise ConfigError(f"{where}.tracking_rmse_max_m: {rmse!r} is not a number (metres)")
        req = rules.get("controllers_required", False)
        if not isinstance(req, bool):
            raise ConfigError(f"{where}.controllers_required: {req!r} is not true/false")
        aliases[str(alias)] = AliasPolicy(
            _numbers(rules.get("metrics_min"), f"{where}.metrics_min"),
            _numbers(rules.get("metrics_max"), f"{where}.metrics_max"),
            _numbers(rules.get("per_class_min"), f"{where}.per_class_min"),
            None if rmse is None else float(rmse),
            req,
            str(rules.get("description") or ""),
            _metric_pairs(rules.get("metrics_min_over"), f"{where}.metrics_min_over"),
        )
    return Policy(aliases, str(path))


def evaluate(
    rules: AliasPolicy,
    metrics: dict[str, float],
    classes: list[str],
    controllers: list[str],
    tracking_rmse: dict[str, float],
) -> list[Check]:
    """Every rule of ``rules`` applied to one version's run metrics, classes and controllers."""
    out: list[Check] = []

    def metric(rule: str, key: str, bound: float, low: bool) -> None:
        if key not in metrics:
            out.append(Check(rule, "missing", None, f"the run has no metric {key!r}"))
            return
        v = metrics[key]
        ok = v >= bound if low else v <= bound
        out.append(Check(rule, f"{v:.4g}", bool(ok)))

    for key, bound in rules.metrics_min.items():
        metric(f"{key} >= {bound:g}", key, bound, True)
    for key, bound in rules.metrics_max.items():
        metric(f"{key} <= {bound:g}", key, bound, False)
    for key, other in rules.metrics_min_over.items():
        rule = f"{key} > {other}"
        lacking = [k for k in (key, other) if k not in metrics]
        if lacking:
            names = " and ".join(repr(k) for k in lacking)
            out.append(Check(rule, "missing", None, f"the run has no metric {names}"))
        else:
            v, w = metrics[key], metrics[other]
            out.append(Check(rule, f"{v:.4g} vs {w:.4g}", bool(v > w)))
    for prefix, bound in rules.per_class_min.items():
        for c in classes:
            metric(f"{prefix}/{c} >= {bound:g}", f"{prefix}/{c}", bound, True)
    if rules.controllers_required or rules.tracking_rmse_max_m is not None:
        have = ", ".join(controllers) if controllers else "none"
        out.append(Check("controllers registered", have, bool(controllers)))
    if rules.tracking_rmse_max_m is not None:
        bound = rules.tracking_rmse_max_m
        for t in controllers:
            rule = f"tracking RMSE of {t} on {t} <= {bound:g} m"
            if t not in tracking_rmse:
                out.append(
                    Check(
                        rule,
                        "missing",
                        None,
                        "controllers.json has no tracking_rmse "
                        "for it (refit with a nav fit that measures it)",
                    )
                )
            else:
                v = tracking_rmse[t]
                out.append(Check(rule, f"{v:.4g} m", v <= bound))
    return out
