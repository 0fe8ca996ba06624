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


def test_the_runtime_opens_a_bundle_without_deploy_or_training_code(bundle):
    """A bundle is read from the artifacts floor (manifest, layout, integrity, signing): opening
    one imports neither deploy nor the registry, lit, data or sweep."""
    code = (
        "import sys, json\n"
        "from vinet_lightning.runtime.robot_bundle import open_bundle\n"
        "rb = open_bundle(sys.argv[1])\n"
        "above = ('deploy', 'registry', 'lit', 'data', 'sweep')\n"
        "print(json.dumps([rb.class_names, sorted(m for m in sys.modules\n"
        "    if m.split('.')[0] == 'vinet_lightning' and m.split('.')[1:2] in [[a] for a in above])]))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(bundle)], capture_output=True, text=True, check=True
    )
    classes, above = json.loads(out.stdout.strip().splitlines()[-1])
    assert classes == ["black_carpet", "concrete", "grass", "soil", "mulch"]
    assert above == []
