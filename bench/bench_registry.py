"""Registry speed: register a version with five controllers, and load it back as pyfunc.

    python bench/bench_registry.py                       # a fresh EfficientNet-B0 checkpoint
    python bench/bench_registry.py --ckpt out/demo/runs/cls5/checkpoints/best.ckpt \\
        --controllers out/demo/controllers               # the demo's model and controllers

Into a throwaway sqlite store: ``register`` (checks, model card, controller checks incl.
loading all five, a smoke prediction, artifact upload, version) timed in process over
``--repeats`` versions, and once as the CLI command (imports included); then
``mlflow.pyfunc.load_model("models:/NAME@champion")`` and a first batch-8 prediction.
Prints the figures; writes bench/results/bench_registry.json.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _common as bc
from vinet_lightning.testing.checkpoints import paper_checkpoint

KNOWN = ["black_carpet", "concrete", "grass", "soil", "mulch"]


def _controllers(out: Path) -> Path:
    from vinet_lightning.control.gp import GPSettings
    from vinet_lightning.nav.fit import fit_controllers

    fast = GPSettings(restarts=0, max_iter=100, hyperopt_points=150, min_points=30)
    fit_controllers(out, KNOWN, duration_s=30.0, seed=0, gp_settings=fast, torchscript=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, bc.RESULTS / "bench_registry.json")
    ap.add_argument("--ckpt", help="checkpoint to register (default: a fresh one)")
    ap.add_argument("--controllers", help="bundle of five controllers (default: fitted here)")
    ap.add_argument("--backbone", default="efficientnet_b0", help="for the fresh checkpoint")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")

    import mlflow
    import numpy as np
    import torch

    from vinet_lightning.registry.model_record import read_model_checkpoint
    from vinet_lightning.registry.register import register
    from vinet_lightning.registry.store import open_store

    tmp = Path(tempfile.mkdtemp(prefix="bench-registry-"))
    t0 = time.perf_counter()
    ckpt = Path(args.ckpt) if args.ckpt else paper_checkpoint(tmp / "bench.ckpt", args.backbone)
    ctl = Path(args.controllers) if args.controllers else _controllers(tmp / "controllers")
    ckpt_mb = ckpt.stat().st_size / 1e6
    print(f"inputs ready in {time.perf_counter() - t0:.1f} s: {ckpt} ({ckpt_mb:.1f} MB), {ctl}")
    uri = f"sqlite:///{tmp / 'registry' / 'mlflow.db'}"
    store = open_store(uri)
    model_of = read_model_checkpoint(ckpt).model

    reg_s = []
    for k in range(args.repeats):
        made, s = bc.timed(register, store, ckpt=ckpt, controllers=ctl, name=f"bench_{k}")
        reg_s.append(s)
        assert made.bundle is not None
        assert len(made.bundle.terrains) == len(model_of.controllers_needed)
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    env.setdefault("OMP_NUM_THREADS", "1")
    cli = ["-m", "vinet_lightning.registry", "--tracking-uri", uri, "register"]
    cli += ["--ckpt", str(ckpt), "--controllers", str(ctl), "--name", "vinet"]
    cli_s = bc.timed(
        subprocess.run, [sys.executable, *cli], check=True, env=env, capture_output=True
    )[1]
    store.client.set_registered_model_alias("vinet", "champion", "1")

    mlflow.set_tracking_uri(uri)
    mlflow.set_registry_uri(uri)
    load_s, pred_s = [], []
    spec = batch = None
    rng = np.random.default_rng(0)
    torch.set_num_threads(1)
    for _ in range(args.repeats):
        model, s = bc.timed(mlflow.pyfunc.load_model, "models:/vinet@champion")
        load_s.append(s)
        if spec is None:  # the version's own ModelDescription gives the input shapes
            spec = model.unwrap_python_model().spec
            p, d, c = spec.patch_px, spec.window, spec.imu_channels
            batch = {
                "image": rng.integers(0, 256, (8, 3, p, p), dtype=np.uint8),
                "imu": rng.normal(size=(8, d, c)).astype(np.float32),
            }
        pred_s.append(bc.timed(model.predict, batch)[1])
    arts = [f for f in (tmp / "registry" / "artifacts").rglob("*") if f.is_file()]
    size = sum(f.stat().st_size for f in arts)
    # the model file of each version (weights only) against the checkpoint it was made from
    model_mb = [f.stat().st_size / 1e6 for f in arts if f.name == "model.ckpt"]
    ctl_mb = sum(f.stat().st_size for f in arts if "controllers" in f.parts) / 1e6
    res = {
        "checkpoint_mb": ckpt_mb,
        "version_model_mb": statistics.median(model_mb),
        "version_model_over_checkpoint": statistics.median(model_mb) / ckpt_mb,
        "version_controllers_mb": ctl_mb / (args.repeats + 1),
        "controllers": len(model_of.controllers_needed),
        "register_s_median": statistics.median(reg_s),
        "register_s": reg_s,
        "register_cli_s": cli_s,
        "load_champion_s_median": statistics.median(load_s),
        "load_champion_s": load_s,
        "first_predict_batch8_s_median": statistics.median(pred_s),
        "store_artifacts_mb_per_version": size / 1e6 / (args.repeats + 1),
        "torch_threads": 1,
    }
    bc.show("registry", res)
    bc.write(args.out, res, args=args, data=[str(ckpt)])
    return 0


if __name__ == "__main__":
    sys.exit(main())
