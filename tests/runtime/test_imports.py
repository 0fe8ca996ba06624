"""The runtime imports nothing of the training stack (Lightning, MLflow, Optuna, timm, sklearn)."""

from __future__ import annotations

import json
import subprocess
import sys

TRAINING = (
    "lightning",
    "pytorch_lightning",
    "mlflow",
    "optuna",
    "timm",
    "sklearn",
    "gpytorch",
    "jsonargparse",
    "matplotlib",
    "pandas",
)


def test_runtime_modules_import_no_training_stack():
    code = (
        "import sys, json\n"
        "import vinet_lightning.runtime.__main__, vinet_lightning.runtime.loop\n"
        "import vinet_lightning.runtime.replay, vinet_lightning.runtime.mcap_log\n"
        "import vinet_lightning.runtime.robot_bundle, vinet_lightning.runtime.ros_node\n"
        "import vinet_lightning.runtime.dds_node, vinet_lightning.runtime.dds_replay\n"
        "import vinet_lightning.runtime.node_core, vinet_lightning.runtime.live\n"
        "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    mods = set(json.loads(out.stdout))
    # torch is imported when a backend that needs it loads a model, not at import time
    assert {"numpy", "scipy", "yaml"} <= mods
    assert not mods & set(TRAINING), sorted(mods & set(TRAINING))
