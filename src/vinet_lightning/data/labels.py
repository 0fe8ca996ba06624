"""Navigation-label tables: a terrain's class in the navigation labels (conf/labels/*.yaml).

Navigation labels (paper eq. 1) come from a table in conf/labels/ and are applied at datamodule
setup, never baked into the cache. A log's semantic labels (terrain per time) are read with the
log: :mod:`vinet_lightning.logs.semantic`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError

__all__ = ["LabelTable", "load_label_table"]


@dataclass(frozen=True)
class LabelTable:
    """A navigation-label table: ``labels[terrain]`` is one of ``classes`` (conf/labels/*.yaml)."""

    name: str
    classes: list[str]
    labels: dict[str, str]
    source: str = ""
    evidence: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    catalog: str = ""  # the terrain catalog it was written for (informative; checked by name)
    source_path: str = ""  # the file it was read from (set by load_label_table)

    def __post_init__(self) -> None:
        bad = {t: c for t, c in self.labels.items() if c not in self.classes}
        if bad:
            t, c = next(iter(bad.items()))
            raise ConfigError(f"labels.{t}: {c!r} is not one of classes {self.classes}")

    def nav_index(self, terrain: str, where: str = "") -> int:
        """Index in ``classes`` of a terrain's navigation label; ConfigError if the table lacks it."""
        if terrain not in self.labels:
            raise ConfigError(
                f"label table {self.name!r}: no navigation label for terrain {terrain!r}"
                f"{' (' + where + ')' if where else ''}; add it under `labels:` in "
                f"conf/labels/{self.name}.yaml (or choose another table)"
            )
        return self.classes.index(self.labels[terrain])


def load_label_table(name_or_path: str | Path = "paper") -> LabelTable:
    """A label table from ``conf/labels/<name>.yaml`` or a YAML path."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = conf_path("labels", f"{name_or_path}.yaml")
        if not path.is_file():
            have = sorted(p.stem for p in path.parent.glob("*.yaml"))
            raise ConfigError(f"label table {name_or_path!r}: no {path}; available: {have}")
    data = load_yaml(path) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a label table is a mapping (name, classes, labels)")
    data.pop("source_path", None)
    return dataclasses.replace(from_dict(LabelTable, data, str(path)), source_path=str(path))
