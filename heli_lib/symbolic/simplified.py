"""The simplified model (27), derived from the symbolic model (SymPy; build time only).

The derivation takes three things from :mod:`heli_lib.symbolic.model`:

* the modified generalized forces (25), ``input_matrix(modified=True)``,
* the exact potential energy U(q),
* the mass matrix, replaced by the constant diagonal ``diag(D(0))``.

U is split into its trigonometric monomials; each monomial's coefficient becomes one named
coefficient (``a1 sin q2 + a2 cos q2 - a3 cos q2 cos q3 + const``). With the inputs
``u1 = F_b + F_f``, ``u2 = F_b - F_f`` and ``a_x = a_x3``, ``a_y = a_y4 = a_y5`` the
equations of motion ``diag(D(0)) q'' = B_mod(q) F - ∂U/∂q`` become (27).

Two properties of the rig are assumptions of the paper's (27): equal motor offsets
``a_y4 = a_y5`` (else u1 enters (27c)) and no lateral centre-of-mass offset of the body,
``y3 = 0`` (else U has a ``cos q2 sin q3`` term). :func:`structure_residual` returns what a
rig violates. Real rigs violate both a little, and neither touches the forces (25) on which
flatness rests, so ``extended=True`` carries them exactly: two more coefficients,

* ``a4 = g m3 y3`` (N m), the potential term ``-a4 cos q2 sin q3``,
* ``a_dy = (a_y4 - a_y5)/2`` (m), which lets ``u1`` enter (27c) as ``a_dy u1``,

and known joint torques ``tau_i`` opposing the motion (identified friction, evaluated by
the controller), given with their time derivatives as jets ``tau1_k``, ``tau2_k``, ``tau3_k``::

    d11 q1'' = -a_x c2 s3 u1 - tau1
    d22 q2'' = -a1 c2 + a2 s2 - a3 s2 c3 - a4 s2 s3 - a_x c3 u1 - tau2
    d33 q3'' = -c2 (a3 s3 - a4 c3) + a_y u2 + a_dy u1 - tau3

With ``a4 = a_dy = tau = 0`` this is the paper's (27) (a test checks it), and the
derivations downstream (:mod:`heli_lib.symbolic.flat`, :mod:`heli_lib.symbolic.controller`)
take the same ``extended`` flag.

>>> f = simplified_dynamics()
>>> f[0]
-a_x*u1*sin(q3)*cos(q2)/d11
>>> simplified_dynamics(extended=True)[0]
-a_x*u1*sin(q3)*cos(q2)/d11 - tau1_0/d11
"""
from __future__ import annotations

from functools import cache

import sympy as sp

from . import model as M
from ..control.coefficients import ASYMMETRY_NAMES, COEFFICIENT_NAMES, EXTENDED_NAMES

__all__ = ["COEFFICIENT_NAMES", "ASYMMETRY_NAMES", "EXTENDED_NAMES", "coefficient_symbols",
           "asymmetry_symbols", "extended_coefficient_symbols", "torque_jets", "TORQUE_ORDER",
           "input_symbols", "coefficient_definitions", "simplified_dynamics",
           "simplified_dynamics_in_parameters", "structure_residual", "simplified_potential",
           "structure_coefficients"]

#: Entries tau_i_0 .. tau_i_3 of each torque jet; the laws need derivatives up to the
#: second (of tau1, tau2) and the value of tau3; the third entry must never appear.
TORQUE_ORDER = 4


@cache
def coefficient_symbols() -> dict[str, sp.Symbol]:
    """The named coefficients of (27) as real symbols (positive where physics says so)."""
    pos = {"d11", "d22", "d33", "a_x", "a_y"}
    return {n: sp.Symbol(n, real=True, positive=n in pos) for n in COEFFICIENT_NAMES}


