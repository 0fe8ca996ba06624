"""The one inference path (:class:`Perception`: TorchScript, ONNX Runtime or torch.export
backends) on a model's typed description (:class:`vinet_lightning.artifacts.model.
ModelDescription`)."""

from vinet_lightning.perception.backends import BACKENDS, Perception, Prediction

__all__ = ["BACKENDS", "Perception", "Prediction"]
