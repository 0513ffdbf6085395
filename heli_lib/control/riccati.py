"""The discrete algebraic Riccati equation of a steady-state Kalman filter, in NumPy.

:func:`solve_filter_dare` returns what ``scipy.linalg.solve_discrete_are(A.T, C.T, Q, R)``
returns, the stabilizing solution P of

    P = A P Aᵀ - A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Q,

by the structure-preserving doubling algorithm (E. K.-W. Chu, H.-Y. Fan, W.-W. Lin,
C.-S. Wang, "Structure-preserving algorithms for periodic discrete-time algebraic Riccati
equations", Int. J. Control 77 (2004); B. D. O. Anderson, "Second-order convergent
algorithms for the steady-state Riccati equation", Int. J. Control 28 (1978)). Each step
doubles the horizon of the Riccati recursion, so a filter whose slowest error mode decays
like ``0.997ᵏ`` (a 1 ms observer with poles of a few rad/s) converges in about a dozen
steps of 9 x 9 solves.

Written out because importing ``scipy.linalg`` takes about a third of a second, which every
``heli sim`` and rig start with the model observer would pay for a 9 x 9 design. SciPy stays
the reference: a test checks both agree, and when doubling does not converge (a pencil
without a stabilizing solution, or one too ill-conditioned for it) the solver hands the
problem to SciPy, which then raises or solves it.

Examples
--------
A scalar random walk observed in white noise: P = P - P²/(P + r) + q, so P² = q (P + r).

>>> import numpy as np
>>> P = solve_filter_dare(np.eye(1), np.eye(1), np.eye(1) * 0.01, np.eye(1))
>>> round(float(P[0, 0]), 12), round((0.01 + (0.01**2 + 4 * 0.01) ** 0.5) / 2, 12)
(0.105124921973, 0.105124921973)
"""
from __future__ import annotations

import numpy as np

__all__ = ["solve_filter_dare"]


def solve_filter_dare(A: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray,
                      tol: float = 1e-14, max_steps: int = 60) -> np.ndarray:
    """Stabilizing solution P of the filter Riccati equation (module docstring).

    Parameters
    ----------
    A : (n, n) array
        The one-sample state map.
    C : (m, n) array
        The measurement map.
    Q, R : (n, n) and (m, m) arrays
        Process noise covariance (symmetric, positive semi-definite) and measurement noise
        covariance (symmetric, positive definite).
    tol : float
        Stop when a step changes P by less than ``tol`` relative (1-norm).
    max_steps : int
        Doubling steps before giving up on doubling and asking SciPy.

    Returns
    -------
    (n, n) ndarray
        P, the a priori error covariance of the steady-state filter.
    """
    A, C, Q, R = (np.asarray(x, float) for x in (A, C, Q, R))
    n = A.shape[0]
    eye = np.eye(n)
    # SDA on the dual (control-form) equation X = a'Xa - a'Xb (R + b'Xb)^-1 b'Xa + q with
    # a = A', b = C', q = Q: A_k -> 0, G_k -> the dual solution, H_k -> X = P
    Ak, Gk, Hk = A.T.copy(), C.T @ np.linalg.solve(R, C), Q.copy()
    with np.errstate(over="ignore", invalid="ignore"):   # divergence is checked below
        for _ in range(max_steps):
            W = eye + Gk @ Hk
            try:
                WA = np.linalg.solve(W, Ak)
                WG = np.linalg.solve(W, Gk)
            except np.linalg.LinAlgError:
                break
            H_next = Hk + Ak.T @ Hk @ WA
            Gk = Gk + Ak @ WG @ Ak.T
            Ak = Ak @ WA
            # the iterates are symmetric in exact arithmetic; keep them so in floating point
            H_next = 0.5 * (H_next + H_next.T)
            Gk = 0.5 * (Gk + Gk.T)
            change = np.linalg.norm(H_next - Hk, 1)
            Hk = H_next
            if not np.all(np.isfinite(Hk)):
                break
            if change <= tol * max(1.0, np.linalg.norm(Hk, 1)):
                if _residual(A, C, Q, R, Hk) <= 1e-10 * max(1.0, np.linalg.norm(Hk, 1)):
                    return Hk
                break
    from scipy.linalg import solve_discrete_are  # the general (QZ) method, and its errors

    return solve_discrete_are(A.T, C.T, Q, R)


def _residual(A, C, Q, R, P) -> float:
    """1-norm of the Riccati equation's residual at P."""
    APC = A @ P @ C.T
    rhs = A @ P @ A.T - APC @ np.linalg.solve(C @ P @ C.T + R, APC.T) + Q
    return float(np.linalg.norm(rhs - P, 1))
