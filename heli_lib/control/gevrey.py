"""Gevrey-class smooth transitions with their time derivatives.

The step function of Rudolph (2003) used for the paper's reference trajectories is

.. math:: \\varphi_\\sigma(\\tau) = \\tfrac12\\Bigl(1 + \\tanh\\frac{2(2\\tau-1)}
          {(4\\tau(1-\\tau))^{\\sigma}}\\Bigr),\\qquad \\tau\\in[0,1],

0 before, 1 after. All its derivatives vanish at both ends, so a reference made of such
transitions and holds is infinitely often differentiable; it is of Gevrey class
:math:`1 + 1/\\sigma` (larger ``sigma``: steeper middle, flatter ends).

The derivatives are computed exactly (to rounding) as truncated Taylor series: the series
of the inner function :math:`g(\\tau)` follows from a power recurrence, ``tanh`` of a series
from :math:`T' = (1 - T^2)\\,g'`. Near the ends :math:`g \\to \\mp\\infty`; where
:math:`|g| > 50` the value is 0 or 1 to double precision and every derivative is below
:math:`\\operatorname{sech}^2(50) \\approx 10^{-43}` times a power of :math:`g`, so they are
set to exactly zero there instead of multiplying underflowed by overflowing numbers
(which gives NaN).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["step_function", "step_scalar", "Transition"]

_G_CUTOFF = 50.0  # beyond |g| = 50, tanh(g) = ±1 exactly and sech²(g) < 1e-43


def _series_g(tau: np.ndarray, sigma: float, order: int) -> np.ndarray:
    """Taylor coefficients g_k of g(tau + h) = sum g_k h^k, shape (order+1, N)."""
    w = [4.0 * tau * (1.0 - tau), 4.0 * (1.0 - 2.0 * tau), np.full_like(tau, -4.0)]
    a = -sigma
    # P = w^a by the recurrence k w0 P_k = sum_{j=1..k} (a j - (k - j)) w_j P_{k-j}
    P = np.zeros((order + 1,) + tau.shape)
    P[0] = w[0] ** a
    for k in range(1, order + 1):
        acc = np.zeros_like(tau)
        for j in (1, 2):
            if j <= k:
                acc += (a * j - (k - j)) * w[j] * P[k - j]
        P[k] = acc / (k * w[0])
    # g = (2(2 tau - 1) + 4 h) P
    lin0 = 2.0 * (2.0 * tau - 1.0)
    G = lin0 * P
    G[1:] += 4.0 * P[:-1]
    return G


def _series_tanh(G: np.ndarray) -> np.ndarray:
    """Taylor coefficients of tanh(G(h)) from those of G, via T' = (1 - T^2) G'."""
    order = G.shape[0] - 1
    T = np.zeros_like(G)
    S = np.zeros_like(G)  # S = 1 - T^2, S_0 = sech^2(g0) computed without cancellation
    T[0] = np.tanh(G[0])
    e = np.exp(-2.0 * np.abs(G[0]))
    S[0] = 4.0 * e / (1.0 + e) ** 2
    for k in range(1, order + 1):
        # k T_k = sum_{j=1..k} j G_j S_{k-j}
        T[k] = sum(j * G[j] * S[k - j] for j in range(1, k + 1)) / k
        # S_k = -(T^2)_k
        S[k] = -sum(T[j] * T[k - j] for j in range(0, k + 1))
    return T


_FACT = tuple(float(math.factorial(k)) for k in range(21))


def step_scalar(tau: float, sigma: float = 1.1, order: int = 5) -> list[float]:
    """The same as :func:`step_function` for one float, in plain Python (fast in loops).

    >>> [round(v, 12) for v in step_scalar(0.5, 1.1, 2)]
    [0.5, 2.0, 0.0]
    """
    if tau <= 0.0 or tau >= 1.0:
        return [0.0 if tau <= 0.0 else 1.0] + [0.0] * order
    w0 = 4.0 * tau * (1.0 - tau)
    lin0 = 4.0 * tau - 2.0
    ws = w0 ** sigma                 # underflows to 0 within ~1e-300 of the ends
    g0 = lin0 / ws if ws > 0.0 else math.copysign(math.inf, lin0)
    if not abs(g0) < _G_CUTOFF:
        return [1.0 if g0 > 0 else 0.0] + [0.0] * order
    # the recurrences of _series_g and _series_tanh, unrolled on floats (w2 = -4)
    w1, inv = 4.0 - 8.0 * tau, 1.0 / w0
    pm1 = w0 ** -sigma
    pm2 = 0.0
    G = [lin0 * pm1]
    for k in range(1, order + 1):
        pk = ((-sigma - k + 1) * w1 * pm1 - 4.0 * (-2.0 * sigma - k + 2) * pm2) * inv / k
        G.append(lin0 * pk + 4.0 * pm1)
        pm2, pm1 = pm1, pk
    e = math.exp(-2.0 * abs(g0))
    T = [math.tanh(g0)]
    S = [4.0 * e / ((1.0 + e) * (1.0 + e))]
    out = [1.0 / (1.0 + e) if g0 >= 0 else e / (1.0 + e)]
    for k in range(1, order + 1):
        acc = 0.0
        for j in range(1, k + 1):
            acc += j * G[j] * S[k - j]
        tk = acc / k
        T.append(tk)
        acc = 0.0
        for j in range(k + 1):
            acc += T[j] * T[k - j]
        S.append(-acc)
        out.append(0.5 * _FACT[k] * tk)
    return out


def step_function(tau, sigma: float = 1.1, order: int = 5) -> np.ndarray:
    """The Gevrey step φ_σ(τ) and its derivatives with respect to τ.

    Parameters
    ----------
    tau : float or array_like
        Normalised time; below 0 the step is 0, above 1 it is 1.
    sigma : float
        Exponent σ > 0 of the step (Gevrey class 1 + 1/σ).
    order : int
        Highest derivative returned.

    Returns
    -------
    numpy.ndarray
        Shape ``(order + 1,) + np.shape(tau)``: row k is d^kφ/dτ^k.

    Examples
    --------
    >>> d = step_function([0.0, 0.5, 1.0], order=2)
    >>> d[0].tolist()
    [0.0, 0.5, 1.0]
    >>> bool(d[1, 1] > 0), float(d[2, 1])        # steepest, inflection in the middle
    (True, 0.0)
    """
    if not sigma > 0:
        raise ValueError(f"Gevrey step: sigma must be positive, got {sigma!r}")
    if order < 0:
        raise ValueError(f"Gevrey step: order must be >= 0, got {order!r}")
    tau = np.asarray(tau, dtype=float)
    shape = tau.shape
    t = np.atleast_1d(tau).ravel()
    out = np.zeros((order + 1, t.size))
    out[0] = (t >= 0.5).astype(float)
    inner = (t > 0.0) & (t < 1.0)
    if inner.any():
        ti = t[inner]
        with np.errstate(over="ignore", divide="ignore", under="ignore"):  # ±inf at ends: fine
            g0 = 2.0 * (2.0 * ti - 1.0) / (4.0 * ti * (1.0 - ti)) ** sigma
        live = np.abs(g0) < _G_CUTOFF
        G = _series_g(ti[live], sigma, order)
        T = _series_tanh(G)
        vals = np.zeros((order + 1, ti.size))
        vals[0] = (g0 > 0).astype(float)
        fact = np.array([math.factorial(k) for k in range(order + 1)])[:, None]
        phi = 0.5 * fact * T
        # value as a logistic function: accurate to full relative precision near 0 and 1
        gl = G[0]
        el = np.exp(-2.0 * np.abs(gl))
        phi[0] = np.where(gl >= 0, 1.0 / (1.0 + el), el / (1.0 + el))
        vals[:, live] = phi
        out[:, inner] = vals
    return out.reshape((order + 1,) + shape)


@dataclass(frozen=True)
class Transition:
    """A Gevrey transition of one signal from ``start`` to ``end`` in ``duration`` seconds.

    It begins at time ``t0``; before it the value is ``start``, after ``t0 + duration`` it
    is ``end``; all derivatives are continuous everywhere.

    Examples
    --------
    >>> tr = Transition(t0=1.0, duration=2.0, start=0.0, end=3.0)
    >>> tr.evaluate(np.array([0.0, 2.0, 5.0]), order=1).round(6).tolist()
    [[0.0, 1.5, 3.0], [0.0, 3.0, 0.0]]
    """

    t0: float
    duration: float
    start: float
    end: float
    sigma: float = 1.1

    def __post_init__(self):
        for name in ("t0", "duration", "start", "end", "sigma"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise ValueError(f"Transition: {name} must be finite, got {v!r}")
        if self.duration <= 0:
            raise ValueError(f"Transition: duration must be positive, got {self.duration!r}")
        if self.sigma <= 0:
            raise ValueError(f"Transition: sigma must be positive, got {self.sigma!r}")

    @property
    def t1(self) -> float:
        """End time of the transition."""
        return self.t0 + self.duration

    def evaluate(self, t, order: int = 5) -> np.ndarray:
        """Value and time derivatives 0..order at times ``t`` (shape ``(order+1,) + shape(t)``)."""
        t = np.asarray(t, dtype=float)
        phi = step_function((t - self.t0) / self.duration, self.sigma, order)
        scale = (self.end - self.start) / self.duration ** np.arange(order + 1)
        out = phi * scale.reshape((-1,) + (1,) * t.ndim)
        out[0] += self.start
        return out

    def evaluate_scalar(self, t: float, order: int = 5) -> list[float]:
        """Value and derivatives at one time, as a list of floats (no numpy)."""
        T = self.duration
        phi = step_scalar((t - self.t0) / T, self.sigma, order)
        d = self.end - self.start
        out = [self.start + d * phi[0]]
        scale = d
        for k in range(1, order + 1):
            scale /= T
            out.append(scale * phi[k])
        return out

    def to_dict(self) -> dict:
        """Plain-JSON form (for run logs)."""
        return {k: float(v) for k, v in asdict(self).items()}
