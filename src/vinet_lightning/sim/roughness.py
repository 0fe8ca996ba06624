"""Terrain roughness: ISO-8608-style random profiles and what a track of length L passes on.

Displacement PSD G_d(n) = level·1e-6·(n/n0)^-w (n0 = 0.1 cycles/m) on [n_min, n_max], zero
outside; profiles are synthesised with random phases (periodic, so any distance maps into them).
The track filters the profile spatially (SIM-NOTES): heave sees the profile averaged over the
contact length L plus a share of shorter bumps through the road wheels; pitch sees the
front-minus-rear difference of the two track halves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vinet_lightning.sim.robot import Body
from vinet_lightning.sim.terrain_types import Roughness

__all__ = ["TrackProfile", "make_track_profile", "profile_psd"]

N0 = 0.1  # cycles/m, ISO 8608 reference spatial frequency


def profile_psd(rough: Roughness, n: np.ndarray) -> np.ndarray:
    """One-sided displacement PSD G_d(n) in m^3 (m^2 per cycle/m), zero outside the cut-offs."""
    n = np.asarray(n, dtype=float)
    g = np.zeros_like(n)
    inside = (n >= rough.n_min) & (n <= rough.n_max)
    g[inside] = rough.level * 1e-6 * (n[inside] / N0) ** (-rough.waviness)
    return g


@dataclass(frozen=True)
class TrackProfile:
    """Periodic heave and pitch inputs of one track along its travelled distance."""

    ds: float  # m between samples
    heave: np.ndarray  # m: profile as the body feels it through the track
    pitch: np.ndarray  # rad: ROS pitch (positive nose down) from front/rear height difference
    height: np.ndarray  # m: the raw profile

    @property
    def period(self) -> float:
        """Length in metres after which the profile repeats."""
        return self.ds * len(self.heave)

    def sample(self, s: np.ndarray, which: str = "heave") -> np.ndarray:
        """Linearly interpolated values at distances ``s`` (m, any sign; periodic)."""
        arr = getattr(self, which)
        pos = np.mod(np.asarray(s, dtype=float), self.period) / self.ds
        i0 = np.floor(pos).astype(np.int64)
        frac = pos - i0
        i0 %= len(arr)
        return arr[i0] * (1.0 - frac) + arr[(i0 + 1) % len(arr)] * frac


def make_track_profile(
    rough: Roughness,
    body: Body,
    rng: np.random.Generator,
    n_samples: int = 1 << 16,
    ds: float = 0.005,
) -> TrackProfile:
    """Synthesise one random profile and its track-filtered heave and pitch inputs."""
    length = n_samples * ds
    n = np.fft.rfftfreq(n_samples, d=ds)  # cycles/m
    dn = 1.0 / length
    amp = np.sqrt(2.0 * profile_psd(rough, n) * dn)  # cosine amplitude per bin
    spec = 0.5 * n_samples * amp * np.exp(1j * rng.uniform(0, 2 * np.pi, n.shape))
    spec[0] = 0.0
    L, lw, beta = body.track_contact_length, body.wheel_contact_length, body.short_bump_gain
    # moving averages are sinc filters: np.sinc(x) = sin(pi x) / (pi x)
    heave_tf = np.sinc(n * L) + beta * (np.sinc(n * lw) - np.sinc(n * L))
    half = L / 2
    # front half centred at +L/4, rear half at -L/4: difference / (L/2); nose up -> pitch < 0
    pitch_tf = -np.sinc(n * half) * 2j * np.sin(2 * np.pi * n * L / 4) / half
    height = np.fft.irfft(spec, n_samples)
    heave = np.fft.irfft(spec * heave_tf, n_samples)
    pitch = np.fft.irfft(spec * pitch_tf, n_samples)
    return TrackProfile(ds=ds, heave=heave, pitch=pitch, height=height)
