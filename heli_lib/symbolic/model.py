"""The Lagrangian model of the 3-DOF helicopter from twists (Sections 2-3 of the paper).

Every parameter stays a symbol (names from :data:`heli_lib.params.PARAM_NAMES`), so one
derivation serves every rig. Each step is one function, named as in the paper, cached
within the process:

* :func:`joint_twists` (11), :func:`configurations` by the product of exponentials,
* :func:`body_jacobians` (13)-(14), :func:`spatial_inertias`, :func:`mass_matrix` (12),
* :func:`christoffel_first_kind`, :func:`christoffel_symbols` (4), :func:`coriolis_matrix`,
* :func:`potential_energy`, :func:`gravity_vector`,
* :func:`input_matrix` (15)-(16), (20)-(21), with ``modified=True`` the forces (25).

Entries are kept in canonical form modulo sin² + cos² - 1 (:func:`~heli_lib.symbolic.trig.trig_reduce`)
instead of calling ``simplify``.

>>> q, dq = coordinates()
>>> D = mass_matrix()
>>> D.diff(q[0]).is_zero_matrix          # D does not depend on the travel angle
True
"""
from __future__ import annotations

from functools import cache

import sympy as sp

from .. import se3
from ..params.names import PARAM_NAMES
from .trig import trig_reduce

__all__ = [
    "coordinates", "parameter_symbols", "joint_twists", "joint_axes",
    "reference_configurations", "motor_reference_configurations", "configurations",
    "body_jacobians", "motor_body_jacobians", "spatial_inertias", "mass_matrix",
    "kinetic_energy", "christoffel_first_kind", "christoffel_symbols", "coriolis_matrix",
    "potential_energy", "gravity_vector", "input_matrix", "input_codistribution",
    "reduce",
]


@cache
def coordinates() -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """Generalized coordinates q = (q1, q2, q3) = (travel, elevation, pitch) and velocities.

    >>> coordinates()
    ((q1, q2, q3), (dq1, dq2, dq3))
    """
    q = sp.symbols("q1:4", real=True)
    dq = sp.symbols("dq1:4", real=True)
    return tuple(q), tuple(dq)


@cache
def parameter_symbols() -> dict[str, sp.Symbol]:
    """One real symbol per mechanical parameter, keyed by its name in ``PARAM_NAMES``.

    >>> P = parameter_symbols()
    >>> P["a_h"], len(P)
    (a_h, 38)
    """
    return {name: sp.Symbol(name, real=True) for name in PARAM_NAMES}


def reduce(expr):
    """Canonical form of an expression in the helicopter's angles (modulo sin² + cos² - 1)."""
    return trig_reduce(expr, coordinates()[0])


def _p(*names):
    P = parameter_symbols()
    return [P[n] for n in names]


@cache
def joint_axes() -> tuple[tuple[sp.Matrix, sp.Matrix], ...]:
    """(w_i, a_i) of the three revolute joints in K0 at q = 0 (book/notation.md, eq. 10).

    >>> [list(w) for w, a in joint_axes()]
    [[0, 0, 1], [0, -1, 0], [-1, 0, 0]]
    """
    a_h, a_z3 = _p("a_h", "a_z3")
    return (
        (sp.Matrix([0, 0, 1]), sp.Matrix([0, 0, 0])),
        (sp.Matrix([0, -1, 0]), sp.Matrix([0, 0, a_h])),
        (sp.Matrix([-1, 0, 0]), sp.Matrix([0, 0, a_h - a_z3])),
    )


@cache
def joint_twists() -> tuple[sp.Matrix, ...]:
    """The joint twists ξ_i = [-w_i × a_i; w_i] of eq. (11).

    >>> [list(x) for x in joint_twists()]
    [[0, 0, 0, 0, 0, 1], [a_h, 0, 0, 0, -1, 0], [0, -a_h + a_z3, 0, -1, 0, 0]]
    """
    return tuple(se3.revolute_twist(w, a) for w, a in joint_axes())


def _pivot():
    a_h, = _p("a_h")
    return sp.Matrix([0, 0, a_h])


def _pitch_point():
    a_h, a_z3 = _p("a_h", "a_z3")
    return sp.Matrix([0, 0, a_h - a_z3])


