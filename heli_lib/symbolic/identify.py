"""What the rig's own logs can tell: the regressor form of the model and its base parameters.

Build time only (SymPy). The equations of motion of :mod:`heli_lib.symbolic.model`, with the
thrusts ``F = K_f V`` of the motor voltages and the joint friction of the notation page (viscous
``b_i q'_i``, Coulomb ``c_i sgn q'_i`` while a joint slips), are written as a residual

    E(q, q', q'', V, sgn) = D(q) q'' + C(q, q') q' + g(q) + b q' + c sgn - B(q) K_f V = 0.

Every entry is a polynomial in the parameters, so the model is linear in the distinct
parameter monomials (``m3*y3*z3``, ``I3yz``, ``K_f*a_x3``, ...), the *standard* parameters π:
``E = Y(q, q', q'', V, sgn) π`` (:func:`standard_regressor`). Columns of Y can be linearly
dependent as functions (``I3yz`` and ``m3*y3*z3`` only ever appear as ``I3yz - m3 y3 z3``;
the yoke's inertia only about the travel axis), and then no experiment separates their
parameters. :func:`base_parameters` finds the dependences
from the exact rank of Y at random rational samples (angles as rational points on the unit
circle, so sin and cos are rational) and regroups π into *base parameters* θ with
``E = Y_b θ`` and Y_b of full column rank.

Because E = 0 is homogeneous, θ is identifiable only up to a common factor: one base
parameter (the thrust lever ``K_f a_x3``) fixes the scale (:data:`GAUGE`).

:func:`controller_combinations` states what the flatness controller needs: the coefficients
of (27) — d11, d22, d33, a1, a2, a3 (and a4 = g m3 y3 of an off-axis body), and the thrust
levers K_f a_x, K_f a_y — each as an exact linear combination of base parameters, found by
solving ``c(p) = w · θ(p)`` identically in the physical parameters. So each of them is
identifiable, and (27) depends only on their ratios (:func:`controller_ratios`).

>>> base = base_parameters()
>>> base.rank, len(base.standard)
(27, 47)
>>> str(base.names[base.names.index("K_f*a_x3")])
'K_f*a_x3'
"""
from __future__ import annotations

import random
from dataclasses import dataclass
from functools import cache

import sympy as sp

from . import model as M
from .simplified import coefficient_definitions, structure_coefficients

__all__ = ["signal_symbols", "friction_symbols", "thrust_symbol", "residual",
           "standard_regressor", "base_parameters", "BaseParameters", "controller_combinations",
           "controller_ratios", "GAUGE", "FRICTION_NAMES", "sample_point", "sampled_regressor",
           "exact_rank"]

#: The base parameter that fixes the scale of θ (E = 0 is homogeneous in θ).
GAUGE = "K_f*a_x3"
#: Friction parameters in the order of the parameter file: viscous b1..b3, Coulomb c1..c3.
FRICTION_NAMES = ("b1", "b2", "b3", "c1", "c2", "c3")


@cache
def signal_symbols():
    """(q'', V, sgn): accelerations ddq1..3, voltages V_b, V_f, directions of motion sgn1..3."""
    ddq = sp.symbols("ddq1:4", real=True)
    V = sp.symbols("V_b V_f", real=True)
    sgn = sp.symbols("sgn1:4", real=True)
    return tuple(ddq), tuple(V), tuple(sgn)


@cache
def friction_symbols() -> tuple[sp.Symbol, ...]:
    """b1, b2, b3 (viscous, N m s/rad) and c1, c2, c3 (Coulomb, N m), positive."""
    return tuple(sp.Symbol(n, positive=True) for n in FRICTION_NAMES)


@cache
def thrust_symbol() -> sp.Symbol:
    """K_f, thrust per motor volt (N/V)."""
    return sp.Symbol("K_f", positive=True)


@cache
def residual() -> sp.Matrix:
    """E = D q'' + C q' + g + b q' + c sgn - B K_f V (3 x 1); zero along every motion."""
    _, dq = M.coordinates()
    ddq, V, sgn = signal_symbols()
    b = friction_symbols()
    D, C, g, B = M.mass_matrix(), M.coriolis_matrix(), M.gravity_vector(), M.input_matrix()
    fr = sp.Matrix([b[i] * dq[i] + b[3 + i] * sgn[i] for i in range(3)])
    E = D * sp.Matrix(ddq) + C * sp.Matrix(dq) + g + fr - B * thrust_symbol() * sp.Matrix(V)
    return E.applyfunc(lambda e: M.reduce(sp.expand(e)))


