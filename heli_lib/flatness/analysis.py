"""Configuration flatness of a Lagrangian system underactuated by one control.

After Rathinam & Murray (1998), Proposition 2, as used in Section 4 of Kiefer, Kugi &
Kemmetmüller (2004): with the metric D(q) of the kinetic energy and the input
codistribution P (rank n - 1), let ζ span the annihilator of P and

    V = span{ζ, ∇_{∂1} ζ, ..., ∇_{∂n} ζ}          (17)

with ∇ the Levi-Civita connection of D. Configuration flat outputs y need ⟨ker Ty, V⟩ = 0
(18), so rank V = n rules them out. When rank V = n - 1, ker Ty = span{η} with η the
D-orthogonal complement of V; y are first integrals of η, and they are flat outputs when
the regularity conditions (19) hold.
"""
from __future__ import annotations

import random
from typing import Sequence

import sympy as sp

from .connection import christoffel_first_kind, lowered_covariant_derivative
from .errors import FlatnessError
from .outputs import OutputsNotFound, first_integrals
from .rank import generic_rank
from .regularity import check_regularity
from .report import FlatnessReport, ProvingMinor
from .trigpoly import TrigAlgebra

__all__ = ["analyze", "annihilator", "cross_vector", "normalize"]


def cross_vector(rows: sp.Matrix) -> sp.Matrix:
    """The vector w with ``det([rows; v]) = w · v``: orthogonal to the n - 1 rows.

    >>> cross_vector(sp.Matrix([[1, 0, 0], [0, 1, 0]])).T
    Matrix([[0, 0, 1]])
    """
    rows = sp.Matrix(rows)
    m, n = rows.shape
    if m != n - 1:
        raise FlatnessError(f"cross_vector needs n - 1 = {n - 1} rows, got {m}")
    return sp.Matrix([(-1) ** (n - 1 + j) * rows[:, [c for c in range(n) if c != j]].det(
        method="berkowitz") for j in range(n)])


def normalize(vec_poly, A: TrigAlgebra) -> sp.Matrix:
    """Scale a vector (poly form) so that one component is 1.

    The first component free of the coordinates is used when there is one (a constant
    scale), otherwise the first component that is not identically zero.

    >>> th, r = sp.symbols("theta r")
    >>> A = TrigAlgebra([th])
    >>> v = [A.to_poly(e) for e in (2*r*sp.cos(th), 2*r*sp.sin(th), 2*r**2)]
    >>> normalize(v, A).applyfunc(A.from_poly).T
    Matrix([[cos(theta)/r, sin(theta)/r, 1]])
    """
    comps = [A.simplify_poly(e) for e in vec_poly]
    nonzero = [i for i, e in enumerate(comps) if e != 0]
    if not nonzero:
        raise FlatnessError("the vector field vanishes identically")
    qsyms = set(A.q) | set(A.s) | set(A.c)
    free = [i for i in nonzero if not (sp.sympify(comps[i]).free_symbols & qsyms)]
    k = (free or nonzero)[0]
    return sp.Matrix([A.simplify_poly(e / comps[k]) for e in comps])


def _check_inputs(D, P, q, A, rng):
    n = len(q)
    if D.shape != (n, n):
        raise FlatnessError(f"metric D must be {n}x{n} for {n} coordinates, got {D.shape}")
    if P.cols != n:
        raise FlatnessError(
            f"P must have n = {n} columns (its rows are the input covectors), got shape "
            f"{P.shape}; pass the transpose of an input matrix B")
    Dp = D.applyfunc(A.to_poly)
    for i in range(n):
        for j in range(i + 1, n):
            if not A.is_zero_poly(Dp[i, j] - Dp[j, i]):
                raise FlatnessError(f"metric D is not symmetric: D[{i},{j}] != D[{j},{i}]")
    Pp = P.applyfunc(A.to_poly)
    rD = generic_rank(Dp, q, algebra=A, poly_form=True, seed=rng.randint(0, 10**6))
    if rD.rank < n:
        raise FlatnessError(
            f"metric D is singular: its generic rank is {rD.rank} < n = {n} "
            f"({rD.upper_proof})")
    rP = generic_rank(Pp, q, algebra=A, poly_form=True, seed=rng.randint(0, 10**6))
    if rP.rank != n - 1:
        if rP.rank < n - 1:
            what = (f"{n - rP.rank} unactuated directions; the theory covers exactly one")
        else:
            what = "no unactuated direction (fully actuated)"
        raise FlatnessError(f"P has generic rank {rP.rank}, needs n - 1 = {n - 1}: {what}")
    return Dp, Pp, rP