@cache
def reference_configurations() -> tuple[sp.Matrix, ...]:
    """g_i(0): the centre-of-mass frames of the yoke, the arm and the helicopter body at q = 0.

    Axes parallel to K0; positions per book/notation.md (body 1 absolute, body 2 relative to the
    elevation pivot, body 3 relative to the pitch-axis point).

    >>> list(reference_configurations()[1][:3, 3])
    [x2, y2, a_h + z2]
    """
    P = parameter_symbols()
    offsets = (sp.zeros(3, 1), _pivot(), _pitch_point())
    return tuple(
        se3.transform(sp.eye(3), off + sp.Matrix([P[f"x{i}"], P[f"y{i}"], P[f"z{i}"]]))
        for i, off in enumerate(offsets, start=1)
    )


@cache
def motor_reference_configurations() -> tuple[sp.Matrix, sp.Matrix]:
    """g_4(0), g_5(0): back and front motor frames at q = 0 (axes parallel to K0).

    >>> list(motor_reference_configurations()[0][:3, 3])
    [-a_x3, -a_y4, a_h - a_z3 + z_m4]
    """
    a_x3, a_y4, a_y5, z_m4, z_m5 = _p("a_x3", "a_y4", "a_y5", "z_m4", "z_m5")
    o = _pitch_point()
    return (se3.transform(sp.eye(3), o + sp.Matrix([-a_x3, -a_y4, z_m4])),
            se3.transform(sp.eye(3), o + sp.Matrix([-a_x3, a_y5, z_m5])))


@cache
def configurations() -> tuple[sp.Matrix, ...]:
    """g_i(q) = exp(ξ1 q1) ⋯ exp(ξi qi) g_i(0), i = 1, 2, 3 (product of exponentials).

    >>> g3 = configurations()[2]
    >>> g3.subs({s: 0 for s in coordinates()[0]}) == reference_configurations()[2]
    True
    """
    q, _ = coordinates()
    xi = joint_twists()
    return tuple(
        se3.product_of_exponentials(xi[:i], q[:i], g0)
        for i, g0 in enumerate(reference_configurations(), start=1)
    )


@cache
def body_jacobians() -> tuple[sp.Matrix, ...]:
    """J_i^b(q) of eq. (13): columns ξ_j† = Ad⁻¹(exp(ξj qj)⋯exp(ξi qi) g_i(0)) ξj (14), j ≤ i.

    >>> body_jacobians()[0]                      # the yoke only turns about its vertical axis
    Matrix([
    [-y1, 0, 0],
    [ x1, 0, 0],
    [  0, 0, 0],
    [  0, 0, 0],
    [  0, 0, 0],
    [  1, 0, 0]])
    """
    q, _ = coordinates()
    xi = joint_twists()
    return tuple(
        reduce(se3.body_jacobian(xi[:i], q[:i], g0, n=3))
        for i, g0 in enumerate(reference_configurations(), start=1)
    )


@cache
def motor_body_jacobians() -> tuple[sp.Matrix, sp.Matrix]:
    """Body Jacobians of the back and front motor frames (they move with all three joints)."""
    q, _ = coordinates()
    xi = joint_twists()
    return tuple(reduce(se3.body_jacobian(xi, q, g0)) for g0 in motor_reference_configurations())


@cache
def spatial_inertias() -> tuple[sp.Matrix, ...]:
    """M_i = diag(m_i I3, I_i): the generalized inertia of body i in its centre-of-mass frame.

    >>> spatial_inertias()[0][3:, 3:]
    Matrix([
    [I1xx, I1xy, I1xz],
    [I1xy, I1yy, I1yz],
    [I1xz, I1yz, I1zz]])
    """
    P = parameter_symbols()
    out = []
    for i in (1, 2, 3):
        I = sp.Matrix(3, 3, lambda r, c: P[f"I{i}{'xyz'[min(r, c)]}{'xyz'[max(r, c)]}"])
        out.append(sp.diag(P[f"m{i}"] * sp.eye(3), I))
    return tuple(out)


@cache
def mass_matrix() -> sp.Matrix:
    """The generalized inertia matrix D(q) = Σ J_iᵀ M_i J_i of eq. (12).

    >>> D = mass_matrix()
    >>> D.is_symmetric()
    True
    """
    D = sp.zeros(3, 3)
    for J, M in zip(body_jacobians(), spatial_inertias()):
        D += J.T * M * J
    return reduce(D.applyfunc(sp.expand))