def _variables():
    q, dq = M.coordinates()
    ddq, V, sgn = signal_symbols()
    return q, list(dq) + list(ddq) + list(V) + list(sgn)


@cache
def standard_regressor() -> tuple[sp.Matrix, tuple[sp.Expr, ...]]:
    """(Y, π): E = Y π with π the distinct monomials of the physical parameters in E.

    E is a polynomial in the parameters (masses, products m x, inertias, K_f times lengths,
    friction); each monomial (``I3yz``, ``m3*y3*z3``, ``K_f*a_x3``, ``g*m2*x2``, ...) is one
    standard parameter, and its column of Y (3 x n) collects what multiplies it: a function
    of q, q', q'', V and sgn only.
    """
    phys = _physical_symbols()
    cols: dict[sp.Expr, list] = {}
    for i, e in enumerate(residual()):
        for monom, coeff in sp.Poly(sp.expand(e), *phys).terms():
            mu = sp.Mul(*[s**k for s, k in zip(phys, monom)])
            cols.setdefault(mu, [0, 0, 0])[i] += coeff
    pi = tuple(sorted(cols, key=sp.default_sort_key))
    Y = sp.Matrix(3, len(pi), lambda i, j: M.reduce(sp.expand(cols[pi[j]][i])))
    return Y, pi


def sample_point(rng: random.Random) -> dict[sp.Expr, sp.Rational]:
    """A random exact point: sin q_i, cos q_i a rational point on the unit circle
    (2t/(1+t²), (1-t²)/(1+t²)), rates, accelerations and voltages small rationals, sgn ±1."""
    q, rates = _variables()
    _, _, sgn = signal_symbols()
    sub = {}
    for x in q:
        t = sp.Rational(rng.randint(-40, 40), rng.randint(1, 40))
        sub[sp.sin(x)] = 2 * t / (1 + t**2)
        sub[sp.cos(x)] = (1 - t**2) / (1 + t**2)
    for r in rates:
        sub[r] = (sp.Integer(rng.choice((-1, 1))) if r in sgn
                  else sp.Rational(rng.randint(-50, 50), rng.randint(1, 20)))
    return sub


def sampled_regressor(Y: sp.Matrix, samples: int = 30, seed: int = 11) -> sp.Matrix:
    """Y stacked at ``samples`` random exact points: a (3 samples) x n rational matrix."""
    rng = random.Random(seed)
    blocks = [Y.xreplace(sample_point(rng)) for _ in range(samples)]
    return sp.Matrix.vstack(*blocks)


def exact_rank(A: sp.Matrix) -> int:
    """Rank of a rational matrix, exactly (fraction-field arithmetic; ``Matrix.rank`` is slow)."""
    from sympy.polys.matrices import DomainMatrix

    return DomainMatrix.from_Matrix(A).convert_to(sp.QQ).rank()


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters θ of E = Y_b θ.

    Attributes
    ----------
    standard : tuple of Expr
        π, the standard parameters (monomials of :func:`standard_regressor`).
    independent : tuple of int
        Columns of Y kept (the pivots of the exact row reduction); ``Y_b = Y[:, independent]``.
    regrouping : sp.Matrix
        R (rank x n) with θ = R π: a dependent column's parameter is added to the base
        parameters of the columns it is a combination of.
    theta : tuple of Expr
        θ as expressions in the physical parameters (R π).
    names : tuple of str
        Readable names: θ_j factored, as a string.
    rank : int
        The number of base parameters (the rank of Y).
    """

    standard: tuple
    independent: tuple
    regrouping: sp.Matrix
    theta: tuple
    names: tuple
    rank: int

    def regressor(self) -> sp.Matrix:
        """Y_b (3 x rank) in q, q', q'', V, sgn."""
        Y, _ = standard_regressor()
        return Y[:, list(self.independent)]


def _name(expr: sp.Expr) -> str:
    # a readable, unique name: the expression without a leading numeric factor
    c, rest = sp.factor(expr).as_coeff_Mul()
    return str(rest if rest != 1 else expr)


