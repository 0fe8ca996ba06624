"""Build the robot bundle from a registered model version (or a checkpoint and controllers).

Every format is checked before the bundle exists: TorchScript, ``.pt2`` and ONNX against eager
PyTorch on real samples of the run's logs (fp32: max abs difference ≤ ``FP32_TOL``; fp16 is
reported; :mod:`.perception_export`, samples from :mod:`.parity`), each GP's TorchScript against
the fitted GP, and each reloaded NMPC against the in-memory one on a stored problem
(:mod:`.controllers`). Any failure stops the build with the difference shown, and nothing
finished-looking is left (the bundle directory and its tar.gz are written atomically). The
model comes from its checkpoint and description alone: no datamodule is rebuilt.
"""

from __future__ import annotations

import dataclasses
import platform
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi
import numpy as np
import torch

import vinet_lightning
from vinet_lightning.artifacts.bundle import hash_tree, load_bundle, make_tarball
from vinet_lightning.artifacts.integrity import write_sums
from vinet_lightning.artifacts.manifest import RUN_TIME_PAIRING, BundleManifest, ModelRef
from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.artifacts.signing import check_private_key, sign_bundle
from vinet_lightning.atomic import atomic_path, check_overwrite
from vinet_lightning.control.settings import load_scheduler_settings
from vinet_lightning.deploy.controllers import control_hz, copy_controllers, need_controllers
from vinet_lightning.deploy.options import BuildOptions
from vinet_lightning.deploy.parity import parity_samples, run_config, run_sources
from vinet_lightning.deploy.perception_export import (
    check_tensorrt,
    export_perception,
    export_tensorrt,
)
from vinet_lightning.errors import UserError
from vinet_lightning.lit.checkpoint import load_vinet_checkpoint
from vinet_lightning.models.raw_input import RawInputVINet
from vinet_lightning.registry.model_record import read_model_checkpoint
from vinet_lightning.registry.versions import fetch_version

__all__ = ["MIN_TORCH", "build_bundle"]

#: the oldest torch this bundle's files are meant to load with: the package's floor
#: (pyproject ``torch>=2.4``); `verify` refuses an older one. Not verified on older torch here.
MIN_TORCH = "2.4"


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
    ref = opt.model or f"{opt.name}/{opt.version}"
    fv = fetch_version(ref, tmp / "version", tracking_uri=opt.tracking_uri)
    configs = sorted((fv.root / "artifacts" / "config").glob("config*.y*ml"))
    if opt.config:
        configs = [Path(opt.config)]
    ctl = Path(opt.controllers) if opt.controllers else fv.controllers
    return _Source(fv.checkpoint, ctl, configs, fv.name, fv.version, fv.run_id, fv.aliases)


def _scheduler(model: ModelDescription, opt: BuildOptions) -> dict[str, Any]:
    s = load_scheduler_settings()
    need = model.controllers_needed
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
    return {
        "python": platform.python_version(),
        "torch": torch.__version__,
        "casadi": casadi.__version__,
        "numpy": np.__version__,
        "vinet_lightning": vinet_lightning.__version__,
    }


def build_bundle(opt: BuildOptions, say: Callable[[str], None] = print) -> Path:
    """Build, check and write the bundle (directory + tar.gz under ``opt.out``); its path."""
    t0 = time.perf_counter()
    if opt.device.startswith("cuda") and not torch.cuda.is_available():
        raise UserError(f"--device {opt.device}: no CUDA device here")
    with tempfile.TemporaryDirectory(prefix="vinet-deploy-") as td:
        tmp = Path(td)
        src = _resolve_source(opt, tmp)
        rec = read_model_checkpoint(src.ckpt)
        desc = _robot_description(rec.model, src.ckpt, say)
        name = f"{src.name}-v{src.version}" if src.version else src.name
        out = Path(opt.out) / name
        tarball = out.with_name(out.name + ".tar.gz")
        check_overwrite(out, opt.force)
        check_overwrite(tarball, opt.force)
        say(
            f"model {name}: classes {', '.join(desc.class_names)} (catalog "
            f"{desc.catalog.get('name')})"
        )
        need_controllers(desc, src.controllers)  # before any slow work
        check_tensorrt(opt)
        if opt.sign:
            check_private_key(opt.sign)
        module = load_vinet_checkpoint(src.ckpt, "checkpoint")[0]
        model = RawInputVINet(module.net, desc.imu_mean, desc.imu_std).eval().to(opt.device)
        if opt.half:
            model = model.half()
        if opt.data:
            sources = list(opt.data)
        else:
            cfg = run_config(
                src.configs, rec.origin.mlflow_run_id, opt.tracking_uri, tmp, opt.notes
            )
            sources = run_sources(cfg)
        image, imu, where = parity_samples(desc, sources, opt.samples)
        say(f"parity inputs: {where}")
        with atomic_path(out) as b:
            (b / "perception").mkdir(parents=True)
            exported = export_perception(model, image, imu, b / "perception", opt, say)
            export_tensorrt(b / "perception", exported, opt, say)
            ctl_figures, nmpc_compiled = copy_controllers(
                desc, src.controllers, b / "controllers", opt, say
            )
            manifest = BundleManifest(
                created=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                model=ModelRef(
                    name=src.name,
                    version=src.version,
                    run_id=src.run_id or rec.origin.mlflow_run_id,
                    aliases=tuple(src.aliases),
                    checkpoint_sha256=rec.origin.checkpoint_sha256,
                ),
                description=desc,
                navigation={c: desc.navigation_class(c) for c in desc.class_names},
                controllers={t: f"controllers/{t}" for t in desc.controllers_needed},
                scheduler=_scheduler(desc, opt),
                control_hz=control_hz(b / "controllers"),
                controller_checks=ctl_figures,
                nmpc_compiled=nmpc_compiled,
                device=opt.device,
                dtype="float16" if opt.half else "float32",
                formats=exported["formats"],
                parity={**exported["parity"], "inputs": where},
                producer=_producer(),
                min_torch=MIN_TORCH,
                notes=(*opt.notes, *[n for n in [desc.skew_note(RUN_TIME_PAIRING)] if n]),
                files=hash_tree(b),
            )
            manifest.write(b)  # canonical: any later edit of a field changes its hash
            write_sums(b)
            if opt.sign:
                say(f"signed SHA256SUMS with key {sign_bundle(b, opt.sign)}")
            load_bundle(b)  # the bundle as the robot will read it, before it is published
        make_tarball(out, tarball)
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    say(
        f"bundle {out} ({size / 1e6:.1f} MB) and {tarball.name} in {time.perf_counter() - t0:.1f} s"
    )
    for n in opt.notes:
        say(f"note: {n}")
    return out


def _robot_description(desc: ModelDescription, ckpt: Path, say) -> ModelDescription:
    """The checkpoint's model description, if a robot can compute its inputs; says when the
    training's pairing is not the robot's (``same_time``)."""
    if desc.synthetic:
        raise UserError(
            f"checkpoint {ckpt}: trained on synthetic tensors, which no robot can compute; a "
            "robot bundle needs the preprocessing it was trained with: retrain it with "
            "vinet_lightning.data.VINetDataModule"
        )
    note = desc.skew_note(RUN_TIME_PAIRING)
    if note:
        say(f"note: {note}")
    return desc
