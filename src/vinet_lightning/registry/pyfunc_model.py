"""The pyfunc flavour of a registered VINet: raw uint8 patches + raw IMU/PWM windows → classes.

``mlflow.pyfunc.load_model("models:/vinet@champion").predict({"image": u8, "imu": x})`` with
``image`` uint8 (B, 3, P, P) RGB and ``imu`` (B, D, C) in physical units (the sample's window,
as ``vinet_lightning.data`` builds it) returns a DataFrame: ``class`` (the predicted class name)
and ``prob_<class>`` per class. Normalisation happens inside, with the train-split statistics
of the checkpoint. The model is rebuilt from the version's weights-only checkpoint artifact by
the project's own loader (weights only, no pickled module) and run through the one inference
path (:class:`vinet_lightning.perception.Perception`) on the checkpoint's ModelDescription; logged
as MLflow "models from code" (``model_code.py``).
"""

from __future__ import annotations

import warnings
from typing import Any

import mlflow.pyfunc
import numpy as np

from vinet_lightning.artifacts.model import ModelDescription, require_description

__all__ = ["VINetPyfunc", "model_signature"]

# MLflow asks for list[...] type hints on predict (it would then convert the input); the
# signature (tensor specs) is given at logging instead
warnings.filterwarnings(
    "ignore", message="Add type hints to the `predict` method", category=UserWarning
)


def _array(batch: Any, key: str) -> np.ndarray | None:
    if isinstance(batch, dict):
        value = batch.get(key)
    else:  # a DataFrame of one column per input, each cell an array (mlflow's tensor columns)
        import pandas as pd

        if not isinstance(batch, pd.DataFrame):
            raise TypeError(
                "VINet pyfunc input: a dict {'image': uint8 (B, 3, P, P), 'imu': (B, D, C)}"
            )
        value = np.stack(batch[key].to_numpy()) if key in batch.columns else None
    return None if value is None else np.asarray(value)


class VINetPyfunc(mlflow.pyfunc.PythonModel):
    """Loads ``artifacts["checkpoint"]`` in ``load_context``; ``predict`` as in the module doc."""

    def load_context(self, context: Any) -> None:
        """Rebuild the network from the checkpoint (CPU, eval mode)."""
        self.load(context.artifacts["checkpoint"])

    def load(self, path: str) -> VINetPyfunc:
        """Load a checkpoint file directly (what ``load_context`` does; weights only, a crafted
        file is refused); returns self."""
        from vinet_lightning.lit.checkpoint import load_vinet_checkpoint
        from vinet_lightning.perception.eager import eager_perception

        module = load_vinet_checkpoint(path, "checkpoint")[0]
        self.spec = spec = require_description(module.spec, f"checkpoint {path}")
        self.class_names = list(spec.class_names)
        # the robot bundle's model and the robot's inference path: raw uint8 patches and raw
        # IMU windows in, the train-split normalisation and the patch conversion inside
        self.perception = eager_perception(spec, module.net)
        return self

    def predict(self, context, model_input, params=None):  # no type hints: MLflow reads them
        """Class names and probabilities of a batch (see the module docstring)."""
        import pandas as pd

        probs = self.perception.predict(_array(model_input, "image"), _array(model_input, "imu"))
        out = pd.DataFrame({f"prob_{k}": probs[:, i] for i, k in enumerate(self.class_names)})
        out.insert(0, "class", [self.class_names[i] for i in probs.argmax(1)])
        return out


def model_signature(spec: ModelDescription):
    """The MLflow signature: tensor inputs ``image`` uint8 (-1, 3, P, P) and ``imu`` float32
    (-1, D, C) (those the network uses), columns ``class`` and ``prob_<class>`` out."""
    from mlflow.models import ModelSignature
    from mlflow.types import ColSpec, Schema, TensorSpec

    inputs = []
    p, d, c = spec.patch_px, spec.window, spec.imu_channels
    if spec.modality != "imu":
        inputs.append(TensorSpec(np.dtype(np.uint8), (-1, 3, p, p), "image"))
    if spec.modality != "image":
        inputs.append(TensorSpec(np.dtype(np.float32), (-1, d, c), "imu"))
    outputs = [ColSpec("string", "class")] + [
        ColSpec("float", f"prob_{k}") for k in spec.class_names
    ]
    return ModelSignature(inputs=Schema(inputs), outputs=Schema(outputs))
