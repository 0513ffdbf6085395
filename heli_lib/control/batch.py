"""The controller for N runs at once (numpy arrays), for Monte-Carlo studies.

One controller design (nominal parameters, one reference) acts on N plants whose states
come as arrays of shape (3, N); the generated numpy code broadcasts over the runs.

>>> import numpy as np
>>> from heli_lib import Parameters
>>> from heli_lib.control.reference import travel_preset
>>> ctl = BatchFlatnessController(Parameters.default(), travel_preset(), n=4)
>>> F = ctl.step(0.0, np.zeros((3, 4)), np.zeros((3, 4)))
>>> F.shape, bool(np.allclose(F[0], F[1]))
((2, 4), True)
"""
from __future__ import annotations

import numpy as np

from ..generated import controller_numpy as _gn
from ..params import Parameters
from .controller import FlatnessController, Gains
from .errors import SingularityError

__all__ = ["BatchFlatnessController"]


class BatchFlatnessController:
    """:class:`FlatnessController` (same laws, saturation, anti-windup) for ``n`` runs.

    Parameters
    ----------
    params, reference, gains, anti_windup, singular_tol, approximate
        As for :class:`FlatnessController` (the design is shared by all runs).
    n : int
        Number of runs.
    """

    def __init__(self, params: Parameters, reference, n: int, gains: Gains | None = None,
                 anti_windup: bool = True, singular_tol: float = 1e-3, approximate: bool = False):
        self.scalar = FlatnessController(params, reference, gains, anti_windup, singular_tol, approximate)
        self.reference, self.n = reference, int(n)
        self._kc = self.scalar._kc
        self.reset()

    def reset(self) -> None:
        """Integrators to zero, forget the previous sample."""
        self.xi = np.zeros((2, self.n))
        self._t_prev = None
        self._e_prev = np.zeros((2, self.n))
        self._hold = np.zeros(self.n, dtype=bool)
        self.saturated = np.zeros(self.n, dtype=bool)
        self.last_voltages = np.zeros((2, self.n))

    def step(self, t: float, q: np.ndarray, dq: np.ndarray, yd=None) -> np.ndarray:
        """Thrusts (2, n) for states q, dq of shape (3, n) at sample time ``t``."""
        s = self.scalar
        if self._t_prev is not None:
            dt = t - self._t_prev
            if dt < 0:
                raise ValueError(f"BatchFlatnessController.step: time went back from {self._t_prev} to {t}")
            grow = ~self._hold if s.anti_windup else np.ones(self.n, dtype=bool)
            self.xi += dt * self._e_prev * grow
        yd = self.reference.evaluate(t) if yd is None else np.asarray(yd)
        r1, r2 = yd[0, :5].tolist(), yd[1, :5].tolist()
        c2, c3 = np.cos(q[1]), np.cos(q[2])
        for name, v in (("cos q3", c3), ("cos q2", c2)):
            bad = np.abs(v) < s.singular_tol
            if bad.any():
                j = int(np.argmax(bad))
                raise SingularityError(t, f"{name} (run {j})", v[j], f"|{name}| >= {s.singular_tol:g}")
        with np.errstate(divide="ignore", invalid="ignore"):
            u1, u2, w, _, _, _, _ = _gn.control_law_fast(q, dq, self.xi, r1, r2, self._kc)
        bad = ~(np.abs(w) >= s._w_min) | ~np.isfinite(u2)
        if bad.any():
            j = int(np.argmax(bad))
            raise SingularityError(t, f"w = a_x u1 + a3 sin q2 sin² q3 (run {j})", w[j],
                                   f"|w| >= {s._w_min:.3g} N m", "the coefficient of u2 vanishes")
        V = np.stack([0.5 * (u1 + u2), 0.5 * (u1 - u2)]) / s.K_f
        sat = (np.abs(V) > s.v_max).any(axis=0)
        V = np.clip(V, -s.v_max, s.v_max)
        self._t_prev = t
        self._e_prev = np.stack([q[0] - r1[0], q[1] - r2[0]])
        self._hold = sat
        self.saturated = sat
        self.last_voltages = V
        return s.K_f * V
