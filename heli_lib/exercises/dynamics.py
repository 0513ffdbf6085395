"""Exercises of chapter 4, inertia and equations of motion."""
from __future__ import annotations

import sympy as sp

from heli_lib.symbolic import model

from ._common import P, ddq, dq, model_symbols, thrusts
from .compare import Mistake, Spec
from .registry import exercise

CH = "04_dynamics"


def _D_from(bodies, translational=True, rotational=True):
    D = sp.zeros(3, 3)
    for i in bodies:
        J, M = model.body_jacobians()[i], model.spatial_inertias()[i]
        M = M.copy()
        if not translational:
            M[:3, :3] = sp.zeros(3, 3)
        if not rotational:
            M[3:, 3:] = sp.zeros(3, 3)
        D += J.T * M * J
    return D


@exercise("dynamics.mass_entry_elevation", CH, "The entry D_22 of the mass matrix")
def _d22() -> Spec:
    D = model.mass_matrix()
    return Spec(D[1, 1], symbols=model_symbols(), what="entry", mistakes=[
        Mistake("body 3 only", _D_from([2])[1, 1],
                "D = Σ J_iᵀ M_i J_i sums over every body that the joint moves: the arm (body 2) too."),
        Mistake("no rotation", _D_from([1, 2], rotational=False)[1, 1],
                "the rotational inertia I_i in M_i = diag(m_i I3, I_i) contributes as well."),
        Mistake("no translation", _D_from([1, 2], translational=False)[1, 1],
                "the translational part m_i I3 of M_i contributes as well (parallel-axis terms)."),
    ])


@exercise("dynamics.christoffel_123", CH, "The Christoffel symbol Γ_123 of the first kind")
def _chr() -> Spec:
    G = model.christoffel_first_kind()
    hint = ("index convention: the first index is the row of D, "
            "Γ_ijk = ½(∂_k D_ij + ∂_j D_ik - ∂_i D_jk).")
    return Spec(G[0][1][2], symbols=model_symbols(), what="symbol", mistakes=[
        Mistake("Γ_213", G[1][0][2], hint), Mistake("Γ_312", G[2][0][1], hint),
    ])


@exercise("dynamics.gravity_vector", CH, "The gravity vector g(q)")
def _grav() -> Spec:
    g = model.gravity_vector()
    P_ = P()
    return Spec(g, symbols=model_symbols(), what="vector", mistakes=[
        Mistake("no body 3", g.subs(P_["m3"], 0),
                "every body contributes to U = g Σ m_i z_i(q): the helicopter body (m3) is missing."),
        Mistake("force not potential", -g,
                "sign: g(q) = +∂U/∂q is the vector on the left of D q'' + C q' + g = Q (not the force -∂U/∂q)."),
    ])


@exercise("dynamics.eom_elevation", CH, "The elevation row of D q'' + C q' + g - Q")
def _eom() -> Spec:
    D, C, g, B = (model.mass_matrix(), model.coriolis_matrix(), model.gravity_vector(),
                  model.input_matrix())
    a, v, F = sp.Matrix(ddq()), sp.Matrix(dq()), sp.Matrix(thrusts())
    row = lambda M: sp.expand(M[1, 0])  # noqa: E731
    full = row(D * a + C * v + g - B * F)
    return Spec(full, symbols=model_symbols(), what="equation", mistakes=[
        Mistake("no Coriolis", row(D * a + g - B * F),
                "missing Coriolis/centrifugal term C(q, q')q': the mass matrix depends on q."),
        Mistake("C transposed", row(D * a + C.T * v + g - B * F),
                "C_ij = Γ_ijk q'^k multiplies q' from the right: use C q', not Cᵀ q'."),
        Mistake("force sign", row(D * a + C * v + g + B * F),
                "the generalized force is on the right side: D q'' + C q' + g - B F."),
    ])
