"""Controller: gains, saturation and anti-windup, sampled vs continuous form, singular errors."""
import math

import numpy as np
import pytest

from heli_lib.actuator import VOLTAGE

from heli_lib import Parameters
from heli_lib.control.controller import FlatnessController, Gains
from heli_lib.control.errors import SingularityError
from heli_lib.control.reference import elevation_preset, travel_preset

P = Parameters.default()


def test_default_gains_are_binomial_coefficients():
    g = Gains.default()
    # independent: the binomial coefficients of (s + 1.5)^5 and (s + 2.5)^3
    c1 = [math.comb(5, j) * 1.5 ** (5 - j) for j in range(5)]      # (k10, ..., k14)
    c2 = [math.comb(3, j) * 2.5 ** (3 - j) for j in range(3)]
    np.testing.assert_allclose(g.k1, c1, rtol=1e-12)
    np.testing.assert_allclose(g.k2, c2, rtol=1e-12)
    A1, A2 = g.error_matrices()
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A2)), [-2.5] * 3, atol=1e-4)


def test_gains_equal_python_control_ackermann():
    import control

    travel, elevation = [-1.0, -1.5 + 0.5j, -1.5 - 0.5j, -2.0, -3.0], [-2.0, -2.5, -4.0]
    g = Gains.from_poles(travel, elevation)
    for ks, poles in ((g.k1, travel), (g.k2, elevation)):
        n = len(poles)
        A = np.diag(np.ones(n - 1), 1)
        B = np.zeros((n, 1))
        B[-1, 0] = 1.0
        np.testing.assert_allclose(ks, np.asarray(control.acker(A, B, poles)).ravel(), rtol=1e-10)
    with pytest.raises(ValueError, match="conjugate pairs"):
        Gains.from_poles([-1.0, -1.5 + 0.5j, -1.5, -2.0, -3.0], elevation)


def test_gains_reject_unstable_poles():
    with pytest.raises(ValueError, match="left half-plane"):
        Gains.from_poles([-1, -1, -1, -1, 0.5], [-2] * 3)
    with pytest.raises(ValueError, match="order 3"):
        Gains.from_poles([-1] * 5, [-2] * 2)


def test_step_matches_continuous_law_and_integrates():
    ref = elevation_preset()
    ctl = FlatnessController(P, ref)
    q, dq = [0.0, 0.01, 0.0], [0.0, 0.0, 0.0]
    F = ctl.step(0.0, q, dq)
    out = ctl.law(0.0, q, dq, [0.0, 0.0])
    assert F == pytest.approx((0.5 * (out.u1 + out.u2), 0.5 * (out.u1 - out.u2)), rel=1e-14)
    ctl.step(0.001, q, dq)
    assert ctl.xi == pytest.approx([0.0, 0.001 * 0.01], rel=1e-12)  # rectangle rule
    ctl.reset()
    assert ctl.xi == [0.0, 0.0]
    with pytest.raises(ValueError, match="time went back"):
        ctl.step(1.0, q, dq)
        ctl.step(0.5, q, dq)


def test_saturation_and_anti_windup():
    ref = travel_preset()
    ctl = FlatnessController(P, ref)
    # a large elevation error below the reference: the law wants a big thrust
    q, dq = [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]
    cmd = ctl.sample(0.0, q, dq)
    assert ctl.saturated and cmd.limited == VOLTAGE
    vm, K_f = P.actuator.voltage_limit, P.actuator.K_f
    assert max(abs(cmd.V_b), abs(cmd.V_f)) == pytest.approx(vm)
    assert max(abs(cmd.F_b), abs(cmd.F_f)) == pytest.approx(K_f * vm)
    assert (cmd.F_b, cmd.F_f) == (K_f * cmd.V_b, K_f * cmd.V_f)
    ctl.step(0.001, q, dq)
    assert ctl.xi == [0.0, 0.0]            # held while saturated
    free = FlatnessController(P, ref, anti_windup=False)
    free.step(0.0, q, dq)
    free.step(0.001, q, dq)
    assert free.xi[1] == pytest.approx(0.001 * 1.0)


