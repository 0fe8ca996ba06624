"""The runtime's own settings (defaults in conf/runtime/default.yaml): faults and degraded modes."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError

__all__ = ["RuntimeSettings", "load_runtime_settings"]


@dataclass(frozen=True)
class RuntimeSettings:
    """Sensor faults → hold the last class → conservative controller at reduced speed → stop."""

    sensor_timeout_s: float = 0.5
    """No camera frame (or IMU sample) for this long: that sensor is stale; the last class holds."""
    fallback_after_s: float = 1.5
    """Stale this long: the scheduler's fallback controller, at ``fallback_speed``."""
    fallback_speed: float = 0.5
    """Fraction of the reference's speed while degraded."""
    stop_after_s: float = 3.0
    """Stale this long: safe stop until the sensors are back."""
    step_budget_s: float | None = None
    """A control step longer than this counts as an overrun (None or 0: the control period)."""
    threads: int = 1
    """torch intra-op threads for perception (ONNX Runtime's intra-op threads too)."""
    backend: str = "torchscript"
    """perception backend: ``torchscript`` (the default), ``onnxruntime`` or ``pt2``."""
    nmpc_solver: str = "compiled"
    """``compiled`` (the default: the bundle's compiled solver where it loads on this machine,
    the portable one otherwise and on each step it does not converge on) or ``portable``
    (casadi's sqpmethod + qpOASES from nmpc.casadi only)."""

    def __post_init__(self) -> None:
        if not 0 < self.sensor_timeout_s <= self.fallback_after_s <= self.stop_after_s:
            raise ConfigError(
                "runtime: need 0 < sensor_timeout_s <= fallback_after_s <= stop_after_s"
            )
        if not 0 < self.fallback_speed <= 1:
            raise ConfigError(f"runtime.fallback_speed: {self.fallback_speed} not in (0, 1]")
        if self.threads < 1:
            raise ConfigError("runtime.threads: need >= 1")
        if self.nmpc_solver not in ("portable", "compiled"):
            raise ConfigError(
                f"runtime.nmpc_solver: {self.nmpc_solver!r} is not one of 'portable', 'compiled'"
            )
        if self.backend not in ("torchscript", "onnxruntime", "pt2"):
            raise ConfigError(
                f"runtime.backend: {self.backend!r} is not one of 'torchscript', 'onnxruntime', "
                "'pt2'"
            )


def load_runtime_settings(path: str | Path | None = None) -> RuntimeSettings:
    """RuntimeSettings from a YAML (default conf/runtime/default.yaml)."""
    path = Path(path) if path else conf_path("runtime", "default.yaml")
    return from_dict(RuntimeSettings, load_yaml(path) or {}, str(path))
