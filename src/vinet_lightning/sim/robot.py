"""The simulated robot's parameters (conf/sim/robot.yaml) as typed, range-checked dataclasses."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from vinet_lightning.config import conf_path, from_dict, load_yaml
from vinet_lightning.errors import ConfigError

__all__ = ["Robot", "load_robot"]


def _check(obj: object, positive: tuple[str, ...] = (), nonneg: tuple[str, ...] = ()) -> None:
    """Raise ConfigError naming the first field that is not > 0 (positive) or >= 0 (nonneg)."""
    for name in positive:
        value = getattr(obj, name)
        if not (value > 0 and math.isfinite(value)):
            raise ConfigError(f"{name}: must be a positive number, got {value!r}")
    for name in nonneg:
        value = getattr(obj, name)
        if not (value >= 0 and math.isfinite(value)):
            raise ConfigError(f"{name}: must be >= 0, got {value!r}")


def _check_range(name: str, value: tuple[float, float], lo: float, hi: float) -> None:
    if not (lo <= value[0] <= value[1] <= hi):
        raise ConfigError(f"{name}: expected [low, high] with {lo} <= low <= high <= {hi}")


@dataclass(frozen=True)
class Body:
    """Geometry and mass of the tracked base."""

    length: float = 0.39
    width: float = 0.27
    height: float = 0.145
    track_width: float = 0.04
    track_contact_length: float = 0.33
    wheel_contact_length: float = 0.05
    short_bump_gain: float = 0.35
    link_pitch: float = 0.035
    link_vibration: float = 0.25
    mass: float = 7.0
    sprocket_radius: float = 0.03

    def __post_init__(self):
        _check(
            self,
            positive=(
                "length",
                "width",
                "height",
                "track_width",
                "track_contact_length",
                "wheel_contact_length",
                "link_pitch",
                "mass",
                "sprocket_radius",
            ),
            nonneg=("short_bump_gain", "link_vibration"),
        )
        if self.track_width >= self.width:
            raise ConfigError("track_width: must be smaller than width (the gauge would be <= 0)")

    @property
    def gauge(self) -> float:
        """Track gauge B: distance between the track centre lines."""
        return self.width - self.track_width


@dataclass(frozen=True)
class Motor:
    """One DC motor + gearbox per track, expressed at the sprocket."""

    battery_voltage: float = 12.0
    no_load_speed: float = 25.0
    stall_torque: float = 2.0
    inertia: float = 0.006
    deadband: float = 0.04
    max_duty: float = 1.0

    def __post_init__(self):
        _check(
            self,
            positive=("battery_voltage", "no_load_speed", "stall_torque", "inertia", "max_duty"),
            nonneg=("deadband",),
        )
        if self.deadband >= 0.5 or self.max_duty > 1.0:
            raise ConfigError("deadband/max_duty: need deadband < 0.5 and max_duty <= 1")


@dataclass(frozen=True)
class Suspension:
    """Natural frequency and damping of the body on its tracks, hard vs fully compliant ground."""

    natural_freq_hard: float = 28.0
    natural_freq_soft: float = 6.0
    damping_hard: float = 0.08
    damping_soft: float = 0.6

    def __post_init__(self):
        _check(
            self,
            positive=("natural_freq_hard", "natural_freq_soft", "damping_hard", "damping_soft"),
        )


@dataclass(frozen=True)
class ImuConfig:
    """IMU rate, mounting and error model."""

    rate_hz: float = 200.0
    mount_xyz: tuple[float, float, float] = (0.0, 0.0, 0.10)
    accel_noise_density: float = 2.5e-4
    gyro_noise_density: float = 8.7e-5
    accel_bias_sigma: float = 0.004
    gyro_bias_sigma: float = 0.0005
    accel_bias_instability: float = 4.0e-4
    gyro_bias_instability: float = 3.9e-5
    motor_vibration: float = 0.04

    def __post_init__(self):
        _check(
            self,
            positive=("rate_hz",),
            nonneg=(
                "accel_noise_density",
                "gyro_noise_density",
                "accel_bias_sigma",
                "gyro_bias_sigma",
                "accel_bias_instability",
                "gyro_bias_instability",
                "motor_vibration",
            ),
        )


@dataclass(frozen=True)
class CameraConfig:
    """Pinhole camera mounted on base_link, pitched down (base_link lies on the ground)."""

    width: int = 640
    height: int = 360
    hfov_deg: float = 70.0
    mount_xyz: tuple[float, float, float] = (0.12, 0.0, 0.40)
    pitch_deg: float = 38.0
    rate_hz: float = 5.0
    jpeg_quality: int = 88
    exposure_s: float = 0.012
    motion_blur: bool = True
    noise_sigma: float = 2.0
    min_ray_below_horizon_deg: float = 3.0

    def __post_init__(self):
        _check(
            self,
            positive=("width", "height", "hfov_deg", "rate_hz", "jpeg_quality"),
            nonneg=("exposure_s", "noise_sigma", "min_ray_below_horizon_deg"),
        )
        if not self.hfov_deg < 170:
            raise ConfigError(f"hfov_deg: must be below 170 degrees, got {self.hfov_deg}")
        if not self.mount_xyz[2] > 0:
            raise ConfigError(
                f"mount_xyz: the camera must be above the ground, z={self.mount_xyz[2]}"
            )
        if not 1 <= self.jpeg_quality <= 100:
            raise ConfigError(f"jpeg_quality: must be in 1..100, got {self.jpeg_quality}")
        fy = (self.width / 2) / math.tan(math.radians(self.hfov_deg) / 2)
        half_vfov = math.degrees(math.atan((self.height / 2) / fy))
        top = self.pitch_deg - half_vfov  # angle below the horizon of the top image row
        if top < self.min_ray_below_horizon_deg or self.pitch_deg >= 90:
            raise ConfigError(
                f"pitch_deg: the camera would see the horizon or sky (pitch {self.pitch_deg} deg, "
                f"half vertical fov {half_vfov:.1f} deg: top row {top:.1f} deg below the horizon, "
                f"need >= {self.min_ray_below_horizon_deg}); pitch it further down (< 90) "
                f"or narrow the field of view"
            )


@dataclass(frozen=True)
class TextureConfig:
    """Resolution and period of the procedural ground textures."""

    resolution_m: float = 0.002
    tile_px: int = 1024

    def __post_init__(self):
        _check(self, positive=("resolution_m", "tile_px"))
        if self.tile_px < 64 or self.tile_px & (self.tile_px - 1):
            raise ConfigError(f"tile_px: must be a power of two >= 64, got {self.tile_px}")


@dataclass(frozen=True)
class LightingConfig:
    """Ranges for per-log lighting and white balance."""

    gain: tuple[float, float] = (0.7, 1.3)
    white_balance: float = 0.12
    drift: float = 0.05
    shadow_strength: tuple[float, float] = (0.0, 0.45)

    def __post_init__(self):
        _check_range("gain", self.gain, 0.05, 5.0)
        _check_range("shadow_strength", self.shadow_strength, 0.0, 0.95)
        _check(self, nonneg=("white_balance", "drift"))


@dataclass(frozen=True)
class Rates:
    """Physics, control and odometry rates (Hz)."""

    physics_hz: float = 200.0
    control_hz: float = 20.0
    odom_hz: float = 50.0

    def __post_init__(self):
        _check(self, positive=("physics_hz", "control_hz", "odom_hz"))
        if self.control_hz > self.physics_hz or self.odom_hz > self.physics_hz:
            raise ConfigError("control_hz/odom_hz: must not exceed physics_hz")


@dataclass(frozen=True)
class OdomNoise:
    """Noise on the published odometry twist."""

    v_noise: float = 0.005
    w_noise: float = 0.01

    def __post_init__(self):
        _check(self, nonneg=("v_noise", "w_noise"))


@dataclass(frozen=True)
class Nominal:
    """Terrain-agnostic inverse kinematics cmd_vel -> PWM used by the simple drivers."""

    icr_expansion: float = 1.4
    track_speed_at_full_duty: float = 0.72
    deadband: float = 0.07

    def __post_init__(self):
        _check(self, positive=("icr_expansion", "track_speed_at_full_duty"), nonneg=("deadband",))


@dataclass(frozen=True)
class Robot:
    """Everything about the simulated robot: body, motors, sensors, rates."""

    body: Body = field(default_factory=Body)
    motor: Motor = field(default_factory=Motor)
    suspension: Suspension = field(default_factory=Suspension)
    imu: ImuConfig = field(default_factory=ImuConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    texture: TextureConfig = field(default_factory=TextureConfig)
    lighting: LightingConfig = field(default_factory=LightingConfig)
    rates: Rates = field(default_factory=Rates)
    odom: OdomNoise = field(default_factory=OdomNoise)
    nominal: Nominal = field(default_factory=Nominal)


def load_robot(path: str | os.PathLike[str] | None = None) -> Robot:
    """Load the robot from ``path`` (default conf/sim/robot.yaml); errors name file and field."""
    path = Path(path) if path is not None else conf_path("sim", "robot.yaml")
    data = load_yaml(path)
    return from_dict(Robot, data if data is not None else {}, str(path))
