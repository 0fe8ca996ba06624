"""The bundle manifest (``manifest.json``), typed: one writer (:meth:`BundleManifest.to_dict`,
written canonically by :func:`~vinet_lightning.artifacts.integrity.write_manifest`) and one
reader (:meth:`BundleManifest.from_dict`), used by deploy, verify, the registry and the runtime.

``vinet_bundle/2`` (:data:`SCHEMA`) carries the model description once (``description``: classes,
channels, window, rates, pairing, normalisation, catalog, label map, calibration) beside what
only the bundle knows: which version it was built from, the controllers and their checks, the
scheduler, the formats and their parity, the producer's versions and the sha256 of every file.
``vinet_bundle/1`` (bundles built before it) wrote the description under ``perception`` and
copied nine of its values again (``class_names``, ``catalog``, ``label_map``, ``topics``,
``rates.imu_hz``, ``preprocessing``, ``pairing``, ``inputs``, ``normalization``): it is migrated
on read (its files and checksums stay as they are). Any other schema is refused naming it.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vinet_lightning.artifacts.integrity import BundleError, write_manifest
from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.config import from_dict
from vinet_lightning.errors import ConfigError

__all__ = [
    "RUN_TIME_PAIRING",
    "SCHEMA",
    "SCHEMAS_READ",
    "BundleManifest",
    "CompiledNMPC",
    "ModelRef",
]

SCHEMA = "vinet_bundle/2"
SCHEMA_1 = "vinet_bundle/1"
SCHEMAS_READ = (SCHEMA, SCHEMA_1)
#: how the robot pairs a frame with its IMU window (the window ending at the frame)
RUN_TIME_PAIRING = "same_time"
_REBUILD = "rebuild the bundle with `python -m vinet_lightning.deploy`"


@dataclass(frozen=True)
class ModelRef:
    """The registered version (or checkpoint) the bundle was built from."""

    name: str
    version: str | None = None
    run_id: str | None = None
    aliases: tuple[str, ...] = ()
    checkpoint_sha256: str = ""


@dataclass(frozen=True)
class CompiledNMPC:
    """The controllers' NMPC compiled for a target (``nmpc/*.so``)."""

    library: str  # bundle-relative path of the shared library
    target: str  # the machine it runs on (``host_target()`` of the build)
    structure: tuple[Any, ...]  # the problem structure it was generated for
    controllers: tuple[str, ...]  # the controllers that share it
    qpsol: str = ""
    source_sha256: str = ""
    details: dict[str, Any] = field(default_factory=dict)  # compiler, flags, ...

    def to_dict(self) -> dict[str, Any]:
        out = {k: v for k, v in dataclasses.asdict(self).items() if k != "details"}
        return {**self.details, **out, "structure": list(self.structure)}

    @classmethod
    def from_dict(cls, doc: dict[str, Any], where: str) -> CompiledNMPC:
        names = [f.name for f in dataclasses.fields(cls) if f.name != "details"]
        typed = {k: doc[k] for k in names if k in doc}
        rest = {k: v for k, v in doc.items() if k not in names}
        return dataclasses.replace(from_dict(cls, typed, where), details=rest)