@cache
def base_parameters(samples: int = 30, seed: int = 11) -> BaseParameters:
    """Base parameters from the exact rank of Y at random rational samples.

    The reduced row echelon form of the sampled Y gives its pivot columns (independent) and,
    for each other column j, the combination Y_j = Σ_i r_ij Y_pivot(i); then
    E = Σ_i Y_pivot(i) (π_pivot(i) + Σ_j r_ij π_j), so θ_i = π_pivot(i) + Σ_j r_ij π_j.
    A sample that happened to lose rank could only make the result smaller, never wrong in
    the other direction; the tests repeat the rank with a second seed.
    """
    Y, pi = standard_regressor()
    S = sampled_regressor(Y, samples, seed)
    rref, pivots = S.rref()
    r = len(pivots)
    R = rref[:r, :]
    theta = tuple(sp.factor(sp.expand(sum(R[i, j] * pi[j] for j in range(len(pi)))))
                  for i in range(r))
    names = tuple(_name(t) for t in theta)
    if len(set(names)) != r:  # pragma: no cover - would mean two proportional base columns
        raise RuntimeError(f"base parameter names are not unique: {names}")
    return BaseParameters(tuple(pi), tuple(pivots), R, theta, names, r)


def _physical_symbols() -> list[sp.Symbol]:
    return list(M.parameter_symbols().values()) + [thrust_symbol()] + list(friction_symbols())


def _as_combination(target: sp.Expr, base: BaseParameters) -> tuple[sp.Rational, ...]:
    """w with target ≡ Σ w_i θ_i as polynomials in the physical parameters; raises if none."""
    w = sp.symbols(f"w0:{base.rank}")
    diff = sp.expand(target - sum(wi * t for wi, t in zip(w, base.theta)))
    eqs = sp.Poly(diff, *_physical_symbols()).coeffs()
    sol = sp.linsolve(eqs, w)
    if not sol:
        raise ValueError(f"{target} is not a combination of the base parameters: not identifiable")
    (vals,) = sol
    free = {s: 0 for s in w}  # a free w_i multiplies a θ_i that target does not need
    return tuple(sp.nsimplify(v.xreplace(free)) for v in vals)


@cache
def controller_combinations() -> dict[str, tuple[sp.Rational, ...]]:
    """Weights w with c = w · θ for each quantity the flatness controller (27)-(32) needs.

    ``d11, d22, d33, a1, a2, a3`` are those of :func:`~heli_lib.symbolic.simplified.coefficient_definitions`,
    ``a4 = g m3 y3`` the off-axis potential term (U gets ``-a4 sin q3 cos q2``), ``Kf_ax = K_f a_x3``
    and ``Kf_ay = K_f (a_y4 + a_y5)/2`` the thrust levers.
    """
    defs = coefficient_definitions()
    Kf = thrust_symbol()
    y3_term = structure_coefficients()[0]          # -g m3 y3 of sin q3 cos q2 in U
    targets = {n: defs[n] for n in ("d11", "d22", "d33", "a1", "a2", "a3")}
    targets["a4"] = -y3_term
    targets["Kf_ax"] = Kf * defs["a_x"]
    targets["Kf_ay"] = Kf * defs["a_y"]
    base = base_parameters()
    return {n: _as_combination(sp.expand(t), base) for n, t in targets.items()}


def controller_ratios() -> dict[str, sp.Expr]:
    """The scale-free coefficients of (27) with y3, in volts: what the logs determine.

    With ``F = K_f V`` and ``U = a1 sin q2 + a2 cos q2 - a3 cos q2 cos q3 - a4 sin q3 cos q2``,

    - q1'' = -(K_f a_x/d11) (V_b + V_f) sin q3 cos q2,
    - q2'' = -((K_f a_x) (V_b + V_f) cos q3 + ∂U/∂q2) / d22,
    - q3'' = ((K_f a_y) (V_b - V_f) - ∂U/∂q3) / d33,

    so (27) is fixed by these nine ratios, eight of them independent
    (a4/d33 = a3/d33 · (a4/d22) / (a3/d22)): the nine quantities d11, d22, d33, a1..a4,
    K_f a_x, K_f a_y less one common scale. Splitting K_f from a_x, a_y is not needed either.

    >>> sorted(controller_ratios())[:3]
    ['Kf_ax/d11', 'Kf_ax/d22', 'Kf_ay/d33']
    """
    s = {n: sp.Symbol(n, real=True) for n in ("d11", "d22", "d33", "a1", "a2", "a3", "a4",
                                            "Kf_ax", "Kf_ay")}
    return {"Kf_ax/d11": s["Kf_ax"] / s["d11"], "Kf_ax/d22": s["Kf_ax"] / s["d22"],
            "Kf_ay/d33": s["Kf_ay"] / s["d33"], "a1/d22": s["a1"] / s["d22"],
            "a2/d22": s["a2"] / s["d22"], "a3/d22": s["a3"] / s["d22"],
            "a4/d22": s["a4"] / s["d22"], "a3/d33": s["a3"] / s["d33"],
            "a4/d33": s["a4"] / s["d33"]}