def kinetic_energy() -> sp.Expr:
    """T = ½ q'ᵀ D(q) q'."""
    _, dq = coordinates()
    dq = sp.Matrix(dq)
    return sp.expand((dq.T * mass_matrix() * dq)[0, 0] / 2)


@cache
def christoffel_first_kind() -> tuple[tuple[tuple[sp.Expr, ...], ...], ...]:
    """Γ_ijk = ½(∂_k D_ij + ∂_j D_ik - ∂_i D_jk) of D(q), indexed [i][j][k] (0-based).

    The connection of the generic :func:`heli_lib.flatness.christoffel_first_kind` (one
    derivation for every metric), each entry reduced to the canonical trig form.
    """
    from ..flatness.connection import christoffel_first_kind as first_kind

    q, _ = coordinates()
    return tuple(tuple(tuple(reduce(sp.expand(e)) for e in row) for row in plane)
                 for plane in first_kind(mass_matrix(), q))


@cache
def christoffel_symbols() -> tuple[tuple[tuple[sp.Expr, ...], ...], ...]:
    """Christoffel symbols of the second kind Γ^i_jk = g^il Γ_ljk (eq. 4), indexed [i][j][k].

    With every inertia a symbol the entries are rational functions of considerable size.
    They are returned *unexpanded*, as (adjugate row · Γ_ljk) / det D
    (:func:`heli_lib.flatness.christoffel_second_kind` without simplification): expanding
    them costs minutes and gains nothing for evaluation. Use :func:`reduce` on an entry
    (after substituting numbers for some parameters) when a canonical form is wanted.
    """
    from ..flatness.connection import christoffel_second_kind as second_kind

    q, _ = coordinates()
    G1 = [[list(row) for row in plane] for plane in christoffel_first_kind()]
    return tuple(tuple(tuple(row) for row in plane)
                 for plane in second_kind(mass_matrix(), q, G1, simplify=False))


@cache
def coriolis_matrix() -> sp.Matrix:
    """C(q, q') with C_ij = Γ_ijk q'^k (first kind), so that dD/dt - 2C is skew-symmetric."""
    _, dq = coordinates()
    G1 = christoffel_first_kind()
    return sp.Matrix(3, 3, lambda i, j: sp.expand(sum(G1[i][j][k] * dq[k] for k in range(3))))


@cache
def potential_energy() -> sp.Expr:
    """U(q) = g Σ m_i z_i(q), z_i the height of body i's centre of mass."""
    P = parameter_symbols()
    return reduce(sp.expand(sum(P["g"] * P[f"m{i}"] * g[2, 3]
                                for i, g in enumerate(configurations(), start=1))))


@cache
def gravity_vector() -> sp.Matrix:
    """g(q) = ∂U/∂q."""
    q, _ = coordinates()
    U = potential_energy()
    return reduce(sp.Matrix([U.diff(x) for x in q]))


@cache
def input_matrix(modified: bool = False) -> sp.Matrix:
    """B(q) with Q = B(q) [F_b, F_f]: generalized forces of the two thrusts (15)-(16), (20)-(21).

    Each thrust is the wrench [0, 0, F, 0, 0, 0] in its motor frame; with the body Jacobian
    J_k of motor frame k, Q = J_kᵀ F_k (power: Fᵀ V^b = Fᵀ J_k q'). Column k is therefore the
    third row of J_k.

    ``modified=True`` gives the paper's modified forces (25): the travel torque is that of
    thrusts whose lines of action meet the arm's centre line at the elevation axis's height
    (lateral offsets a_y4, a_y5, motor heights and a_z3 set to zero in the first row only),
    so γ1 = γ2 = -a_x3 sin q3 cos q2; elevation and pitch rows are unchanged.

    >>> B = input_matrix()
    >>> list(B[2, :])
    [a_y4, -a_y5]
    >>> input_matrix(modified=True)[0, 0]
    -a_x3*sin(q3)*cos(q2)
    """
    cols = [J[2, :].T for J in motor_body_jacobians()]
    B = reduce(sp.Matrix.hstack(*cols))
    if modified:
        zero = {s: 0 for s in _p("a_y4", "a_y5", "a_z3", "z_m4", "z_m5")}
        B = B.copy()
        for k in range(2):
            B[0, k] = reduce(B[0, k].subs(zero))
    return B


def input_codistribution(modified: bool = False) -> sp.Matrix:
    """The codistribution P of the inputs (20): its rows are the covectors Bᵀ, shape (2, 3)."""
    return input_matrix(modified).T
