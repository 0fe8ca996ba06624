"""Robot-bundle perception latency per format on this CPU, batch 1 and 8, and file sizes.

Builds the raw-input VINet (uint8 patches + raw IMU, normalisation inside) with the given
backbone (random weights: latency does not depend on their values), exports TorchScript,
torch.export (.pt2) and ONNX, and times eager, TorchScript, the .pt2 program and ONNX Runtime
(median over repeats, after warm-up) at one intra-op thread, as on a shared robot CPU.

    python bench/bench_deploy.py --backbone efficientnet_b0 [--bundle dist/vinet-v1]

Prints the figures and writes bench/results/deploy.json.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path


def _time(fn, repeats: int) -> float:
    for _ in range(3):
        fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1e3


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--backbone", default="efficientnet_b0")
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--bundle", help="a built bundle folder: report its size too")
    ap.add_argument("--out", default="bench/results/deploy.json")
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
    res: dict = {
        "backbone": args.backbone,
        "threads": args.threads,
        "latency_ms": {},
        "size_mb": {},
    }
    with tempfile.TemporaryDirectory() as td:
        d = Path(td)
        img = torch.randint(0, 256, (2, 3, 128, 128), dtype=torch.uint8)
        imu = torch.randn(2, cfg.window, 8)
        t0 = time.perf_counter()
        ex.export_torchscript(model, d / "m.ts")
        ex.export_pt2(model, img, imu, d / "m.pt2")
        have_onnx = ex.onnx_available()
        if have_onnx:
            ex.export_onnx(model, img, imu, d / "m.onnx")
        res["export_s"] = round(time.perf_counter() - t0, 1)
        ts = torch.jit.load(str(d / "m.ts")).eval()
        pt2 = torch.export.load(str(d / "m.pt2")).module()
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
        for f in d.iterdir():
            res["size_mb"][f.suffix.lstrip(".")] = round(f.stat().st_size / 1e6, 2)
        for b in (1, 8):
            i = torch.randint(0, 256, (b, 3, 128, 128), dtype=torch.uint8)
            u = torch.randn(b, cfg.window, 8)
            row = {}
            with torch.no_grad():
                row["eager"] = _time(lambda i=i, u=u: model(i, u), args.repeats)
                row["torchscript"] = _time(lambda i=i, u=u: ts(i, u), args.repeats)
                row["pt2"] = _time(lambda i=i, u=u: pt2(i, u), args.repeats)
            if sess is not None:
                feed = {"image": i.numpy(), "imu": u.numpy().astype(np.float32)}
                row["onnxruntime"] = _time(lambda feed=feed: sess.run(None, feed), args.repeats)
            res["latency_ms"][f"batch{b}"] = {k: round(v, 2) for k, v in row.items()}
    if args.bundle:
        p = Path(args.bundle)
        files = {f.relative_to(p).as_posix(): f.stat().st_size for f in p.rglob("*") if f.is_file()}
        res["bundle_mb"] = round(sum(files.values()) / 1e6, 1)
        res["bundle_files_kb"] = {k: round(v / 1e3, 1) for k, v in sorted(files.items())}
        tar = p.with_name(p.name + ".tar.gz")
        if tar.is_file():
            res["tarball_mb"] = round(tar.stat().st_size / 1e6, 1)
    print(f"backbone {args.backbone}, {args.threads} thread(s); export {res['export_s']} s")
    for b, row in res["latency_ms"].items():
        ratios = ""
        if "torchscript" in row:
            ratios += f"  TorchScript/eager {row['torchscript'] / row['eager']:.2f}"
        if "onnxruntime" in row:
            ratios += f"  ORT/TorchScript {row['onnxruntime'] / row['torchscript']:.2f}"
        print(f"{b}: " + ", ".join(f"{k} {v:.2f} ms" for k, v in row.items()) + ratios)
    print(
        "sizes (MB): "
        + ", ".join(f"{k} {v}" for k, v in res["size_mb"].items())
        + (f"; bundle {res['bundle_mb']} MB" if "bundle_mb" in res else "")
    )
    if args.bundle:
        print("bundle files (kB, largest first):")
        for k, v in sorted(res["bundle_files_kb"].items(), key=lambda kv: -kv[1]):
            print(f"  {v:>10.1f}  {k}")
    from vinet_lightning.provenance import write_result

    out = write_result(args.out, res, args=args, seed=0, data=args.bundle)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