def test_anti_windup_sees_what_was_applied():
    # Unsaturated near hover: the integrators run, unless the voltages applied (a slew
    # limit, a ramp-down) differ from the command, reported through applied().
    ref = elevation_preset()
    q, dq = [0.0, 0.01, 0.0], [0.0, 0.0, 0.0]
    for report, grows in (("same", True), ("ramped", False)):
        ctl = FlatnessController(P, ref)
        cmd = ctl.sample(0.0, q, dq)
        assert cmd.limited == 0
        ctl.applied(cmd.V_b, cmd.V_f) if report == "same" else ctl.applied(0.5 * cmd.V_b,
                                                                          0.5 * cmd.V_f)
        ctl.sample(0.001, q, dq)
        assert (ctl.xi[1] == pytest.approx(0.001 * 0.01)) is grows, (report, ctl.xi)
        assert (ctl.xi[1] == 0.0) is not grows


def test_singular_configurations_raise_with_time_not_nan():
    ctl = FlatnessController(P, travel_preset())
    with pytest.raises(SingularityError, match=r"t = 3\.0000 s: cos q3"):
        ctl.step(3.0, [0.0, 0.0, math.pi / 2], [0.0, 0.0, 0.0])
    with pytest.raises(SingularityError, match="cos q2"):
        ctl.step(4.0, [0.0, -math.pi / 2, 0.0], [0.0, 0.0, 0.0])
    # w = a_x u1 + a3 s2 s3^2 = 0: choose the elevation rate that makes u1 vanish at q = 0
    c, g = ctl.coefficients, ctl.gains
    dq2 = c.a1 / (c.d22 * g.k2[2])       # then d22 v2 + a1 = 0, so u1 = 0
    with pytest.raises(SingularityError, match="coefficient of u2"):
        ctl.step(5.0, [0.0, 0.0, 0.0], [0.0, dq2, 0.0])
    for bad in ([0.0, 0.0, math.pi / 2 + 1e-12], [0.0, math.pi / 2, 0.1]):
        with pytest.raises(SingularityError):
            ctl.law(0.0, bad, [0.0, 0.0, 0.0], [0.0, 0.0])


def test_nlsys_form_agrees_with_methods():
    import control
    ref = travel_preset()
    ctl = FlatnessController(P, ref)
    sys = ctl.as_nlsys()
    assert isinstance(sys, control.NonlinearIOSystem)
    assert sys.nstates == 2 and sys.ninputs == 6 and sys.noutputs == 2
    x = np.array([0.01, -0.02])
    t = 20.0
    u = np.array([ref.evaluate(t)[0, 0] + 0.01, 0.02, 0.01, 0.0, 0.01, 0.0])
    np.testing.assert_allclose(sys.output(t, x, u), ctl.output(t, u[:3], u[3:], x))
    np.testing.assert_allclose(sys.dynamics(t, x, u), ctl.integrator_rates(t, u[:3], u[3:], x))
    np.testing.assert_allclose(sys.dynamics(t, x, u), [0.01, 0.02], rtol=1e-9)


def test_batch_controller_equals_scalar_controller_run_by_run():
    from heli_lib.control.batch import BatchFlatnessController
    ref = travel_preset()
    rng = np.random.default_rng(5)
    n = 6
    q = rng.uniform(-0.05, 0.05, (3, n))
    dq = rng.uniform(-0.05, 0.05, (3, n))
    y = ref.evaluate(19.0)
    q[0] += y[0, 0]                         # near the reference ...
    dq[0] += y[0, 1]
    q[1, 0], dq[1, 0] = 1.0, 2.0            # ... except run 0, which saturates
    batch = BatchFlatnessController(P, ref, n)
    scalars = [FlatnessController(P, ref) for _ in range(n)]
    for t in (19.0, 19.001, 19.002):
        F = batch.step(t, q, dq)
        for j, s in enumerate(scalars):
            np.testing.assert_allclose(F[:, j], s.step(t, q[:, j], dq[:, j]), rtol=1e-11, atol=1e-14)
            assert batch.saturated[j] == s.saturated
            np.testing.assert_allclose(batch.xi[:, j], s.xi, rtol=1e-12, atol=1e-18)
    assert batch.saturated[0] and not batch.saturated[1:].any()
    q[2, 3] = math.pi / 2
    with pytest.raises(SingularityError, match="run 3"):
        batch.step(19.003, q, dq)