def annihilator(P, q, *, algebra: TrigAlgebra | None = None, seed: int = 0) -> sp.Matrix:
    """A vector field ζ spanning the annihilator of the codistribution P (normalized).

    Examples
    --------
    Planar ducted fan: Q = f1 (cos θ, sin θ, r) + f2 (-sin θ, cos θ, 0):

    >>> x, y, th, r = sp.symbols("x y theta r")
    >>> P = sp.Matrix([[sp.cos(th), sp.sin(th), r], [-sp.sin(th), sp.cos(th), 0]])
    >>> annihilator(P, [x, y, th]).T
    Matrix([[-r*cos(theta), -r*sin(theta), 1]])
    """
    A = algebra or TrigAlgebra(q)
    Pp = sp.Matrix(P).applyfunc(A.to_poly)
    rP = generic_rank(Pp, q, algebra=A, poly_form=True, seed=seed)
    if rP.rank != len(q) - 1:
        raise FlatnessError(f"P has generic rank {rP.rank}, needs n - 1 = {len(q) - 1}")
    return normalize(cross_vector(Pp.extract(list(rP.rows), list(range(len(q))))),
                     A).applyfunc(A.from_poly)


def analyze(D, P, q: Sequence[sp.Symbol], U=None, *, seed: int = 0) -> FlatnessReport:
    """Configuration-flatness analysis of a system underactuated by one control.

    Parameters
    ----------
    D : sympy Matrix (n, n)
        Metric of the kinetic energy T = ½ q̇ᵀ D(q) q̇ (may depend on q and parameters).
    P : sympy Matrix (n - 1, n)
        Rows: covectors spanning the input codistribution (the transpose of B in
        D q̈ + ... = B u).
    q : sequence of Symbol
        The configuration coordinates.
    U : Expr, optional
        Potential energy, used in the regularity conditions (19).
    seed : int
        Seed of the private random generator for the rational test points.

    Returns
    -------
    FlatnessReport

    Raises
    ------
    FlatnessError
        Singular or non-square metric, P not of rank n - 1, or entries that are not
        rational in q and sin q, cos q.

    Examples
    --------
    The planar ducted fan (PVTOL) is configuration flat; η is along the centre of
    oscillation's fibres:

    >>> x, y, th = sp.symbols("x y theta")
    >>> m, J, r = sp.symbols("m J r", positive=True)
    >>> P = sp.Matrix([[sp.cos(th), sp.sin(th), r], [-sp.sin(th), sp.cos(th), 0]])
    >>> rep = analyze(sp.diag(m, m, J), P, [x, y, th])
    >>> rep.rank, rep.configuration_flat
    (2, True)
    >>> rep.flat_outputs.T
    Matrix([[-J*sin(theta)/(m*r) + x, J*cos(theta)/(m*r) + y]])
    """
    q = tuple(q)
    n = len(q)
    D, P = sp.Matrix(D), sp.Matrix(P)
    A = TrigAlgebra(q)
    rng = random.Random(seed)
    Dp, Pp, rP = _check_inputs(D, P, q, A, rng)
    notes = []
    zeta_p = normalize(cross_vector(Pp.extract(list(rP.rows), list(range(n)))), A)
    zeta = zeta_p.applyfunc(A.from_poly)
    G1 = christoffel_first_kind(D, q)
    cols = [D * zeta] + [lowered_covariant_derivative(D, q, zeta, i, G1) for i in range(n)]
    Vlow = sp.Matrix.hstack(*cols)
    labels = ["zeta"] + [f"nabla_(d/d{qi}) zeta" for qi in q]
    rV = generic_rank(Vlow, q, algebra=A, seed=rng.randint(0, 10**6),
                      extra_symbols=set().union(*[sp.sympify(e).free_symbols for e in Dp]))
    rep = FlatnessReport(q=q, D=D, P=P, U=U, annihilator=zeta, V_lowered=Vlow,
                         labels=labels, rank_result=rV, algebra=A, notes=notes)
    if rV.rank == n:
        rep.configuration_flat = False
        rep.minor = ProvingMinor.from_rank(rep)
        return rep
    if rV.rank < n - 1:
        notes.append(f"rank V = {rV.rank} < n - 1: η is not unique; this tool does not "
                     "search the family of candidate η")
        return rep
    # rank n - 1: η is the Euclidean complement of the lowered columns, i.e. ⟨η, V⟩_D = 0.
    Vp = Vlow.applyfunc(A.to_poly)
    basis = Vp.extract(list(range(n)), list(rV.cols)).T
    eta_p = normalize(cross_vector(basis), A)
    rep.eta = eta_p.applyfunc(A.from_poly)
    try:
        outs, k = first_integrals(rep.eta, q, A)
    except OutputsNotFound as exc:
        notes.append(f"flat outputs not computed: {exc}; rank V = n - 1 holds, so "
                     "first integrals of η exist locally")
        return rep
    rep.flat_outputs = sp.Matrix(outs)
    rep.complement = q[k]
    try:
        rep.regularity = check_regularity(D, q, zeta, rep.eta, list(rep.flat_outputs), k, U,
                                          G1=G1, seed=rng.randint(0, 10**6), algebra=A)
    except FlatnessError as exc:
        notes.append(f"regularity (19) not checked: {exc}")
        return rep
    rep.configuration_flat = rep.regularity.holds
    if U is None:
        notes.append("no potential U given: (19) was checked without the gravity term")
        if not rep.regularity.holds:
            rep.configuration_flat = None  # the gravity term might still depend on z
    elif not rep.regularity.holds:
        notes.append("η is unique up to scale, so every candidate y is a function of these "
                     "outputs: none satisfies (19)")
    return rep

