"""ModelOrigin: where a trained model came from — not what it is (that is its
:class:`~vinet_lightning.artifacts.model.ModelDescription`), but which checkpoint, which MLflow
run and which data made it.

The registry records it beside the description in every version (``vinet.json``) and tags the
version with it; no field of the description (classes, catalog, normalisation, channels) is
repeated here.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from vinet_lightning.config import from_dict
from vinet_lightning.errors import ConfigError

__all__ = ["ORIGIN_FORMAT", "ModelOrigin"]

ORIGIN_FORMAT = "vinet_origin/1"


@dataclass(frozen=True)
class ModelOrigin:
    """A trained model's provenance.

    Fields:
        checkpoint_sha256: sha256 of the training's full checkpoint (a weights-only copy names
            it as ``vinet.source_checkpoint_sha256``).
        mlflow_run_id: the MLflow run that trained it, None for a fit without the MLflow logger.
        data_fingerprint: fingerprint of the training's sample cache, None when unknown.
        label_table: the navigation-label table of the training's data, None when it had none.
        catalog_source: where the description's terrain catalog came from: ``checkpoint``,
            ``datamodule`` or an assumption (a checkpoint from before catalogs were saved).
    """

    checkpoint_sha256: str
    mlflow_run_id: str | None = None
    data_fingerprint: str | None = None
    label_table: str | None = None
    catalog_source: str = "checkpoint"
    format: str = ORIGIN_FORMAT

    def __post_init__(self) -> None:
        if self.format != ORIGIN_FORMAT:
            raise ConfigError(f"format: {self.format!r}, this code reads {ORIGIN_FORMAT!r}")
        if not self.checkpoint_sha256:
            raise ConfigError("checkpoint_sha256: empty; the origin must name its checkpoint")

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Any, where: str) -> ModelOrigin:
        """The origin of :meth:`to_dict` data; ConfigError naming ``where`` and the field."""
        return from_dict(cls, data, where)
