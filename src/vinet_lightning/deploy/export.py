"""Export the raw-input perception model: TorchScript, torch.export (.pt2), ONNX; and check each
against eager PyTorch on the same inputs (max abs difference of the probabilities)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import torch

from vinet_lightning.artifacts.bundle import BundleError

__all__ = [
    "AOTI_NOTE",
    "ONNX_OPSET",
    "TRT_FP16_TOL",
    "export_aoti",
    "export_onnx",
    "export_pt2",
    "export_tensorrt",
    "export_torchscript",
    "max_abs_diff",
    "onnx_available",
    "run_aoti",
    "run_onnx",
    "run_pt2",
    "run_tensorrt",
    "run_torchscript",
    "tensorrt_unavailable",
]

#: TensorRT 10 parses ONNX opsets up to 20; 18 is the first with the current reduce ops
ONNX_OPSET = 18
#: max |probability difference| of the FP16 TensorRT engine against eager fp32
TRT_FP16_TOL = 1e-2
#: why ``pt2`` ships the exported program alone by default (README, Deploy)
AOTI_NOTE = (
    "an AOTInductor package is compiled only with --aoti: it is machine code for the building "
    "machine's CPU and torch (build it on the robot), and compiling the Lite0 VINet took 733 s "
    "on the 2-core build host under a load average of ~14 (2026-12-17)"
)


def max_abs_diff(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| over all elements (inf when shapes differ)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return float(np.abs(a - b).max()) if a.shape == b.shape else float("inf")


def export_torchscript(model: torch.nn.Module, path: Path) -> Path:
    """``torch.jit.script`` (control flow kept: the branch switches are data-independent)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # TorchScript is deprecated upstream
        scripted = torch.jit.script(model)
        scripted.save(str(path))
    return path


