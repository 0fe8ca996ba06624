"""Procedural, periodically tiling ground textures (RGB uint8) per terrain texture family."""

from __future__ import annotations

import math

import cv2
import numpy as np

from vinet_lightning.sim.terrain_types import Visual

__all__ = ["make_texture", "periodic_noise"]


def periodic_noise(n: int, scale_px: float, rng: np.random.Generator) -> np.ndarray:
    """Zero-mean, unit-std Gaussian noise of feature size ``scale_px`` that tiles with period n."""
    white = rng.standard_normal((n, n)).astype(np.float32)
    f = np.fft.fftfreq(n)[:, None] ** 2 + np.fft.rfftfreq(n)[None, :] ** 2
    sigma = 1.0 / (2 * np.pi * max(scale_px, 0.5))
    spec = np.fft.rfft2(white) * np.exp(-f / (2 * sigma * sigma))
    out = np.fft.irfft2(spec, s=(n, n)).astype(np.float32)
    return (out - out.mean()) / max(float(out.std()), 1e-8)


def _palette(colors, k: int, rng: np.random.Generator, variation: float) -> np.ndarray:
    """k colours drawn from the palette with per-item brightness jitter (float32, RGB)."""
    pal = np.asarray(colors, dtype=np.float32)
    picks = pal[rng.integers(0, len(pal), k)]
    return picks * (1.0 + variation * 0.35 * rng.standard_normal((k, 1)).astype(np.float32))


def _wrapped(draw, x: float, y: float, extent: float, n: int) -> None:
    """Call draw(x, y) at every periodic copy of (x, y) that reaches into the tile."""
    xs = [x] + ([x + n] if x < extent else []) + ([x - n] if x > n - extent else [])
    ys = [y] + ([y + n] if y < extent else []) + ([y - n] if y > n - extent else [])
    for xx in xs:
        for yy in ys:
            draw(xx, yy)


