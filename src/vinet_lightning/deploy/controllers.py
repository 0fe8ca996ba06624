"""The controllers of a bundle: each navigation class's controller copied as the robot reads it
(its record checked first), the NMPC compiled once for the target, and each checked: the GP the
runtime loads (and a TorchScript GP where shipped) on a grid of u, the reloaded and the compiled
NMPC on a stored problem (``check.npz``: built once, reproduced by ``deploy verify``)."""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from vinet_lightning.artifacts.controllers import ControllerRecord
from vinet_lightning.artifacts.integrity import BundleError
from vinet_lightning.artifacts.manifest import CompiledNMPC
from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.control.controller import TerrainController
from vinet_lightning.control.gp_export import export_torchscript
from vinet_lightning.control.nmpc_compiled import (
    compile_solver,
    find_compiler,
    host_target,
    load_compiled,
)
from vinet_lightning.control.terrain_gp import TerrainGP
from vinet_lightning.deploy.options import BuildOptions
from vinet_lightning.errors import UserError
from vinet_lightning.hashing import sha256_file

__all__ = [
    "CONTROLLER_FILES",
    "GP_TOL",
    "NMPC_TOL",
    "control_hz",
    "controller_checks",
    "copy_controllers",
    "need_controllers",
]

GP_TOL = 1e-6  # PWM units: TorchScript GP mean against the fitted GP
NMPC_TOL = 1e-6  # reloaded solver against the one that wrote the bundle, on the same problem
#: the files of a controller the robot reads (TerrainController.load: the GP from gp.json +
#: gp.npz, the NMPC from nmpc.json + nmpc.casadi); gp_casadi.casadi (the GP as a casadi
#: Function, also inside nmpc.casadi) and gp.pt (the GP as TorchScript) would be the GP twice more
CONTROLLER_FILES = ("gp.json", "gp.npz", "nmpc.json", "nmpc.casadi")


