"""Closed loop on the simplified plant (27): exact tracking and the designed error dynamics."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from heli_lib import Parameters
from heli_lib.control.coefficients import SimplifiedModel
from heli_lib.control.controller import FlatnessController, Gains
from heli_lib.control.flat import FlatParametrization
from heli_lib.control.reference import elevation_preset, travel_preset

P = Parameters.default()


def closed_loop(ctl, x0, t_end, t_eval):
    m = SimplifiedModel(ctl.coefficients)

    def rhs(t, x):
        q, dq, xi = x[:3].tolist(), x[3:6].tolist(), x[6:8].tolist()
        out = ctl.law(t, q, dq, xi)
        return [*dq, *m.accelerations(q, (out.u1, out.u2)), out.e1, out.e2]

    sol = solve_ivp(rhs, (0.0, t_end), x0, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t_eval)
    assert sol.status == 0, sol.message
    return sol


@pytest.mark.parametrize("make", [travel_preset, elevation_preset], ids=["travel", "elevation"])
def test_zero_initial_error_tracks_whole_preset(make):
    ref = make()
    ctl = FlatnessController(P, ref)
    t = np.linspace(0.0, ref.duration, 3501)
    sol = closed_loop(ctl, np.zeros(8), ref.duration, t)
    Y = ref.evaluate_array(t)
    e = sol.y[:2] - Y[:, 0]
    assert np.abs(e).max() < 1e-6
    # the manoeuvre really happened (not a trivially zero reference)
    assert np.ptp(Y[:, 0]) > 0.2


@pytest.mark.parametrize("make", [travel_preset, elevation_preset], ids=["travel", "elevation"])
def test_initial_error_follows_designed_linear_error_system(make):
    ref = make()
    gains = Gains.from_poles([-1.5, -1.7, -1.9, -2.1, -2.3], [-2.5] * 3)
    ctl = FlatnessController(P, ref, gains)
    # moderate: a large elevation error drives u1 through 0, a true singularity (w = 0)
    x0 = np.array([0.05, 0.01, 0.02, 0.02, 0.005, -0.02, 0.0, 0.0])
    T = 25.0  # covers the start of both manoeuvres; the error has decayed by then
    t = np.linspace(0.0, T, 501)
    sol = closed_loop(ctl, x0, T, t)
    out = ctl.law(0.0, x0[:3].tolist(), x0[3:6].tolist(), [0.0, 0.0])
    z1 = np.array([0.0, out.e1, out.e1d, out.e1dd, out.e1ddd])
    z2 = np.array([0.0, out.e2, out.e2d])
    A1, A2 = gains.error_matrices()
    Y = ref.evaluate_array(t)
    e1_lin = np.array([(expm(A1 * tk) @ z1)[1] for tk in t])
    e2_lin = np.array([(expm(A2 * tk) @ z2)[1] for tk in t])
    np.testing.assert_allclose(sol.y[0] - Y[0, 0], e1_lin, rtol=0, atol=1e-6)
    np.testing.assert_allclose(sol.y[1] - Y[1, 0], e2_lin, rtol=0, atol=1e-6)
    # the initial error is not negligible against the tolerance
    assert np.abs(e1_lin).max() > 1e-2 and np.abs(e2_lin).max() > 5e-3


@pytest.mark.parametrize("make,T", [(travel_preset, 70.0), (elevation_preset, 70.0)],
                         ids=["travel", "elevation"])
def test_flat_feedforward_alone_reproduces_outputs(make, T):
    ref = make()
    flat = FlatParametrization.from_parameters(P)
    m = SimplifiedModel(flat.coefficients)

    def rhs(t, x):
        pt = flat.point(ref.evaluate(t), t)
        return [*x[3:6], *m.accelerations(x[:3].tolist(), (pt.u1, pt.u2))]

    p0 = flat.point(ref.evaluate(0.0), 0.0)
    t = np.linspace(0.0, T, 1401)
    sol = solve_ivp(rhs, (0.0, T), [*p0.q, *p0.dq], method="DOP853", rtol=1e-12, atol=1e-13,
                    t_eval=t)
    Y = ref.evaluate_array(t)
    assert np.abs(sol.y[:2] - Y[:, 0]).max() < 1e-8
    # and the pitch follows the flat parametrization's q3
    q3 = flat.along(ref, t[::50]).q[2]
    assert np.abs(sol.y[2, ::50] - q3).max() < 1e-8
