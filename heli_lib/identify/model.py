"""The model in the coordinates that identification estimates (numeric, no SymPy).

The base parameters θ (``heli_lib/generated/identify_numpy.py``) are changed to coordinates
φ = W θ whose first entries are what the controller needs:

========  ==========================================  =======================
name      meaning                                     role
========  ==========================================  =======================
d11..d33  diag D(0) of (27)                           estimated
a1..a4    gravity coefficients of (27), a4 = g m3 y3  estimated
Kf_dy     K_f (a_y4 - a_y5)/2, unequal motor arms     estimated
b1..c3    viscous and Coulomb friction                estimated
Kf_ax     K_f a_x3, elevation thrust lever            gauge: the start file's
Kf_ay     K_f (a_y4 + a_y5)/2, pitch thrust lever     gauge: the start file's
I...      the remaining inertial base parameters      estimated where the logs
          (products of inertia, the q-dependence of   excite them, else held at
          D, ...): :data:`INERTIAL`                   the start file's values
others    K_f a_z3, a_z3 m3 y3                        held at the start file's
========  ==========================================  =======================

Why the inertial ones are estimated too: the controller does not use them, but the
regressor does, and a rig's own masses and centres of mass move them as much as they move
d22. Held at the start file's values they leave a model error in every row, which the
least squares puts into the estimated coordinates: on a hidden rig 8 % heavier than the
start file, ``I2yy + I3zz + ...`` (the elevation's share of the travel inertia, 1.08 in
the start file, 1.17 on the rig) and ``I3xy - m3 x3 y3`` (0 in the symmetric start file,
-0.010 on the rig) biased Kf_ax/d22 and a1/d22 by 5 %; estimated, by 0.1 %.
K_f a_z3 (the thrusts' lever height) hardly appears in the regressor, and a_z3 m3 y3 is
all but the same column as a4 = g m3 y3 at safe pitch angles: both stay held.

E = Y_b θ = Y_b W⁻¹ φ, so the regressor in φ is Y_b W⁻¹.

Two gauges. E = 0 is homogeneous, so the logs determine φ only up to a common factor:
Kf_ax is fixed at the start file's K_f a_x3. And the pitch equation is nearly homogeneous
on its own: it shares with the others only a3, which enters the elevation equation as
``a3 sin q2 cos q3``, hardly distinguishable from ``a2 sin q2`` at the small pitch angles
of a safe flight. So the pitch equation's scale is tied to the rest through the ratio of
the thrust levers, K_f a_y / K_f a_x = a_y / a_x: arm lengths, measured on the rig with a
ruler far better than any fit could give them. Kf_ay is fixed by it.

>>> from heli_lib import Parameters
>>> phi = Coordinates().phi(Parameters.default())
>>> round(phi["d22"], 4), phi["Kf_dy"]
(1.0531, 0.0)
"""
from __future__ import annotations

import numpy as np

from ..generated import identify_numpy

__all__ = ["Coordinates", "theta_of", "ESTIMATED", "GAUGE_NAMES", "CONTROLLER_NAMES",
           "INERTIAL"]

CONTROLLER_NAMES = ("d11", "d22", "d33", "a1", "a2", "a3", "a4")
ESTIMATED = CONTROLLER_NAMES + ("Kf_dy",) + identify_numpy.FRICTION_NAMES
GAUGE_NAMES = ("Kf_ax", "Kf_ay")


def theta_of(params) -> np.ndarray:
    """θ of a :class:`~heli_lib.params.Parameters` (friction from its file)."""
    fr = list(params.friction.viscous) + list(params.friction.coulomb)
    return np.array(identify_numpy.base_parameters(params.vector(), [params.actuator.K_f], fr), float)


class Coordinates:
    """The change of coordinates φ = W θ (see the module docstring)."""

    def __init__(self):
        n = identify_numpy.N_BASE
        rows, names = [], []
        w = {k: np.array(v) for k, v in identify_numpy.CONTROLLER_WEIGHTS.items()}
        i18, i19 = identify_numpy.BASE_NAMES.index("K_f*a_y4"), identify_numpy.BASE_NAMES.index("K_f*a_y5")
        dy = np.zeros(n)
        dy[i18], dy[i19] = 0.5, -0.5
        w["Kf_dy"] = dy
        for name in identify_numpy.FRICTION_NAMES:
            e = np.zeros(n)
            e[identify_numpy.BASE_NAMES.index(name)] = 1.0
            w[name] = e
        for name in ESTIMATED + GAUGE_NAMES:
            rows.append(w[name])
            names.append(name)
        # complete to a basis with unit rows of the remaining base parameters
        for j in range(n):
            e = np.zeros(n)
            e[j] = 1.0
            if np.linalg.matrix_rank(np.vstack(rows + [e])) > len(rows):
                rows.append(e)
                names.append(identify_numpy.BASE_NAMES[j])
        self.W = np.vstack(rows)
        if self.W.shape != (n, n):  # pragma: no cover - the weights are independent
            raise RuntimeError("the controller's combinations are not independent")
        self.Winv = np.linalg.inv(self.W)
        self.names = tuple(names)
        self.est = [self.names.index(k) for k in ESTIMATED]
        self.gauge = [self.names.index(k) for k in GAUGE_NAMES]
        self.fixed = [i for i in range(n) if i not in self.est and i not in self.gauge]

    def phi(self, params) -> dict[str, float]:
        """φ of a rig, by name."""
        return dict(zip(self.names, (self.W @ theta_of(params)).tolist()))

    def phi_vector(self, params) -> np.ndarray:
        return self.W @ theta_of(params)

    def theta(self, phi: np.ndarray) -> np.ndarray:
        return self.Winv @ phi

    def regressor(self, q, dq, ddq, V, sgn) -> np.ndarray:
        """Y_φ, shape (3, N_BASE, N): E = Y_φ φ."""
        n = q.shape[-1]
        Yb = np.array([np.broadcast_arrays(*row, np.zeros(n))[:-1]
                       for row in identify_numpy.regressor(q, dq, ddq, V, sgn)], float)
        return np.einsum("ikn,kj->ijn", Yb, self.Winv)


def _inertial() -> tuple[str, ...]:
    c = Coordinates()
    return tuple(c.names[i] for i in c.fixed if c.names[i].startswith("I"))


#: The base parameters of inertia that the coordinates leave over once the controller's
#: combinations are taken (products of inertia, the q-dependence of D): the linear step
#: estimates each that the logs excite (:func:`heli_lib.identify.fit.linear_fit`).
INERTIAL = _inertial()
