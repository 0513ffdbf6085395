"""The LQR with integral action: linearisation, optimality, the law, and how it flies."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import heli_lib
from heli_lib.control.coefficients import Coefficients
from heli_lib.control.lqr import (BatchLQRController, LQRController, LQRWeights, design,
                                  hover_linearization)
from heli_lib.control.reference import Reference, Signal, elevation_preset, travel_preset
from heli_lib.model import HelicopterModel
from heli_lib.sim.compare import peak_voltage, with_step_torque
from heli_lib.sim.scenarios import make_scenario

P = heli_lib.Parameters.default()


def test_linearisation_predicts_small_motions_to_second_order():
    # the linear model against the nonlinear full model from a small initial deviation:
    # halving the deviation must quarter the (relative) difference
    A, B, V_h = hover_linearization(P)
    model = HelicopterModel(P)
    F = P.actuator.K_f * np.array([V_h, V_h])

    def gap(scale):
        x0 = scale * np.array([0.0, 0.02, 0.03, 0.0, -0.01, 0.02])
        sol = solve_ivp(lambda t, x: model(t, x, F), (0, 0.5), x0, rtol=1e-11, atol=1e-13)
        lin = expm(A * 0.5) @ x0
        return np.abs(sol.y[:, -1] - lin).max() / scale
    g1, g2 = gap(1.0), gap(0.5)
    assert g2 < 0.6 * g1 and g1 < 1e-3


def test_linearisation_elevation_row_agrees_with_the_simplified_model():
    # at hover the elevation dynamics of (27b) and of the full model coincide
    A, B, _ = hover_linearization(P)
    c = Coefficients.from_parameters(P)
    assert A[4, 1] == pytest.approx((c.a2 - c.a3) / c.d22, rel=1e-6)
    assert B[4, 0] == pytest.approx(-c.a_x * P.actuator.K_f / c.d22, rel=1e-6)
    assert B[4, 0] == pytest.approx(B[4, 1], rel=1e-9)
    assert B[5, 0] == pytest.approx(-B[5, 1], rel=1e-9) and B[5, 0] > 0


def test_gain_is_optimal_for_its_weights():
    # J(K) = x0' S x0 with S from the closed-loop Lyapunov equation is least at the LQR gain
    from scipy.linalg import solve_continuous_lyapunov

    g = design(P)
    A, B, _ = hover_linearization(P)
    Aa = np.zeros((8, 8))
    Aa[:6, :6] = A
    Aa[6, 0] = Aa[7, 1] = 1.0
    Ba = np.vstack([B, np.zeros((2, 2))])
    Q, R = g.weights.matrices()

    def cost(K):
        Acl = Aa - Ba @ K
        assert np.linalg.eigvals(Acl).real.max() < 0
        S = solve_continuous_lyapunov(Acl.T, -(Q + K.T @ R @ K))
        return np.trace(S)
    J0 = cost(g.K)
    rng = np.random.default_rng(3)
    for _ in range(10):
        assert cost(g.K * (1 + 0.05 * rng.standard_normal(g.K.shape))) > J0
    assert all(p.real < 0 for p in g.closed_loop_poles)


def test_law_at_hover_and_its_symmetry():
    ctl = LQRController(P, travel_preset())
    F_b, F_f = ctl.step(0.0, [0, 0, 0], [0, 0, 0])
    assert F_b == F_f and F_b + F_f == pytest.approx(Coefficients.from_parameters(P).hover_thrust())
    # body below the reference (q2 > 0 lowers it): more thrust on both motors
    ctl.reset()
    ctl.step(0.0, [0, 0.05, 0], [0, 0, 0])
    V_b, V_f = ctl.last_voltages
    assert V_b > ctl.gains.V_hover and V_b == pytest.approx(V_f)
    # travel behind its reference: opposite motors (a pitch command), equal in size
    ctl.reset()
    ctl.step(0.0, [-0.05, 0, 0], [0, 0, 0])
    V_b, V_f = ctl.last_voltages
    assert V_b - ctl.gains.V_hover == pytest.approx(-(V_f - ctl.gains.V_hover))
    assert abs(V_b - V_f) > 0.1


def test_gravity_feedforward_is_the_hover_voltage_at_the_reference():
    ctl = LQRController(P, travel_preset())
    c = Coefficients.from_parameters(P)
    assert ctl.hover_voltage(0.0) == pytest.approx(0.5 * c.hover_thrust() / P.actuator.K_f, rel=1e-6)
    assert ctl.hover_voltage(math.radians(-15)) == pytest.approx(
        ctl.gains.V_hover * c.hover_thrust(math.radians(-15)) / c.hover_thrust())
    flat = LQRController(P, travel_preset(), gravity_feedforward=False)
    assert flat.hover_voltage(math.radians(-15)) == flat.gains.V_hover


def test_anti_windup_holds_the_integrators_while_saturated():
    ctl = LQRController(P, travel_preset())
    for k in range(5):
        ctl.step(k * 1e-3, [0, 2.0, 0], [0, 0, 0])        # far below: saturates
    assert ctl.saturated and max(map(abs, ctl.last_voltages)) == P.actuator.voltage_limit
    assert ctl.xi == [0.0, 0.0]                          # saturated from the first step on
    ctl.step(5e-3, [0, 0.01, 0], [0, 0, 0])              # back in range: the step after
    ctl.step(6e-3, [0, 0.01, 0], [0, 0, 0])              # integrates again
    assert not ctl.saturated and ctl.xi[1] == pytest.approx(1e-3 * 0.01)
    free = LQRController(P, travel_preset(), anti_windup=False)
    for k in range(5):
        free.step(k * 1e-3, [0, 2.0, 0], [0, 0, 0])
    assert free.xi[1] == pytest.approx(4e-3 * 2.0)


def test_batch_controller_equals_the_scalar_one():
    ref = elevation_preset()
    batch = BatchLQRController(P, ref, 3)
    scalars = [LQRController(P, ref) for _ in range(3)]
    rng = np.random.default_rng(0)
    for k in range(50):
        t = 5.0 + 0.01 * k
        q, dq = 0.05 * rng.standard_normal((3, 3)), 0.1 * rng.standard_normal((3, 3))
        yd = ref.evaluate(t)
        F = batch.step(t, q, dq, yd)
        for j, s in enumerate(scalars):
            np.testing.assert_allclose(F[:, j], s.step(t, q[:, j], dq[:, j], yd), rtol=1e-12)


def test_weights_are_checked():
    with pytest.raises(ValueError, match="positive"):
        LQRWeights(travel=0.0).matrices()
    w = LQRWeights().scaled(travel=2.0)
    assert w.travel == 2 * LQRWeights().travel and w.elevation == LQRWeights().elevation


def test_integral_action_removes_a_constant_torque():
    # a hold, then a step torque on the elevation joint: the integrator brings it back
    ref = Reference(Signal(0.0), Signal(0.0), 30.0, "hold")
    scn = make_scenario("elevation", controller="lqr")
    scn.reference = ref
    scn.controller = LQRController(P, ref)
    with_step_torque(scn, 1, 0.2, t_step=1.0)
    res = scn.run()
    e = np.degrees(res.errors[1])
    assert np.abs(e).max() > 0.3                      # it was pushed
    assert np.abs(e[-2000:]).max() < 0.1              # and is back within about a count


@pytest.mark.parametrize("name", ["travel", "elevation"])
def test_tuned_to_the_flatness_controllers_peak_voltage(name):
    # the default weights' claim (LQRWeights): about the same peak voltage on each preset
    res_f = make_scenario(name).run()
    res_l = make_scenario(name, controller="lqr").run()
    vf, vl = peak_voltage(res_f), peak_voltage(res_l)
    e_f, e_l = res_f.max_errors_deg(), res_l.max_errors_deg()
    print(f"\n{name}: peak voltage flatness {vf:.2f} V, LQR {vl:.2f} V; errors (travel, elevation) "
          f"flatness {e_f[0]:.3f}, {e_f[1]:.3f} deg, LQR {e_l[0]:.3f}, {e_l[1]:.3f} deg")
    assert vl == pytest.approx(vf, rel=0.03)
    assert max(e_l) < 1.5                               # and it tracks