@cache
def asymmetry_symbols() -> dict[str, sp.Symbol]:
    """a4 = g m3 y3 and a_dy = (a_y4 - a_y5)/2 of the extended (27), as real symbols."""
    return {n: sp.Symbol(n, real=True) for n in ASYMMETRY_NAMES}


def extended_coefficient_symbols() -> dict[str, sp.Symbol]:
    """The coefficients of the extended (27), in :data:`EXTENDED_NAMES` order."""
    return {**coefficient_symbols(), **asymmetry_symbols()}


@cache
def torque_jets() -> tuple[tuple[sp.Symbol, ...], ...]:
    """(tau1_0..tau1_3), (tau2_0..), (tau3_0..): known joint torques and their derivatives.

    >>> torque_jets()[0][:3]
    (tau1_0, tau1_1, tau1_2)
    """
    return tuple(tuple(sp.symbols(f"tau{i}_0:{TORQUE_ORDER}", real=True)) for i in (1, 2, 3))


def torque_rates() -> dict[sp.Symbol, sp.Symbol]:
    """tau_i_k -> tau_i_{k+1} (the highest entry has no rate: it must not appear)."""
    return {jet[k]: jet[k + 1] for jet in torque_jets() for k in range(TORQUE_ORDER - 1)}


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
    >>> coefficient_definitions()["a4"], coefficient_definitions()["a_dy"]
    (g*m3*y3, a_y4/2 - a_y5/2)
    """
    q, _ = M.coordinates()
    s2, c2, s3, c3 = sp.sin(q[1]), sp.cos(q[1]), sp.sin(q[2]), sp.cos(q[2])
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
        # the extended (27): U has -a4 c2 s3; B_mod[2, :] = (a_y + a_dy, -(a_y - a_dy))
        "a4": sp.factor(-terms.get(c2 * s3, 0)),
        "a_dy": (P["a_y4"] - P["a_y5"]) / 2,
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
def simplified_potential(extended: bool = False) -> sp.Expr:
    """U of (27) in the named coefficients (without its constant); ``extended``: with a4."""
    q, _ = M.coordinates()
    a = coefficient_symbols()
    U = a["a1"] * sp.sin(q[1]) + a["a2"] * sp.cos(q[1]) - a["a3"] * sp.cos(q[1]) * sp.cos(q[2])
    if extended:
        U -= asymmetry_symbols()["a4"] * sp.cos(q[1]) * sp.sin(q[2])
    return U


def _dynamics(Dd, B, U, tau=(0, 0, 0)) -> list[sp.Expr]:
    q, _ = M.coordinates()
    u1, u2 = input_symbols()
    F = sp.Matrix([(u1 + u2) / 2, (u1 - u2) / 2])  # F_b, F_f
    Q = B * F - sp.Matrix([U.diff(x) for x in q]) - sp.Matrix(tau)
    return [sp.expand(Q[i] / Dd[i]) for i in range(3)]


@cache
def simplified_dynamics(extended: bool = False) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """q'' = f(q, u1, u2) of (27) in the named coefficients.

    Built from the modified input matrix with ``a_x3 -> a_x``, ``a_y4, a_y5 -> a_y`` and the
    potential in its named coefficients. ``extended=True``: ``a_y4, a_y5 -> a_y ± a_dy``,
    the potential with a4 and the known torques ``tau1_0, tau2_0, tau3_0`` (module docstring).
    """
    a = coefficient_symbols()
    P = M.parameter_symbols()
    if extended:
        b = asymmetry_symbols()
        ay4, ay5 = a["a_y"] + b["a_dy"], a["a_y"] - b["a_dy"]
        tau = [jet[0] for jet in torque_jets()]
    else:
        ay4 = ay5 = a["a_y"]
        tau = [0, 0, 0]
    B = M.input_matrix(modified=True).subs({P["a_x3"]: a["a_x"], P["a_y4"]: ay4, P["a_y5"]: ay5})
    return tuple(_dynamics([a["d11"], a["d22"], a["d33"]], B, simplified_potential(extended), tau))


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
