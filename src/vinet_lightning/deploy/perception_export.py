"""The perception model in every format the bundle ships, each checked against eager PyTorch on
the parity samples at batch 8 and batch 1 (one tolerance): TorchScript always, ``.pt2`` (and an
AOTInductor package), ONNX and a TensorRT FP16 engine on request."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from vinet_lightning.artifacts.integrity import BundleError
from vinet_lightning.deploy import export as ex
from vinet_lightning.deploy.options import BuildOptions
from vinet_lightning.errors import UserError

__all__ = ["FP32_TOL", "check_tensorrt", "export_perception", "export_tensorrt"]

FP32_TOL = 1e-5  # max |probability difference| of an fp32 export against eager


def export_perception(model, image, imu, pdir: Path, opt: BuildOptions, say) -> dict[str, Any]:
    """Write each format and compare it with eager at batch 8 and batch 1 (the robot's), one
    tolerance; returns the parity figures and the formats' files."""
    dev = torch.device(opt.device)
    ti, tu = torch.from_numpy(image).to(dev), torch.from_numpy(imu).to(dev)
    with torch.no_grad():
        ref = model(ti, tu).cpu().numpy()
    tol = 1e-2 if opt.half else FP32_TOL
    parity: dict[str, Any] = {
        "samples": len(image),
        "tolerance": tol,
        "dtype": "float16" if opt.half else "float32",
    }
    files: dict[str, str] = {}

    def check(fmt: str, run: Callable[[np.ndarray, np.ndarray], np.ndarray | None]) -> None:
        got = run(image, imu)
        if got is None:
            parity[fmt] = "not checked (runtime not installed)"
            return
        d, d1 = ex.max_abs_diff(got, ref), ex.max_abs_diff(run(image[:1], imu[:1]), ref[:1])
        parity[fmt] = {"max_abs_diff": d, "batch1": d1}
        say(f"  {fmt:<12} max |Δp| vs eager = {d:.2e} (batch 1: {d1:.2e})")
        if not opt.half and not max(d, d1) <= tol:
            raise BundleError(
                f"{fmt} export differs from eager PyTorch by {max(d, d1):.3e} (> {tol:g}) on "
                f"{len(ref)} validation samples (or the first at batch 1); not building a bundle "
                "that disagrees with its model"
            )

    say("perception: TorchScript")
    ex.export_torchscript(model, pdir / "model.ts")
    files["torchscript"] = "perception/model.ts"
    check("torchscript", lambda i, u: ex.run_torchscript(pdir / "model.ts", i, u, opt.device))
    if "pt2" in opt.formats:
        say("perception: torch.export (.pt2)")
        ex.export_pt2(model, ti, tu, pdir / "model.pt2")
        files["pt2"] = "perception/model.pt2"
        check("pt2", lambda i, u: ex.run_pt2(pdir / "model.pt2", i, u, opt.device))
        if opt.aoti and opt.device == "cpu" and not opt.half:
            say("perception: AOTInductor package of the .pt2 (minutes)")
            t0 = time.perf_counter()
            ex.export_aoti(pdir / "model.pt2", pdir / "model.aoti.pt2")
            files["pt2_aoti"] = "perception/model.aoti.pt2"
            check("pt2_aoti", lambda i, u: ex.run_aoti(pdir / "model.aoti.pt2", i, u))
            if not isinstance(parity["pt2_aoti"], dict):
                raise BundleError(
                    "the AOTInductor package does not load on the machine that compiled it"
                )
            from vinet_lightning.control.nmpc_compiled import host_target

            parity["pt2_aoti"].update(
                target=host_target(),
                torch=torch.__version__,
                compile_s=round(time.perf_counter() - t0, 1),
            )
        else:
            opt.notes.append(f"pt2: the torch.export program ({ex.AOTI_NOTE})")
    if "onnx" in opt.formats:
        if opt.half or opt.device != "cpu":
            parity["onnx"] = "not built (fp32 CPU export only)"
        elif not ex.onnx_available():
            parity["onnx"] = "not built (pip install onnx onnxscript onnxruntime)"
            say("perception: ONNX skipped (onnx/onnxscript not installed)")
        else:
            say(f"perception: ONNX (opset {ex.ONNX_OPSET})")
            ex.export_onnx(model, ti, tu, pdir / "model.onnx")
            files["onnx"] = "perception/model.onnx"
            check("onnx", lambda i, u: ex.run_onnx(pdir / "model.onnx", i, u))
    # compressed: the patches are uint8 as the robot gets them (8 x 3 x P x P bytes)
    np.savez_compressed(pdir / "parity.npz", image=image, imu=imu, probabilities=ref)
    return {"parity": parity, "formats": files}


def export_tensorrt(pdir: Path, exported: dict[str, Any], opt: BuildOptions, say) -> None:
    """``--formats tensorrt``: an FP16 engine from the ONNX file, checked against eager
    (:func:`check_tensorrt` refused the build before any slow work where it cannot be made)."""
    if "tensorrt" not in opt.formats:
        return
    if "onnx" not in exported["formats"]:
        raise UserError(
            "--formats tensorrt: the engine is built from the ONNX file, which was "
            f"not built ({exported['parity'].get('onnx')})"
        )
    say("perception: TensorRT FP16 engine from the ONNX")
    ex.export_tensorrt(pdir / "model.onnx", pdir / "model.engine")
    with np.load(pdir / "parity.npz", allow_pickle=False) as z:
        image, imu, ref = z["image"], z["imu"], z["probabilities"]
    d = ex.max_abs_diff(ex.run_tensorrt(pdir / "model.engine", image, imu), ref)
    d1 = ex.max_abs_diff(ex.run_tensorrt(pdir / "model.engine", image[:1], imu[:1]), ref[:1])
    say(f"  tensorrt     max |Δp| vs eager = {d:.2e} (batch 1: {d1:.2e}; fp16)")
    if not max(d, d1) <= ex.TRT_FP16_TOL:
        raise BundleError(
            f"the TensorRT FP16 engine differs from eager PyTorch by "
            f"{max(d, d1):.3e} (> {ex.TRT_FP16_TOL:g}); not building it"
        )
    import tensorrt

    exported["formats"]["tensorrt"] = "perception/model.engine"
    exported["parity"]["tensorrt"] = {
        "max_abs_diff": d,
        "batch1": d1,
        "dtype": "float16",
        "tolerance": ex.TRT_FP16_TOL,
        "tensorrt": tensorrt.__version__,
    }


def check_tensorrt(opt: BuildOptions) -> None:
    """``--formats tensorrt`` where no engine can be built: one UserError saying why and how to
    get one (before any slow work: a bundle without the format asked for is not built)."""
    if "tensorrt" not in opt.formats:
        return
    why = ex.tensorrt_unavailable()
    if why is None and "onnx" not in opt.formats:
        why = (
            "the engine is built from the ONNX file: add onnx (--formats torchscript onnx tensorrt)"
        )
    if why is not None:
        raise UserError(
            f"--formats tensorrt: {why}. TensorRT engines are built on the GPU they run on: "
            "build the bundle here without tensorrt (--formats torchscript onnx) and make the "
            "engine on the Orin with `trtexec --onnx=perception/model.onnx --fp16 ...` (README, "
            "Deploy), or run `deploy build --formats torchscript onnx tensorrt --device cuda` there"
        )
