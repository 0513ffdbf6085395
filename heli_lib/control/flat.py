"""The flat parametrization of (27): state and inputs from y = (q1, q2) and y', ..., y⁽⁴⁾.

q1, q2 and their rates are the outputs; the pitch q3 is the root of the implicit equation
R(q3; y1'', y2, y2'') = 0 (:func:`heli_lib.symbolic.flat.implicit_equation`), found
by :func:`scipy.optimize.brentq` in (-90°, 90°). q3', q3'' follow by implicit
differentiation; u1 from (27b), u2 from (27c). All on generated code, no SymPy.

>>> from heli_lib import Parameters
>>> from heli_lib.control.reference import travel_preset
>>> flat = FlatParametrization.from_parameters(Parameters.default())
>>> pt = flat.point(travel_preset().evaluate(0.0))      # steady hover at q = 0
>>> [round(abs(v), 9) for v in pt.q], round(pt.u1, 4), round(abs(pt.u2), 9)
([0.0, 0.0, 0.0], 0.9676, 0.0)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..generated import controller_math
from ..params import Parameters
from .coefficients import Coefficients
from .errors import NoPitchSolutionError, SingularityError

__all__ = ["FlatPoint", "FlatTrajectory", "FlatParametrization"]

_EDGE = 1e-9            # bracket (-pi/2 + _EDGE, pi/2 - _EDGE): cos q3 > 0 strictly
_DR_TOL = 1e-9          # relative |dR/dq3| below which the implicit function theorem fails
_SCAN = 36              # 5° intervals: finds every root apart by more than that
_GRID = [-math.pi / 2 + _EDGE + (math.pi - 2 * _EDGE) * i / _SCAN for i in range(_SCAN + 1)]


@dataclass(frozen=True)
class FlatPoint:
    """State (q, dq), pitch acceleration and inputs at one instant."""

    t: float
    q: tuple[float, float, float]
    dq: tuple[float, float, float]
    ddq3: float
    u1: float
    u2: float

    @property
    def thrusts(self) -> tuple[float, float]:
        """(F_b, F_f) = ((u1 + u2)/2, (u1 - u2)/2)."""
        return 0.5 * (self.u1 + self.u2), 0.5 * (self.u1 - self.u2)


@dataclass(frozen=True)
class FlatTrajectory:
    """The flat parametrization along a time grid: arrays of length N."""

    t: np.ndarray
    q: np.ndarray      # (3, N)
    dq: np.ndarray     # (3, N)
    ddq3: np.ndarray
    u1: np.ndarray
    u2: np.ndarray

    @property
    def thrusts(self) -> np.ndarray:
        """(2, N): F_b, F_f."""
        return np.stack([0.5 * (self.u1 + self.u2), 0.5 * (self.u1 - self.u2)])


class FlatParametrization:
    """State and inputs of (27) from the flat outputs.

    Parameters
    ----------
    coefficients : Coefficients
        Of the simplified model (27).
    """

    def __init__(self, coefficients: Coefficients):
        self.coefficients = coefficients
        if coefficients.is_symmetric:
            self._c = coefficients.as_tuple()
            self._residual, self._state = controller_math.flat_residual, controller_math.flat_state
        else:  # the extended (27), without joint torques
            self._c = coefficients.as_extended_tuple()
            tau = (0.0,) * 7
            self._residual = lambda q3, r1, r2, c: controller_math.flat_residual_ext(q3, r1, r2, c, tau)
            self._state = lambda q3, r1, r2, c: controller_math.flat_state_ext(q3, r1, r2, c, tau)

    @classmethod
    def from_parameters(cls, params: Parameters, approximate: bool = False) -> "FlatParametrization":
        """From a rig's parameters (see :meth:`Coefficients.from_parameters`)."""
        return cls(Coefficients.from_parameters(params, approximate))

    def pitch(self, yjet, t: float = float("nan")) -> float:
        """The root q3 of R(q3; y) = 0 in (-90°, 90°) nearest to level pitch.

        R is sampled on :data:`_SCAN` intervals of (-90°, 90°); of the intervals where it
        changes sign, the one nearest q3 = 0 is refined by :func:`scipy.optimize.brentq`.
        Raises :class:`NoPitchSolutionError` when R has no sign change (no thrust direction
        realises the demanded travel acceleration at that elevation).
        """
        r1, r2 = self._jets(yjet)
        c = self._c

        def R(x):
            return self._residual((x,), r1, r2, c)

        vals = [R(x) for x in _GRID]
        best = None
        for i in range(_SCAN):
            a, b = vals[i], vals[i + 1]
            if not (math.isfinite(a) and math.isfinite(b)):
                continue
            if a == 0.0 or a * b < 0.0:
                mid = abs(_GRID[i] + _GRID[i + 1])
                if best is None or mid < best[0]:
                    best = (mid, i)
        if vals[-1] == 0.0 and best is None:
            return _GRID[-1]
        if best is None:
            raise NoPitchSolutionError(
                t, "R(q3) at q3 = -90°", vals[0], "a sign change of the implicit pitch equation in (-90°, 90°)",
                "the demanded travel acceleration and elevation need a thrust the pitch cannot give")
        i = best[1]
        if vals[i] == 0.0:
            return _GRID[i]
        from scipy.optimize import brentq   # loaded when a root is refined: it is slow to import

        return brentq(R, _GRID[i], _GRID[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)

    def point(self, yjet, t: float = float("nan")) -> FlatPoint:
        """Everything at one instant from ``yjet`` of shape (2, K >= 5) (rows y1, y2)."""
        r1, r2 = self._jets(yjet)
        q3 = self.pitch(yjet, t)
        dq3, ddq3, u1, u2, dR = self._state((q3,), r1, r2, self._c)
        scale = abs(self.coefficients.d11 * r1[2]) + abs(self.coefficients.a1) + abs(self.coefficients.a3)
        if abs(dR) < _DR_TOL * scale or not math.isfinite(u2):
            raise SingularityError(t, "dR/dq3", dR, "a nonzero derivative of the pitch equation",
                                   "the flat parametrization is singular here")
        return FlatPoint(t, (r1[0], r2[0], q3), (r1[1], r2[1], dq3), ddq3, u1, u2)

    def along(self, reference, t) -> FlatTrajectory:
        """The flat parametrization of ``reference`` on the time grid ``t``."""
        t = np.asarray(t, dtype=float)
        Y = reference.evaluate_array(t, max(5, reference.order))
        n = t.size
        q, dq = np.zeros((3, n)), np.zeros((3, n))
        ddq3, u1, u2 = np.zeros(n), np.zeros(n), np.zeros(n)
        for j in range(n):
            pt = self.point(Y[:, :, j], t[j])
            q[:, j], dq[:, j] = pt.q, pt.dq
            ddq3[j], u1[j], u2[j] = pt.ddq3, pt.u1, pt.u2
        return FlatTrajectory(t, q, dq, ddq3, u1, u2)

    @staticmethod
    def _jets(yjet):
        y = np.asarray(yjet, dtype=float)
        if y.ndim != 2 or y.shape[0] != 2 or y.shape[1] < 5:
            raise ValueError(f"flat parametrization: expected a jet of shape (2, K >= 5), got {y.shape}")
        return tuple(y[0, :5].tolist()), tuple(y[1, :5].tolist())
