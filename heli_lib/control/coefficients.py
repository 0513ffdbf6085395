"""Numeric coefficients of the simplified model (27) and the model itself (no SymPy).

>>> from heli_lib import Parameters
>>> c = Coefficients.from_parameters(Parameters.default())
>>> round(c.hover_thrust(), 4)                      # u1 = F_b + F_f in hover at q = 0
0.9676
>>> m = SimplifiedModel(c)
>>> [abs(round(v, 12)) for v in m.accelerations([0, 0, 0], [c.hover_thrust(), 0.0])]
[0.0, 0.0, 0.0]
"""
from __future__ import annotations

from dataclasses import astuple, dataclass, fields

import numpy as np

from ..generated import controller_math as _g
from ..params import Parameters
from .errors import ModelStructureError

__all__ = ["Coefficients", "SimplifiedModel", "COEFFICIENT_NAMES"]

_STRUCTURE_TOL = 1e-9  # relative: below this an asymmetry is rounding, not a rig property


@dataclass(frozen=True)
class Coefficients:
    """a1, a2, a3 (N m), d11, d22, d33 (kg m²), a_x, a_y (m) of (27)."""

    a1: float
    a2: float
    a3: float
    d11: float
    d22: float
    d33: float
    a_x: float
    a_y: float

    @classmethod
    def from_parameters(cls, params: Parameters, approximate: bool = False) -> "Coefficients":
        """Coefficients of a rig, from the generated formulas of :mod:`.simplified`.

        (27) assumes ``a_y4 = a_y5`` and ``y3 = 0``; a rig that differs is refused with
        :class:`ModelStructureError`, unless ``approximate=True`` (then a_y is the mean
        motor offset and the ``sin q3 cos q2`` potential term is dropped).

        A parameter file with identified ``[lumped]`` coefficients
        (:class:`~heli_lib.params.Lumped`) gives (27) directly: they are used as given.
        """
        lumped = getattr(params, "lumped", None)
        if lumped is not None:
            return cls.from_lumped(lumped, approximate)
        p = [float(v) for v in params.vector()]
        c = [float(v) for v in _g.coefficients(p)]
        y3_term, dy = (float(v) for v in _g.structure_residual(p))
        if not approximate:
            scale = max(abs(c[0]), abs(c[2]), 1e-12)
            if abs(y3_term) > _STRUCTURE_TOL * scale:
                raise ModelStructureError(
                    f"simplified model (27): body 3 has a lateral centre-of-mass offset "
                    f"(g m3 y3 = {y3_term:.3g} N m); (27) needs y3 = 0 (approximate=True drops it)")
            if abs(dy) > _STRUCTURE_TOL * c[7]:
                raise ModelStructureError(
                    f"simplified model (27): motor offsets differ (a_y4 - a_y5 = {dy:.3g} m); "
                    f"(27) needs a_y4 = a_y5 (approximate=True uses their mean)")
        return cls(*c)

    @classmethod
    def from_lumped(cls, lumped, approximate: bool = False) -> "Coefficients":
        """Coefficients as identified (:class:`~heli_lib.params.Lumped`), not composed.

        >>> from heli_lib.params import Lumped
        >>> Coefficients.from_lumped(Lumped(1.0, 2.0, 0.05, -0.7, 0.3, 0.15, 0.0, 0.66, 0.178)).d22
        2.0
        """
        if lumped.a4 != 0.0 and not approximate:
            scale = max(abs(lumped.a1), abs(lumped.a3), 1e-12)
            if abs(lumped.a4) > _STRUCTURE_TOL * scale:
                raise ModelStructureError(
                    f"simplified model (27): the identified off-axis term a4 = g m3 y3 = "
                    f"{lumped.a4:.3g} N m is not zero; (27) needs y3 = 0 "
                    "(approximate=True drops it)")
        return cls(**{f.name: float(getattr(lumped, f.name)) for f in fields(cls)})

    def as_tuple(self) -> tuple[float, ...]:
        """In the order the generated code takes (:data:`COEFFICIENT_NAMES`)."""
        return astuple(self)

    def hover_thrust(self, q2: float = 0.0, q3: float = 0.0) -> float:
        """u1 that holds q2 at rest (from (27b) with q2'' = 0)."""
        ddq = _g.simplified_rhs([0.0, q2, q3], [0.0, 0.0], self.as_tuple())
        # (27b) is affine in u1 with slope -a_x cos q3 / d22
        return float(ddq[1] * self.d22 / (self.a_x * np.cos(q3)))


#: The coefficients' names in the order of the generated code: the fields of
#: :class:`Coefficients`, which the symbolic derivation (:mod:`.simplified`) also uses.
COEFFICIENT_NAMES: tuple[str, ...] = tuple(f.name for f in fields(Coefficients))


class SimplifiedModel:
    """The simplified plant (27) on generated code: q'' = f(q, u1, u2).

    Parameters
    ----------
    coefficients : Coefficients
    """

    def __init__(self, coefficients: Coefficients):
        self.coefficients = coefficients
        self._c = coefficients.as_tuple()

    def accelerations(self, q, u) -> list[float]:
        """q'' for q = (q1, q2, q3) and u = (u1, u2)."""
        return _g.simplified_rhs(q, u, self._c)

    def rhs(self, t: float, x, u) -> np.ndarray:
        """State derivative for x = (q, dq) (length 6), as solve_ivp wants it."""
        return np.concatenate([x[3:6], self.accelerations(x[:3], u)])
