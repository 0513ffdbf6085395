"""Rigid motions: SO(3), SE(3), twists, the exponential map, adjoints and wrenches.

One small function per concept, named as in Murray, Li & Sastry (1994), *A Mathematical
Introduction to Robotic Manipulation* (MLS), Chapter 2. Twists are ``xi = [v; w]`` and
wrenches ``F = [f; tau]``.

Every function accepts SymPy objects *or* numbers / numpy arrays and answers in kind: a
SymPy ``Matrix`` when any input is symbolic, a numpy array otherwise. The formulas are the
same for both; nothing branches on numeric norms, so a symbolic angle flows through
unchanged. SymPy is imported only when a symbolic input arrives, so the numeric runtime
never loads it.

Examples
--------
>>> import numpy as np
>>> g = exp_twist(revolute_twist([0, 0, 1], [1, 0, 0]), np.pi)
>>> (np.round(g[:3, 3], 12) + 0.0).tolist()   # rotating about x = 1 moves the origin to x = 2
[2.0, 0.0, 0.0]
>>> import sympy as sp
>>> th = sp.Symbol("theta")
>>> rodrigues([0, 0, 1], th)
Matrix([
[cos(theta), -sin(theta), 0],
[sin(theta),  cos(theta), 0],
[         0,           0, 1]])
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

__all__ = [
    "is_symbolic", "hat3", "vee3", "hat6", "vee6", "rodrigues", "transform",
    "rotation_of", "translation_of", "inverse_transform", "adjoint", "adjoint_inv",
    "revolute_twist", "exp_twist", "transform_wrench", "product_of_exponentials",
    "body_jacobian",
]


def _symbolic_leaf(x: Any) -> bool:
    return type(x).__module__.split(".")[0] == "sympy"


def is_symbolic(*args: Any) -> bool:
    """True when any argument (or any element of a nested sequence) is a SymPy object.

    >>> is_symbolic([0, 1.0], 2)
    False
    >>> import sympy as sp
    >>> is_symbolic([0, sp.Symbol("a")])
    True
    """
    for a in args:
        if _symbolic_leaf(a):
            return True
        if isinstance(a, np.ndarray):
            if a.dtype == object and any(_symbolic_leaf(v) for v in a.flat):
                return True
        elif isinstance(a, (list, tuple)) and is_symbolic(*a):
            return True
    return False


class _Ops:
    """The handful of operations that differ between SymPy and numpy."""

    def __init__(self, symbolic: bool):
        self.symbolic = symbolic
        if symbolic:
            import sympy

            self.sp = sympy
            self.sin, self.cos = sympy.sin, sympy.cos

    def mat(self, rows):
        if self.symbolic:
            return self.sp.Matrix(rows)
        return np.array(rows, dtype=float)

    def vec(self, x):
        """A column (SymPy) or 1-D array (numpy) from any sequence."""
        if self.symbolic:
            return self.sp.Matrix(list(self.sp.Matrix(x)))
        return np.asarray(x, dtype=float).reshape(-1)

    def eye(self, n):
        return self.sp.eye(n) if self.symbolic else np.eye(n)

    def zeros(self, r, c):
        return self.sp.zeros(r, c) if self.symbolic else np.zeros((r, c))

    def trig(self, th):
        if self.symbolic:
            return self.sp.sin(th), self.sp.cos(th)
        return math.sin(th), math.cos(th)

    def block(self, rows):
        if self.symbolic:
            return self.sp.Matrix(self.sp.BlockMatrix(rows).as_explicit())
        return np.block(rows)

    def mm(self, a, b):
        return a * b if self.symbolic else a @ b


def _ops(*args) -> _Ops:
    return _Ops(is_symbolic(*args))


def hat3(w: Sequence) -> Any:
    """The skew matrix ŵ of w in R³, so that ŵ x = w × x (MLS eq. 2.4).

    >>> hat3([1, 2, 3]).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    """
    o = _ops(w)
    w = o.vec(w)
    return o.mat([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def vee3(W: Any) -> Any:
    """The vector w of a skew matrix W = ŵ (inverse of :func:`hat3`).

    >>> vee3(hat3([1, 2, 3])).tolist()
    [1.0, 2.0, 3.0]
    """
    o = _ops(W)
    return o.vec([W[2, 1], W[0, 2], W[1, 0]])


def hat6(xi: Sequence) -> Any:
    """The 4x4 matrix ξ^ = [[ŵ, v], [0, 0]] of a twist ξ = [v; w] (MLS eq. 2.28).

    >>> (hat6([1, 2, 3, 0, 0, 1])[:3] + 0.0).tolist()
    [[0.0, -1.0, 0.0, 1.0], [1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 0.0, 3.0]]
    """
    o = _ops(xi)
    xi = o.vec(xi)
    W = hat3([xi[3], xi[4], xi[5]])
    return o.mat([[W[0, 0], W[0, 1], W[0, 2], xi[0]],
                  [W[1, 0], W[1, 1], W[1, 2], xi[1]],
                  [W[2, 0], W[2, 1], W[2, 2], xi[2]],
                  [0, 0, 0, 0]])


def vee6(X: Any) -> Any:
    """The twist [v; w] of a 4x4 matrix X = ξ^ (inverse of :func:`hat6`).

    >>> vee6(hat6([1, 2, 3, 4, 5, 6])).tolist()
    [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    """
    o = _ops(X)
    return o.vec([X[0, 3], X[1, 3], X[2, 3], X[2, 1], X[0, 2], X[1, 0]])


def rodrigues(w: Sequence, theta: Any) -> Any:
    """Rotation exp(ŵθ) = I + ŵ sinθ + ŵ²(1 - cosθ) about the *unit* axis w (MLS eq. 2.14).

    >>> import numpy as np
    >>> np.round(rodrigues([0, 0, 1], np.pi / 2) @ [1, 0, 0], 12).tolist()
    [0.0, 1.0, 0.0]
    """
    o = _ops(w, theta)
    W = hat3(o.vec(w))
    s, c = o.trig(theta)
    return o.eye(3) + W * s + o.mm(W, W) * (1 - c)


def transform(R: Any, p: Sequence) -> Any:
    """The homogeneous 4x4 matrix g = [[R, p], [0, 1]] (MLS eq. 2.20).

    >>> transform(np.eye(3), [1, 2, 3])[:, 3].tolist()
    [1.0, 2.0, 3.0, 1.0]
    """
    o = _ops(R, p)
    p = o.vec(p)
    R = o.mat([[R[i, j] for j in range(3)] for i in range(3)])
    return o.mat([[R[0, 0], R[0, 1], R[0, 2], p[0]],
                  [R[1, 0], R[1, 1], R[1, 2], p[1]],
                  [R[2, 0], R[2, 1], R[2, 2], p[2]],
                  [0, 0, 0, 1]])


def rotation_of(g: Any) -> Any:
    """The rotation part R of g = [[R, p], [0, 1]].

    >>> rotation_of(transform(np.eye(3), [1, 2, 3])).shape
    (3, 3)
    """
    return g[:3, :3]


def translation_of(g: Any) -> Any:
    """The translation part p of g = [[R, p], [0, 1]] (a column, or a 1-D array).

    >>> translation_of(transform(np.eye(3), [1, 2, 3])).tolist()
    [1.0, 2.0, 3.0]
    """
    o = _ops(g)
    return o.vec([g[0, 3], g[1, 3], g[2, 3]])


def inverse_transform(g: Any) -> Any:
    """g⁻¹ = [[Rᵀ, -Rᵀp], [0, 1]], without a general matrix inverse (MLS eq. 2.21).

    >>> g = exp_twist([1, 0, 0, 0, 0, 1], 0.3)
    >>> bool(np.allclose(inverse_transform(g) @ g, np.eye(4)))
    True
    """
    o = _ops(g)
    R, p = rotation_of(g), translation_of(g)
    Rt = R.T
    return transform(Rt, -o.mm(Rt, p))


def adjoint(g: Any) -> Any:
    """The 6x6 adjoint Ad_g = [[R, p̂R], [0, R]] acting on twists [v; w] (MLS eq. 2.58).

    Ad_g ξ equals (g ξ^ g⁻¹)ᵛ.

    >>> Ad = adjoint(transform(np.eye(3), [1, 0, 0]))
    >>> (Ad @ [0, 0, 0, 0, 0, 1]).tolist()      # a rotation about z seen from x = 1
    [0.0, -1.0, 0.0, 0.0, 0.0, 1.0]
    """
    o = _ops(g)
    R, p = rotation_of(g), translation_of(g)
    return o.block([[R, o.mm(hat3(p), R)], [o.zeros(3, 3), R]])


def adjoint_inv(g: Any) -> Any:
    """Ad_g⁻¹ = Ad_{g⁻¹} = [[Rᵀ, -Rᵀp̂], [0, Rᵀ]] (MLS p. 56).

    >>> g = exp_twist([1, 2, 0, 0, 1, 0], 0.7)
    >>> bool(np.allclose(adjoint_inv(g) @ adjoint(g), np.eye(6)))
    True
    """
    o = _ops(g)
    R, p = rotation_of(g), translation_of(g)
    Rt = R.T
    return o.block([[Rt, -o.mm(Rt, hat3(p))], [o.zeros(3, 3), Rt]])


def revolute_twist(w: Sequence, a: Sequence) -> Any:
    """The twist ξ = [-w × a; w] of a revolute joint with unit axis w through point a (MLS eq. 2.41).

    >>> (revolute_twist([0, -1, 0], [0, 0, 0.5]) + 0.0).tolist()
    [0.5, 0.0, 0.0, 0.0, -1.0, 0.0]
    """
    o = _ops(w, a)
    w, a = o.vec(w), o.vec(a)
    v = -o.mm(hat3(w), a)
    return o.vec([v[0], v[1], v[2], w[0], w[1], w[2]])


def exp_twist(xi: Sequence, theta: Any) -> Any:
    """exp(ξ^θ) for a twist ξ = [v; w] with unit w (MLS eq. 2.36), or with w = 0 (a translation).

    Uses [[R, (I - R)(w × v) + w wᵀ v θ], [0, 1]]. For w = 0 this formula gives the
    identity rotation but no translation, so pure translations are handled by their own
    formula [[I, vθ], [0, 1]]; the test is on the *structure* of w (exact zeros), not a norm.

    >>> g = exp_twist(revolute_twist([0, 0, 1], [0, 0, 0]), np.pi / 2)
    >>> np.round(g, 12)[:3, :3].tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    o = _ops(xi, theta)
    xi = o.vec(xi)
    v, w = o.vec([xi[0], xi[1], xi[2]]), o.vec([xi[3], xi[4], xi[5]])
    if all(wi == 0 for wi in w):
        return transform(o.eye(3), v * theta)
    R = rodrigues(w, theta)
    W = hat3(w)
    if o.symbolic:
        p = (o.eye(3) - R) * (W * v) + w * (w.T * v)[0, 0] * theta
    else:
        p = (np.eye(3) - R) @ (W @ v) + w * float(w @ v) * theta
    return transform(R, p)


def transform_wrench(g_ij: Any, F_i: Sequence) -> Any:
    """F_j = Ad_{g_ij}ᵀ F_i: the wrench [f; τ] at frame i as an equivalent wrench at frame j.

    ``g_ij`` is the pose of frame j relative to frame i (eq. 15 of the paper, MLS eq. 2.66).
    Twists map as V_i = Ad_{g_ij} V_j, so the power is kept: F_jᵀ V_j = F_iᵀ V_i.

    >>> F = transform_wrench(transform(np.eye(3), [1, 0, 0]), [0, 0, 1, 0, 0, 0])
    >>> F.tolist()            # a vertical force seen from a point 1 m along -x of it: torque +y
    [0.0, 0.0, 1.0, 0.0, 1.0, 0.0]
    """
    o = _ops(g_ij, F_i)
    return o.mm(adjoint(g_ij).T, o.vec(F_i))


def product_of_exponentials(twists: Sequence, q: Sequence, g0: Any) -> Any:
    """g(q) = exp(ξ1^ q1) ⋯ exp(ξn^ qn) g(0) (MLS eq. 3.3).

    >>> xi = [revolute_twist([0, 0, 1], [0, 0, 0])]
    >>> g = product_of_exponentials(xi, [np.pi], transform(np.eye(3), [1, 0, 0]))
    >>> np.round(g[:3, 3], 12).tolist()
    [-1.0, 0.0, 0.0]
    """
    o = _ops(twists, q, g0)
    g = g0 if not o.symbolic else o.sp.Matrix(g0)
    for xi, qi in reversed(list(zip(twists, q))):
        g = o.mm(exp_twist(xi, qi), g)
    return g


def body_jacobian(twists: Sequence, q: Sequence, g0: Any, n: int | None = None) -> Any:
    """Body Jacobian J^b of a serial chain: V^b = J^b q', columns ξ_j† (MLS eq. 3.55).

    Column j is Ad⁻¹_{exp(ξj^ qj) ⋯ exp(ξk^ qk) g(0)} ξj for the k = len(twists) joints that
    move the frame; ``n`` pads with zero columns for the joints that do not (eq. 13 of the paper).

    >>> xi = [revolute_twist([0, 0, 1], [0, 0, 0])]
    >>> body_jacobian(xi, [0.0], transform(np.eye(3), [1, 0, 0]), n=2).tolist()[1]
    [1.0, 0.0]
    """
    o = _ops(twists, q, g0)
    k = len(twists)
    n = k if n is None else n
    cols = []
    g = g0 if not o.symbolic else o.sp.Matrix(g0)
    # Build the tail products exp(ξj qj)...exp(ξk qk) g(0) from the last joint backwards.
    tails = [None] * k
    for j in reversed(range(k)):
        g = o.mm(exp_twist(twists[j], q[j]), g)
        tails[j] = g
    for j in range(k):
        col = o.mm(adjoint_inv(tails[j]), o.vec(twists[j]))
        cols.append(col)
    for _ in range(k, n):
        cols.append(o.vec([0] * 6))
    if o.symbolic:
        return o.sp.Matrix.hstack(*cols)
    return np.column_stack(cols)
