"""Build the robot bundle from a registered model version (or a checkpoint and controllers).

Every format is checked before the bundle exists: TorchScript, ``.pt2`` and ONNX against eager
PyTorch on real validation samples of the run (fp32: max abs difference ≤ ``FP32_TOL``; fp16 is
reported), each GP's TorchScript against the fitted GP, and each reloaded NMPC against the
in-memory one on a stored problem. Any failure stops the build with the difference shown, and
nothing finished-looking is left (the bundle directory and its tar.gz are written atomically).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import platform
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.deploy.bundle import SCHEMA, BundleError, hash_tree, make_tarball
from vinet_lightning.deploy.integrity import write_manifest, write_sums
from vinet_lightning.errors import UserError

__all__ = [
    "FP32_TOL",
    "PARITY_SAMPLES",
    "BuildOptions",
    "build_bundle",
    "check_tensorrt",
    "controller_checks",
    "parity_samples",
]

FP32_TOL = 1e-5  # max |probability difference| of an fp32 export against eager
GP_TOL = 1e-6  # PWM units: TorchScript GP mean against the fitted GP
NMPC_TOL = 1e-6  # reloaded solver against the one that wrote the bundle, on the same problem
#: the oldest torch this bundle's files are meant to load with: the package's floor
#: (pyproject ``torch>=2.4``); `verify` refuses an older one. Not verified on older torch here.
MIN_TORCH = "2.4"
#: parity samples: the fewest that check batch 8 and (its first) batch 1
PARITY_SAMPLES = 8
#: the files of a controller the robot reads (TerrainController.load: the GP from gp.json +
#: gp.npz, the NMPC from nmpc.json + nmpc.casadi); gp_casadi.casadi (the GP as a casadi
#: Function, also inside nmpc.casadi) and gp.pt (the GP as TorchScript) would be the GP twice more
CONTROLLER_FILES = ("gp.json", "gp.npz", "nmpc.json", "nmpc.casadi")


@dataclass
class BuildOptions:
    """What ``python -m vinet_lightning.deploy build`` was asked (see its ``--help``)."""

    model: str | None = None  # NAME@ALIAS or NAME/VERSION in the registry
    version: str | None = None  # with ``name``: a version number
    name: str = "vinet"
    ckpt: str | None = None
    controllers: str | None = None
    out: str = "dist"
    device: str = "cpu"
    half: bool = False
    formats: tuple[str, ...] = ("torchscript",)  # the user's format; others on request
    data: list[str] | None = None  # logs for the parity samples (default: the run's config)
    config: str | None = None  # the run's resolved config (default: from the registry/run)
    samples: int = PARITY_SAMPLES
    fallback: str | None = None  # the scheduler's conservative controller
    tracking_uri: str | None = None
    force: bool = False
    sign: str | None = None  # Ed25519 private key (deploy keygen): writes SHA256SUMS.sig
    gp_torchscript: bool = False  # also ship gp.pt (the runtime reads gp.json + gp.npz)
    aoti: bool = False  # pt2: also an AOTInductor package for this machine (minutes to compile)
    gp_variance: str = "none"  # none | float32 | lowrank (the controller uses the mean only)
    gp_rank: int = 128  # rank of the low-rank variance
    compile_nmpc: bool = True  # casadi-generated C solver as a shared library beside the portable
    cc: str | None = None  # C compiler of the target (default $CC, else cc)
    notes: list[str] = field(default_factory=list)


@dataclass
class _Source:
    ckpt: Path
    controllers: Path | None
    configs: list[Path]
    name: str
    version: str | None
    run_id: str | None
    aliases: list[str]


def _resolve_source(opt: BuildOptions, tmp: Path) -> _Source:
    """The checkpoint, controllers and configs: from the registry or from files."""
    if opt.ckpt:
        if opt.model or opt.version:
            raise UserError("give --model/--version (a registered version) or --ckpt, not both")
        ckpt = Path(opt.ckpt)
        if not ckpt.is_file():
            raise UserError(f"--ckpt {ckpt}: no such file")
        configs = [Path(opt.config)] if opt.config else []
        return _Source(
            ckpt,
            Path(opt.controllers) if opt.controllers else None,
            configs,
            ckpt.stem,
            None,
            None,
            [],
        )
    if not opt.model and not opt.version:
        raise UserError("name the model: --model vinet@champion, --version N, or --ckpt FILE")
    from vinet_lightning.registry.versions import fetch_version

    ref = opt.model or f"{opt.name}/{opt.version}"
    fv = fetch_version(ref, tmp / "version", tracking_uri=opt.tracking_uri)
    configs = sorted((fv.root / "artifacts" / "config").glob("config*.y*ml"))
    if opt.config:
        configs = [Path(opt.config)]
    ctl = Path(opt.controllers) if opt.controllers else fv.controllers
    return _Source(fv.checkpoint, ctl, configs, fv.name, fv.version, fv.run_id, fv.aliases)


def _run_config(src: _Source, opt: BuildOptions, run_id: str | None, tmp: Path) -> dict | None:
    """The training run's resolved config (fit's), from the version, --config, or its run."""
    import yaml

    paths = list(src.configs)
    if not paths and run_id:
        try:
            from vinet_lightning.registry.store import open_store

            store = open_store(opt.tracking_uri)
            names = [a.path for a in store.client.list_artifacts(run_id) if not a.is_dir]
            for n in sorted(x for x in names if x.startswith("config") and x.endswith(".yaml")):
                paths.append(Path(store.client.download_artifacts(run_id, n, str(tmp))))
        except Exception as exc:  # no store / no such run: the user can pass --config / --data
            opt.notes.append(f"run {run_id}: config not found ({type(exc).__name__})")
    fit = [p for p in paths if "fit" in p.name] or paths
    for p in fit:
        doc = yaml.safe_load(Path(p).read_text("utf-8")) or {}
        if isinstance(doc.get("data"), dict):
            return doc
    return None


def parity_samples(
    rec, src: _Source, opt: BuildOptions, tmp: Path
) -> tuple[np.ndarray, np.ndarray, str]:
    """Up to ``opt.samples`` real validation samples of the run, as raw model inputs: uint8
    patches (B,3,P,P) and IMU windows in physical units (B,D,C); and where they came from."""
    import torch

    cfg = _run_config(src, opt, rec.origin.mlflow_run_id, tmp)
    data = (cfg or {}).get("data") or {}
    class_path = data.get("class_path", "vinet_lightning.data.VINetDataModule")
    init = dict(data.get("init_args") or {})
    if opt.data:
        init["sources"] = list(opt.data)
    if not init and not opt.data:
        raise UserError(
            "the parity check needs real samples of the run's data: no training config found "
            "(neither in the registered version nor its MLflow run); pass --data LOGS (and "
            "--config the run's config_fit.yaml for its topics, sidecar and catalog)"
        )
    if "num_workers" in init:
        init["num_workers"] = 0
    mod, _, cls_name = class_path.rpartition(".")
    try:
        dm = getattr(importlib.import_module(mod), cls_name)(**init)
    except UserError:
        raise
    except Exception as exc:
        raise UserError(
            f"the run's datamodule {class_path} cannot be rebuilt here ({exc}); pass --data LOGS"
        ) from None
    try:
        dm.setup("validate")
        loader = dm.val_dataloader()
        batch = next(iter(loader), None)
        if batch is None or len(batch["label"]) == 0:
            loader = dm.test_dataloader()
            batch = next(iter(loader))
    except UserError as exc:
        raise UserError(f"parity samples: {exc} (pass --data LOGS of the run's data)") from None
    n = min(opt.samples, len(batch["label"]))
    image = batch["image"][:n]
    if image.dtype != torch.uint8:
        image = (image.float() * 255).round().clamp(0, 255).to(torch.uint8)
    mean = torch.tensor(rec.model.imu_mean, dtype=torch.float32)
    std = torch.tensor(rec.model.imu_std, dtype=torch.float32)
    imu = batch["imu"][:n].float() * std + mean  # back to physical units
    where = f"{n} validation samples of {init.get('sources', class_path)}"
    return image.contiguous().numpy(), imu.contiguous().numpy(), where


def _export_perception(model, image, imu, pdir: Path, opt: BuildOptions, say) -> dict[str, Any]:
    """Write each format and compare it with eager at batch 8 and batch 1 (the robot's), one
    tolerance; returns the parity figures and the formats' files."""
    import torch

    from vinet_lightning.deploy import export as ex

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


def _export_tensorrt(pdir: Path, exported: dict[str, Any], opt: BuildOptions, say) -> None:
    """``--formats tensorrt``: an FP16 engine from the ONNX file, checked against eager
    (:func:`check_tensorrt` refused the build before any slow work where it cannot be made)."""
    if "tensorrt" not in opt.formats:
        return
    from vinet_lightning.deploy import export as ex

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
    from vinet_lightning.deploy import export as ex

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
    from vinet_lightning.control.controller import TerrainController

    ctl = TerrainController.load(ctl_dir)  # checks the files against their manifest's sha256
    gp_meta = json.loads((ctl_dir / "manifest.json").read_text("utf-8")).get("gp_export") or {}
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
        import torch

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


def _need_controllers(card, src_dir: Path | None) -> list[str]:
    """The navigation classes the model selects, each with a controller in ``src_dir``."""
    need = card.controllers_needed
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


def _lean_controller(ctl_dir: Path, man: dict, opt: BuildOptions) -> dict[str, Any]:
    """The controller's manifest rewritten to the files shipped (:data:`CONTROLLER_FILES`, and
    with ``--gp-torchscript`` gp.pt re-exported from the safe-format GP: float32 mean, the
    variance as ``opt.gp_variance`` asks) and their sha256; the GP export's figures or {}."""
    from vinet_lightning.hashing import sha256_file

    files = list(CONTROLLER_FILES)
    figs: dict[str, Any] = {}
    man.pop("gp_export", None)
    if opt.gp_torchscript:
        from vinet_lightning.control.gp_export import export_torchscript
        from vinet_lightning.control.terrain_gp import TerrainGP

        figs = export_torchscript(
            TerrainGP.load(ctl_dir), ctl_dir / "gp.pt", _GP_VARIANCE[opt.gp_variance], opt.gp_rank
        )
        files.append("gp.pt")
        man["gp_export"] = figs
    files.sort()
    man.update(files=files, sha256={f: sha256_file(ctl_dir / f) for f in files})
    (ctl_dir / "manifest.json").write_text(json.dumps(man, indent=2) + "\n", "utf-8")
    return figs


def _compile_nmpc(dst: Path, need: list[str], opt: BuildOptions, say):
    """The controllers' NMPC compiled once (they share one problem structure) into
    ``<bundle>/nmpc/``; (its manifest entry, the loaded solver) or (None, None) with a note."""
    if not opt.compile_nmpc:
        return None, None
    from vinet_lightning.config import from_dict
    from vinet_lightning.control.nmpc import NMPCSettings
    from vinet_lightning.control.nmpc_compiled import (
        compile_solver,
        find_compiler,
        host_target,
        load_compiled,
    )

    settings = {
        t: from_dict(
            NMPCSettings,
            json.loads((dst / t / "nmpc.json").read_text("utf-8")),
            str(dst / t / "nmpc.json"),
        )
        for t in need
    }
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
    from vinet_lightning.hashing import sha256_file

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
    entry = {
        **cs.describe(),
        "library": "nmpc/" + cs.library.name,
        "source_sha256": source_sha256,
        "structure": list(next(iter(keys))),
        "controllers": list(need),
    }
    if not cs.target.startswith(host_target()):
        opt.notes.append(
            f"the compiled NMPC is for {cs.target}, this machine is "
            f"{host_target()}: checked on the target by `deploy verify`"
        )
        return entry, None
    return entry, load_compiled(cs.library)


def _copy_controllers(card, src_dir: Path | None, dst: Path, opt: BuildOptions, say):
    """Copy each navigation class's controller (the files the robot reads, checked against
    their manifest's sha256 first; gp.pt only on request), compile the NMPC, then check
    everything there. (figures per class, compiled-NMPC entry)."""
    from vinet_lightning.control.controller import verify_files

    need = _need_controllers(card, src_dir)
    figures = {}
    for t in need:
        man = json.loads((src_dir / t / "manifest.json").read_text("utf-8"))
        try:
            verify_files(src_dir / t, man)
        except UserError as exc:
            raise UserError(f"controller {t}: {exc}") from None
        lacking = [f for f in CONTROLLER_FILES if f not in man.get("files", [])]
        if lacking:
            raise UserError(
                f"{src_dir / t / 'manifest.json'}: lists no {', '.join(lacking)}; "
                "refit the controllers with nav fit"
            )
        (dst / t).mkdir(parents=True)
        for f in CONTROLLER_FILES:
            shutil.copy2(src_dir / t / f, dst / t / f)
        gp_figs = _lean_controller(dst / t, man, opt)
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


def _scheduler(card, opt: BuildOptions) -> dict[str, Any]:
    from vinet_lightning.control.settings import load_scheduler_settings

    s = load_scheduler_settings()
    need = card.controllers_needed
    fallback = opt.fallback or s.fallback or need[0]  # null in conf: the first controller (p0)
    if fallback not in need:
        if opt.fallback:
            raise UserError(
                f"--fallback {opt.fallback}: not one of the controllers {', '.join(need)}"
            )
        opt.notes.append(
            f"scheduler fallback {s.fallback!r} (conf/control/scheduler.yaml) is "
            f"not a controller of this model; using {need[0]!r}"
        )
        fallback = need[0]
    return {**dataclasses.asdict(s), "fallback": fallback}


def _producer() -> dict[str, str]:
    import casadi
    import torch

    import vinet_lightning

    return {
        "python": platform.python_version(),
        "torch": torch.__version__,
        "casadi": casadi.__version__,
        "numpy": np.__version__,
        "vinet_lightning": vinet_lightning.__version__,
    }


def build_bundle(opt: BuildOptions, say: Callable[[str], None] = print) -> Path:
    """Build, check and write the bundle (directory + tar.gz under ``opt.out``); its path."""
    import torch

    from vinet_lightning.atomic import atomic_path, check_overwrite
    from vinet_lightning.lit.checkpoint import load_vinet_checkpoint
    from vinet_lightning.models.raw_input import RawInputVINet
    from vinet_lightning.registry.model_record import read_model_checkpoint

    t0 = time.perf_counter()
    if opt.device.startswith("cuda") and not torch.cuda.is_available():
        raise UserError(f"--device {opt.device}: no CUDA device here")
    with tempfile.TemporaryDirectory(prefix="vinet-deploy-") as td:
        tmp = Path(td)
        src = _resolve_source(opt, tmp)
        rec = read_model_checkpoint(src.ckpt)
        card = rec.model
        name = f"{src.name}-v{src.version}" if src.version else src.name
        out = Path(opt.out) / name
        tarball = out.with_name(out.name + ".tar.gz")
        check_overwrite(out, opt.force)
        check_overwrite(tarball, opt.force)
        say(
            f"model {name}: classes {', '.join(card.class_names)} (catalog "
            f"{card.catalog.get('name')})"
        )
        _need_controllers(card, src.controllers)  # before any slow work
        check_tensorrt(opt)
        if opt.sign:
            from vinet_lightning.deploy.signing import check_private_key

            check_private_key(opt.sign)
        module = load_vinet_checkpoint(src.ckpt, "checkpoint")[0]
        spec = _perception_spec(module, src.ckpt, say)
        model = RawInputVINet(module.net, spec.imu_mean, spec.imu_std).eval().to(opt.device)
        if opt.half:
            model = model.half()
        image, imu, where = parity_samples(rec, src, opt, tmp)
        say(f"parity inputs: {where}")
        with atomic_path(out) as b:
            (b / "perception").mkdir(parents=True)
            exported = _export_perception(model, image, imu, b / "perception", opt, say)
            _export_tensorrt(b / "perception", exported, opt, say)
            ctl_figures, nmpc_compiled = _copy_controllers(
                card, src.controllers, b / "controllers", opt, say
            )
            net = card.net
            manifest = {
                "schema": SCHEMA,
                "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "model": {
                    "name": src.name,
                    "version": src.version,
                    "run_id": src.run_id or rec.origin.mlflow_run_id,
                    "aliases": src.aliases,
                    "checkpoint_sha256": rec.origin.checkpoint_sha256,
                    "net": net,
                },
                "catalog": card.catalog,
                "class_names": list(card.class_names),
                "label_map": card.label_map,
                "navigation": {c: card.navigation_class(c) for c in card.class_names},
                "topics": spec.preprocessing.get("topics"),
                "rates": {
                    "imu_hz": spec.imu_rate_hz,
                    "control_hz": round(1.0 / _first_ts(b / "controllers"), 6),
                },
                "preprocessing": spec.preprocessing,
                "perception": spec.to_dict(),
                "pairing": {
                    "trained": spec.pairing,
                    "run_time": "same_time",
                    "note": spec.skew_note("same_time"),
                },
                "inputs": spec.input_layout(),
                "output": "class probabilities (B, n), float32, in class_names order",
                "normalization": {
                    "imu_mean": list(spec.imu_mean),
                    "imu_std": list(spec.imu_std),
                    "imu_channels": spec.imu_channels,
                    "inside_model": True,
                },
                "scheduler": _scheduler(card, opt),
                "controllers": {t: f"controllers/{t}" for t in card.controllers_needed},
                "controller_checks": ctl_figures,
                "nmpc_compiled": nmpc_compiled,
                "device": opt.device,
                "dtype": "float16" if opt.half else "float32",
                "formats": exported["formats"],
                "parity": {**exported["parity"], "inputs": where},
                "producer": _producer(),
                "min_torch": MIN_TORCH,
                "notes": list(opt.notes) + [n for n in [spec.skew_note("same_time")] if n],
            }
            manifest["files"] = hash_tree(b)
            write_manifest(b, manifest)  # canonical: any later edit of a field changes its hash
            write_sums(b)
            if opt.sign:
                from vinet_lightning.deploy.signing import sign_bundle

                say(f"signed SHA256SUMS with key {sign_bundle(b, opt.sign)}")
            from vinet_lightning.deploy.bundle import load_bundle

            load_bundle(b)  # the bundle as the robot will read it, before it is published
        make_tarball(out, tarball)
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    say(
        f"bundle {out} ({size / 1e6:.1f} MB) and {tarball.name} in {time.perf_counter() - t0:.1f} s"
    )
    for n in opt.notes:
        say(f"note: {n}")
    return out


def _perception_spec(module, ckpt: Path, say: Callable[[str], None]):
    """The checkpoint's PerceptionSpec (a bundle needs one); says when the training's pairing
    is not the robot's (``same_time``)."""
    from vinet_lightning.artifacts.model import require_description

    spec = require_description(getattr(module, "spec", None), f"checkpoint {ckpt}")
    if spec.synthetic:
        raise UserError(
            f"checkpoint {ckpt}: trained on synthetic tensors, which no robot can compute; a "
            "robot bundle needs the preprocessing it was trained with: retrain it with "
            "vinet_lightning.data.VINetDataModule"
        )
    note = spec.skew_note("same_time")
    if note:
        say(f"note: {note}")
    return spec


def _first_ts(ctl_root: Path) -> float:
    for d in sorted(ctl_root.iterdir()):
        return float(json.loads((d / "nmpc.json").read_text("utf-8"))["ts"])
    raise BundleError(f"{ctl_root}: no controller")