def test_nlsys_closes_the_loop_with_python_control():
    import control
    from scipy.integrate import solve_ivp
    from heli_lib.control.coefficients import SimplifiedModel
    ref = elevation_preset()
    ctl = FlatnessController(P, ref)
    m = SimplifiedModel(ctl.coefficients)
    # the plant takes thrusts; (27) takes u1 = F_b + F_f, u2 = F_b - F_f
    mix = control.ss([], [], [], [[1, 1], [1, -1]], inputs=["F_b", "F_f"], outputs=["u1", "u2"],
                     name="mix")
    plant_u = control.nlsys(
        lambda t, x, u, params: m.rhs(t, x, u), lambda t, x, u, params: x,
        states=6, inputs=["u1", "u2"], outputs=["q1", "q2", "q3", "dq1", "dq2", "dq3"],
        name="plant")
    loop = control.interconnect([plant_u, mix, ctl.as_nlsys()], inputs=[], outputs=["q1", "q2"])
    x0 = np.zeros(loop.nstates)
    x0[1] = 0.01                                   # plant's q2 (the plant's states come first)
    T = np.linspace(0.0, 8.0, 81)
    resp = control.input_output_response(loop, T, 0, x0, solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-11})

    def rhs(t, x):
        q, dq, xi = x[:3].tolist(), x[3:6].tolist(), x[6:8].tolist()
        out = ctl.law(t, q, dq, xi)
        return [*dq, *m.accelerations(q, (out.u1, out.u2)), out.e1, out.e2]
    direct = solve_ivp(rhs, (0, 8.0), x0[:8], t_eval=T, rtol=1e-9, atol=1e-11, method="DOP853")
    np.testing.assert_allclose(resp.outputs, direct.y[:2], atol=1e-7)
    # the initial elevation error has decayed while the manoeuvre (from 5 s) goes on
    assert abs(resp.outputs[1, -1] - ref.evaluate(8.0)[1, 0]) < 1e-6
    assert abs(ref.evaluate(8.0)[1, 0]) > 1e-3


def test_batch_controller_stops_singular_runs_only_when_asked():
    from heli_lib.control.batch import BatchFlatnessController
    ref = elevation_preset()
    q, dq = np.zeros((3, 3)), np.zeros((3, 3))
    q[2, 1] = math.pi / 2
    batch = BatchFlatnessController(P, ref, 3, on_singular="stop")
    F = batch.step(1.0, q, dq)
    assert batch.failed.tolist() == [False, True, False]
    assert F[:, 1].tolist() == [0.0, 0.0] and np.isfinite(F).all()
    np.testing.assert_allclose(F[:, 0], FlatnessController(P, ref).step(1.0, q[:, 0], dq[:, 0]))
    q[2, 1] = 0.0
    assert batch.step(1.001, q, dq)[:, 1].tolist() == [0.0, 0.0]   # stays stopped


def test_placed_gains_give_the_error_systems_the_chosen_poles():
    travel = [-1.0 + 0.5j, -1.0 - 0.5j, -1.5, -2.0, -3.0]
    g = Gains.from_poles(travel, [-2.0, -2.5, -3.0])
    for ks, poles in ((g.k1, travel), (g.k2, [-2.0, -2.5, -3.0])):
        # the companion matrix of the chain of integrators closed by -k
        n = len(ks)
        A = np.diag(np.ones(n - 1), 1)
        A[-1, :] = -np.asarray(ks)
        assert np.sort_complex(np.linalg.eigvals(A)) == pytest.approx(np.sort_complex(poles),
                                                                       abs=1e-9)
    with pytest.raises(ValueError, match="conjugate pairs"):
        Gains.from_poles([-1 + 1j, -1, -2, -3, -4], [-2] * 3)
