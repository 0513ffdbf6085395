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

from ..generated import controller_math
from ..params import Parameters

__all__ = ["Coefficients", "SimplifiedModel", "COEFFICIENT_NAMES", "ASYMMETRY_NAMES",
           "EXTENDED_NAMES"]


@dataclass(frozen=True)
class Coefficients:
    """The lumped parameters of the design model (27), extended for asymmetric rigs.

    Each is a combination of the rig's parameters (:func:`heli_lib.symbolic.simplified.coefficient_definitions`):

    ========  ==========================================  =====
    name      definition                                  unit
    ========  ==========================================  =====
    a1        coefficient of sin q2 in U                  N m
    a2        coefficient of cos q2 in U                  N m
    a3        -g m3 z3 (U has -a3 cos q2 cos q3)          N m
    d11..d33  diagonal of D(0)                            kg m²
    a_x       arm length a_x3                             m
    a_y       mean motor offset (a_y4 + a_y5)/2           m
    a4        g m3 y3 (U has -a4 cos q2 sin q3)           N m
    a_dy      half the motor offset difference            m
              (a_y4 - a_y5)/2
    ========  ==========================================  =====

    The paper's (27) has ``a4 = a_dy = 0`` (:attr:`is_symmetric`); then the generated code
    of (27) runs, else that of the extended (27) (:mod:`heli_lib.symbolic.simplified`).

    >>> from heli_lib import Parameters
    >>> c = Coefficients.from_parameters(Parameters.default())
    >>> c.is_symmetric, len(c.as_tuple()), len(c.as_extended_tuple())
    (True, 8, 10)
    """

    a1: float
    a2: float
    a3: float
    d11: float
    d22: float
    d33: float
    a_x: float
    a_y: float
    a4: float = 0.0
    a_dy: float = 0.0

    @classmethod
    def from_parameters(cls, params: Parameters, approximate: bool = False) -> "Coefficients":
        """Coefficients of a rig, from the generated formulas of :mod:`.simplified`.

        A lateral centre-of-mass offset of the body (``y3 != 0``) and unequal motor offsets
        (``a_y4 != a_y5``) are carried exactly as ``a4`` and ``a_dy``. ``approximate=True``
        drops them (the paper's (27) with the mean motor offset), for comparison.

        A parameter file with identified ``[lumped]`` coefficients
        (:class:`~heli_lib.params.Lumped`) gives them directly: they are used as given.
        """
        lumped = getattr(params, "lumped", None)
        if lumped is not None:
            return cls.from_lumped(lumped, approximate)
        p = [float(v) for v in params.vector()]
        c = [float(v) for v in controller_math.coefficients(p)]
        if approximate:
            return cls(*c)
        a4, a_dy = (float(v) for v in controller_math.asymmetry_coefficients(p))
        return cls(*c, a4=a4, a_dy=a_dy)

    @classmethod
    def from_lumped(cls, lumped, approximate: bool = False) -> "Coefficients":
        """Coefficients as identified (:class:`~heli_lib.params.Lumped`), not composed;
        ``approximate=True`` drops a4 and a_dy as for composed ones.

        >>> from heli_lib.params import Lumped
        >>> Coefficients.from_lumped(Lumped(1.0, 2.0, 0.05, -0.7, 0.3, 0.15, 0.01, 0.66, 0.178)).a4
        0.01
        """
        vals = {f.name: float(getattr(lumped, f.name)) for f in fields(cls)}
        if approximate:
            vals.update(a4=0.0, a_dy=0.0)
        return cls(**vals)

    @property
    def is_symmetric(self) -> bool:
        """True for the paper's (27): ``a4 = a_dy = 0`` exactly."""
        return self.a4 == 0.0 and self.a_dy == 0.0

    def as_tuple(self) -> tuple[float, ...]:
        """The coefficients of the paper's (27), in :data:`COEFFICIENT_NAMES` order."""
        return astuple(self)[:len(COEFFICIENT_NAMES)]

    def as_extended_tuple(self) -> tuple[float, ...]:
        """All coefficients, in :data:`EXTENDED_NAMES` order (the extended generated code)."""
        return astuple(self)

    def accelerations(self, q, u, tau=None) -> list[float]:
        """q'' of (27) at q = (q1, q2, q3), u = (u1, u2), with joint torques ``tau`` (3)."""
        if tau is None and self.is_symmetric:
            return controller_math.simplified_rhs(q, u, self.as_tuple())
        return controller_math.simplified_rhs_ext(q, u, self.as_extended_tuple(),
                                     (0.0, 0.0, 0.0) if tau is None else tau)

    def hover_thrust(self, q2: float = 0.0, q3: float = 0.0) -> float:
        """u1 that holds q2 at rest (from (27b) with q2'' = 0)."""
        ddq = self.accelerations([0.0, q2, q3], [0.0, 0.0])
        # (27b) is affine in u1 with slope -a_x cos q3 / d22
        return float(ddq[1] * self.d22 / (self.a_x * np.cos(q3)))


#: The two coefficients of an asymmetric rig (zero on the paper's rig).
ASYMMETRY_NAMES: tuple[str, ...] = ("a4", "a_dy")
#: The names of the paper's coefficients of (27), in the order of its generated code;
#: the symbolic derivation (:mod:`heli_lib.symbolic.simplified`) uses the same names.
COEFFICIENT_NAMES: tuple[str, ...] = tuple(f.name for f in fields(Coefficients)
                                           if f.name not in ASYMMETRY_NAMES)
#: All coefficients, in the order of the extended generated code.
EXTENDED_NAMES: tuple[str, ...] = COEFFICIENT_NAMES + ASYMMETRY_NAMES


class SimplifiedModel:
    """The simplified plant (27) on generated code: q'' = f(q, u1, u2).

    Parameters
    ----------
    coefficients : Coefficients
    """

    def __init__(self, coefficients: Coefficients):
        self.coefficients = coefficients
        self._c = coefficients.as_tuple()

    def accelerations(self, q, u, tau=None) -> list[float]:
        """q'' for q = (q1, q2, q3) and u = (u1, u2) (and joint torques ``tau``, extended)."""
        if tau is None and self.coefficients.is_symmetric:
            return controller_math.simplified_rhs(q, u, self._c)
        return self.coefficients.accelerations(q, u, tau)

    def rhs(self, t: float, x, u) -> np.ndarray:
        """State derivative for x = (q, dq) (length 6), as solve_ivp wants it."""
        return np.concatenate([x[3:6], self.accelerations(x[:3], u)])
