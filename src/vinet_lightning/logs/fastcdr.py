"""Fast CDR decoders for the few high-rate fixed-layout messages (IMU, odometry, PWM, twist).

``mcap_ros2``'s generic decoder walks the schema for every field in Python (~0.5 ms for an IMU
message), which made decoding a 200 Hz IMU cost more than all the image work of a log. These
decoders read a message's doubles with one ``struct.unpack_from`` after its header and check
that the message ends exactly where the layout says, so a type that only shares a name falls
back to the generic decoder (``None`` returned) instead of being misread.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from types import SimpleNamespace as NS
from typing import Any

import numpy as np

__all__ = ["fast_decoder", "table"]

_I_HDR = struct.Struct("<iII")  # stamp.sec, stamp.nanosec, frame_id length


def _header(buf: memoryview, pos: int) -> tuple[Any, int]:
    """std_msgs/Header at ``pos`` (data offset, after the 4-byte encapsulation) → (header, end)."""
    sec, nsec, n = _I_HDR.unpack_from(buf, 4 + pos)
    end = pos + 12 + n
    if n == 0 or end + 4 > len(buf):
        raise ValueError("bad header")
    frame = bytes(buf[4 + pos + 12 : 4 + end - 1]).decode()
    return NS(stamp=NS(sec=sec, nanosec=nsec), frame_id=frame), end


def _string(buf: memoryview, pos: int) -> tuple[str, int]:
    pos = (pos + 3) & ~3
    (n,) = struct.unpack_from("<I", buf, 4 + pos)
    if n == 0:
        raise ValueError("bad string")
    return bytes(buf[4 + pos + 4 : 4 + pos + 4 + n - 1]).decode(), pos + 4 + n


def _doubles(buf: memoryview, pos: int, n: int) -> tuple[tuple[float, ...], int]:
    pos = (pos + 7) & ~7
    end = pos + 8 * n
    if 4 + end != len(buf):
        raise ValueError("length differs from the layout")
    return struct.unpack_from(f"<{n}d", buf, 4 + pos), end


def _v3(d: tuple, i: int) -> NS:
    return NS(x=d[i], y=d[i + 1], z=d[i + 2])


def _q(d: tuple, i: int) -> NS:
    return NS(x=d[i], y=d[i + 1], z=d[i + 2], w=d[i + 3])


def _imu(buf: memoryview) -> Any:
    h, pos = _header(buf, 0)
    d, _ = _doubles(buf, pos, 37)
    return NS(
        header=h,
        orientation=_q(d, 0),
        orientation_covariance=d[4:13],
        angular_velocity=_v3(d, 13),
        angular_velocity_covariance=d[16:25],
        linear_acceleration=_v3(d, 25),
        linear_acceleration_covariance=d[28:37],
    )


def _odom(buf: memoryview) -> Any:
    h, pos = _header(buf, 0)
    child, pos = _string(buf, pos)
    d, _ = _doubles(buf, pos, 85)
    pose = NS(pose=NS(position=_v3(d, 0), orientation=_q(d, 3)), covariance=d[7:43])
    twist = NS(twist=NS(linear=_v3(d, 43), angular=_v3(d, 46)), covariance=d[49:85])
    return NS(header=h, child_frame_id=child, pose=pose, twist=twist)


def _pwm(buf: memoryview) -> Any:
    h, pos = _header(buf, 0)
    pos = (pos + 3) & ~3
    if 4 + pos + 8 != len(buf):
        raise ValueError("length differs from the layout")
    left, right = struct.unpack_from("<2f", buf, 4 + pos)
    return NS(header=h, left=left, right=right)


def _twist(buf: memoryview) -> Any:
    d, _ = _doubles(buf, 0, 6)
    return NS(linear=_v3(d, 0), angular=_v3(d, 3))


_FAST: dict[str, Callable[[memoryview], Any]] = {
    "sensor_msgs/msg/Imu": _imu,
    "nav_msgs/msg/Odometry": _odom,
    "vinet_msgs/msg/TrackPwm": _pwm,
    "geometry_msgs/msg/Twist": _twist,
}


def fast_decoder(schema_name: str, generic: Callable[[bytes], Any]) -> Callable[[bytes], Any]:
    """A decoder for ``schema_name`` that takes the fast path when the bytes fit the standard
    little-endian layout and ``generic`` otherwise (big-endian, another definition)."""
    fast = _FAST.get(schema_name)
    if fast is None:
        return generic

    def decode(data: bytes) -> Any:
        buf = memoryview(data)
        if len(buf) >= 4 and buf[1] == 1:  # CDR_LE encapsulation
            try:
                return fast(buf)
            except (ValueError, struct.error, UnicodeDecodeError):
                pass
        return generic(data)

    return decode


# Vectorised decoding of a whole topic: (schema, number of float64/float32 values, their type).
_TABLE = {
    "sensor_msgs/msg/Imu": (1, 37, "<f8"),
    "nav_msgs/msg/Odometry": (2, 85, "<f8"),
    "vinet_msgs/msg/TrackPwm": (1, 2, "<f4"),
    "geometry_msgs/msg/Twist": (0, 6, "<f8"),
}


def table(schema_name: str, payloads: list[bytes]) -> tuple[np.ndarray, np.ndarray] | None:
    """(header stamps in ns (N,) int64 or zeros, values (N, k) float64) of a topic's messages, or
    None when they do not share one little-endian layout (then decode one by one)."""
    spec = _TABLE.get(schema_name)
    if spec is None or not payloads:
        return None
    strings, k, dt = spec
    size = len(payloads[0])
    if any(len(p) != size for p in payloads):
        return None
    first = memoryview(payloads[0])
    if first[1] != 1:
        return None
    # offset of the values: after the header's and other strings (same size => same offset)
    pos = 0
    try:
        if strings >= 1:
            _, pos = _header(first, 0)
        if strings >= 2:
            _, pos = _string(first, pos)
    except (ValueError, struct.error):
        return None
    width = np.dtype(dt).itemsize
    pos = (pos + width - 1) & ~(width - 1)
    if 4 + pos + k * width != size:
        return None
    arr = np.frombuffer(b"".join(payloads), dtype=np.uint8).reshape(len(payloads), size)
    if not np.all(arr[:, 1] == 1):
        return None
    vals = np.ascontiguousarray(arr[:, 4 + pos : 4 + pos + k * width]).view(dt).astype(np.float64)
    if strings >= 1:
        st = np.ascontiguousarray(arr[:, 4:12]).view("<i4").astype(np.int64)
        stamps = st[:, 0] * 1_000_000_000 + (st[:, 1] & 0xFFFFFFFF)
    else:
        stamps = np.zeros(len(payloads), dtype=np.int64)
    return stamps, vals
