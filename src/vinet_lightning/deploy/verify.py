"""Verify a robot bundle where it will run: checksums (and signature), schema, no pickle, the local
torch against the bundle's minimum, and parity of every format (batch 8 and batch 1, one
tolerance) and controller against the stored answers. A format that cannot be run here fails
unless it is named in ``allow_unchecked``."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import torch

from vinet_lightning.artifacts.bundle import Bundle, BundleError, load_bundle, version_tuple
from vinet_lightning.control.nmpc_compiled import host_target, load_compiled
from vinet_lightning.deploy import export as ex
from vinet_lightning.deploy.controllers import controller_checks
from vinet_lightning.deploy.perception_export import FP32_TOL
from vinet_lightning.errors import UserError

__all__ = ["verify_bundle"]


def verify_bundle(
    path: str | Path,
    say: Callable[[str], None] = print,
    public_key: str | os.PathLike[str] | None = None,
    allow_unchecked: Iterable[str] = (),
) -> dict:
    """Check the bundle at ``path`` (a folder, or a tarball unpacked into a fresh temporary
    folder that is removed afterwards); a BundleError naming the file and the problem, else the
    figures (max abs differences per format and controller)."""
    b = load_bundle(path, public_key=public_key)
    try:
        return _verify(b, say, set(allow_unchecked))
    finally:
        b.close()


def _verify(b: Bundle, say, allow_unchecked: set[str]) -> dict:
    m = b.manifest
    signed = f", signed by {b.signed_by}" if b.signed_by else ""
    say(f"{b.root}: schema {m.schema}, {len(m.files)} files, SHA256SUMS all match{signed}")
    need = m.min_torch
    if version_tuple(torch.__version__) < version_tuple(need):
        raise BundleError(
            f"{b.root}: needs torch >= {need} (manifest min_torch), this machine has "
            f"{torch.__version__}; install a newer torch (JetPack: NVIDIA's wheel for your "
            "JetPack) or rebuild the bundle with the robot's torch"
        )
    unknown = sorted(set(allow_unchecked) - set(m.formats))
    if unknown:
        raise BundleError(
            f"--allow-unchecked {', '.join(unknown)}: not a format of this bundle "
            f"({', '.join(m.formats)})"
        )
    with np.load(b.path("perception/parity.npz"), allow_pickle=False) as z:
        image, imu, want = z["image"], z["imu"], z["probabilities"]
    tol = 1e-2 if m.dtype == "float16" else FP32_TOL
    device = "cuda" if m.device.startswith("cuda") and torch.cuda.is_available() else "cpu"
    runners = {
        "torchscript": lambda p, i, u: ex.run_torchscript(p, i, u, device),
        "pt2": lambda p, i, u: ex.run_pt2(p, i, u, device),
        "pt2_aoti": ex.run_aoti,
        "onnx": ex.run_onnx,
        "tensorrt": ex.run_tensorrt,
    }
    out: dict = {"formats": {}, "controllers": {}, "unchecked": []}
    for fmt, rel in m.formats.items():
        run = runners.get(fmt)
        got = None if run is None else run(b.path(rel), image, imu)
        if got is None:
            why = (
                "unknown to this vinet_lightning"
                if run is None
                else "its runtime is missing, or it was built for another machine"
            )
            if fmt not in allow_unchecked:
                raise BundleError(
                    f"{b.root}: {rel}: format {fmt} cannot be checked here ({why}); install its "
                    f"runtime, or pass --allow-unchecked {fmt} to accept the bundle without it"
                )
            out["unchecked"].append(fmt)
            say(f"  {fmt:<12} NOT checked ({why}; allowed by --allow-unchecked)")
            continue
        par = m.parity.get(fmt)  # e.g. TensorRT fp16 records its own tolerance
        fmt_tol = float(par.get("tolerance", tol)) if isinstance(par, dict) else tol
        d = ex.max_abs_diff(got, want)
        d1 = ex.max_abs_diff(run(b.path(rel), image[:1], imu[:1]), want[:1])
        out["formats"][fmt] = d
        out["formats"][f"{fmt}_batch1"] = d1
        say(f"  {fmt:<12} max |Δp| vs the build's eager model = {d:.2e} (batch 1: {d1:.2e})")
        for what, diff in (("", d), (" at batch 1", d1)):
            if not diff <= fmt_tol:
                raise BundleError(
                    f"{b.root}: {rel}: outputs{what} differ from the stored ones by "
                    f"{diff:.3e} (> {fmt_tol:g}) on this machine"
                )
    compiled = _compiled_solver(b, say)
    for t, d in b.controllers.items():
        figs = controller_checks(d, d / "check.npz", compiled)
        out["controllers"][t] = figs
        say(
            f"  controller {t:<14} GP |Δ| {figs['gp_max_abs_diff']:.1e}, NMPC |Δu| "
            f"{figs['nmpc_u_max_abs_diff']:.1e}"
            + (
                f", compiled NMPC |Δu| {figs['compiled_u_max_abs_diff']:.1e}"
                if "compiled_u_max_abs_diff" in figs
                else ""
            )
        )
    say(f"{b.root}: verified")
    return out


def _compiled_solver(b: Bundle, say):
    """The bundle's compiled NMPC loaded here, or None (none shipped / built for another
    machine, said). A library for this machine that does not load is an error."""
    entry = b.manifest.nmpc_compiled
    if entry is None:
        say("  NMPC         portable solver only (no compiled solver in the bundle)")
        return None
    if not entry.target.startswith(host_target()):
        say(
            f"  NMPC         compiled for {entry.target}, this machine is {host_target()}: "
            "not checked here"
        )
        return None
    try:
        return load_compiled(b.path(entry.library))
    except UserError as exc:
        raise BundleError(str(exc)) from None