def _ellipse(img, x, y, ax, ay, angle, color, shift=4) -> None:
    s = 1 << shift
    cv2.ellipse(
        img,
        (int(x * s), int(y * s)),
        (max(int(ax * s), s // 2), max(int(ay * s), s // 2)),
        angle,
        0,
        360,
        [float(c) for c in color],
        -1,
        cv2.LINE_AA,
        shift,
    )


def _base(n, vis, rng, px):
    """A base colour field: palette mixed by multi-scale noise, brightness varied."""
    pal = np.asarray(vis.colors, dtype=np.float32)
    mix = periodic_noise(n, 6 * px, rng)
    img = np.empty((n, n, 3), np.float32)
    img[:] = pal[0]
    if len(pal) > 1:
        w = np.clip(0.5 + 0.35 * mix, 0, 1)[..., None]
        img = img * (1 - w) + pal[1] * w
    bright = 1.0 + vis.variation * (
        0.18 * periodic_noise(n, 20 * px, rng) + 0.08 * periodic_noise(n, 2 * px, rng)
    )
    return img * bright[..., None]


def _fibers(n, vis, rng, px):
    img = _base(n, vis, rng, px)
    fine = periodic_noise(n, 0.7, rng)
    tufts = periodic_noise(n, max(px, 1.0), rng)
    img *= (1.0 + 0.25 * fine + 0.12 * tufts)[..., None]
    return img


def _noise(n, vis, rng, px):
    img = _base(n, vis, rng, px)
    img *= (1.0 + 0.10 * periodic_noise(n, 0.8, rng))[..., None]
    pal = vis.colors
    k = int(n * n / (px * px) * 0.08)
    cols = _palette(pal[1:] or pal, k, rng, vis.variation)
    xs, ys = rng.uniform(0, n, k), rng.uniform(0, n, k)
    r = rng.uniform(0.3, 1.0, k) * px * 0.5
    for i in range(k):
        _wrapped(
            lambda x, y, i=i: _ellipse(img, x, y, r[i], r[i] * rng.uniform(0.6, 1), 0, cols[i]),
            xs[i],
            ys[i],
            r[i] + 1,
            n,
        )
    return img


def _blades(n, vis, rng, px):
    img = _base(n, vis, rng, px) * 0.75
    k = int(n * n / (px * px) * 14)
    cols = _palette(vis.colors, k, rng, vis.variation)
    xs, ys = rng.uniform(0, n, k), rng.uniform(0, n, k)
    ang = rng.uniform(0, np.pi, k) if vis.variation > 0.35 else rng.normal(1.2, 0.5, k)
    length = px * rng.uniform(0.4, 1.0, k)
    dx, dy = np.cos(ang) * length * 0.5, np.sin(ang) * length * 0.5
    width = max(1, round(px / 12))
    for i in range(k):

        def draw(x, y, i=i):
            cv2.line(
                img,
                (int(x - dx[i]), int(y - dy[i])),
                (int(x + dx[i]), int(y + dy[i])),
                [float(c) for c in cols[i]],
                width,
                cv2.LINE_AA,
            )

        _wrapped(draw, xs[i], ys[i], length[i], n)
    return img


def _clumps(n, vis, rng, px):
    img = _base(n, vis, rng, px)
    k = int(n * n / (px * px) * 0.6)
    cols = _palette(vis.colors, k, rng, vis.variation)
    xs, ys = rng.uniform(0, n, k), rng.uniform(0, n, k)
    for i in range(k):
        a, b = px * rng.uniform(0.15, 0.5), px * rng.uniform(0.1, 0.4)
        ang = rng.uniform(0, 180)
        _wrapped(
            lambda x, y, i=i, a=a, b=b, ang=ang: (
                _ellipse(img, x + 0.15 * a, y + 0.15 * a, a, b, ang, cols[i] * 0.7),
                _ellipse(img, x, y, a, b, ang, cols[i]),
            ),
            xs[i],
            ys[i],
            a + 2,
            n,
        )
    img *= (1.0 + 0.12 * periodic_noise(n, 1.0, rng))[..., None]
    return img


def _chips(n, vis, rng, px, density=1.0, img=None):
    img = _base(n, vis, rng, px) * 0.45 if img is None else img
    k = int(n * n / (px * px) * 3.0 * density)
    cols = _palette(vis.colors, k, rng, vis.variation)
    xs, ys = rng.uniform(0, n, k), rng.uniform(0, n, k)
    for i in range(k):
        a, b = 0.5 * px * rng.uniform(0.4, 1.0), 0.5 * px * rng.uniform(0.12, 0.3)
        ang = rng.uniform(0, 180)
        c = cols[i]

        def draw(x, y, a=a, b=b, ang=ang, c=c):
            box = cv2.boxPoints(((x, y), (2 * a, 2 * b), ang))
            cv2.fillConvexPoly(
                img, np.round(box * 16).astype(np.int32), [float(v) for v in c], cv2.LINE_AA, 4
            )
            cv2.line(
                img,
                tuple(np.round(box[0]).astype(int)),
                tuple(np.round(box[1]).astype(int)),
                [float(v) * 0.6 for v in c],
                1,
                cv2.LINE_AA,
            )

        _wrapped(draw, xs[i], ys[i], a + 2, n)
    img *= (1.0 + 0.1 * periodic_noise(n, 0.8, rng))[..., None]
    return img


def _stones(n, vis, rng, px, density=1.0, img=None):
    img = _base(n, vis, rng, px) * 0.55 if img is None else img
    k = int(n * n / (px * px) * 1.3 * density)
    cols = _palette(vis.colors, k, rng, vis.variation)
    xs, ys = rng.uniform(0, n, k), rng.uniform(0, n, k)
    for i in range(k):
        a = 0.5 * px * rng.uniform(0.5, 1.0)
        b = a * rng.uniform(0.6, 1.0)
        ang = rng.uniform(0, 180)
        c = cols[i]

        def draw(x, y, a=a, b=b, ang=ang, c=c):
            _ellipse(img, x + 0.12 * a, y + 0.12 * a, a, b, ang, c * 0.45)  # shadow side
            _ellipse(img, x, y, a, b, ang, c)
            _ellipse(img, x - 0.25 * a, y - 0.25 * a, 0.45 * a, 0.45 * b, ang, c * 1.15)  # lit top

        _wrapped(draw, xs[i], ys[i], a + 2, n)
    img *= (1.0 + 0.08 * periodic_noise(n, 0.8, rng))[..., None]
    return img


def _chips_stones(n, vis, rng, px):
    img = _chips(n, vis, rng, px * 0.8, density=0.8)
    return _stones(n, vis, rng, px, density=0.25, img=img)


def _tiles(n, vis, rng, px):
    count = max(1, round(n / px))
    size = n / count
    pal = np.asarray(vis.colors, dtype=np.float32)
    shades = 1.0 + vis.variation * 0.25 * rng.standard_normal((count, count)).astype(np.float32)
    idx = (np.arange(n) / size).astype(int)
    img = np.empty((n, n, 3), np.float32)
    img[:] = pal[0]
    img *= shades[idx][:, idx][..., None]
    img *= (
        1.0
        + vis.variation * 0.3 * periodic_noise(n, size / 6, rng)
        + 0.03 * periodic_noise(n, 1.0, rng)
    )[..., None]
    grout = pal[-1]
    gw = max(2, int(size * 0.02))
    for i in range(count):
        o = round(i * size)
        img[max(o - gw // 2, 0) : o + gw - gw // 2, :] = grout
        img[:, max(o - gw // 2, 0) : o + gw - gw // 2] = grout
    return img


_FAMILIES = {
    "fibers": _fibers,
    "noise": _noise,
    "blades": _blades,
    "clumps": _clumps,
    "chips": _chips,
    "stones": _stones,
    "chips_stones": _chips_stones,
    "tiles": _tiles,
}


def make_texture(
    vis: Visual, tile_px: int, resolution_m: float, rng: np.random.Generator
) -> np.ndarray:
    """An RGB uint8 (tile_px, tile_px, 3) texture that tiles periodically; pixel = resolution_m."""
    px = vis.scale_m / resolution_m  # feature size in texture pixels
    img = _FAMILIES[vis.family](tile_px, vis, rng, max(px, 1.0))
    return np.clip(img, 0, 255).astype(np.uint8)


def mip_levels(tex: np.ndarray, levels: int) -> list[np.ndarray]:
    """The texture at 1, 1/2, 1/4, ... resolution (box-averaged, still periodic)."""
    out = [tex]
    for _ in range(levels - 1):
        h, w = out[-1].shape[:2]
        out.append(cv2.resize(out[-1], (w // 2, h // 2), interpolation=cv2.INTER_AREA))
    return out


def shading_map(n: int, rng: np.random.Generator, strength: float) -> np.ndarray:
    """A soft multiplicative light map (float32, ~1) with blotchy shadows, tiling with period n."""
    base = periodic_noise(n, n / 24, rng)
    shadow = 1.0 / (1.0 + np.exp(-3.0 * (base - 0.6)))  # blotches where the noise is high
    return (1.0 - strength * shadow + 0.05 * periodic_noise(n, n / 10, rng)).astype(np.float32)


__all__ += ["mip_levels", "shading_map"]
_ = math
