"""The full helicopter model on generated code: D(q), C(q, q'), g(q), B(q) and the dynamics.

No SymPy here: the functions come from ``heli_lib/generated/model_math.py``, written by
:mod:`heli_lib.symbolic.codegen` from the symbolic derivation.
"""
from __future__ import annotations

import numpy as np

from .generated import model_math
from .params import Parameters

__all__ = ["HelicopterModel", "as_configuration"]


def as_configuration(x, name: str = "q") -> np.ndarray:
    """``x`` as a float array of shape (3,), or a ``ValueError`` saying what is wrong.

    >>> as_configuration([0, 0.1, 0]).tolist()
    [0.0, 0.1, 0.0]
    >>> as_configuration([0, 1])
    Traceback (most recent call last):
    ...
    ValueError: q must have shape (3,) = [travel, elevation, pitch], got shape (2,)
    """
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 numbers [travel, elevation, pitch], got {x!r}") from None
    if a.shape != (3,):
        raise ValueError(f"{name} must have shape (3,) = [travel, elevation, pitch], got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a


def solve_spd3(A, b) -> tuple[float, float, float]:
    """x with A x = b for a symmetric positive definite 3x3 A (nested lists), by Cholesky.

    >>> [round(x, 12) for x in solve_spd3([[4.0, 2.0, 0.0], [2.0, 3.0, 0.0], [0.0, 0.0, 2.0]], [2.0, 1.0, 4.0])]
    [0.5, 0.0, 2.0]
    """
    l00 = A[0][0] ** 0.5
    l10 = A[1][0] / l00
    l20 = A[2][0] / l00
    l11 = (A[1][1] - l10 * l10) ** 0.5
    l21 = (A[2][1] - l20 * l10) / l11
    l22 = (A[2][2] - l20 * l20 - l21 * l21) ** 0.5
    y0 = b[0] / l00
    y1 = (b[1] - l10 * y0) / l11
    y2 = (b[2] - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return (x0, x1, x2)


class HelicopterModel:
    """The Lagrangian model D(q) q'' + C(q, q') q' + g(q) = B(q) F of the 3-DOF helicopter.

    Parameters
    ----------
    params : Parameters
        The rig's parameters (``Parameters.default()`` for the Quanser-like defaults).
    modified_forces : bool
        Use the paper's modified generalized forces (25) instead of (20).

    Examples
    --------
    >>> m = HelicopterModel(Parameters.default())
    >>> D = m.mass_matrix([0.0, 0.3, 0.1])
    >>> bool(np.allclose(D, D.T))
    True
    >>> ddq = m.forward_dynamics([0, 0, 0], [0, 0, 0], [0.0, 0.0])
    >>> bool(ddq[1] > 0)              # without thrust the helicopter body falls: q2 grows
    True
    """

    def __init__(self, params: Parameters | None = None, modified_forces: bool = False):
        if params is not None and not callable(getattr(params, "vector", None)):
            raise TypeError(f"HelicopterModel: params must be a Parameters (e.g. "
                            f"Parameters.default() or Parameters.from_toml(path)), got "
                            f"{type(params).__name__} {params!r}")
        self.params = Parameters.default() if params is None else params
        self.p = tuple(float(v) for v in self.params.vector())
        # lumped coefficients: every parameter product the model needs, computed once
        self.k = tuple(float(v) for v in model_math.lumped_parameters(self.p))
        self.modified_forces = modified_forces
        self._B = model_math.input_matrix_modified if modified_forces else model_math.input_matrix

    def mass_matrix(self, q) -> np.ndarray:
        """D(q), shape (3, 3), eq. (12)."""
        return np.array(model_math.mass_matrix(as_configuration(q), self.k))

    def coriolis_matrix(self, q, dq) -> np.ndarray:
        """C(q, q'), shape (3, 3), from the Christoffel symbols; dD/dt - 2C is skew-symmetric."""
        return np.array(model_math.coriolis_matrix(as_configuration(q), as_configuration(dq, "dq"), self.k))

    def gravity_vector(self, q) -> np.ndarray:
        """g(q) = ∂U/∂q, shape (3,)."""
        return np.array(model_math.gravity_vector(as_configuration(q), self.k))

    def input_matrix(self, q) -> np.ndarray:
        """B(q), shape (3, 2): generalized forces Q = B(q) [F_b, F_f]."""
        return np.array(self._B(as_configuration(q), self.k))

    def potential_energy(self, q) -> float:
        """U(q), J."""
        return float(model_math.potential_energy(as_configuration(q), self.k))

    def kinetic_energy(self, q, dq) -> float:
        """T = ½ q'ᵀ D(q) q', J."""
        dq = as_configuration(dq, "dq")
        return float(0.5 * dq @ self.mass_matrix(q) @ dq)

    def energy(self, q, dq) -> float:
        """Total energy T + U, J."""
        return self.kinetic_energy(q, dq) + self.potential_energy(q)

    def generalized_forces(self, q, F) -> np.ndarray:
        """Q = B(q) F for thrusts F = [F_b, F_f] in N."""
        try:
            F = np.asarray(F, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"F must be 2 numbers [F_b, F_f] in N, got {F!r}") from None
        if F.shape != (2,):
            raise ValueError(f"F must have shape (2,) = [F_b, F_f], got shape {F.shape}")
        if not np.isfinite(F).all():
            raise ValueError(f"F must be finite, got {F.tolist()}")
        return self.input_matrix(q) @ F

    def forward_dynamics(self, q, dq, F, tau=None) -> np.ndarray:
        """q'' = D(q)⁻¹ (B(q) F + τ - C(q, q') q' - g(q)) by a linear solve.

        ``tau`` adds joint torques (friction, disturbances), shape (3,).
        """
        q = as_configuration(q)
        dq = as_configuration(dq, "dq")
        rhs = self.generalized_forces(q, F) - np.array(model_math.bias_forces(q, dq, self.k))
        if tau is not None:
            rhs = rhs + as_configuration(tau, "tau")
        return np.linalg.solve(self.mass_matrix(q), rhs)

    def acceleration(self, q, dq, F, tau=(0.0, 0.0, 0.0)) -> tuple[float, float, float]:
        """Fast, unchecked :meth:`forward_dynamics` on plain floats, for integrator inner loops.

        Solves D q'' = rhs by a 3x3 Cholesky factorization in pure Python (D is symmetric
        positive definite), which beats ``numpy.linalg.solve`` on such small systems.
        """
        k = self.k
        D = model_math.mass_matrix(q, k)
        h = model_math.bias_forces(q, dq, k)
        B = self._B(q, k)
        Fb, Ff = F
        r = [B[i][0] * Fb + B[i][1] * Ff + tau[i] - h[i] for i in range(3)]
        return solve_spd3(D, r)

    def __call__(self, t, x, u, params=None):
        """``nlsys``-style state derivative f(t, x, u, params) with x = [q, q'], u = [F_b, F_f]."""
        try:
            x = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"x must be 6 numbers [q1, q2, q3, dq1, dq2, dq3], got {x!r}") from None
        if x.shape != (6,):
            raise ValueError(f"x must have shape (6,) = [q1, q2, q3, dq1, dq2, dq3], "
                             f"got shape {x.shape}")
        return np.concatenate([x[3:], self.forward_dynamics(x[:3], x[3:], u)])
