"""The twist-based model against an independent Lagrange derivation with sympy.physics.mechanics.

The reference builds the rig from reference frames rotated about the joint axes, points
located by offsets and rigid bodies with inertia dyadics: no twists, no body Jacobians,
no Christoffel symbols. It is compared with heli_lib's generated code at random
configurations, velocities, thrusts and random (physically valid) parameters.
"""
from functools import cache

import numpy as np
import pytest
import sympy as sp
import sympy.physics.mechanics as me

from heli_lib.generated import model_numpy
from heli_lib.params import PARAM_NAMES

rng = np.random.default_rng(12)


@cache
def reference_model():
    q = me.dynamicsymbols("q1:4")
    dq = me.dynamicsymbols("q1:4", 1)
    P = {n: sp.Symbol(n, real=True) for n in PARAM_NAMES}
    Fb, Ff = sp.symbols("F_b F_f", real=True)
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", [q[0], N.z])        # travel about z0
    B = A.orientnew("B", "Axis", [-q[1], A.y])       # elevation about -y
    C = B.orientnew("C", "Axis", [-q[2], B.x])       # pitch about -x
    O = me.Point("O")
    O.set_vel(N, 0)
    pivot = O.locatenew("pivot", P["a_h"] * A.z)
    pitch = pivot.locatenew("pitch", -P["a_z3"] * B.z)
    pivot.v2pt_theory(O, N, A)
    pitch.v2pt_theory(pivot, N, B)

    def body(i, frame, origin):
        G = origin.locatenew(f"G{i}", P[f"x{i}"] * frame.x + P[f"y{i}"] * frame.y + P[f"z{i}"] * frame.z)
        G.v2pt_theory(origin, N, frame)
        I = me.inertia(frame, P[f"I{i}xx"], P[f"I{i}yy"], P[f"I{i}zz"],
                       P[f"I{i}xy"], P[f"I{i}yz"], P[f"I{i}xz"])
        rb = me.RigidBody(f"body{i}", G, frame, P[f"m{i}"], (I, G))
        rb.potential_energy = P[f"m{i}"] * P["g"] * G.pos_from(O).dot(N.z)
        return rb

    bodies = [body(1, A, O), body(2, B, pivot), body(3, C, pitch)]
    m4 = pitch.locatenew("M4", -P["a_x3"] * C.x - P["a_y4"] * C.y + P["z_m4"] * C.z)
    m5 = pitch.locatenew("M5", -P["a_x3"] * C.x + P["a_y5"] * C.y + P["z_m5"] * C.z)
    m4.v2pt_theory(pitch, N, C)
    m5.v2pt_theory(pitch, N, C)
    L = me.Lagrangian(N, *bodies)
    lm = me.LagrangesMethod(L, q, forcelist=[(m4, Fb * C.z), (m5, Ff * C.z)], frame=N)
    lm.form_lagranges_equations()
    qs, dqs = sp.symbols("q1:4", real=True), sp.symbols("dq1:4", real=True)
    sub = {**dict(zip(dq, dqs)), **dict(zip(q, qs))}
    Mm = lm.mass_matrix.xreplace(sub)
    f = lm.forcing.xreplace(sub)
    args = [qs, dqs, [P[n] for n in PARAM_NAMES], (Fb, Ff)]
    return sp.lambdify(args, Mm, "numpy"), sp.lambdify(args, f, "numpy")


def random_parameters():
    """Masses, offsets and SPD inertias drawn at random: nothing special about the rig."""
    v = {}
    for n, lo, hi in (("a_h", 0.3, 0.7), ("a_z3", 0.0, 0.05), ("a_x3", 0.4, 0.8), ("a_y4", 0.1, 0.3),
                      ("a_y5", 0.1, 0.3), ("z_m4", -0.05, 0.05), ("z_m5", -0.05, 0.05), ("g", 9.0, 10.0)):
        v[n] = rng.uniform(lo, hi)
    for i in (1, 2, 3):
        v[f"m{i}"] = rng.uniform(0.2, 2.0)
        for c in "xyz":
            v[f"{c}{i}"] = rng.uniform(-0.7, 0.7)
        R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        I = R @ np.diag(rng.uniform(1e-3, 5e-2, 3)) @ R.T
        for key, (r, c) in zip(("xx", "xy", "xz", "yy", "yz", "zz"),
                               ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
            v[f"I{i}{key}"] = I[r, c]
    return np.array([v[n] for n in PARAM_NAMES])


@pytest.mark.parametrize("trial", range(24))
def test_mass_matrix_and_forcing_match_mechanics(trial):
    M_ref, f_ref = reference_model()
    p = random_parameters()
    q, dq, F = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3), rng.normal(size=2)
    D_ref = np.array(M_ref(q, dq, p, F), dtype=float)
    D = np.array(model_numpy.mass_matrix(q, p), dtype=float)
    assert np.allclose(D, D_ref, rtol=1e-10, atol=1e-10 * np.abs(D_ref).max())
    B = np.array(model_numpy.input_matrix(q, p), dtype=float)
    h = np.array(model_numpy.bias_forces(q, dq, p), dtype=float)
    forcing = B @ F - h
    forcing_ref = np.array(f_ref(q, dq, p, F), dtype=float).reshape(3)
    assert np.allclose(forcing, forcing_ref, rtol=1e-10, atol=1e-10 * np.abs(forcing_ref).max())
