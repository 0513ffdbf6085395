"""Physical properties of the generated model: symmetry, positivity, skew-symmetry,
virtual work of the thrusts, energy conservation, and agreement with the symbolic model."""
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from heli_lib import HelicopterModel, Parameters
from heli_lib.generated import model_math, model_numpy

rng = np.random.default_rng(7)
model = HelicopterModel(Parameters.default())
P = Parameters.default()


def grid():
    for q2 in np.linspace(-1.2, 1.2, 7):
        for q3 in np.linspace(-1.2, 1.2, 7):
            yield np.array([rng.uniform(-3, 3), q2, q3])


def test_mass_matrix_symmetric_positive_definite_on_a_grid():
    for q in grid():
        D = model.mass_matrix(q)
        assert np.allclose(D, D.T, atol=0)
        assert np.linalg.eigvalsh(D).min() > 1e-3


def test_mass_matrix_independent_of_travel():
    q = np.array([0.0, 0.4, -0.3])
    for q1 in rng.uniform(-10, 10, 5):
        assert np.allclose(model.mass_matrix(q + [q1, 0, 0]), model.mass_matrix(q), rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("trial", range(10))
def test_ddot_minus_2c_is_skew_symmetric(trial):
    q, dq = rng.uniform(-1.5, 1.5, 3), rng.normal(size=3)
    eps = 1e-6
    Ddot = (model.mass_matrix(q + eps * dq) - model.mass_matrix(q - eps * dq)) / (2 * eps)
    N = Ddot - 2 * model.coriolis_matrix(q, dq)
    assert np.allclose(N + N.T, 0, atol=1e-8)
    # and the matrix is not trivially skew: C carries real velocity terms
    assert np.abs(model.coriolis_matrix(q, dq)).max() > 1e-4


def test_gravity_is_gradient_of_potential():
    for q in list(grid())[:10]:
        eps = 1e-6
        num = [(model.potential_energy(q + e) - model.potential_energy(q - e)) / (2 * eps)
               for e in np.eye(3) * eps]
        assert np.allclose(model.gravity_vector(q), num, atol=1e-8)


def motor_points(q, p=P):
    """Positions of the two motors and the body-3 z axis from rotations: independent of twists."""
    R1 = Rotation.from_rotvec([0, 0, q[0]])
    R2 = R1 * Rotation.from_rotvec([0, -q[1], 0])
    R3 = R2 * Rotation.from_rotvec([-q[2], 0, 0])
    pivot = np.array([0, 0, p.a_h])
    pitch = pivot + R2.apply([0, 0, -p.a_z3])
    back = pitch + R3.apply([-p.a_x3, -p.a_y4, p.z_m4])
    front = pitch + R3.apply([-p.a_x3, p.a_y5, p.z_m5])
    return back, front, R3.apply([0, 0, 1])


@pytest.mark.parametrize("trial", range(20))
def test_input_matrix_is_virtual_work_of_thrusts(trial):
    q, F = rng.uniform(-1.5, 1.5, 3), rng.uniform(0, 2, 2)
    _, _, zc = motor_points(q)
    eps = 1e-6
    Q = np.zeros(3)
    for i in range(3):
        e = np.eye(3)[i] * eps
        bp, fp, _ = motor_points(q + e)
        bm, fm, _ = motor_points(q - e)
        Q[i] = F[0] * zc @ (bp - bm) / (2 * eps) + F[1] * zc @ (fp - fm) / (2 * eps)
    assert np.allclose(model.input_matrix(q) @ F, Q, atol=1e-8)


def test_energy_conserved_without_input_and_friction():
    x0 = np.array([0.0, 0.4, 0.3, 0.8, -0.5, 1.0])

    def f(t, x):
        return np.concatenate([x[3:], model.forward_dynamics(x[:3], x[3:], [0.0, 0.0])])

    sol = solve_ivp(f, (0, 10), x0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    assert sol.success
    ts = np.linspace(0, 10, 201)
    E = np.array([model.energy(x[:3], x[3:]) for x in sol.sol(ts).T])
    T = np.array([model.kinetic_energy(x[:3], x[3:]) for x in sol.sol(ts).T])
    # relative to the energy that is exchanged between kinetic and potential form
    scale = T.max()
    assert scale > 0.1
    assert np.abs(E - E[0]).max() / scale < 1e-8


def test_fast_acceleration_equals_linear_solve():
    for _ in range(10):
        q, dq, F, tau = rng.normal(size=3), rng.normal(size=3), rng.normal(size=2), rng.normal(size=3)
        a = model.acceleration(tuple(q), tuple(dq), tuple(F), tuple(tau))
        assert np.allclose(a, model.forward_dynamics(q, dq, F, tau), rtol=1e-12, atol=1e-12)


def test_batched_numpy_code_equals_scalar_code():
    N = 50
    q, dq = rng.normal(size=(3, N)), rng.normal(size=(3, N))
    p = np.array(P.vector())
    D = np.array(np.broadcast_arrays(*[e for row in model_numpy.mass_matrix(q, p) for e in row])).reshape(3, 3, N)
    h = np.array(np.broadcast_arrays(*model_numpy.bias_forces(q, dq, p)))
    for n in range(N):
        assert np.allclose(D[:, :, n], model.mass_matrix(q[:, n]), rtol=1e-12)
        assert np.allclose(h[:, n], model_math.bias_forces(q[:, n], dq[:, n], model.k), rtol=1e-12)


def test_hover_thrust_matches_the_specification():
    g = model.gravity_vector([0, 0, 0])
    B = model.input_matrix([0, 0, 0])
    u1 = g[1] / B[1, 0]
    assert u1 == pytest.approx(0.97, abs=0.01)           # book/notation.md: about 0.97 N
    assert u1 / 2 / P.actuator.K_f == pytest.approx(4.1, abs=0.05)  # about 4.1 V per motor


@pytest.mark.parametrize("bad, message", [
    ([0, 1], r"shape \(3,\)"),
    ([[0, 0, 0]], r"shape \(3,\)"),
    (["a", 0, 0], "3 numbers"),
    ([0, np.nan, 0], "finite"),
])
def test_wrongly_shaped_inputs_get_clear_errors(bad, message):
    with pytest.raises(ValueError, match=message):
        model.mass_matrix(bad)
    with pytest.raises(ValueError, match="dq" if "shape" in message else message):
        model.coriolis_matrix([0, 0, 0], bad)


def test_thrust_vector_shape_checked():
    with pytest.raises(ValueError, match=r"F must have shape \(2,\)"):
        model.forward_dynamics([0, 0, 0], [0, 0, 0], [1.0, 2.0, 3.0])


def test_runtime_never_imports_sympy():
    code = ("import sys, heli_lib; m = heli_lib.HelicopterModel(); m.forward_dynamics([0,0,0],[0,0,0],[1,1]);"
            "m.energy([0,0,0],[0,0,0]); assert 'sympy' not in sys.modules, 'sympy imported'")
    subprocess.run([sys.executable, "-c", code], check=True)
