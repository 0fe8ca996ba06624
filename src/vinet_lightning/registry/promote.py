"""Give a model version an alias (``champion``, ``candidate``, …) if the policy allows it.

MLflow 3 aliases, not stages. The policy's rules for the alias are printed with the version's
values; a failing rule refuses the promotion (naming it), a rule whose metric the run lacks is
its own error; ``force`` promotes anyway and records the override as the version tag
``promote.forced.<alias>``. :func:`promote_or` gives a refused version another alias instead
(the demo: ``champion``, else ``candidate``) and says so in one line.
"""

from __future__ import annotations

import getpass
import time
from collections.abc import Callable
from pathlib import Path

from vinet_lightning.errors import UserError
from vinet_lightning.registry.policy import Check, evaluate, load_policy
from vinet_lightning.registry.store import Store, mlflow_errors
from vinet_lightning.registry.versions import get_version, version_metrics

__all__ = ["PolicyRefusal", "promote", "promote_or"]


class PolicyRefusal(UserError):
    """A version fails a rule of the alias's policy (a rule that cannot be checked is a plain
    UserError: the policy or the run is wrong, not the model)."""

    def __init__(self, msg: str, version: str, check: Check) -> None:
        super().__init__(msg)
        self.version = version
        self.check = check


def promote(
    store: Store,
    name: str,
    version: str,
    alias: str,
    policy: str | Path | None = None,
    force: bool = False,
    say: Callable[[str], None] = print,
) -> list[Check]:
    """Check ``name`` ``version`` against the policy's rules for ``alias`` and set the alias."""
    mv = get_version(store, name, str(version))
    pol = load_policy(policy)
    rules = pol.aliases.get(alias)
    if rules is None:
        say(f"policy {pol.source}: no rule for alias {alias!r}; any version may take it")
        checks: list[Check] = []
    else:
        tags = mv.tags
        controllers = [t for t in tags.get("controllers", "none").split(",") if t and t != "none"]
        rmse = {
            k[len("tracking_rmse.") :]: float(v)
            for k, v in tags.items()
            if k.startswith("tracking_rmse.")
        }
        classes = [c for c in tags.get("classes", "").split(",") if c]
        checks = evaluate(rules, version_metrics(store, mv), classes, controllers, rmse)
        say(f"policy {pol.source}, alias {alias!r}, {name} version {mv.version}:")
        for c in checks:
            say(c.line())
    missing = [c for c in checks if c.ok is None]
    failed = [c for c in checks if c.ok is False]
    if (missing or failed) and not force:
        if missing:
            c = missing[0]
            raise UserError(
                f"policy {pol.source} ({alias}): rule '{c.rule}' cannot be checked: {c.why} "
                f"(run {mv.run_id or 'none'}); fix the policy or log that metric (`test` the "
                "checkpoint), or pass --force to promote anyway (recorded)"
            )
        c = failed[0]
        raise PolicyRefusal(
            f"{name} version {mv.version} fails policy rule '{c.rule}' (value {c.value}) of "
            f"{pol.source} for alias {alias!r}; pass --force to promote anyway (recorded as tag "
            f"promote.forced.{alias})",
            str(mv.version),
            c,
        )
    client = store.client
    with mlflow_errors(f"promote {name} {mv.version} --alias {alias}", store.uri):
        previous = client.get_registered_model(name).aliases.get(alias)
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        if missing or failed:
            why = "; ".join(f"{c.rule}: {c.value}" for c in (*failed, *missing))
            client.set_model_version_tag(
                name,
                mv.version,
                f"promote.forced.{alias}",
                f"{why} (by {_user()} at {stamp})"[:5000],
            )
            say(
                f"FORCED past {len(failed) + len(missing)} rule(s): recorded as tag "
                f"promote.forced.{alias}"
            )
        client.set_registered_model_alias(name, alias, mv.version)
        client.set_model_version_tag(name, mv.version, f"promoted.{alias}", stamp)
    moved = f" (was version {previous})" if previous and str(previous) != str(mv.version) else ""
    say(f"{name}@{alias} -> version {mv.version}{moved}")
    return checks


def promote_or(
    store: Store,
    name: str,
    version: str,
    alias: str,
    fallback: str,
    policy: str | Path | None = None,
    say: Callable[[str], None] = print,
) -> str:
    """Promote to ``alias``; if its policy refuses the version (a failing rule, not a missing
    metric), give that same version ``fallback`` under its own rules instead, saying so in one
    line. Returns the reference set, ``NAME@ALIAS`` or ``NAME@FALLBACK``."""
    if fallback == alias:
        raise UserError(f"--else-alias {fallback}: name an alias other than --alias {alias}")
    try:
        promote(store, name, version, alias, policy, say=say)
        return f"{name}@{alias}"
    except PolicyRefusal as exc:
        refused = exc
    promote(store, name, refused.version, fallback, policy, say=say)
    c = refused.check
    say(
        f"{name} version {refused.version} is not {alias} (fails '{c.rule}', value {c.value}): "
        f"it is {name}@{fallback}, and what follows uses {name}@{fallback}"
    )
    return f"{name}@{fallback}"


def _user() -> str:
    try:
        return getpass.getuser()
    except Exception:
        return "unknown"
