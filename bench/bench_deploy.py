"""Robot-bundle perception latency per format on this CPU, batch 1 and 8, and file sizes.

Builds the raw-input VINet (uint8 patches + raw IMU, normalisation inside) with the given
backbone (random weights: latency does not depend on their values), exports TorchScript,
torch.export (.pt2) and ONNX, and times eager, TorchScript, the .pt2 program and ONNX Runtime
(median over repeats, after warm-up) at one intra-op thread, as on a shared robot CPU.

    python bench/bench_deploy.py --backbone efficientnet_b0 [--bundle dist/vinet-v1]

Prints the figures and writes bench/results/deploy.json.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import _common as bc


def _time(fn, repeats: int, *args) -> float:
    """Median milliseconds of ``repeats`` calls ``fn(*args)``, after 3 warm-up calls."""
    return bc.ms(bc.repeat(fn, repeats, *args, warmup=3), ("median",), 2)["median_ms"]


def main() -> int:
    ap = bc.parser(__doc__, "bench/results/deploy.json")
    ap.add_argument("--backbone", default="efficientnet_b0")
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--bundle", help="a built bundle folder: report its size too")
    args = ap.parse_args()

    import numpy as np
    import torch

    from vinet_lightning.deploy import export as ex
    from vinet_lightning.models.config import VINetConfig
    from vinet_lightning.models.raw_input import RawInputVINet
    from vinet_lightning.models.vinet import VINet

    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    cfg = VINetConfig(num_classes=5, backbone=args.backbone)
    model = RawInputVINet(VINet(cfg), [0.0] * 8, [1.0] * 8).eval()
    res: dict = {"backbone": args.backbone, "threads": args.threads, "latency_ms": {}}
    with tempfile.TemporaryDirectory() as td:
        d = Path(td)
        img = torch.randint(0, 256, (2, 3, 128, 128), dtype=torch.uint8)
        imu = torch.randn(2, cfg.window, 8)
        have_onnx = ex.onnx_available()

        def export() -> None:
            ex.export_torchscript(model, d / "m.ts")
            ex.export_pt2(model, img, imu, d / "m.pt2")
            if have_onnx:
                ex.export_onnx(model, img, imu, d / "m.onnx")

        res["export_s"] = round(bc.timed(export)[1], 1)
        runners = {
            "eager": model,
            "torchscript": torch.jit.load(str(d / "m.ts")).eval(),
            "pt2": torch.export.load(str(d / "m.pt2")).module(),
        }
        sess = None
        if have_onnx:
            try:
                import onnxruntime as ort

                o = ort.SessionOptions()
                o.intra_op_num_threads = args.threads
                sess = ort.InferenceSession(
                    str(d / "m.onnx"), o, providers=["CPUExecutionProvider"]
                )
            except ImportError:
                sess = None
        sizes = bc.file_sizes(d)
        res["size_mb"] = {Path(f).suffix.lstrip("."): round(n / 1e6, 2) for f, n in sizes.items()}
        for b in (1, 8):
            i = torch.randint(0, 256, (b, 3, 128, 128), dtype=torch.uint8)
            u = torch.randn(b, cfg.window, 8)
            with torch.no_grad():
                row = {k: _time(f, args.repeats, i, u) for k, f in runners.items()}
            if sess is not None:
                feed = {"image": i.numpy(), "imu": u.numpy().astype(np.float32)}
                row["onnxruntime"] = _time(sess.run, args.repeats, None, feed)
            res["latency_ms"][f"batch{b}"] = row
    if args.bundle:
        p = Path(args.bundle)
        files = bc.file_sizes(p)
        res["bundle_mb"] = round(sum(files.values()) / 1e6, 1)
        res["bundle_files_kb"] = {k: round(v / 1e3, 1) for k, v in files.items()}
        tar = p.with_name(p.name + ".tar.gz")
        if tar.is_file():
            res["tarball_mb"] = round(tar.stat().st_size / 1e6, 1)
    print(f"backbone {args.backbone}, {args.threads} thread(s); export {res['export_s']} s")
    for b, row in res["latency_ms"].items():
        ratios = {"TorchScript/eager": round(row["torchscript"] / row["eager"], 2)}
        if "onnxruntime" in row:
            ratios["ORT/TorchScript"] = round(row["onnxruntime"] / row["torchscript"], 2)
        bc.show(f"{b} (ms)", {**row, **ratios})
    bc.show("sizes (MB)", {**res["size_mb"], "bundle": res.get("bundle_mb")})
    for k, v in sorted(res.get("bundle_files_kb", {}).items(), key=lambda kv: -kv[1]):
        print(f"  {v:>10.1f} kB  {k}")
    bc.write(args.out, res, args=args, seed=0, data=args.bundle)
    return 0


if __name__ == "__main__":
    sys.exit(main())
