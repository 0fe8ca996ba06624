"""Image messages → BGR arrays: CompressedImage (jpeg/png) and raw Image (rgb8/bgr8/mono8/...)."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

__all__ = ["RAW_ENCODINGS", "decode_image", "image_bytes"]

RAW_ENCODINGS = ("rgb8", "bgr8", "mono8", "rgba8", "bgra8", "8UC1", "8UC3")
_REDUCED = {
    1: cv2.IMREAD_COLOR,
    2: cv2.IMREAD_REDUCED_COLOR_2,
    4: cv2.IMREAD_REDUCED_COLOR_4,
    8: cv2.IMREAD_REDUCED_COLOR_8,
}


def image_bytes(data: Any) -> np.ndarray:
    """A uint8 view of a message's ``data`` (bytes from mcap_ros2, ndarray from rosbags)."""
    if isinstance(data, np.ndarray):
        return data.view(np.uint8).ravel()
    return np.frombuffer(data, dtype=np.uint8)


def decode_image(msg: Any, msgtype: str, reduce: int = 1) -> np.ndarray:
    """BGR uint8 (H, W, 3) of an image message; ``reduce`` in {1, 2, 4, 8} shrinks JPEGs while
    decoding (libjpeg DCT scaling, far cheaper than a full decode). Raises ValueError."""
    if msgtype.endswith("CompressedImage"):
        buf = image_bytes(msg.data)
        img = cv2.imdecode(buf, _REDUCED[reduce] if _is_jpeg(buf) else cv2.IMREAD_COLOR)
        if img is None:
            raise ValueError(f"cannot decode {msg.format!r} image ({len(buf)} bytes)")
        return img
    enc = str(msg.encoding)
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    buf = image_bytes(msg.data)
    ch = {"rgb8": 3, "bgr8": 3, "8UC3": 3, "mono8": 1, "8UC1": 1, "rgba8": 4, "bgra8": 4}.get(enc)
    if ch is None:
        raise ValueError(f"unsupported raw image encoding {enc!r}; supported: {RAW_ENCODINGS}")
    if step < w * ch or len(buf) < h * step:
        raise ValueError(f"raw image {w}x{h} {enc}: {len(buf)} bytes, step {step}: too short")
    arr = buf[: h * step].reshape(h, step)[:, : w * ch].reshape(h, w, ch)
    if enc in ("rgb8",):
        return cv2.cvtColor(arr, cv2.COLOR_RGB2BGR)
    if enc in ("rgba8",):
        return cv2.cvtColor(arr, cv2.COLOR_RGBA2BGR)
    if enc in ("bgra8",):
        return cv2.cvtColor(arr, cv2.COLOR_BGRA2BGR)
    if ch == 1:
        return cv2.cvtColor(arr, cv2.COLOR_GRAY2BGR)
    return np.ascontiguousarray(arr)


def _is_jpeg(buf: np.ndarray) -> bool:
    return len(buf) > 2 and buf[0] == 0xFF and buf[1] == 0xD8
