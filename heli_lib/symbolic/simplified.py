"""The simplified model (27), derived from the symbolic model (SymPy; build time only).

The derivation takes three things from :mod:`heli_lib.symbolic.model`:

* the modified generalized forces (25), ``input_matrix(modified=True)``,
* the exact potential energy U(q),
* the mass matrix, replaced by the constant diagonal ``diag(D(0))``.

U is split into its trigonometric monomials; each monomial's coefficient becomes one named
coefficient (``a1 sin q2 + a2 cos q2 - a3 cos q2 cos q3 + const``). With the inputs
``u1 = F_b + F_f``, ``u2 = F_b - F_f`` and ``a_x = a_x3``, ``a_y = a_y4 = a_y5`` the
equations of motion ``diag(D(0)) q'' = B_mod(q) F - ∂U/∂q`` become (27).

Two properties of the rig are assumptions of (27): equal motor offsets ``a_y4 = a_y5`` (else
u1 enters (27c)) and no lateral centre-of-mass offset of the body, ``y3 = 0`` (else U has a
``sin q3 cos q2`` term). :func:`structure_residual` returns what a rig violates;
the numeric coefficients (:mod:`heli_lib.control.coefficients`) refuse such rigs.

>>> f = simplified_dynamics()
>>> f[0]
-a_x*u1*sin(q3)*cos(q2)/d11
"""
from __future__ import annotations

from functools import cache

import sympy as sp

from . import model as M
from ..control.coefficients import COEFFICIENT_NAMES

__all__ = ["COEFFICIENT_NAMES", "coefficient_symbols", "input_symbols", "coefficient_definitions",
           "simplified_dynamics", "simplified_dynamics_in_parameters", "structure_residual",
           "simplified_potential", "structure_coefficients"]


@cache
def coefficient_symbols() -> dict[str, sp.Symbol]:
    """The named coefficients of (27) as real symbols (positive where physics says so)."""
    pos = {"d11", "d22", "d33", "a_x", "a_y"}
    return {n: sp.Symbol(n, real=True, positive=n in pos) for n in COEFFICIENT_NAMES}


@cache
def input_symbols() -> tuple[sp.Symbol, sp.Symbol]:
    """u1 = F_b + F_f (total thrust) and u2 = F_b - F_f (thrust difference)."""
    return sp.symbols("u1 u2", real=True)


def _potential_split():
    """U = Σ c_m m(q) + const over trig monomials m; returns ({monomial: coeff}, const)."""
    q, _ = M.coordinates()
    U = sp.expand(M.potential_energy())
    terms: dict[sp.Expr, sp.Expr] = {}
    const = sp.S.Zero
    for term in sp.Add.make_args(U):
        c, m = term.as_independent(*q, as_Add=False)
        if m == 1:
            const += c
        else:
            terms[m] = terms.get(m, 0) + c
    return terms, const


@cache
def coefficient_definitions() -> dict[str, sp.Expr]:
    """Each named coefficient as an expression in the model's parameter symbols.

    >>> coefficient_definitions()["a3"]
    -g*m3*z3
    """
    q, _ = M.coordinates()
    s2, c2, c3 = sp.sin(q[1]), sp.cos(q[1]), sp.cos(q[2])
    terms, _ = _potential_split()
    D0 = M.mass_matrix().subs({x: 0 for x in q})
    B = M.input_matrix(modified=True)
    P = M.parameter_symbols()
    return {
        "a1": sp.factor(terms.get(s2, 0)),
        "a2": sp.factor(terms.get(c2, 0)),
        "a3": sp.factor(-terms.get(c2 * c3, 0)),
        "d11": sp.expand(D0[0, 0]),
        "d22": sp.expand(D0[1, 1]),
        "d33": sp.expand(D0[2, 2]),
        # B_mod[1, :] = -a_x3 cos q3 for both motors, B_mod[2, :] = (a_y4, -a_y5)
        "a_x": -B[1, 0].subs(q[2], 0),
        "a_y": (P["a_y4"] + P["a_y5"]) / 2,
    }


@cache
def structure_residual() -> dict[str, sp.Expr]:
    """Expressions that must vanish for (27) to be exact under the modification.

    >>> structure_residual()
    {'potential': -g*m3*y3*sin(q3)*cos(q2), 'motor offsets': a_y4 - a_y5}
    """
    q, _ = M.coordinates()
    s2, c2, c3 = sp.sin(q[1]), sp.cos(q[1]), sp.cos(q[2])
    terms, _ = _potential_split()
    rest = sum((c * m for m, c in terms.items() if m not in (s2, c2, c2 * c3)), sp.S.Zero)
    P = M.parameter_symbols()
    return {"potential": rest, "motor offsets": P["a_y4"] - P["a_y5"]}


def structure_coefficients() -> list[sp.Expr]:
    """Parameter expressions that must vanish for (27): extra potential coefficients, a_y4 - a_y5.

    >>> structure_coefficients()
    [-g*m3*y3, a_y4 - a_y5]
    """
    q, _ = M.coordinates()
    s2, c2, c3 = sp.sin(q[1]), sp.cos(q[1]), sp.cos(q[2])
    terms, _ = _potential_split()
    P = M.parameter_symbols()
    return [c for m, c in terms.items() if m not in (s2, c2, c2 * c3)] + [P["a_y4"] - P["a_y5"]]


@cache
def simplified_potential() -> sp.Expr:
    """U of (27) in the named coefficients (without its constant)."""
    q, _ = M.coordinates()
    a = coefficient_symbols()
    return a["a1"] * sp.sin(q[1]) + a["a2"] * sp.cos(q[1]) - a["a3"] * sp.cos(q[1]) * sp.cos(q[2])


def _dynamics(Dd, B, U) -> list[sp.Expr]:
    q, _ = M.coordinates()
    u1, u2 = input_symbols()
    F = sp.Matrix([(u1 + u2) / 2, (u1 - u2) / 2])  # F_b, F_f
    Q = B * F - sp.Matrix([U.diff(x) for x in q])
    return [sp.expand(Q[i] / Dd[i]) for i in range(3)]


@cache
def simplified_dynamics() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """q'' = f(q, u1, u2) of (27) in the named coefficients.

    Built from the modified input matrix with ``a_x3 -> a_x``, ``a_y4, a_y5 -> a_y`` and the
    potential in its named coefficients.
    """
    a = coefficient_symbols()
    P = M.parameter_symbols()
    B = M.input_matrix(modified=True).subs({P["a_x3"]: a["a_x"], P["a_y4"]: a["a_y"],
                                            P["a_y5"]: a["a_y"]})
    return tuple(_dynamics([a["d11"], a["d22"], a["d33"]], B, simplified_potential()))


@cache
def simplified_dynamics_in_parameters() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """diag(D(0))⁻¹ (B_mod(q) F - ∂U/∂q) straight from the model, in the 38 parameters.

    Equal to :func:`simplified_dynamics` with :func:`coefficient_definitions` substituted
    whenever :func:`structure_residual` vanishes (a test checks this).
    """
    q, _ = M.coordinates()
    D0 = M.mass_matrix().subs({x: 0 for x in q})
    return tuple(_dynamics([D0[i, i] for i in range(3)], M.input_matrix(modified=True),
                           M.potential_energy()))
