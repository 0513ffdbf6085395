"""Numeric cross-check of V (17) at a point by finite differences (no SymPy).

Independent of the symbolic path: ζ is a null vector of P(q) from an SVD, the Christoffel
symbols come from central differences of D(q), and ∂_i ζ from central differences of ζ.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["numeric_annihilator", "numeric_V"]


def numeric_annihilator(P: Callable, q, k: int) -> np.ndarray:
    """Null vector of the (n-1, n) array ``P(q)``, scaled so that component k is 1.

    >>> numeric_annihilator(lambda q: np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]),
    ...                     np.zeros(3), 2).round(12)
    array([ 0., -1.,  1.])
    """
    _, _, vt = np.linalg.svd(np.atleast_2d(np.asarray(P(q), dtype=float)))
    z = vt[-1]
    return z / z[k]


def numeric_V(D: Callable, P: Callable, q, k: int, h: float = 1e-5) -> np.ndarray:
    """Columns ζ, ∇_{∂1}ζ, ..., ∇_{∂n}ζ at q, shape (n, n + 1), by finite differences.

    Parameters
    ----------
    D, P : callables q -> arrays (n, n) and (n - 1, n)
    q : array (n,)
    k : int
        Normalization ζ^k = 1 (the same as the symbolic annihilator's).
    h : float
        Finite-difference step.

    Examples
    --------
    Polar coordinates, P = dr: ζ = ∂θ and ∇_{∂r}ζ = ζ / r:

    >>> V = numeric_V(lambda q: np.diag([1.0, q[0]**2]), lambda q: np.array([[1.0, 0.0]]),
    ...               np.array([2.0, 0.3]), 1)
    >>> V.round(6)
    array([[ 0. ,  0. , -2. ],
           [ 1. ,  0.5,  0. ]])
    """
    q = np.asarray(q, dtype=float)
    n = q.size
    E = np.eye(n) * h
    Dq = np.asarray(D(q), dtype=float)
    dD = [(np.asarray(D(q + E[i]), float) - np.asarray(D(q - E[i]), float)) / (2 * h)
          for i in range(n)]
    # first kind Γ_lij = ½(∂_j D_li + ∂_i D_lj - ∂_l D_ij), then raise with D⁻¹
    G1 = np.empty((n, n, n))
    for l in range(n):
        for i in range(n):
            for j in range(n):
                G1[l, i, j] = 0.5 * (dD[j][l, i] + dD[i][l, j] - dD[l][i, j])
    G2 = np.linalg.solve(Dq, G1.reshape(n, n * n)).reshape(n, n, n)
    zeta = numeric_annihilator(P, q, k)
    cols = [zeta]
    for i in range(n):
        dz = (numeric_annihilator(P, q + E[i], k) - numeric_annihilator(P, q - E[i], k)) / (2 * h)
        cols.append(dz + G2[:, i, :] @ zeta)
    return np.column_stack(cols)
