"""Simulated quadrature encoders: angles to counts and back, with optional noise.

The rig measures angles only (book/notation.md, "The lab rig"): travel 8192 counts per revolution, pitch and
elevation 4096, all zeroed at the start position. An encoder reports
``round(angle / resolution)`` counts; the controller sees ``counts * resolution``, so the
error of a noise-free encoder is at most half a count (0.022 deg for travel, 0.044 deg for
elevation and pitch).

Examples
--------
>>> enc = Encoders()
>>> enc.resolution.round(6).tolist()           # rad per count: travel, elevation, pitch
[0.000767, 0.001534, 0.001534]
>>> enc.measure([0.0100, -0.0020, 0.0]).round(6).tolist()
[0.009971, -0.001534, 0.0]
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["COUNTS_PER_REV", "Encoders"]

# Joint order of the model: travel q1, elevation q2, pitch q3.
COUNTS_PER_REV: tuple[int, int, int] = (8192, 4096, 4096)


class Encoders:
    """Quantizing encoders for the three joints.

    Parameters
    ----------
    counts_per_rev : sequence of 3 int
        Counts per revolution for travel, elevation, pitch (quadrature X4 counts).
    noise_counts : float
        Standard deviation of additive Gaussian noise in counts, applied *before* rounding
        (electrical noise and vibration shake the reading by a count now and then); 0 for
        an ideal encoder.
    seed : int or None
        Seed of the noise generator, for reproducible runs.
    zero : sequence of 3 float
        Angle at which the encoders were reset (their reading is ``q - zero``, quantized,
        plus ``zero``, so that the reading is in model angles).
    """

    def __init__(self, counts_per_rev: Sequence[int] = COUNTS_PER_REV, noise_counts: float = 0.0,
                 seed: int | None = 0, zero: Sequence[float] = (0.0, 0.0, 0.0)):
        cpr = np.asarray(counts_per_rev, dtype=float)
        if cpr.shape != (3,) or (cpr <= 0).any():
            raise ValueError(f"counts_per_rev must be 3 positive numbers, got {counts_per_rev!r}")
        if noise_counts < 0 or not np.isfinite(noise_counts):
            raise ValueError(f"noise_counts must be finite and >= 0, got {noise_counts!r}")
        self.counts_per_rev = cpr
        self.resolution = 2 * np.pi / cpr
        self.noise_counts = float(noise_counts)
        self.zero = np.asarray(zero, dtype=float)
        self._rng = np.random.default_rng(seed)
        # plain floats for the per-sample path: numpy calls on 3-vectors cost more than math
        self._res = [float(r) for r in self.resolution]
        self._z = [float(z) for z in self.zero]

    def counts(self, q: Sequence[float]) -> np.ndarray:
        """Integer counts the encoders report at angles ``q`` (shape (3,) or (3, N))."""
        q = np.asarray(q, dtype=float)
        c = (q - self.zero.reshape((3,) + (1,) * (q.ndim - 1))) / self.resolution.reshape(
            (3,) + (1,) * (q.ndim - 1))
        if self.noise_counts:
            c = c + self._rng.normal(scale=self.noise_counts, size=c.shape)
        return np.rint(c).astype(np.int64)

    def angles(self, counts: np.ndarray) -> np.ndarray:
        """Model angles for encoder counts."""
        c = np.asarray(counts, dtype=float)
        shape = (3,) + (1,) * (c.ndim - 1)
        return c * self.resolution.reshape(shape) + self.zero.reshape(shape)

    def measure(self, q: Sequence[float]) -> np.ndarray:
        """What the controller reads at true angles ``q``: quantized (and noisy) angles."""
        return self.angles(self.counts(q))

    def counts_scalar(self, q1: float, q2: float, q3: float) -> tuple[int, int, int]:
        """:meth:`counts` for one sample on plain floats: counts from the zero, in the
        direction of the angles (the simulated rig gives them the wiring's signs)."""
        r1, r2, r3 = self._res
        z1, z2, z3 = self._z
        c1, c2, c3 = (q1 - z1) / r1, (q2 - z2) / r2, (q3 - z3) / r3
        if self.noise_counts:
            n1, n2, n3 = self._rng.normal(scale=self.noise_counts, size=3)
            c1, c2, c3 = c1 + n1, c2 + n2, c3 + n3
        return round(c1), round(c2), round(c3)

    def measure_scalar(self, q1: float, q2: float, q3: float) -> tuple[float, float, float]:
        """:meth:`measure` for one sample on plain floats (the fast path of the loop).

        >>> Encoders().measure_scalar(0.01, -0.002, 0.0) == tuple(Encoders().measure(
        ...     [0.01, -0.002, 0.0]))
        True
        """
        r1, r2, r3 = self._res
        z1, z2, z3 = self._z
        c1, c2, c3 = (q1 - z1) / r1, (q2 - z2) / r2, (q3 - z3) / r3
        if self.noise_counts:
            n1, n2, n3 = self._rng.normal(scale=self.noise_counts, size=3)
            c1, c2, c3 = c1 + n1, c2 + n2, c3 + n3
        return (round(c1) * r1 + z1, round(c2) * r2 + z2, round(c3) * r3 + z3)
