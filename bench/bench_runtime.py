"""The on-robot control step over a replayed log, per perception backend: p50/p99 of the whole
step (and of the steps that ran perception), each stage's share, and batch-1 perception alone,
at ``--threads`` intra-op threads, through the real loop (``runtime.replay``), every backend
(``eager``: the raw-input model of ``--ckpt``) on the same log. ``--backbone efficientnet_b0`` swaps the bundle's model for a
random-weight VINet with that backbone (latency does not depend on the weights), exported here,
so a test-sized bundle times the paper's model; ``--aoti`` also compiles an AOTInductor package.

    python bench/bench_runtime.py --bundle dist/vinet-v1 --log logs/run.mcap \\
        [--ckpt best.ckpt] [--backbone efficientnet_b0] \\
        [--backends torchscript onnxruntime pt2 eager] [--repeats 3]

Prints a table per backend and writes bench/results/runtime.json (with provenance).
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import _common as bc


def _export(spec, backbone: str, formats: list[str], out: Path, aoti: bool):
    """(spec with the backbone, {format: file}) of a random-weight VINet on the bundle's spec."""
    import numpy as np
    import torch

    from vinet_lightning.config import from_dict
    from vinet_lightning.deploy import export as ex
    from vinet_lightning.models.config import VINetConfig
    from vinet_lightning.models.raw_input import RawInputVINet
    from vinet_lightning.models.vinet import VINet

    torch.manual_seed(0)
    net = from_dict(VINetConfig, {**spec.net, "backbone": backbone}, "bundle spec net")
    spec = dataclasses.replace(spec, net=dataclasses.asdict(net))
    model = RawInputVINet(VINet(net), spec.imu_mean, spec.imu_std).eval()
    image = torch.zeros(2, 3, spec.patch_px, spec.patch_px, dtype=torch.uint8)
    imu = torch.from_numpy(np.tile(np.float32(spec.imu_mean), (2, spec.window, 1)))
    files = {"torchscript": ex.export_torchscript(model, out / "model.ts")}
    if "pt2" in formats:
        files["pt2"] = ex.export_pt2(model, image, imu, out / "model.pt2")
        if aoti:
            files["pt2_aoti"] = ex.export_aoti(files["pt2"], out / "model.aoti.pt2")
    if "onnx" in formats:
        files["onnx"] = ex.export_onnx(model, image, imu, out / "model.onnx")
    return spec, files, model


