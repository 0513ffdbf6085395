"""Levi-Civita connection of a metric D(q), computed from D alone.

Index conventions (as in the model chapters): first kind
``Γ_kij = ½(∂_j D_ki + ∂_i D_kj - ∂_k D_ij)`` (the lowered index first), second kind
``Γ^k_ij = (D⁻¹)_kl Γ_lij``. The covariant derivative of a vector field X along ∂_i is
``(∇_{∂i} X)^k = ∂_i X^k + Γ^k_ij X^j``. The *lowered* form ``D ∇_{∂i} X`` needs only the
first-kind symbols, so no symbolic inverse of D is formed; the flatness analysis works
with it (rank and metric orthogonality are the same for V and D V).
"""
from __future__ import annotations

from typing import Sequence

import sympy as sp

__all__ = ["christoffel_first_kind", "christoffel_second_kind", "covariant_derivative",
           "solve_metric",
           "lowered_covariant_derivative", "lowered_covariant_derivative_along"]


def christoffel_first_kind(D: sp.Matrix, q: Sequence[sp.Symbol]) -> list:
    """Christoffel symbols of the first kind, ``G[k][i][j] = Γ_kij``.

    Examples
    --------
    Polar coordinates of the plane, metric diag(1, r²):

    >>> import sympy as sp
    >>> r, th = sp.symbols("r theta", positive=True)
    >>> G = christoffel_first_kind(sp.diag(1, r**2), [r, th])
    >>> G[0][1][1], G[1][0][1]
    (-r, r)
    """
    n = len(q)
    dD = [sp.Matrix(D).diff(qi) for qi in q]
    return [[[sp.Rational(1, 2) * (dD[j][k, i] + dD[i][k, j] - dD[k][i, j])
              for j in range(n)] for i in range(n)] for k in range(n)]


def christoffel_second_kind(D: sp.Matrix, q: Sequence[sp.Symbol], G1: list | None = None,
                            simplify: bool = True) -> list:
    """Christoffel symbols of the second kind, ``G[k][i][j] = Γ^k_ij = (D⁻¹)_kl Γ_lij``.

    D⁻¹ is written as adj(D) / det D with the cofactors multiplied out but not expanded, so
    a large symbolic metric (the helicopter's D(q) with every inertia a symbol) stays
    tractable; ``simplify`` cancels each entry to a canonical fraction (for small metrics).

    >>> import sympy as sp
    >>> r, th = sp.symbols("r theta", positive=True)
    >>> G = christoffel_second_kind(sp.diag(1, r**2), [r, th])
    >>> G[0][1][1], G[1][0][1]
    (-r, 1/r)
    """
    D = sp.Matrix(D)
    n = len(q)
    G1 = G1 if G1 is not None else christoffel_first_kind(D, q)
    det = _det(D)
    adj = [[(-1) ** (k + l) * _det(D.minor_submatrix(l, k)) for l in range(n)]
           for k in range(n)]
    tidy = sp.cancel if simplify else (lambda e: e)
    return [[[tidy(sum(adj[k][l] * G1[l][i][j] for l in range(n)) / det)
              for j in range(n)] for i in range(n)] for k in range(n)]


def _det(M: sp.Matrix) -> sp.Expr:
    """Determinant by cofactors along the first row, products not expanded.

    >>> a, b, c, d = sp.symbols("a b c d")
    >>> _det(sp.Matrix([[a + b, c], [d, 1]]))
    a + b - c*d
    """
    n = M.rows
    if n == 1:
        return M[0, 0]
    if n == 2:
        return M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    return sum((-1) ** j * M[0, j] * _det(M.minor_submatrix(0, j))
               for j in range(n) if M[0, j] != 0)


def lowered_covariant_derivative(D: sp.Matrix, q: Sequence[sp.Symbol], X, i: int,
                                 G1: list | None = None) -> sp.Matrix:
    """``D ∇_{∂i} X`` as a column: ``D ∂_i X + Γ_{·ij} X^j`` (no inverse of D).

    >>> import sympy as sp
    >>> r, th = sp.symbols("r theta", positive=True)
    >>> lowered_covariant_derivative(sp.diag(1, r**2), [r, th], [0, 1], 1).T
    Matrix([[-r, 0]])
    """
    D = sp.Matrix(D)
    X = sp.Matrix(X)
    n = len(q)
    G1 = G1 if G1 is not None else christoffel_first_kind(D, q)
    dX = X.diff(q[i])
    return sp.Matrix([sum(D[k, l] * dX[l] for l in range(n))
                      + sum(G1[k][i][j] * X[j] for j in range(n)) for k in range(n)])


def lowered_covariant_derivative_along(D, q, Y, X, G1=None) -> sp.Matrix:
    """``D ∇_Y X`` for vector fields Y, X (components in the coordinates q).

    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> lowered_covariant_derivative_along(sp.eye(2), [x, y], [1, 0], [x*y, 0]).T
    Matrix([[y, 0]])
    """
    D = sp.Matrix(D)
    X, Y = sp.Matrix(X), sp.Matrix(Y)
    n = len(q)
    G1 = G1 if G1 is not None else christoffel_first_kind(D, q)
    dX = sp.Matrix([sum(Y[i] * sp.diff(X[l], q[i]) for i in range(n)) for l in range(n)])
    return sp.Matrix([sum(D[k, l] * dX[l] for l in range(n))
                      + sum(G1[k][i][j] * Y[i] * X[j] for i in range(n) for j in range(n))
                      for k in range(n)])


def covariant_derivative(D: sp.Matrix, q: Sequence[sp.Symbol], X, i: int) -> sp.Matrix:
    """``∇_{∂i} X`` with ``(∇_{∂i} X)^k = ∂_i X^k + Γ^k_ij X^j`` (solves with D).

    Examples
    --------
    The coordinate field ∂θ of polar coordinates is not parallel along itself:

    >>> import sympy as sp
    >>> r, th = sp.symbols("r theta", positive=True)
    >>> covariant_derivative(sp.diag(1, r**2), [r, th], [0, 1], 1).T
    Matrix([[-r, 0]])
    >>> covariant_derivative(sp.diag(1, r**2), [r, th], [0, 1], 0).T
    Matrix([[0, 1/r]])
    """
    D = sp.Matrix(D)
    low = lowered_covariant_derivative(D, q, X, i)
    return solve_metric(D, low, q)


def solve_metric(D: sp.Matrix, rhs: sp.Matrix, q: Sequence[sp.Symbol]) -> sp.Matrix:
    """``D⁻¹ rhs`` as adj(D) rhs / det D, simplified modulo sin² + cos² - 1 when possible.

    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> solve_metric(sp.diag(1, sp.cos(x)), sp.Matrix([1, sp.sin(x)]), [x]).T
    Matrix([[1, sin(x)/cos(x)]])
    """
    from .errors import FlatnessError
    from .trigpoly import TrigAlgebra

    D, rhs = sp.Matrix(D), sp.Matrix(rhs)
    A = TrigAlgebra(q)
    try:
        Dp, rp = D.applyfunc(A.to_poly), rhs.applyfunc(A.to_poly)
    except FlatnessError:  # e.g. undefined functions: plain elimination, no simplification
        return D.LUsolve(rhs)
    det = A.simplify_poly(Dp.det(method="berkowitz"))
    num = Dp.adjugate(method="berkowitz") * rp
    return num.applyfunc(lambda e: A.from_poly(A.simplify_poly(e / det)))
