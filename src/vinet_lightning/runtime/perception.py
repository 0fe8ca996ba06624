"""The bundle's perception for the runtime: its manifest's ModelDescription and the chosen backend
(:class:`vinet_lightning.perception.Perception`; TorchScript by default) at batch 1."""

from __future__ import annotations

from typing import Any

from vinet_lightning.perception import BACKENDS, Perception, Prediction

__all__ = ["BACKENDS", "Perception", "Prediction", "bundle_perception"]


def bundle_perception(rb: Any, backend: str = "torchscript", threads: int | None = 1) -> Perception:
    """The perception of an opened :class:`~vinet_lightning.runtime.robot_bundle.RobotBundle`
    on ``backend`` (warmed up)."""
    spec = rb.spec
    formats = {k: rb.bundle.path(v) for k, v in rb.manifest.formats.items()}
    perception = Perception.from_files(spec, formats, backend, threads)
    perception.warm_up()
    return perception