@dataclass(frozen=True)
class BundleManifest:
    """A robot bundle's ``manifest.json``."""

    model: ModelRef
    description: ModelDescription
    navigation: dict[str, str]  # perception class -> controller
    controllers: dict[str, str]  # controller -> its bundle-relative folder
    scheduler: dict[str, Any]  # SchedulerSettings' fields
    control_hz: float
    formats: dict[str, str]  # format -> bundle-relative file (torchscript always)
    parity: dict[str, Any]  # per format its figures; samples, tolerance, dtype, inputs
    files: dict[str, str] = field(default_factory=dict)  # every other file -> sha256
    controller_checks: dict[str, dict[str, Any]] = field(default_factory=dict)
    nmpc_compiled: CompiledNMPC | None = None
    device: str = "cpu"
    dtype: str = "float32"
    producer: dict[str, str] = field(default_factory=dict)
    min_torch: str = "0"
    notes: tuple[str, ...] = ()
    created: str = ""
    schema: str = SCHEMA

    # -- what the description already says ----------------------------------------------
    @property
    def class_names(self) -> list[str]:
        """The perception model's classes, in output order."""
        return list(self.description.class_names)

    @property
    def pairing_note(self) -> str | None:
        """Said when the training paired frames and windows otherwise than the robot can."""
        return self.description.skew_note(RUN_TIME_PAIRING)

    # -- storage --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data (the manifest the build writes)."""
        doc = {
            "schema": self.schema,
            "created": self.created,
            "model": {**dataclasses.asdict(self.model), "aliases": list(self.model.aliases)},
            "description": self.description.to_dict(),
            "navigation": dict(self.navigation),
            "controllers": dict(self.controllers),
            "scheduler": dict(self.scheduler),
            "control_hz": self.control_hz,
            "controller_checks": dict(self.controller_checks),
            "nmpc_compiled": None if self.nmpc_compiled is None else self.nmpc_compiled.to_dict(),
            "device": self.device,
            "dtype": self.dtype,
            "formats": dict(self.formats),
            "parity": dict(self.parity),
            "producer": dict(self.producer),
            "min_torch": self.min_torch,
            "notes": list(self.notes),
            "files": dict(self.files),
        }
        return json.loads(json.dumps(doc, allow_nan=False))  # plain JSON data: lists, no tuples

    def write(self, root: Path) -> Path:
        """``root/manifest.json`` in canonical form (with the sha256 of every other file)."""
        return write_manifest(root, self.to_dict())

    @classmethod
    def from_dict(cls, doc: Any, where: str) -> BundleManifest:
        """The manifest of this schema or a known older one (migrated); BundleError naming
        ``where`` and the field, or the schema found and the schemas this code reads."""
        schema = doc.get("schema") if isinstance(doc, dict) else None
        if schema == SCHEMA_1:
            doc = _migrate_1(doc, where)
        elif schema != SCHEMA:
            raise BundleError(
                f"{where}: unknown schema {schema!r}; this vinet_lightning reads "
                f"{', '.join(map(repr, SCHEMAS_READ))} (build the bundle with the same version, "
                "or update vinet_lightning on the robot)"
            )
        try:
            return cls._typed(doc, where)
        except ConfigError as exc:
            raise BundleError(f"{exc}; {_REBUILD}") from None

    @classmethod
    def _typed(cls, doc: dict[str, Any], where: str) -> BundleManifest:
        for key in ("model", "description", "navigation", "controllers", "formats"):
            if not isinstance(doc.get(key), dict):
                raise ConfigError(f"{where}: no `{key}`")
        if "torchscript" not in doc["formats"]:
            raise ConfigError(f"{where}: formats: no torchscript model")
        files = doc.get("files")
        if not isinstance(files, dict) or not files:
            raise ConfigError(f"{where}: no `files` with their sha256")
        compiled = doc.get("nmpc_compiled")
        plain = {
            k: v
            for k, v in doc.items()
            if k not in ("model", "description", "nmpc_compiled", "schema")
        }
        head = from_dict(_Plain, plain, where)
        return cls(
            model=from_dict(ModelRef, doc["model"], f"{where}: model"),
            description=ModelDescription.from_dict(doc["description"], f"{where}: description"),
            nmpc_compiled=(
                CompiledNMPC.from_dict(compiled, f"{where}: nmpc_compiled") if compiled else None
            ),
            **{f.name: getattr(head, f.name) for f in dataclasses.fields(_Plain)},
        )


@dataclass(frozen=True)
class _Plain:
    """The manifest's fields that need no reader of their own (checked by ``from_dict``)."""

    navigation: dict[str, str]
    controllers: dict[str, str]
    scheduler: dict[str, Any]
    control_hz: float
    formats: dict[str, str]
    parity: dict[str, Any]
    files: dict[str, str]
    controller_checks: dict[str, dict[str, Any]] = field(default_factory=dict)
    device: str = "cpu"
    dtype: str = "float32"
    producer: dict[str, str] = field(default_factory=dict)
    min_torch: str = "0"
    notes: tuple[str, ...] = ()
    created: str = ""


#: vinet_bundle/1's copies of the description's values (dropped on migration)
_V1_COPIES = (
    "catalog",
    "class_names",
    "label_map",
    "topics",
    "rates",
    "preprocessing",
    "perception",
    "pairing",
    "inputs",
    "normalization",
    "output",
)


def _migrate_1(doc: dict[str, Any], where: str) -> dict[str, Any]:
    """A ``vinet_bundle/1`` manifest in the ``vinet_bundle/2`` form."""
    if not isinstance(doc.get("perception"), dict):
        raise BundleError(
            f"{where}: a vinet_bundle/1 manifest without `perception` (the model description: "
            f"built before the runtime read it); {_REBUILD}"
        )
    model = dict(doc.get("model") or {})
    model.pop("net", None)  # the description's own net settings
    out = {k: v for k, v in doc.items() if k not in _V1_COPIES}
    out.update(
        schema=SCHEMA,
        model=model,
        description=doc["perception"],
        control_hz=(doc.get("rates") or {}).get("control_hz"),
    )
    return out
