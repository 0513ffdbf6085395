"""The symbolic derivation reproduces the paper's equations (EQUATIONS.md), and the
generated numeric code is up to date with it."""
import numpy as np
import sympy as sp

from heli_lib import HelicopterModel, Parameters
from heli_lib.symbolic import codegen
from heli_lib.symbolic import model as M
from heli_lib.symbolic.trig import trig_equal

q, dq = M.coordinates()
P = M.parameter_symbols()
s1, s2, s3 = (sp.sin(x) for x in q)
c1, c2, c3 = (sp.cos(x) for x in q)
a_h, a_z3, a_x3, a_y4, a_y5 = (P[n] for n in ("a_h", "a_z3", "a_x3", "a_y4", "a_y5"))


def test_joint_twists_eq_11():
    expected = [[0, 0, 0, 0, 0, 1], [a_h, 0, 0, 0, -1, 0], [0, a_z3 - a_h, 0, -1, 0, 0]]
    assert [list(x) for x in M.joint_twists()] == expected


def test_generalized_forces_eq_20_21():
    B = M.input_matrix().subs({P["z_m4"]: 0, P["z_m5"]: 0})
    gamma1 = -a_x3 * s3 * c2 + s2 * (a_z3 * s3 - a_y4)
    gamma2 = -a_x3 * s3 * c2 + s2 * (a_z3 * s3 + a_y5)
    expected = sp.Matrix([[gamma1, gamma2], [-a_x3 * c3, -a_x3 * c3], [a_y4, -a_y5]])
    assert trig_equal(B, expected, q)


def test_annihilator_eq_22():
    zeta = sp.Matrix([1, -(a_x3 * c2 - a_z3 * s2) * s3 / (a_x3 * c3), s2])
    P_rows = M.input_codistribution().subs({P["z_m4"]: 0, P["z_m5"]: 0})
    assert all(sp.simplify(e) == 0 for e in P_rows * zeta)


def test_modified_forces_eq_25_and_annihilator_26():
    B = M.input_matrix(modified=True).subs({P["z_m4"]: 0, P["z_m5"]: 0})
    assert trig_equal(B[0, :], sp.Matrix([[-a_x3 * s3 * c2] * 2]), q)
    assert B[1:, :] == M.input_matrix()[1:, :].subs({P["z_m4"]: 0, P["z_m5"]: 0})
    zeta = sp.Matrix([1, -sp.tan(q[2]) * c2, 0])
    assert all(sp.simplify(e) == 0 for e in B.T * zeta)


def test_potential_has_the_structure_of_eq_27():
    # with y3 = 0: U = a1 s2 + a2 c2 - a3 c2 c3 + const
    U = M.potential_energy().subs(P["y3"], 0)
    g, m2, m3 = P["g"], P["m2"], P["m3"]
    a1 = g * (m2 * P["x2"] + m3 * P["x3"])
    a2 = g * (m2 * P["z2"] - m3 * a_z3)
    a3 = -g * m3 * P["z3"]
    rest = sp.expand(U - (a1 * s2 + a2 * c2 - a3 * c2 * c3))
    assert not rest.has(*q)


def test_mass_matrix_is_independent_of_travel_symbolically():
    assert all(sp.diff(e, q[0]) == 0 for e in M.mass_matrix())


def test_skew_symmetry_symbolically():
    D, C = M.mass_matrix(), M.coriolis_matrix()
    Ddot = sp.Matrix(3, 3, lambda i, j: sum(sp.diff(D[i, j], x) * v for x, v in zip(q, dq)))
    N = Ddot - 2 * C
    assert all(M.reduce(sp.expand(e)) == 0 for e in (N + N.T))


def _numeric(expr_matrix, args):
    """Plain lambdify (no cse, no lumping): an evaluation path independent of the generated code."""
    return sp.lambdify(args, expr_matrix, "numpy")


def test_second_kind_christoffel_symbols_lower_back_to_first_kind():
    pv = Parameters.default().vector()
    args = [q, list(P.values())]
    G2 = _numeric([[list(r) for r in s] for s in M.christoffel_symbols()], args)
    G1 = _numeric([[list(r) for r in s] for s in M.christoffel_first_kind()], args)
    D = _numeric(M.mass_matrix(), args)
    qv = [0.2, 0.3, -0.4]
    g2, g1, Dn = np.array(G2(qv, pv)), np.array(G1(qv, pv)), np.array(D(qv, pv))
    assert np.allclose(np.einsum("il,ljk->ijk", Dn, g2), g1, atol=1e-12)


def test_generated_code_equals_symbolic_model_at_random_points():
    rng = np.random.default_rng(3)
    p = Parameters.default()
    m = HelicopterModel(p)
    pv = p.vector()
    Dn = _numeric(M.mass_matrix(), [q, list(P.values())])
    Cn = _numeric(M.coriolis_matrix(), [q, dq, list(P.values())])
    Bn = _numeric(M.input_matrix(), [q, list(P.values())])
    for _ in range(5):
        qv, dqv = rng.normal(size=3), rng.normal(size=3)
        assert np.allclose(Dn(qv, pv), m.mass_matrix(qv), rtol=1e-12)
        assert np.allclose(Cn(qv, dqv, pv), m.coriolis_matrix(qv, dqv), rtol=1e-12, atol=1e-15)
        assert np.allclose(Bn(qv, pv), m.input_matrix(qv), rtol=1e-12)


def test_committed_generated_code_is_not_stale():
    assert codegen.stale_files() == [], "run `make generate` and commit heli_lib/generated"
