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

from ..actuator import Command
from ..generated import controller_numpy
from ..params import Parameters
from .controller import FlatnessController, Gains
from .errors import SingularityError

__all__ = ["BatchFlatnessController"]


class BatchFlatnessController:
    """:class:`FlatnessController` (same laws, saturation, anti-windup) for ``n`` runs.

    Parameters
    ----------
    params, reference, gains, anti_windup, singular_tol, approximate, friction_compensation
        As for :class:`FlatnessController` (the design is shared by all runs).
    n : int
        Number of runs.
    on_singular : {"raise", "stop"}
        ``"raise"``: a run near a singularity raises :class:`SingularityError` (naming the
        run); ``"stop"``: the run is marked in :attr:`failed` and gets 0 V from then on,
        while the other runs go on (for Monte-Carlo statistics).
    """

    def __init__(self, params: Parameters, reference, n: int, gains: Gains | None = None,
                 anti_windup: bool = True, singular_tol: float = 1e-3, approximate: bool = False,
                 on_singular: str = "raise", friction_compensation=None):
        if on_singular not in ("raise", "stop"):
            raise ValueError(f"on_singular must be 'raise' or 'stop', got {on_singular!r}")
        self.on_singular = on_singular
        self.scalar = FlatnessController(params, reference, gains, anti_windup, singular_tol, approximate,
                                         friction_compensation=friction_compensation)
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
        self.failed = np.zeros(self.n, dtype=bool)

    def step(self, t: float, q: np.ndarray, dq: np.ndarray, yd=None) -> np.ndarray:
        """Thrusts (2, n) of :meth:`sample`."""
        c = self.sample(t, q, dq, yd)
        return np.stack([c.F_b, c.F_f])

    def sample(self, t: float, q: np.ndarray, dq: np.ndarray, yd=None) -> Command:
        """The :class:`~heli_lib.actuator.Command` of arrays (n,) for states q, dq of shape
        (3, n) at sample time ``t``; the actuator is the scalar controller's."""
        s = self.scalar
        if self._t_prev is not None:
            dt = t - self._t_prev
            if dt < 0:
                raise ValueError(f"BatchFlatnessController.step: time went back from {self._t_prev} to {t}")
            grow = ~self._hold if s.anti_windup else np.ones(self.n, dtype=bool)
            self.xi += dt * self._e_prev * grow
        yd = self.reference.evaluate(t) if yd is None else np.asarray(yd)
        r1, r2 = yd[0, :5].tolist(), yd[1, :5].tolist()
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if s.extended:
                u1, u2, w, _, _, c2, c3 = controller_numpy.control_law_fast_ext(q, dq, self.xi, r1, r2,
                                                                   s.torques(r1, r2, dq), self._kc)
            else:
                u1, u2, w, _, _, c2, c3 = controller_numpy.control_law_fast(q, dq, self.xi, r1, r2, self._kc)
            checks = (
                ("cos q3", c3, np.abs(c3) < s.singular_tol, f"|cos q3| >= {s.singular_tol:g}"),
                ("cos q2", c2, np.abs(c2) < s.singular_tol, f"|cos q2| >= {s.singular_tol:g}"),
                (s._w_name, w, ~(np.abs(w) >= s._w_min) | ~np.isfinite(u2),
                 f"|w| >= {s._w_min:.3g} N m"),
            )
        for name, v, bad, limit in checks:
            bad = np.broadcast_to(bad, (self.n,)) & ~self.failed
            if bad.any():
                if self.on_singular == "raise":
                    j = int(np.argmax(bad))
                    raise SingularityError(t, f"{name} (run {j})", np.broadcast_to(v, (self.n,))[j], limit)
                self.failed |= bad
        u1 = np.where(self.failed, 0.0, u1)
        u2 = np.where(self.failed, 0.0, u2)
        cmd = s.actuator.command_array(0.5 * (u1 + u2), 0.5 * (u1 - u2))
        self._t_prev = t
        self._e_prev = np.stack([q[0] - r1[0], q[1] - r2[0]])
        self._hold = self.saturated = cmd.limited != 0
        return cmd
