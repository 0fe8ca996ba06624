"""The bundle's perception for the runtime: its manifest's ModelDescription and the chosen backend
(:class:`vinet_lightning.perception.Perception`; TorchScript by default) at batch 1."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.deploy.bundle import BundleError
from vinet_lightning.perception import BACKENDS, Perception, Prediction

__all__ = ["BACKENDS", "Perception", "Prediction", "bundle_perception", "bundle_spec"]


def bundle_spec(manifest: dict[str, Any], root: Path) -> ModelDescription:
    """The manifest's ModelDescription; BundleError naming the field when missing or malformed."""
    where = f"{root / 'manifest.json'}: perception"
    if not isinstance(manifest.get("perception"), dict):
        raise BundleError(
            f"{where}: missing (a bundle from before PerceptionSpecs); rebuild it with "
            "`python -m vinet_lightning.deploy --model NAME@ALIAS`"
        )
    from vinet_lightning.errors import ConfigError

    try:
        return ModelDescription.from_dict(manifest["perception"], where)
    except ConfigError as exc:
        raise BundleError(str(exc)) from None


def bundle_perception(rb: Any, backend: str = "torchscript", threads: int | None = 1) -> Perception:
    """The perception of an opened :class:`~vinet_lightning.runtime.robot_bundle.RobotBundle`
    on ``backend`` (warmed up)."""
    spec = rb.spec
    formats = {k: rb.bundle.path(v) for k, v in (rb.manifest.get("formats") or {}).items()}
    perception = Perception.from_files(spec, formats, backend, threads)
    perception.warm_up()
    return perception