def run_torchscript(path: Path, image: np.ndarray, imu: np.ndarray, device: str = "cpu"):
    """Probabilities of the TorchScript file on numpy inputs."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        m = torch.jit.load(str(path), map_location=device).eval()
    with torch.no_grad():
        out = m(torch.from_numpy(image).to(device), torch.from_numpy(imu).to(device))
    return out.float().cpu().numpy()


def export_pt2(model: torch.nn.Module, image: torch.Tensor, imu: torch.Tensor, path: Path) -> Path:
    """``torch.export`` with a dynamic batch dimension, saved as ``.pt2``."""
    batch = torch.export.Dim("batch", min=1, max=1024)
    ep = torch.export.export(
        model, (image, imu), dynamic_shapes={"image": {0: batch}, "imu": {0: batch}}
    )
    torch.export.save(ep, str(path))
    return path


def run_pt2(path: Path, image: np.ndarray, imu: np.ndarray, device: str = "cpu"):
    """Probabilities of the ``.pt2`` program on numpy inputs."""
    ep = torch.export.load(str(path))
    with torch.no_grad():
        out = ep.module()(torch.from_numpy(image).to(device), torch.from_numpy(imu).to(device))
    return out.float().cpu().numpy()


def export_aoti(pt2_path: Path, path: Path) -> Path:
    """An AOTInductor package (``.aoti.pt2``: the program compiled to a shared library for this
    machine's CPU and torch) of the exported program at ``pt2_path``; needs a C++ compiler."""
    import shutil

    if shutil.which("g++") is None and shutil.which("c++") is None:
        raise BundleError("--aoti: no C++ compiler here (apt install g++)")
    ep = torch.export.load(str(pt2_path))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch._inductor.aoti_compile_and_package(ep, package_path=str(path))
    return Path(path)


def run_aoti(path: Path, image: np.ndarray, imu: np.ndarray) -> np.ndarray | None:
    """Probabilities of the AOTInductor package, or None when it cannot be loaded here (built
    for another CPU or torch)."""
    try:
        m = torch._inductor.aoti_load_package(str(path))
    except Exception:  # another machine's package: torch raises RuntimeError or OSError
        return None
    with torch.no_grad():
        out = m(torch.from_numpy(image), torch.from_numpy(imu))
    return out.float().cpu().numpy()


def onnx_available() -> bool:
    """Whether ``torch.onnx`` can export here (it needs the ``onnx`` and ``onnxscript`` packages)."""
    try:
        import onnx  # noqa: F401
        import onnxscript  # noqa: F401
    except ImportError:
        return False
    return True


def export_onnx(model: torch.nn.Module, image: torch.Tensor, imu: torch.Tensor, path: Path) -> Path:
    """ONNX at :data:`ONNX_OPSET` with a dynamic batch dimension (torch's dynamo exporter)."""
    import io
    import logging
    from contextlib import redirect_stdout

    batch = torch.export.Dim("batch", min=1, max=1024)
    logging.getLogger("torch.onnx").setLevel(logging.ERROR)
    with warnings.catch_warnings(), redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        prog = torch.onnx.export(
            model,
            (image, imu),
            dynamo=True,
            opset_version=ONNX_OPSET,
            input_names=["image", "imu"],
            output_names=["probabilities"],
            dynamic_shapes={"image": {0: batch}, "imu": {0: batch}},
            verbose=False,
        )
        if prog is None:
            raise BundleError("torch.onnx.export returned no program")
        prog.save(str(path))
    return path


def run_onnx(path: Path, image: np.ndarray, imu: np.ndarray) -> np.ndarray | None:
    """Probabilities from ONNX Runtime (CPU), or None when ``onnxruntime`` is not installed."""
    try:
        import onnxruntime as ort
    except ImportError:
        return None
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    sess = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    return sess.run(None, {"image": image, "imu": imu})[0]


def tensorrt_unavailable() -> str | None:
    """Why a TensorRT engine cannot be built or run here (None when it can)."""
    if not torch.cuda.is_available():
        return "no CUDA device here (TensorRT engines are built on the GPU they run on)"
    try:
        import tensorrt  # noqa: F401
    except ImportError:
        return "the `tensorrt` package is not installed (pip install tensorrt, or JetPack's)"
    return None


def export_tensorrt(onnx_path: Path, path: Path, max_batch: int = 32) -> Path:
    """An FP16 TensorRT engine from the ONNX file (batch 1..``max_batch``, optimised for 1).

    The engine is specific to the GPU and TensorRT version that build it: on the Orin, build it
    there (``trtexec``, see the README) or with ``deploy build --device cuda`` on the robot.
    """
    import tensorrt as trt

    logger = trt.Logger(trt.Logger.ERROR)
    builder = trt.Builder(logger)
    network = builder.create_network(0)  # TensorRT 10: explicit batch is the only mode
    parser = trt.OnnxParser(network, logger)
    if not parser.parse(Path(onnx_path).read_bytes()):
        errs = "; ".join(str(parser.get_error(i)) for i in range(parser.num_errors))
        raise BundleError(f"{onnx_path}: TensorRT cannot parse the ONNX model ({errs})")
    config = builder.create_builder_config()
    config.set_flag(trt.BuilderFlag.FP16)
    profile = builder.create_optimization_profile()
    for i in range(network.num_inputs):
        inp = network.get_input(i)
        rest = tuple(inp.shape)[1:]
        profile.set_shape(inp.name, (1, *rest), (1, *rest), (max_batch, *rest))
    config.add_optimization_profile(profile)
    engine = builder.build_serialized_network(network, config)
    if engine is None:
        raise BundleError(f"{onnx_path}: TensorRT could not build an FP16 engine")
    Path(path).write_bytes(bytes(engine))
    return Path(path)


def run_tensorrt(path: Path, image: np.ndarray, imu: np.ndarray) -> np.ndarray | None:
    """Probabilities of the TensorRT engine (inputs copied to the GPU), or None when TensorRT or
    CUDA is missing here."""
    if tensorrt_unavailable() is not None:
        return None
    import tensorrt as trt

    runtime = trt.Runtime(trt.Logger(trt.Logger.ERROR))
    engine = runtime.deserialize_cuda_engine(Path(path).read_bytes())
    if engine is None:
        raise BundleError(
            f"{path}: not a TensorRT engine for this GPU / TensorRT version; "
            "rebuild it on this machine"
        )
    ctx = engine.create_execution_context()
    feeds = {"image": torch.from_numpy(image).cuda(), "imu": torch.from_numpy(imu).cuda()}
    out = None
    for i in range(engine.num_io_tensors):
        name = engine.get_tensor_name(i)
        if engine.get_tensor_mode(name) == trt.TensorIOMode.INPUT:
            ctx.set_input_shape(name, tuple(feeds[name].shape))
            ctx.set_tensor_address(name, feeds[name].data_ptr())
    for i in range(engine.num_io_tensors):
        name = engine.get_tensor_name(i)
        if engine.get_tensor_mode(name) == trt.TensorIOMode.OUTPUT:
            out = torch.empty(tuple(ctx.get_tensor_shape(name)), dtype=torch.float32, device="cuda")
            ctx.set_tensor_address(name, out.data_ptr())
    stream = torch.cuda.current_stream()
    if not ctx.execute_async_v3(stream.cuda_stream):
        raise BundleError(f"{path}: TensorRT execution failed")
    stream.synchronize()
    return out.float().cpu().numpy()
