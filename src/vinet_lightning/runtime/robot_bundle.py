"""A robot bundle opened for the runtime: checked files, settings, controllers, perception."""

from __future__ import annotations

import dataclasses
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

from vinet_lightning.artifacts.bundle import Bundle, BundleError, load_bundle
from vinet_lightning.artifacts.manifest import RUN_TIME_PAIRING, BundleManifest, CompiledNMPC
from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.control.controller import TerrainController
from vinet_lightning.control.nmpc_compiled import host_target, load_compiled
from vinet_lightning.control.scheduler import SchedulerSettings
from vinet_lightning.errors import UserError
from vinet_lightning.perception.backends import warn_once
from vinet_lightning.preprocess.code_digest import code_digest
from vinet_lightning.preprocess.settings import PrepConfig, prep_config_from_resolved

__all__ = ["RobotBundle", "open_bundle"]


@dataclass
class RobotBundle:
    """What the loop needs from a bundle, read and checked once at start."""

    bundle: Bundle
    prep: PrepConfig  # the training's preprocessing (causal filter), same_time pairing
    class_names: list[str]
    navigation: dict[str, str]  # perception class -> controller
    controllers: dict[str, TerrainController]
    scheduler: SchedulerSettings
    control_hz: float
    imu_channels: int
    notes: list[str]
    spec: ModelDescription  # the manifest's ``description``: what the model expects

    @property
    def manifest(self) -> BundleManifest:
        """The bundle's manifest."""
        return self.bundle.manifest

    @property
    def pwm_fields(self) -> int:
        """Actuation channels after the 6 IMU channels in the model's window."""
        return self.imu_channels - 6

    @property
    def model_path(self) -> Path:
        """The TorchScript perception model."""
        return self.bundle.path(self.manifest.formats["torchscript"])


def open_bundle(
    path: str | os.PathLike[str],
    require_signature: str | os.PathLike[str] | None = None,
    compiled_nmpc: bool = True,
) -> RobotBundle:
    """Check the bundle (SHA256SUMS over the canonical manifest and every file, no file missing
    or added, schema, no pickle: :func:`load_bundle`, which names the file that fails; the
    signature by ``require_signature``'s public key when given) and read what the loop needs.
    ``compiled_nmpc``: solve with the bundle's compiled NMPC where it loads (runtime setting
    ``nmpc_solver: compiled``, the default); False: the portable solver only. BundleError/UserError
    when unusable."""
    b = load_bundle(path, public_key=require_signature)  # the typed manifest, migrated
    man, root = b.manifest, b.root
    where = f"{root / 'manifest.json'}"
    spec = man.description  # the one contract: channels, window, pairing, code digest
    notes: list[str] = []
    prep = prep_config_from_resolved(spec.preprocessing, f"{where}: description.preprocessing")
    if prep.imu_filter != "causal":
        notes.append(
            f"the model was trained on zero-phase filtered IMU ({prep.imu_filter}); the robot can "
            "only filter causally, so its windows differ from the training's (retrain with "
            "imu_filter: causal)"
        )
        warnings.warn(notes[-1], stacklevel=2)
        prep = dataclasses.replace(prep, imu_filter="causal")
    prep = dataclasses.replace(
        prep, pairing=dataclasses.replace(prep.pairing, mode=RUN_TIME_PAIRING)
    )
    skew = man.pairing_note
    if skew:  # the robot computes only same_time: said at start (notes) and warned once
        notes.append(skew)
        warn_once(f"{root}: {skew}")
    code_note = spec.code_note(code_digest())
    if code_note:
        notes.append(code_note)
    if spec.modality == "imu":
        notes.append(
            "an IMU-only model: the loop still predicts at camera frames (a frame "
            "triggers each prediction), so the robot needs its camera running"
        )
    classes = man.class_names
    nav = dict(man.navigation)
    dirs = dict(man.controllers)
    missing = sorted({nav.get(c, c) for c in classes} - set(dirs))
    if missing:
        raise BundleError(
            f"{where}: navigation names controllers "
            f"{', '.join(missing)} that the bundle does not hold"
        )
    try:
        controllers = {t: TerrainController.load(root / d) for t, d in dirs.items()}
    except UserError as exc:
        raise BundleError(f"{root}: {exc}") from None
    if compiled_nmpc:
        _use_compiled_nmpc(man.nmpc_compiled, root, controllers, notes)
    elif man.nmpc_compiled is not None:
        notes.append(
            "NMPC: the portable solver (runtime setting nmpc_solver: portable); the bundle's "
            "compiled one is not used"
        )
    sched = dict(man.scheduler)
    fields = {f.name for f in dataclasses.fields(SchedulerSettings)}
    scheduler = SchedulerSettings(**{k: v for k, v in sched.items() if k in fields})
    if scheduler.fallback not in controllers:
        raise BundleError(
            f"{where}: scheduler.fallback {scheduler.fallback!r} "
            f"is not one of its controllers {', '.join(controllers)}"
        )
    control_hz = float(man.control_hz)
    return RobotBundle(
        b, prep, classes, nav, controllers, scheduler, control_hz, spec.imu_channels, notes, spec
    )


def _use_compiled_nmpc(
    entry: CompiledNMPC | None, root: Path, controllers: dict, notes: list[str]
) -> None:
    """Switch the controllers to the bundle's compiled NMPC where it loads on this machine;
    otherwise they keep the portable solver, with a note saying why."""
    if not entry:
        return
    if not entry.target.startswith(host_target()):
        notes.append(
            f"the compiled NMPC is for {entry.target}, this machine is "
            f"{host_target()}: using the portable solver"
        )
        return
    try:
        solver = load_compiled(root / entry.library)
    except UserError as exc:
        notes.append(f"{exc}; using the portable solver")
        return
    structure = list(entry.structure)
    for t in entry.controllers:
        nmpc = controllers[t].nmpc
        if list(nmpc.settings.structure_key()) == structure:
            nmpc.use_compiled(solver)
    notes.append(
        f"NMPC: the compiled solver ({entry.qpsol}, {entry.target}); a step it "
        "does not converge on is solved by the portable one (event count nmpc_compiled_fallback)"
    )
