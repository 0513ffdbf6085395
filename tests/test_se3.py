"""The SE(3) toolkit against SciPy's matrix exponential and rotations, and its own identities."""
import numpy as np
import pytest
import scipy.linalg
import sympy as sp
from scipy.spatial.transform import Rotation

from heli_lib import se3

rng = np.random.default_rng(20040901)


def random_unit(n=3):
    v = rng.normal(size=n)
    return v / np.linalg.norm(v)


def random_g():
    R = Rotation.random(random_state=rng).as_matrix()
    return se3.transform(R, rng.normal(size=3))


def random_twist():
    w = random_unit()
    return se3.revolute_twist(w, rng.normal(size=3))


@pytest.mark.parametrize("trial", range(10))
def test_exp_twist_equals_matrix_exponential(trial):
    xi, th = random_twist(), rng.uniform(-4, 4)
    assert np.allclose(se3.exp_twist(xi, th), scipy.linalg.expm(se3.hat6(xi) * th), atol=1e-12)


def test_exp_of_pure_translation():
    xi = np.array([1.0, -2.0, 0.5, 0, 0, 0])
    assert np.allclose(se3.exp_twist(xi, 0.7), scipy.linalg.expm(se3.hat6(xi) * 0.7), atol=1e-14)


@pytest.mark.parametrize("trial", range(10))
def test_rodrigues_equals_scipy_rotation(trial):
    w, th = random_unit(), rng.uniform(-4, 4)
    assert np.allclose(se3.rodrigues(w, th), Rotation.from_rotvec(w * th).as_matrix(), atol=1e-12)


def test_hat_vee_inverse_and_cross_product():
    w, x = rng.normal(size=3), rng.normal(size=3)
    assert np.allclose(se3.hat3(w) @ x, np.cross(w, x))
    assert np.allclose(se3.vee3(se3.hat3(w)), w)
    xi = rng.normal(size=6)
    assert np.allclose(se3.vee6(se3.hat6(xi)), xi)


@pytest.mark.parametrize("trial", range(5))
def test_adjoint_is_a_homomorphism(trial):
    g, h = random_g(), random_g()
    assert np.allclose(se3.adjoint(g @ h), se3.adjoint(g) @ se3.adjoint(h), atol=1e-12)
    assert np.allclose(se3.adjoint_inv(g), np.linalg.inv(se3.adjoint(g)), atol=1e-12)


@pytest.mark.parametrize("trial", range(5))
def test_adjoint_acts_by_conjugation(trial):
    g, xi = random_g(), rng.normal(size=6)
    conj = g @ se3.hat6(xi) @ np.linalg.inv(g)
    assert np.allclose(se3.adjoint(g) @ xi, se3.vee6(conj), atol=1e-12)


def test_inverse_transform():
    g = random_g()
    assert np.allclose(se3.inverse_transform(g), np.linalg.inv(g), atol=1e-12)


def test_wrench_transformation_keeps_power():
    g_ij = random_g()                      # pose of frame j relative to frame i
    F_i, V_j = rng.normal(size=6), rng.normal(size=6)
    V_i = se3.adjoint(g_ij) @ V_j
    assert np.isclose(se3.transform_wrench(g_ij, F_i) @ V_j, F_i @ V_i)


def test_wrench_of_a_force_matches_cross_product():
    # a pure force f at point r (in frame j) is the wrench [f; r x f] about j's origin
    r, f = rng.normal(size=3), rng.normal(size=3)
    g_ij = se3.transform(np.eye(3), -r)    # frame i sits at r in j, so j sits at -r in i
    F_j = se3.transform_wrench(g_ij, np.concatenate([f, np.zeros(3)]))
    assert np.allclose(F_j, np.concatenate([f, np.cross(r, f)]))


def test_body_jacobian_against_numerical_derivative():
    twists = [random_twist() for _ in range(3)]
    g0, q = random_g(), rng.normal(size=3)
    J = se3.body_jacobian(twists, q, g0)
    g = se3.product_of_exponentials(twists, q, g0)
    eps = 1e-6
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = eps
        dg = (se3.product_of_exponentials(twists, q + dq, g0)
              - se3.product_of_exponentials(twists, q - dq, g0)) / (2 * eps)
        # body twist: (g^-1 dg)^v
        assert np.allclose(J[:, j], se3.vee6(np.linalg.inv(g) @ dg), atol=1e-8)


def test_symbolic_and_numeric_paths_agree():
    th1, th2, a = sp.symbols("th1 th2 a", real=True)
    w1, w2 = sp.Matrix([0, 0, 1]), sp.Matrix([1, 0, 0])
    twists = [se3.revolute_twist(w1, [0, 0, 0]), se3.revolute_twist(w2, [0, a, 0])]
    g0 = se3.transform(sp.eye(3), [a, 0, 1])
    G = se3.product_of_exponentials(twists, [th1, th2], g0)
    J = se3.body_jacobian(twists, [th1, th2], g0)
    Ad = se3.adjoint(G)
    assert isinstance(G, sp.MatrixBase) and isinstance(J, sp.MatrixBase)
    vals = {th1: 0.4, th2: -1.1, a: 0.3}
    tw_n = [se3.revolute_twist([0, 0, 1], [0, 0, 0]), se3.revolute_twist([1, 0, 0], [0, 0.3, 0])]
    g0_n = se3.transform(np.eye(3), [0.3, 0, 1])
    G_n = se3.product_of_exponentials(tw_n, [0.4, -1.1], g0_n)
    assert isinstance(G_n, np.ndarray)
    assert np.allclose(np.array(G.subs(vals), dtype=float), G_n, atol=1e-14)
    assert np.allclose(np.array(J.subs(vals), dtype=float), se3.body_jacobian(tw_n, [0.4, -1.1], g0_n), atol=1e-14)
    assert np.allclose(np.array(Ad.subs(vals), dtype=float), se3.adjoint(G_n), atol=1e-14)


def test_symbolic_rodrigues_is_exact():
    th = sp.Symbol("th")
    R = se3.rodrigues([0, 1, 0], th)
    assert R == sp.Matrix([[sp.cos(th), 0, sp.sin(th)], [0, 1, 0], [-sp.sin(th), 0, sp.cos(th)]])