def main() -> int:
    ap = bc.parser(__doc__, "bench/results/runtime.json")
    ap.add_argument("--bundle", required=True)
    ap.add_argument("--log", required=True, help="a log of the bundle's robot")
    ap.add_argument("--backbone", help="time a perception model with this backbone instead")
    ap.add_argument(
        "--backends",
        nargs="+",
        default=["torchscript", "onnxruntime", "pt2"],
        choices=["torchscript", "onnxruntime", "pt2", "pt2_aoti", "eager"],
        help="pt2: the exported program; pt2_aoti: the pt2 backend on an "
        "AOTInductor package (--aoti, or the bundle's)",
    )
    ap.add_argument("--ckpt", help="eager: the bundle's checkpoint (its raw-input model in memory)")
    aoti = "pt2_aoti: compile an AOTInductor package here (minutes), or use the one at this path"
    ap.add_argument("--aoti", nargs="?", const="compile", help=aoti)
    ap.add_argument("--repeats", type=int, default=3, help="replays of the log per backend")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--perception-calls", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0, help="weights of the --backbone model")
    args = ap.parse_args()

    import torch

    from vinet_lightning.perception import Perception
    from vinet_lightning.perception.backends import FORMAT_OF
    from vinet_lightning.runtime.latency import Latency
    from vinet_lightning.runtime.replay import replay
    from vinet_lightning.runtime.robot_bundle import open_bundle
    from vinet_lightning.runtime.settings import load_runtime_settings

    torch.set_num_threads(args.threads)
    rb = open_bundle(args.bundle)
    settings = dataclasses.replace(load_runtime_settings(), threads=args.threads)
    spec = rb.spec
    results: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as td:
        wanted = [FORMAT_OF.get(b, "pt2") for b in args.backends if b != "eager"]
        eager_model = None
        if args.backbone:
            t0 = time.perf_counter()
            spec, files, eager_model = _export(
                spec, args.backbone, wanted, Path(td), args.aoti == "compile"
            )
            print(
                f"exported {args.backbone} to {', '.join(files)} in {time.perf_counter() - t0:.0f} s"
            )
        else:
            files = {k: rb.bundle.path(v) for k, v in rb.manifest.formats.items()}
            if args.aoti == "compile" and "pt2" in files:
                from vinet_lightning.deploy import export as ex

                files["pt2_aoti"] = ex.export_aoti(files["pt2"], Path(td) / "model.aoti.pt2")
            if "eager" in args.backends:
                if not args.ckpt:
                    ap.error("--backends eager needs --ckpt (or --backbone)")
                from vinet_lightning.lit.checkpoint import load_vinet_checkpoint
                from vinet_lightning.models.raw_input import RawInputVINet

                module = load_vinet_checkpoint(args.ckpt, "--ckpt")[0]
                eager_model = RawInputVINet(module.net, spec.imu_mean, spec.imu_std)
        if args.aoti not in (None, "compile"):
            files["pt2_aoti"] = Path(args.aoti)
        samples = None
        for backend in args.backends:
            if backend == "eager":
                per = Perception.eager(spec, eager_model, args.threads)
            elif backend == "pt2_aoti":
                if "pt2_aoti" not in files:
                    ap.error("--backends pt2_aoti needs --aoti [PACKAGE] or a bundle built --aoti")
                per = Perception.from_files(spec, files, "pt2", args.threads)
            else:  # pt2: the exported program alone
                plain = {k: v for k, v in files.items() if k != "pt2_aoti"}
                per = Perception.from_files(spec, plain, backend, args.threads)
            per.warm_up(calls=5)
            lat = Latency()
            for k in range(args.repeats):
                keep = samples is None and k == 0
                kw = dict(say=None, perception=per, keep_steps=False, keep_samples=keep)
                res = replay(rb, args.log, settings, **kw)
                for st, xs in res.loop.latency.samples.items():
                    lat.samples[st].extend(xs)
                samples = samples or res.loop.samples
            calls = [samples[i % len(samples)] for i in range(args.perception_calls)]
            ts = [bc.timed(per, s.t, s.patch, s.imu)[1] for s in calls]  # batch 1, real samples
            ms = bc.ms(ts, ("median", "p99", "max"), 6)
            alone = {"p50": ms["median_ms"], "p99": ms["p99_ms"], "max": ms["max_ms"], "n": len(ts)}
            results[backend] = {"stages": lat.summary(), "perception_batch1_ms": alone}
            results[backend]["aoti"] = backend == "pt2_aoti"
            print(f"\n== {backend} ({args.backbone or 'bundle model'}, {args.log} x{args.repeats})")
            print(lat.table())
            bc.show("perception batch 1 alone (ms)", alone)
    for backend, r in results.items():
        bc.show(f"{backend} step", r["stages"]["step"])
    out = {
        "bundle": str(rb.bundle.root),
        "log": str(args.log),
        "threads": args.threads,
        "backbone": args.backbone or spec.net.get("backbone"),
        "repeats": args.repeats,
        "params": int(sum(p.numel() for p in eager_model.parameters()))
        if eager_model is not None
        else None,
        "nmpc": next((n for n in rb.notes if "NMPC" in n), None),
        "control_hz": rb.control_hz,
        "backends": results,
    }
    bc.write(args.out, out, args=args, seed=args.seed, data=[args.log])
    return 0


if __name__ == "__main__":
    sys.exit(main())