def _nmpc_problem(ctl) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A stored tracking problem: start off a gently curving reference at moderate speed."""
    s = ctl.nmpc.settings
    n, ts = s.horizon, s.ts
    v = 0.5 * (s.u_max[0] + max(s.u_min[0], 0.0))
    w = 0.25 * s.u_max[1]
    t = ts * np.arange(1, n + 1)
    th = w * t
    x_ref = np.stack([v / w * np.sin(th), v / w * (1 - np.cos(th)), th], 1)
    u_ref = np.tile([v, w], (n, 1))
    return np.array([0.02, -0.03, 0.05]), x_ref, u_ref


def controller_checks(
    ctl_dir: Path, check_file: Path | None = None, compiled=None
) -> dict[str, float]:
    """Check one controller directory: the GP the runtime loads (gp.json + gp.npz) and, where
    shipped, its TorchScript ``gp.pt`` (to the tolerance its export recorded) on a grid of u,
    the NMPC (from its ``Function.save``) on a stored problem, and the ``compiled`` solver (a
    loaded library) on the same problem. Without ``check_file``'s answers the loaded controller
    answers first (build); with them, the answers must be reproduced (verify). Returns the
    differences; BundleError when beyond tolerance."""
    ctl = TerrainController.load(ctl_dir)  # checks the files against their manifest's sha256
    gp_meta = ControllerRecord.read(ctl_dir).gp_export or {}
    gp_tol = float(gp_meta.get("mean_tolerance", GP_TOL))
    s = ctl.nmpc.settings
    vv, ww = np.meshgrid(
        np.linspace(s.u_min[0], s.u_max[0], 7), np.linspace(s.u_min[1], s.u_max[1], 7)
    )
    u = np.stack([vv.ravel(), ww.ravel()], 1)
    fitted = ctl.gp.predict(u, return_var=False)[0]  # the mean (the controller then clips)
    ts_mean = None
    out: dict[str, Any] = {}
    if (ctl_dir / "gp.pt").is_file():  # --gp-torchscript: the same GP for a libtorch consumer
        gp_ts = torch.jit.load(str(ctl_dir / "gp.pt"))
        with torch.no_grad():
            ts_mean = gp_ts(torch.from_numpy(u))[0].numpy()
        d_ts = float(np.abs(ts_mean - fitted).max())
        if not d_ts <= gp_tol:
            raise BundleError(
                f"{ctl_dir}: gp.pt differs from the fitted GP by {d_ts:.3e} PWM "
                f"(> {gp_tol:g}) on a 7x7 grid of u"
            )
        out["gp_torchscript_max_abs_diff"] = d_ts
    x0, x_ref, u_ref = _nmpc_problem(ctl)
    # this checks the answer, not the speed of the machine that builds or verifies the bundle: a
    # loaded host must not turn a slow solve into the time-budget fallback (the runtime keeps it)
    ctl.nmpc.settings = dataclasses.replace(s, time_budget_s=float("inf"))
    ctl.nmpc.reset()
    res = ctl.nmpc.step(x0, x_ref, u_ref)
    if res.status != "ok":
        raise BundleError(f"{ctl_dir}: the NMPC did not solve the stored problem ({res.fault})")
    if check_file is None:
        return {
            **out,
            "_u": res.u,
            "_plan": res.plan,
            "_gp": fitted,
            "_x0": x0,
            "_x_ref": x_ref,
            "_u_ref": u_ref,
            "_grid": u,
        }
    with np.load(check_file, allow_pickle=False) as z:
        want_u, want_plan, want_gp = z["u"], z["plan"], z["gp_pwm"]
    d_u = float(np.abs(res.u - want_u).max())
    d_plan = float(np.abs(res.plan - want_plan).max()) if res.plan is not None else 0.0
    out["gp_max_abs_diff"] = d_gp = float(np.abs(fitted - want_gp).max())  # the runtime's GP
    if not d_gp <= GP_TOL:
        raise BundleError(
            f"{ctl_dir}: the GP (gp.json + gp.npz) answers the stored grid of u "
            f"differently by {d_gp:.3e} PWM (> {GP_TOL:g})"
        )
    d_gp_stored = float(np.abs(ts_mean - want_gp).max()) if ts_mean is not None else 0.0
    figs = {}
    if compiled is not None:  # the same problem through the compiled solver, same warm start
        ctl.nmpc.reset()
        ctl.nmpc.use_compiled(compiled)
        rc = ctl.nmpc.step(x0, x_ref, u_ref)
        ctl.nmpc.use_compiled(None)
        # a compiled solve that did not converge is answered by the portable solver (the
        # runtime's fallback): that answer would pass the comparison below without the library
        if ctl.nmpc.faults.compiled_fallback:
            raise BundleError(
                f"{ctl_dir}: the compiled NMPC did not converge on the stored problem (the "
                "portable solver answered it)"
            )
        if rc.status != "ok":
            raise BundleError(
                f"{ctl_dir}: the compiled NMPC did not solve the stored problem ({rc.fault})"
            )
        figs = {
            "compiled_u_max_abs_diff": float(np.abs(rc.u - want_u).max()),
            "compiled_plan_max_abs_diff": float(np.abs(rc.plan - want_plan).max()),
        }
        if not max(figs.values()) <= NMPC_TOL:
            raise BundleError(
                f"{ctl_dir}: the compiled NMPC answers the stored problem differently from the "
                f"portable one (|Δu| {figs['compiled_u_max_abs_diff']:.3e}, |Δplan| "
                f"{figs['compiled_plan_max_abs_diff']:.3e} > {NMPC_TOL:g})"
            )
    if not max(d_u, d_plan) <= NMPC_TOL:
        raise BundleError(
            f"{ctl_dir}: the reloaded NMPC answers the stored problem differently (|Δu| "
            f"{d_u:.3e}, |Δplan| {d_plan:.3e} > {NMPC_TOL:g})"
        )
    if not d_gp_stored <= gp_tol:
        raise BundleError(
            f"{ctl_dir}: gp.pt differs from the stored GP answers by {d_gp_stored:.3e}"
        )
    return {**out, "nmpc_u_max_abs_diff": d_u, "nmpc_plan_max_abs_diff": d_plan, **figs}


def need_controllers(model: ModelDescription, src_dir: Path | None) -> list[str]:
    """The navigation classes the model selects, each with a controller in ``src_dir``."""
    need = model.controllers_needed
    if src_dir is None:
        raise UserError(
            f"this model version has no controllers; its classes need {', '.join(need)}. "
            "Register it with --controllers DIR (nav fit's output) or pass --controllers DIR"
        )
    if not src_dir.is_dir():
        raise UserError(f"--controllers {src_dir}: no such folder; run nav fit")
    missing = [t for t in need if not (src_dir / t / "manifest.json").is_file()]
    if missing:
        raise UserError(
            f"{src_dir}: no controller for {', '.join(missing)} (the model's classes select "
            f"{', '.join(need)}); fit them with nav fit"
        )
    return need


_GP_VARIANCE = {"none": "none", "float32": "exact", "lowrank": "lowrank"}  # CLI -> gp_export


def _lean_controller(ctl_dir: Path, rec: ControllerRecord, opt: BuildOptions) -> dict[str, Any]:
    """The controller's record rewritten to the files shipped (:data:`CONTROLLER_FILES`, and
    with ``--gp-torchscript`` gp.pt re-exported from the safe-format GP: float32 mean, the
    variance as ``opt.gp_variance`` asks) and their sha256; the GP export's figures or {}."""
    files = list(CONTROLLER_FILES)
    figs: dict[str, Any] = {}
    if opt.gp_torchscript:
        figs = export_torchscript(
            TerrainGP.load(ctl_dir), ctl_dir / "gp.pt", _GP_VARIANCE[opt.gp_variance], opt.gp_rank
        )
        files.append("gp.pt")
    dataclasses.replace(rec, files=tuple(files), gp_export=figs or None).write(ctl_dir)
    return figs


