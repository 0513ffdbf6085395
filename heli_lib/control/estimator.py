"""Velocity estimation from sampled, quantized encoder angles.

The rig measures angles only (encoder steps 2π/4096 or 2π/8192 rad) while the controller
needs q'. :class:`VelocityEstimator` is a second-order low-pass differentiator per joint,

.. math:: \\hat{\\dot q}(s) = \\frac{\\omega^2 s}{s^2 + 2\\zeta\\omega s + \\omega^2}\\, q_m(s),

realised as the state-variable filter ``x1' = x2``, ``x2' = ω²(q_m - x1) - 2ζω x2``
(x1: filtered angle, x2: rate estimate) and discretised with the bilinear (Tustin)
transform at the sampling time, so the estimate at sample k already uses sample k.

Delay against noise
-------------------
For slow signals the estimate lags by the group delay ``2ζ/ω`` (:attr:`delay`); the
quantization (uniform, variance δ²/12 per sample) reaches the estimate amplified by
:meth:`noise_gain`, which grows like ω^{3/2}: halving the delay multiplies the rate noise
by about 2.8. The default ω = 2π·10 Hz, ζ = 1/√2 gives 22.5 ms delay, small against the
controller's time constants (poles at -1.5 and -2.5 rad/s), and for the 4096-count encoders
a rate noise of about 0.004 rad/s (std).

>>> est = VelocityEstimator(dt=1e-3)
>>> round(est.delay * 1e3, 1)
22.5
>>> round(est.noise_std(2 * 3.141592653589793 / 4096), 3)
0.004
>>> est.reset([0.0, 0.0, 0.0])
>>> for k in range(2000):                  # a ramp of 0.5 rad/s on joint 1
...     q_hat, dq_hat = est.update([0.5 * k * 1e-3, 0.0, 0.0])
>>> round(float(dq_hat[0]), 6)
0.5
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["VelocityEstimator"]


def _bilinear(A, B, C, D, dt):
    """Tustin discretisation, the formulas of ``scipy.signal.cont2discrete(...,
    method="bilinear")`` (a test checks they agree): with ``M = I - A dt/2``,
    ``Ad = M⁻¹ (I + A dt/2)``, ``Bd = M⁻¹ B dt``, ``Cd = C M⁻¹``, ``Dd = D + C Bd / 2``.
    Written out because importing scipy.signal takes most of a second, which every
    simulation and rig start would pay."""
    n = A.shape[0]
    M = np.eye(n) - 0.5 * dt * A
    Ad = np.linalg.solve(M, np.eye(n) + 0.5 * dt * A)
    Bd = np.linalg.solve(M, dt * B)
    Cd = np.linalg.solve(M.T, C.T).T
    Dd = D + 0.5 * (C @ Bd)
    return Ad, Bd, Cd, Dd


class VelocityEstimator:
    """Second-order filtered differentiator for ``n`` joints, discretised by Tustin.

    Parameters
    ----------
    dt : float
        Sampling time, s.
    cutoff_hz : float
        Natural frequency ω/2π of the filter.
    damping : float
        ζ; 1/√2 (Butterworth) by default, 1 for no overshoot.
    n : int
        Number of joints.
    """

    def __init__(self, dt: float, cutoff_hz: float = 10.0, damping: float = 1 / math.sqrt(2),
                 n: int = 3):
        if not (dt > 0 and cutoff_hz > 0 and damping > 0):
            raise ValueError(f"VelocityEstimator: dt, cutoff_hz, damping must be positive, "
                             f"got {dt!r}, {cutoff_hz!r}, {damping!r}")
        if cutoff_hz >= 0.5 / dt:
            raise ValueError(f"VelocityEstimator: cutoff {cutoff_hz} Hz is not below the Nyquist "
                             f"frequency {0.5 / dt} Hz")
        self.dt, self.cutoff_hz, self.damping, self.n = float(dt), float(cutoff_hz), float(damping), n
        w = 2 * math.pi * cutoff_hz
        self.omega = w
        A = np.array([[0.0, 1.0], [-w * w, -2 * damping * w]])
        B = np.array([[0.0], [w * w]])
        Ad, Bd, Cd, Dd = _bilinear(A, B, np.eye(2), np.zeros((2, 1)), dt)
        self.Ad, self.Bd, self.Cd, self.Dd = Ad, Bd[:, 0], Cd, Dd[:, 0]
        self._x_unit = np.linalg.solve(np.eye(2) - Ad, self.Bd)
        self.reset(np.zeros(n))

    @property
    def delay(self) -> float:
        """Low-frequency group delay 2ζ/ω of the estimate, s."""
        return 2 * self.damping / self.omega

    def noise_gain(self, samples: int = 20000) -> float:
        """Std of the rate estimate per unit std of white measurement noise, 1/s."""
        x = np.zeros(2)
        acc = 0.0
        y = 1.0  # impulse response: sum of squares gives the white-noise gain
        for _ in range(samples):
            out = self.Cd[1] @ x + self.Dd[1] * y
            acc += out * out
            x = self.Ad @ x + self.Bd * y
            y = 0.0
        return math.sqrt(acc)

    def noise_std(self, quantum: float) -> float:
        """Rate-estimate std for an encoder step ``quantum`` (quantization noise δ/√12)."""
        return self.noise_gain() * quantum / math.sqrt(12)

    def reset(self, q0) -> None:
        """Start at rest at angles ``q0`` (no start-up transient)."""
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != (self.n,):
            raise ValueError(f"VelocityEstimator.reset: expected {self.n} angles, got shape {q0.shape}")
        # steady state of the discrete filter for a constant input (the bilinear
        # realisation's state is not (angle, rate) itself)
        self.x = np.outer(self._x_unit, q0)

    def update(self, q_meas) -> tuple[np.ndarray, np.ndarray]:
        """Feed one sample; returns (filtered angles, rate estimates), each of shape (n,)."""
        y = np.asarray(q_meas, dtype=float)
        out = self.Cd @ self.x + np.outer(self.Dd, y)
        self.x = self.Ad @ self.x + np.outer(self.Bd, y)
        return out[0], out[1]

    def rate_updater(self):
        """The per-sample update on plain floats: ``update(q_meas) -> [rate per joint]``.

        Same discrete filter and the same starting state as :meth:`update` (it copies
        :attr:`x` now and advances its own copy), without numpy: at 1 kHz numpy's per-call
        overhead on (2, n) arrays costs more than the arithmetic. The simulator's and the
        rig's loops step the estimator through this.

        >>> a, b = VelocityEstimator(1e-3), VelocityEstimator(1e-3)
        >>> fast = b.rate_updater()
        >>> q = [0.1, -0.2, 0.3]
        >>> bool(np.allclose(a.update(q)[1], fast(q), rtol=0, atol=1e-12))
        True
        """
        (a11, a12), (a21, a22) = self.Ad.tolist()
        b1, b2 = self.Bd.tolist()
        c21, c22 = self.Cd[1].tolist()
        d2 = float(self.Dd[1])
        x1, x2 = self.x[0].tolist(), self.x[1].tolist()
        joints = range(self.n)

        def update(q_meas) -> list[float]:
            out = []
            for j in joints:
                y, u, v = q_meas[j], x1[j], x2[j]
                out.append(c21 * u + c22 * v + d2 * y)
                x1[j] = a11 * u + a12 * v + b1 * y
                x2[j] = a21 * u + a22 * v + b2 * y
            return out
        return update

    def filter_array(self, q_meas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Run over samples of shape (n, N) from the first sample at rest; returns two (n, N).

        The same discrete filter as :meth:`update`, as transfer functions run by
        :func:`scipy.signal.lfilter` from the steady state at the first sample. The
        estimator's own state (:meth:`update`) is left as it was.

        >>> est = VelocityEstimator(1e-3, n=1)
        >>> q = np.array([[0.0005 * k for k in range(3000)]])     # 0.5 rad/s
        >>> _, dq = est.filter_array(q)
        >>> round(float(dq[0, -1]), 6)
        0.5
        """
        from scipy.signal import lfilter, lfilter_zi, ss2tf

        q_meas = np.asarray(q_meas, dtype=float)
        if q_meas.ndim != 2 or q_meas.shape[0] != self.n or q_meas.shape[1] == 0:
            raise ValueError(f"VelocityEstimator.filter_array: expected shape ({self.n}, N), "
                             f"got {q_meas.shape}")
        q0 = q_meas[:, 0]
        outs = []
        for row in range(2):                      # filtered angle, rate estimate
            b, a = ss2tf(self.Ad, self.Bd[:, None], self.Cd[row:row + 1],
                         self.Dd[row:row + 1, None])
            b = b[0]
            zi = np.outer(q0, lfilter_zi(b, a))
            outs.append(lfilter(b, a, q_meas, axis=1, zi=zi)[0])
        return outs[0], outs[1]
