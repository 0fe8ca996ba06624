"""The perception contract (:class:`PerceptionSpec`) and the one inference path
(:class:`Perception`: TorchScript, ONNX Runtime or torch.export backends)."""

from vinet_lightning.perception.backends import BACKENDS, Perception, Prediction
from vinet_lightning.perception.spec import SPEC_FORMAT, Channel, PerceptionSpec

__all__ = ["BACKENDS", "SPEC_FORMAT", "Channel", "Perception", "PerceptionSpec", "Prediction"]
