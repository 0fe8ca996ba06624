"""ModelDescription: what a trained VINet is and expects, typed, in one place.

Built once at ``fit`` (:func:`describe_model` from the network and the datamodule's saved state)
and stored once, identically, in the checkpoint (``vinet.spec``), the registered model version
(``spec.json``) and the robot bundle's manifest (``perception``); read back everywhere with
:meth:`ModelDescription.from_dict` (errors name the field; the older ``vinet_perception_spec/1``
is migrated on read, an unknown format refused). The IMU window D, the channels (their order and
units), the patch size, the rate, the filter and the pairing are the preprocessing's: the
network's copies are checked against it when the description is built, so a model, a checkpoint
and a bundle cannot disagree about them. What is not the model's (which checkpoint, which run,
which data) is :class:`~vinet_lightning.artifacts.origin.ModelOrigin`, beside it.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from typing import Any

from vinet_lightning.config import from_dict
from vinet_lightning.errors import ConfigError, UserError

__all__ = [
    "IMU_CHANNELS",
    "MODEL_FORMAT",
    "MODEL_FORMATS_READ",
    "Calibration",
    "Channel",
    "ModelDescription",
    "describe_model",
    "imu_channels_of",
    "require_description",
    "synthetic_preprocessing",
]

MODEL_FORMAT = "vinet_model/2"
#: the first format (no calibration): checkpoints, registry versions and bundles written before
#: ``vinet_model/2`` carry it; read as an uncalibrated model
_SPEC_FORMAT_1 = "vinet_perception_spec/1"
#: every format this code reads, newest first
MODEL_FORMATS_READ = (MODEL_FORMAT, _SPEC_FORMAT_1)


@dataclass(frozen=True)
class Channel:
    """One channel of the IMU (+ actuation) window: its name, unit and where it comes from."""

    name: str
    unit: str
    source: str


#: the six IMU channels, in the cache's order (specific force, then angular rate)
IMU_CHANNELS = (
    ("ax", "m/s^2"),
    ("ay", "m/s^2"),
    ("az", "m/s^2"),
    ("wx", "rad/s"),
    ("wy", "rad/s"),
    ("wz", "rad/s"),
)


def imu_channels_of(prep: dict[str, Any], count: int) -> tuple[Channel, ...]:
    """The first ``count`` channels of the window the preprocessing ``prep`` (resolved settings)
    builds: 6 IMU channels in base_link (or the IMU's own axes without rotation), then the topic
    map's actuation fields in order (e.g. BorealTC's wheel velocities and motor currents)."""
    topics = prep.get("topics") or {}
    frame = topics.get("base_frame", "base_link") if prep.get("rotate_imu_to_base", True) else None
    imu_src = f"{topics.get('imu', '/imu')} in {frame or 'the IMU frame'}"
    out = [Channel(n, u, imu_src) for n, u in IMU_CHANNELS]
    pwm_topic = topics.get("pwm") or "/cmd_pwm"
    for f in topics.get("pwm_fields") or ("left", "right"):
        out.append(Channel(f"{pwm_topic}.{f}", "as logged (held)", pwm_topic))
    if count > len(out):
        raise ConfigError(
            f"imu_channels: {count} channels, but the preprocessing's topic map gives only "
            f"{len(out)} (6 IMU + pwm_fields {list(topics.get('pwm_fields') or [])})"
        )
    return tuple(out[:count])


@dataclass(frozen=True)
class Calibration:
    """How the model's class probabilities are calibrated: ``softmax(logits / temperature)``.

    The default is an uncalibrated model (temperature 1.0, ``method`` ``none``); a fitted
    temperature names its method (e.g. ``temperature_scaling``) and the data it was fitted on.
    """

    temperature: float = 1.0
    method: str = "none"
    fitted_on: str = ""

    def __post_init__(self) -> None:
        if not float(self.temperature) > 0:  # also refuses NaN
            raise ConfigError(
                f"temperature: {self.temperature!r}, must be > 0 (1.0 = uncalibrated)"
            )


@dataclass(frozen=True)
class ModelDescription:
    """The contract between a trained VINet and whoever feeds it (pyfunc, nav, the robot).

    Fields:
        net: the network's settings (``VINetConfig`` fields; ``pretrained`` always ``off``).
        preprocessing: the resolved preprocessing settings (``PrepConfig.resolved()``: topic
            map, IMU rate, window D, filter, rotation, patch geometry, pairing, code digest).
        channels: the IMU window's channels, in order, with units.
        class_names: the network's outputs, in order.
        terrain_names: the semantic terrains of the data (test confusion rows).
        catalog: the terrain catalog (known / unknown / nav-only terrains).
        label_map: semantic terrain -> navigation class (unknown terrains included).
        imu_mean, imu_std: train-split normalisation of each channel (applied inside the model).
        code_digest: digest of the code that made the training samples.
        calibration: temperature scaling of the probabilities (default: uncalibrated).
        format: the description's schema version (:data:`MODEL_FORMAT`).
    """

    net: dict[str, Any]
    preprocessing: dict[str, Any]
    channels: tuple[Channel, ...]
    class_names: tuple[str, ...]
    imu_mean: tuple[float, ...]
    imu_std: tuple[float, ...]
    terrain_names: tuple[str, ...] = ()
    catalog: dict[str, Any] = field(default_factory=dict)
    label_map: dict[str, str] = field(default_factory=dict)
    code_digest: str = ""
    calibration: Calibration = field(default_factory=Calibration)
    format: str = MODEL_FORMAT

    def __post_init__(self) -> None:
        if self.format != MODEL_FORMAT:
            raise ConfigError(_format_error(self.format))
        for key in ("window", "imu_rate_hz", "patch", "pairing", "imu_filter"):
            if key not in self.preprocessing:
                raise ConfigError(f"preprocessing: missing {key!r}")
        n = len(self.channels)
        if len(self.imu_mean) != n or len(self.imu_std) != n:
            raise ConfigError(
                f"imu_mean/imu_std: {len(self.imu_mean)}/{len(self.imu_std)} values for {n} "
                "channels"
            )
        if any(s <= 0 for s in self.imu_std):
            raise ConfigError("imu_std: every channel's standard deviation must be > 0")
        if int(self.net.get("num_classes", len(self.class_names))) != len(self.class_names):
            raise ConfigError(
                f"class_names: {len(self.class_names)} names for a network of "
                f"{self.net.get('num_classes')} outputs"
            )
        # the network's own copies of the preprocessing's values (one value, one place)
        net_of = {"window": self.window, "patch_size": self.patch_px, "imu_dims": n}
        if self.net.get("modality") == "image":
            net_of.pop("imu_dims")
        for key, want in net_of.items():
            have = self.net.get(key)
            if have is not None and int(have) != want:
                raise ConfigError(
                    f"net.{key}: {have}, but the preprocessing gives {want}; the network must "
                    "be built from the preprocessing (retrain)"
                )

    # -- derived values --------------------------------------------------------------------
    @property
    def window(self) -> int:
        """D: IMU samples per window."""
        return int(self.preprocessing["window"])

    @property
    def imu_rate_hz(self) -> float:
        """The rate the IMU is resampled to."""
        return float(self.preprocessing["imu_rate_hz"])

    @property
    def imu_channels(self) -> int:
        """C: channels of the IMU window."""
        return len(self.channels)

    @property
    def patch_px(self) -> int:
        """Side of the square uint8 RGB patch."""
        return int(self.preprocessing["patch"]["size_px"])

    @property
    def pairing(self) -> str:
        """How training paired a frame with its IMU window (``nearest`` or ``same_time``)."""
        return str(self.preprocessing["pairing"]["mode"])

    @property
    def synthetic(self) -> bool:
        """Trained on synthetic tensors: no preprocessing a robot could reproduce."""
        return bool(self.preprocessing.get("synthetic", False))

    @property
    def modality(self) -> str:
        """``both``, ``image`` or ``imu``."""
        return str(self.net.get("modality", "both"))

    # -- navigation ------------------------------------------------------------------------
    def navigation_class(self, cls: str) -> str:
        """The controller that class ``cls`` selects: itself when it is a known terrain (a
        navigation class), else its navigation label (a ``cls11`` model's unknown terrains)."""
        if cls in self.catalog.get("known", ()):
            return cls
        return self.label_map.get(cls, cls)

    @property
    def controllers_needed(self) -> list[str]:
        """Navigation classes the model can select, in class order, each once."""
        out: list[str] = []
        for c in self.class_names:
            nav = self.navigation_class(c)
            if nav not in out:
                out.append(nav)
        return out

    def input_layout(self) -> dict[str, Any]:
        """The model's inputs as the bundle manifest describes them."""
        chans = ", ".join(f"{c.name} ({c.unit})" for c in self.channels)
        return {
            "image": {
                "dtype": "uint8",
                "shape": [-1, 3, self.patch_px, self.patch_px],
                "layout": "RGB, 0..255 (converted and normalised inside)",
            },
            "imu": {
                "dtype": "float32",
                "shape": [-1, self.window, self.imu_channels],
                "layout": chans,
                "rate_hz": self.imu_rate_hz,
            },
        }

    def skew_note(self, run_time_pairing: str = "same_time") -> str | None:
        """A note when the robot pairs frames and windows otherwise than the training did."""
        if self.pairing == run_time_pairing or self.synthetic:
            return None
        return (
            f"the model was trained with `pairing: {self.pairing}` (the IMU window of when the "
            f"robot is over the patch); the robot can only compute `{run_time_pairing}` (the "
            "window ending at the frame), so its inputs differ from the training's; retrain with "
            "`--data.init_args.pairing same_time` (`python -m vinet_lightning.sweep.analysis "
            "pairing-skew` measures the cost)"
        )

    def code_note(self, current: str) -> str | None:
        """A note when the training's samples were made by other preprocessing code than
        ``current`` (this checkout's ``data.code_digest``): run-time inputs may differ."""
        if self.synthetic or not self.code_digest or self.code_digest == current:
            return None
        return (
            f"the model's samples were made by other preprocessing code (digest "
            f"{self.code_digest}, this code {current}); run-time inputs may differ from the "
            "training's"
        )

    # -- storage ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data (what checkpoints, registry versions and manifests store)."""
        return json.loads(json.dumps(dataclasses.asdict(self)))

    @classmethod
    def from_dict(cls, data: Any, where: str) -> ModelDescription:
        """The description of :meth:`to_dict` data, of this format or an older one (migrated:
        ``vinet_perception_spec/1`` gets the default calibration); ConfigError naming ``where``
        and the field, or the format found and the formats this code reads."""
        if isinstance(data, dict):
            found = data.get("format", MODEL_FORMAT)
            if found == _SPEC_FORMAT_1:
                data = {**data, "format": MODEL_FORMAT}
                data.setdefault("calibration", {})
            elif found != MODEL_FORMAT:
                raise ConfigError(f"{where}: {_format_error(found)}")
        return from_dict(cls, data, where)


def _format_error(found: Any) -> str:
    return (
        f"format: {found!r} is not a model description format this code reads "
        f"({', '.join(MODEL_FORMATS_READ)}); a newer vinet_lightning wrote it: upgrade, or "
        "re-export the model with this version"
    )


def require_description(spec: ModelDescription | None, where: str) -> ModelDescription:
    """``spec``, or the one error for a checkpoint without one (the same words in deploy, the
    registry's pyfunc model and nav): what it lacks and how to get a usable checkpoint."""
    if spec is None:
        raise UserError(
            f"{where}: no PerceptionSpec (model description), and no preprocessing settings to "
            "derive one (a "
            "checkpoint from before they were saved). A checkpoint with its datamodule's `prep` "
            "gets its spec on load, and `python -m vinet_lightning.lit.checkpoint upgrade OLD "
            "NEW` writes it in once; this one has none to re-export: retrain it with "
            "vinet_lightning.data.VINetDataModule (`python -m vinet_lightning fit`)"
        )
    return spec


def synthetic_preprocessing(net: dict[str, Any], dm: dict[str, Any]) -> dict[str, Any]:
    """The stand-in preprocessing of a datamodule that makes no samples from logs (synthetic
    tensors): the network's geometry, flagged ``synthetic`` (a robot bundle refuses it)."""
    return {
        "synthetic": True,
        "window": int(net.get("window", 0)),
        "imu_rate_hz": float(dm.get("imu_rate_hz") or 30.0),
        "patch": {"size_px": int(net.get("patch_size", 0))},
        "pairing": {"mode": "synthetic"},
        "imu_filter": "none",
    }


def describe_model(
    net: dict[str, Any], section: dict[str, Any], dm: dict[str, Any], where: str
) -> ModelDescription:
    """The description of a training: the network's settings ``net``, the checkpoint's VINet section
    (class names, terrains, catalog) and the datamodule's saved state ``dm`` (resolved
    preprocessing, normalisation, channels, label map). A datamodule without preprocessing
    (synthetic tensors) gets :func:`synthetic_preprocessing`. ConfigError naming ``where`` when
    the parts disagree."""
    prep = dm.get("prep")
    channels = int(dm.get("imu_channels") or net.get("imu_dims") or len(dm["imu_mean"]))
    try:
        if isinstance(prep, dict):
            chans = imu_channels_of(prep, channels)
        else:
            prep = synthetic_preprocessing(net, dm)
            chans = tuple(Channel(f"ch{i}", "synthetic", "synthetic") for i in range(channels))
        return ModelDescription(
            net={**net, "pretrained": "off"},
            preprocessing=prep,
            channels=chans,
            class_names=tuple(str(c) for c in section.get("class_names") or dm["class_names"]),
            imu_mean=tuple(float(v) for v in dm["imu_mean"][:channels]),
            imu_std=tuple(float(v) for v in dm["imu_std"][:channels]),
            terrain_names=tuple(str(t) for t in section.get("terrain_names") or ()),
            catalog=dict(section.get("catalog") or dm.get("catalog") or {}),
            label_map={str(k): str(v) for k, v in (dm.get("label_map") or {}).items()},
            code_digest=str(prep.get("code") or ""),
        )
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
