"""The one inference path: a :class:`ModelDescription` and a backend that runs the raw-input model
(uint8 patches (B, 3, P, P) and raw IMU windows (B, D, C) in, probabilities (B, n) out).

Backends: ``torchscript`` (the bundle's ``model.ts``; the default), ``onnxruntime`` (its
``model.onnx``), ``pt2`` (the AOTInductor package ``model.aoti.pt2`` where ``deploy build
--aoti`` compiled one and it loads here, else the ``torch.export`` program ``model.pt2``) and
``eager`` (an ``nn.Module`` in memory: the pyfunc
model and nav's checkpoint predictor). The runtime, the pyfunc model and nav all call it.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.errors import UserError

__all__ = ["BACKENDS", "Perception", "Prediction", "warn_once"]

#: backends that run a bundle's files (``eager`` runs an in-memory module)
BACKENDS = ("torchscript", "onnxruntime", "pt2")
#: the manifest's ``formats`` entry each backend reads
FORMAT_OF = {"torchscript": "torchscript", "onnxruntime": "onnx", "pt2": "pt2"}
_PACKAGE_OF = {"onnxruntime": "onnxruntime", "pt2": "torch (>= 2.6, torch.export)"}
_warned: set[str] = set()


def warn_once(message: str) -> None:
    """A warning written once per process (the same bundle opened twice says it once)."""
    if message not in _warned:
        _warned.add(message)
        warnings.warn(message, stacklevel=3)


@dataclass(frozen=True)
class Prediction:
    """One model output: probabilities in ``class_names`` order; ``None`` class when not finite."""

    t: float
    probabilities: np.ndarray  # (n,) float32
    terrain: str | None  # the most probable class; None when the output is NaN/inf
    confidence: float


Runner = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _torch_runner(module: Any) -> Runner:
    import torch

    def run(image: np.ndarray, imu: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            out = module(torch.from_numpy(image), torch.from_numpy(imu))
        return out.float().numpy()

    return run


def _torchscript(path: Path, threads: int | None) -> Runner:
    import torch

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # TorchScript is deprecated upstream
        return _torch_runner(torch.jit.load(str(path), map_location="cpu").eval())


def _onnxruntime(path: Path, threads: int | None) -> Runner:
    try:
        import onnxruntime as ort
    except ImportError:
        raise UserError(
            "--backend onnxruntime: the package `onnxruntime` is not installed "
            "(pip install onnxruntime; on the Orin: onnxruntime-gpu from NVIDIA's Jetson index)"
        ) from None
    opts = ort.SessionOptions()
    if threads:
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
    opts.log_severity_level = 3
    sess = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    names = [i.name for i in sess.get_inputs()]

    def run(image: np.ndarray, imu: np.ndarray) -> np.ndarray:
        return sess.run(None, dict(zip(names, (image, imu))))[0]

    return run


def _pt2(path: Path, threads: int | None, aoti: Path | None = None) -> Runner:
    import torch

    if aoti is not None:  # compiled at `deploy build --aoti` for that machine's CPU and torch
        try:
            return _torch_runner(torch._inductor.aoti_load_package(str(aoti)))
        except Exception as exc:  # another machine's package: the portable program instead
            warn_once(
                f"{aoti}: the AOTInductor package does not load here "
                f"({type(exc).__name__}: built for another CPU or torch); running the "
                f"exported program {path}"
            )
    return _torch_runner(torch.export.load(str(path)).module())


_LOADERS = {"torchscript": _torchscript, "onnxruntime": _onnxruntime, "pt2": _pt2}


class Perception:
    """A spec and a backend: ``predict`` for batches, ``__call__`` for the robot's one sample."""

    def __init__(self, spec: ModelDescription, runner: Runner, backend: str) -> None:
        self.spec = spec
        self.backend = backend
        self.class_names = list(spec.class_names)
        self._run = runner

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def from_files(
        cls,
        spec: ModelDescription,
        formats: dict[str, Path],
        backend: str = "torchscript",
        threads: int | None = 1,
    ) -> Perception:
        """The backend on the bundle's exported file of its format (``formats``: manifest
        format name -> path). One UserError for an unknown backend, a format the bundle lacks
        or a missing package."""
        if backend not in _LOADERS:
            raise UserError(f"--backend {backend!r} is not one of {', '.join(BACKENDS)}")
        fmt = FORMAT_OF[backend]
        if fmt not in formats:
            raise UserError(
                f"--backend {backend}: the bundle has no {fmt!r} model (it has "
                f"{', '.join(sorted(formats))}); rebuild it with `deploy build --formats "
                f"torchscript {fmt}` or choose another backend"
            )
        _set_threads(threads)
        if backend == "pt2":  # the AOTInductor package where the bundle has one that loads
            aoti = formats.get("pt2_aoti")
            return cls(spec, _pt2(Path(formats[fmt]), threads, aoti and Path(aoti)), backend)
        return cls(spec, _LOADERS[backend](Path(formats[fmt]), threads), backend)

    @classmethod
    def eager(cls, spec: ModelDescription, module: Any, threads: int | None = None) -> Perception:
        """An in-memory raw-input model (:class:`~vinet_lightning.models.raw_input.RawInputVINet`)
        in eval mode."""
        _set_threads(threads)
        return cls(spec, _torch_runner(module.eval()), "eager")

    # -- inference -------------------------------------------------------------------------
    def check_inputs(
        self, image: np.ndarray | None, imu: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Inputs of the spec's shapes (the single-branch networks' unused input may be None:
        zeros stand in). ValueError naming the input for anything else."""
        s = self.spec
        p, d, c = s.patch_px, s.window, s.imu_channels
        n = None
        if s.modality != "imu":
            if image is None or image.ndim != 4 or image.shape[1:] != (3, p, p):
                got = None if image is None else tuple(image.shape)
                raise ValueError(f"VINet input 'image': uint8 (B, 3, {p}, {p}) RGB, got {got}")
            if image.dtype != np.uint8:
                raise ValueError(
                    f"VINet input 'image': dtype uint8 (raw patches), got {image.dtype}"
                )
            n = image.shape[0]
        if s.modality != "image":
            if imu is None or imu.ndim != 3 or imu.shape[1] != d or imu.shape[2] < c:
                got = None if imu is None else tuple(imu.shape)
                raise ValueError(f"VINet input 'imu': raw windows (B, {d}, {c}), got {got}")
            if n is not None and imu.shape[0] != n:
                raise ValueError(f"VINet inputs: {n} patches but {imu.shape[0]} IMU windows")
            n = imu.shape[0]
        img = (
            np.ascontiguousarray(image)
            if s.modality != "imu"
            else np.zeros((n, 3, p, p), dtype=np.uint8)
        )
        win = (
            np.ascontiguousarray(imu[:, :, :c], dtype=np.float32)
            if s.modality != "image"
            else np.zeros((n, d, c), dtype=np.float32)
        )
        return img, win

    def predict(self, image: np.ndarray | None, imu: np.ndarray | None) -> np.ndarray:
        """Probabilities (B, n) float32 of raw batches (shapes checked against the spec)."""
        return np.asarray(self._run(*self.check_inputs(image, imu)), dtype=np.float32)

    def __call__(self, t: float, patch: np.ndarray, imu: np.ndarray) -> Prediction:
        """The robot's case: one patch (3, P, P) uint8 and one IMU window (D, C) float32."""
        img = np.ascontiguousarray(patch)[None]
        win = np.ascontiguousarray(imu, dtype=np.float32)[None]
        p = np.asarray(self._run(img, win)[0], dtype=np.float32)
        if not np.isfinite(p).all():
            return Prediction(t, p, None, float("nan"))
        k = int(np.argmax(p))
        return Prediction(t, p, self.class_names[k], float(p[k]))

    def warm_up(self, calls: int = 3) -> None:
        """A few calls on zeros: TorchScript's profiling executor (and ONNX Runtime's first
        run) optimise during the first calls, which would otherwise be the first steps'."""
        s = self.spec
        patch = np.zeros((3, s.patch_px, s.patch_px), dtype=np.uint8)
        imu = np.zeros((s.window, s.imu_channels), dtype=np.float32)
        for _ in range(calls):
            self(0.0, patch, imu)


def _set_threads(threads: int | None) -> None:
    if threads:
        import torch

        torch.set_num_threads(threads)