def _compile_nmpc(dst: Path, need: list[str], opt: BuildOptions, say):
    """The controllers' NMPC compiled once (they share one problem structure) into
    ``<bundle>/nmpc/``; (its manifest entry, the loaded solver) or (None, None) with a note."""
    if not opt.compile_nmpc:
        return None, None
    settings = {t: ControllerRecord.read(dst / t, t).nmpc for t in need}
    keys = {s.structure_key() for s in settings.values()}
    why = None
    if len(keys) != 1:
        why = f"the controllers differ in problem structure ({sorted(map(str, keys))})"
    elif settings[need[0]].solver != "sqpmethod":
        why = f"solver {settings[need[0]].solver} (only sqpmethod is generated)"
    elif find_compiler(opt.cc) is None:
        why = f"no C compiler {opt.cc or 'cc'!r} here (--cc)"
    if why:
        opt.notes.append(f"NMPC not compiled: {why}; the robot uses the portable solver")
        say(f"NMPC: not compiled ({why})")
        return None, None
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="vinet-nmpc-") as td:
        cs = compile_solver(settings[need[0]], Path(td), opt.cc)
        # the library only: the robot does not compile (its C source, 0.6 MB, is generated again
        # from the settings by `deploy build --cc <target compiler>`; its sha256 is recorded)
        (dst.parent / "nmpc").mkdir(exist_ok=True)
        lib = dst.parent / "nmpc" / cs.library.name
        shutil.copy2(cs.library, lib)
        source_sha256 = sha256_file(cs.source)
    cs = dataclasses.replace(cs, library=lib)
    say(
        f"NMPC: solver generated and compiled ({cs.compiler}, {cs.target}) in "
        f"{time.perf_counter() - t0:.1f} s"
    )
    entry = CompiledNMPC.from_dict(
        {
            **cs.describe(),
            "library": "nmpc/" + cs.library.name,
            "source_sha256": source_sha256,
            "structure": list(next(iter(keys))),
            "controllers": list(need),
        },
        "the compiled NMPC",
    )
    if not cs.target.startswith(host_target()):
        opt.notes.append(
            f"the compiled NMPC is for {cs.target}, this machine is "
            f"{host_target()}: checked on the target by `deploy verify`"
        )
        return entry, None
    return entry, load_compiled(cs.library)


def copy_controllers(
    model: ModelDescription, src_dir: Path | None, dst: Path, opt: BuildOptions, say
):
    """Copy each navigation class's controller (the files the robot reads, checked against
    their manifest's sha256 first; gp.pt only on request), compile the NMPC, then check
    everything there. (figures per class, compiled-NMPC entry)."""
    need = need_controllers(model, src_dir)
    figures = {}
    for t in need:
        try:
            rec = ControllerRecord.read(src_dir / t, t)  # its files and their sha256 checked
        except UserError as exc:
            raise UserError(f"controller {t}: {exc}") from None
        lacking = [f for f in CONTROLLER_FILES if f not in rec.files]
        if lacking:
            raise UserError(
                f"{src_dir / t / 'manifest.json'}: lists no {', '.join(lacking)}; "
                "refit the controllers with nav fit"
            )
        (dst / t).mkdir(parents=True)
        for f in CONTROLLER_FILES:
            shutil.copy2(src_dir / t / f, dst / t / f)
        gp_figs = _lean_controller(dst / t, rec, opt)
        figures[t] = {"gp_export": gp_figs} if gp_figs else {}
    compiled_entry, compiled = _compile_nmpc(dst, need, opt, say)
    for t in need:
        say(f"controller {t}: GP and NMPC checks")
        res = controller_checks(dst / t)
        np.savez_compressed(
            dst / t / "check.npz",
            x0=res.pop("_x0"),
            x_ref=res.pop("_x_ref"),
            u_ref=res.pop("_u_ref"),
            u=res.pop("_u"),
            plan=res.pop("_plan"),
            grid=res.pop("_grid"),
            gp_pwm=res.pop("_gp"),
        )
        figures[t] |= res | controller_checks(dst / t, dst / t / "check.npz", compiled)
    return figures, compiled_entry


def control_hz(ctl_root: Path) -> float:
    """The control rate: 1 / T_s of the bundle's first controller."""
    for d in sorted(p for p in ctl_root.iterdir() if p.is_dir()):
        return round(1.0 / ControllerRecord.read(d).nmpc.ts, 6)
    raise BundleError(f"{ctl_root}: no controller")
