"""The extended (27): an asymmetric rig (y3 != 0, a_y4 != a_y5) carried exactly through
(27)-(32), and joint friction cancelled in the feed-forward."""
import dataclasses
import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from heli_lib import HelicopterModel, Parameters
from heli_lib.control.coefficients import Coefficients, SimplifiedModel
from heli_lib.control.compensation import FrictionCompensation
from heli_lib.control.controller import FlatnessController, Gains
from heli_lib.control.flat import FlatParametrization
from heli_lib.control.reference import elevation_preset, travel_preset
from heli_lib.generated import controller_math as g
from heli_lib.sim.plant import SimplifiedPlant
from heli_lib.sim.scenarios import make_scenario
from heli_lib.symbolic import controller as SC
from heli_lib.symbolic import flat as SF
from heli_lib.symbolic import model as M
from heli_lib.symbolic import simplified as S

P = Parameters.default()


def shifted(params, dy=0.005, a_y5=None):
    """The rig with the helicopter body's centre of mass moved sideways by ``dy``."""
    b1, b2, b3 = params.bodies
    out = params.replace(bodies=(b1, b2, dataclasses.replace(b3, com=b3.com + np.array([0.0, dy, 0.0]))))
    return out if a_y5 is None else out.replace(a_y5=a_y5)


def scaled_friction(params, k):
    f = params.friction
    return params.replace(friction=dataclasses.replace(f, viscous=k * f.viscous, coulomb=k * f.coulomb))


RIGS = {"y3 = 5 mm": shifted(P), "y3 = 5 mm, a_y5 = 0.17 m": shifted(P, a_y5=0.17)}


# -- the derivation ----------------------------------------------------------------------
def test_extended_27_is_the_direct_derivation_for_every_rig():
    # no condition on y3 or a_y4, a_y5 any more: with the definitions of a4, a_dy the extended
    # (27) equals diag(D(0))^-1 (B_mod F - dU/dq) computed straight from the model
    a = S.extended_coefficient_symbols()
    defs = S.coefficient_definitions()
    sub = {a[n]: defs[n] for n in S.EXTENDED_NAMES}
    no_tau = {jet[0]: 0 for jet in S.torque_jets()}
    for named, direct in zip(S.simplified_dynamics(extended=True), S.simplified_dynamics_in_parameters()):
        diff = named.xreplace(sub).xreplace(no_tau) - direct
        assert sp.simplify(M.reduce(sp.expand(sp.together(diff)))) == 0
    P_ = M.parameter_symbols()
    assert defs["a4"] == P_["g"] * P_["m3"] * P_["y3"]
    # the paper's (27) is the extended one for a symmetric rig, step by step
    zero = {**{a["a4"]: 0, a["a_dy"]: 0}, **{s: 0 for jet in S.torque_jets() for s in jet}}
    for ext, paper in zip(S.simplified_dynamics(extended=True), S.simplified_dynamics()):
        assert sp.expand(ext.xreplace(zero) - paper) == 0
    assert sp.expand(SF.implicit_equation(True).xreplace(zero) - SF.implicit_equation()) == 0
    assert sp.simplify(SC.elevation_law(True)[1].xreplace(zero) - SC.elevation_law()[1]) == 0
    assert sp.expand(SC.u2_coefficient(True).xreplace(zero) - SC.u2_coefficient()) == 0
    # a4 enters the singular factor of (32); the torques do not
    assert SC.u2_coefficient(True).has(a["a4"])
    assert not SC.u2_coefficient(True).free_symbols & set(no_tau)


def test_extended_code_at_zero_asymmetry_equals_the_papers_code():
    c = Coefficients.from_parameters(P)
    ce, k = c.as_extended_tuple(), Gains.default().as_tuple()
    assert c.is_symmetric and ce[8:] == (0.0, 0.0)
    kc, kce = g.control_constants(c.as_tuple(), k), g.control_constants_ext(ce, k)
    rng = np.random.default_rng(3)
    tau0 = (0.0,) * 7
    for _ in range(20):
        x = rng.uniform(-0.5, 0.5, 18).tolist()
        args = (x[0:3], x[3:6], x[6:8], x[8:13], x[13:18])
        np.testing.assert_allclose(g.control_law_fast_ext(*args, tau0, kce), g.control_law_fast(*args, kc),
                                   rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(g.control_law_ext(*args, ce, k, tau0), g.control_law(*args, c.as_tuple(), k),
                                   rtol=1e-11, atol=1e-13)
        q3 = (x[2],)
        np.testing.assert_allclose(g.flat_state_ext(q3, x[8:13], x[13:18], ce, tau0),
                                   g.flat_state(q3, x[8:13], x[13:18], c.as_tuple()), rtol=1e-11, atol=1e-13)


def test_default_rig_runs_exactly_the_papers_code():
    # the default rig keeps the generated code of (27): bit for bit the law it always had
    ref = travel_preset()
    ctl = FlatnessController(P, ref)
    assert not ctl.extended
    kc = g.control_constants(Coefficients.from_parameters(P).as_tuple(), Gains.default().as_tuple())
    q, dq, xi = [0.01, 0.02, -0.03], [0.1, -0.05, 0.2], [0.001, -0.002]
    r1, r2 = ref.jets(20.0, 4)
    assert ctl._raw(20.0, q, dq, xi, r1, r2) == g.control_law_fast(q, dq, xi, r1, r2, kc)


@pytest.mark.parametrize("rig", list(RIGS))
def test_asymmetric_coefficients_match_the_numeric_full_model(rig):
    p = RIGS[rig]
    c = Coefficients.from_parameters(p)
    assert c.a4 == pytest.approx(p.g * p.bodies[2].mass * 0.005, rel=1e-12)
    assert c.a_dy == pytest.approx((p.a_y4 - p.a_y5) / 2, abs=1e-15)
    m = HelicopterModel(p, modified_forces=True)
    D0 = np.diag(m.mass_matrix([0.0, 0.0, 0.0]))
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(-1, 1, 3)
        F = rng.uniform(0, 1, 2)
        want = (m.input_matrix(q) @ F - m.gravity_vector(q)) / D0
        np.testing.assert_allclose(c.accelerations(q.tolist(), [F[0] + F[1], F[0] - F[1]]), want,
                                   rtol=1e-12, atol=1e-13)
    # the approximation of the paper's (27) drops both terms
    approx = Coefficients.from_parameters(p, approximate=True)
    assert approx.is_symmetric and approx.a_y == pytest.approx((p.a_y4 + p.a_y5) / 2)


# -- exact tracking on the simplified plant ------------------------------------------------
def closed_loop(ctl, plant_params, t_end, t_eval, x0=None, tau=None):
    """The controller on the plant (27) of ``plant_params`` (numeric model: D(0), g, B_mod)."""
    terms = SimplifiedPlant(plant_params, friction=False).terms

    def rhs(t, x):
        q, dq, xi = x[:3].tolist(), x[3:6].tolist(), x[6:8].tolist()
        out = ctl.law(t, q, dq, xi)
        T = terms(q, dq)
        F_b, F_f = (out.u1 + out.u2) / 2, (out.u1 - out.u2) / 2
        fr = (0.0, 0.0, 0.0) if tau is None else tau(dq)
        ddq = [(T[9 + 2 * i] * F_b + T[10 + 2 * i] * F_f - T[6 + i] - fr[i]) / T[(0, 3, 5)[i]]
               for i in range(3)]
        return [*dq, *ddq, out.e1, out.e2]

    x0 = np.zeros(8) if x0 is None else x0
    sol = solve_ivp(rhs, (0.0, t_end), x0, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t_eval)
    assert sol.status == 0, sol.message
    return sol


@pytest.mark.parametrize("rig", list(RIGS))
@pytest.mark.parametrize("make", [travel_preset, elevation_preset], ids=["travel", "elevation"])
def test_exact_controller_tracks_an_asymmetric_simplified_plant(make, rig):
    p = RIGS[rig]
    ref = make()
    ctl = FlatnessController(p, ref)
    assert ctl.extended
    t = np.linspace(0.0, ref.duration, 1401)
    sol = closed_loop(ctl, p, ref.duration, t)
    Y = ref.evaluate_array(t)
    err = np.abs(sol.y[:2] - Y[:, 0]).max()
    assert err < 1e-9, err                  # like the symmetric rig: integration error only
    assert np.ptp(Y[:, 0]) > 0.2
    # the pitch is held level against the lateral centre of mass: u2 carries a4 / a_y
    if make is elevation_preset:
        assert np.abs(sol.y[2]).max() < 1e-9


def test_the_approximation_does_not_track_the_asymmetric_plant():
    p = RIGS["y3 = 5 mm"]
    ref = elevation_preset()
    t = np.linspace(0.0, 30.0, 301)
    exact = closed_loop(FlatnessController(p, ref), p, 30.0, t)
    approx = closed_loop(FlatnessController(p, ref, approximate=True), p, 30.0, t)
    Y = ref.evaluate_array(t)
    e_exact = np.abs(exact.y[:2] - Y[:, 0]).max()
    e_approx = np.abs(approx.y[:2] - Y[:, 0]).max()
    assert e_exact < 1e-9 and e_approx > 1e-3, (e_exact, e_approx)


def test_designed_error_dynamics_on_the_asymmetric_plant():
    from scipy.linalg import expm
    p = RIGS["y3 = 5 mm, a_y5 = 0.17 m"]
    ref = travel_preset()
    gains = Gains.from_poles([-1.5, -1.7, -1.9, -2.1, -2.3], [-2.5] * 3)
    ctl = FlatnessController(p, ref, gains)
    x0 = np.array([0.05, 0.01, 0.02, 0.02, 0.005, -0.02, 0.0, 0.0])
    t = np.linspace(0.0, 20.0, 201)
    sol = closed_loop(ctl, p, 20.0, t, x0)
    out = ctl.law(0.0, x0[:3].tolist(), x0[3:6].tolist(), [0.0, 0.0])
    A1, A2 = gains.error_matrices()
    z1 = np.array([0.0, out.e1, out.e1d, out.e1dd, out.e1ddd])
    z2 = np.array([0.0, out.e2, out.e2d])
    Y = ref.evaluate_array(t)
    np.testing.assert_allclose(sol.y[0] - Y[0, 0], [(expm(A1 * tk) @ z1)[1] for tk in t], atol=1e-8)
    np.testing.assert_allclose(sol.y[1] - Y[1, 0], [(expm(A2 * tk) @ z2)[1] for tk in t], atol=1e-8)


def test_flat_feedforward_alone_reproduces_outputs_of_an_asymmetric_rig():
    p = RIGS["y3 = 5 mm, a_y5 = 0.17 m"]
    ref = travel_preset()
    flat = FlatParametrization.from_parameters(p)
    m = SimplifiedModel(flat.coefficients)

    def rhs(t, x):
        pt = flat.point(ref.evaluate(t), t)
        return [*x[3:6], *m.accelerations(x[:3].tolist(), (pt.u1, pt.u2))]

    p0 = flat.point(ref.evaluate(0.0), 0.0)
    # hover with a lateral centre of mass: level pitch, held by a thrust difference
    assert abs(p0.q[2]) < 1e-12 and abs(p0.u2) > 0.1
    assert p0.u2 == pytest.approx(-(flat.coefficients.a4 + flat.coefficients.a_dy * p0.u1) / flat.coefficients.a_y)
    t = np.linspace(0.0, 40.0, 401)
    sol = solve_ivp(rhs, (0.0, 40.0), [*p0.q, *p0.dq], method="DOP853", rtol=1e-12, atol=1e-13, t_eval=t)
    assert np.abs(sol.y[:2] - ref.evaluate_array(t)[:, 0]).max() < 1e-8


# -- friction in the feed-forward ----------------------------------------------------------
def test_torque_jets_are_time_derivatives_along_the_reference():
    # v_smooth below the peak elevation rate (0.035 rad/s): the tanh bends, its derivatives count
    comp = FrictionCompensation((0.05, 0.04, 0.0), (0.03, 0.02, 0.0), v_smooth=0.01)
    ref = elevation_preset()
    t = np.linspace(0.0, ref.duration, 140001)
    Y = ref.evaluate_array(t)
    tau = np.array([comp.torques(Y[0, :, j], Y[1, :, j], 0.0) for j in range(t.size)]).T
    h = t[1] - t[0]
    # central differences (error of order h^2 times the third derivative) against the jets
    assert np.abs(np.gradient(tau[3], h) - tau[4])[2:-2].max() < 1e-7
    assert np.abs(np.gradient(tau[4], h) - tau[5])[2:-2].max() < 1e-7
    assert np.abs(tau[3:6]).max(axis=1).min() > 0.01          # not a trivially flat signal
    assert not tau[:3].any() and not tau[6].any()              # travel held, pitch at rest


def test_compensated_law_cancels_smooth_friction_exactly():
    # a plant (27) whose joints have friction b v + c tanh(v / v_smooth) in all three joints:
    # the compensated law knows it and tracks as on a frictionless plant
    p = RIGS["y3 = 5 mm"]
    comp = FrictionCompensation((0.05, 0.05, 0.004), (0.04, 0.04, 0.004),
                                joints=("travel", "elevation", "pitch"), v_smooth=0.05)
    ref = travel_preset()

    def friction(dq):
        return [b * v + c * math.tanh(v / comp.v_smooth) for b, c, v in zip(comp.viscous, comp.coulomb, dq)]

    t = np.linspace(0.0, ref.duration, 701)
    Y = ref.evaluate_array(t)
    with_comp = closed_loop(FlatnessController(p, ref, friction_compensation=comp), p, ref.duration, t,
                            tau=friction)
    without = closed_loop(FlatnessController(p, ref), p, ref.duration, t, tau=friction)
    e_with = np.abs(with_comp.y[:2] - Y[:, 0]).max()
    e_without = np.abs(without.y[:2] - Y[:, 0]).max()
    assert e_with < 1e-9 and e_without > 1e-3, (e_with, e_without)


def test_friction_compensation_validates_its_input():
    with pytest.raises(ValueError, match="unknown joint"):
        FrictionCompensation((0, 0, 0), (0, 0, 0), joints=("yaw",))
    with pytest.raises(ValueError, match=">= 0"):
        FrictionCompensation((0, -1, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="v_smooth"):
        FrictionCompensation((0, 0, 0), (0, 0, 0), v_smooth=0.0)
    comp = FlatnessController(P, travel_preset(), friction_compensation=True).friction_compensation
    assert comp.viscous == tuple(P.friction.viscous) and comp.joints == ("travel", "elevation", "pitch")


@pytest.mark.parametrize("rig", list(RIGS))
def test_presets_are_feasible_on_an_asymmetric_rig_with_its_own_singular_factor(rig):
    from heli_lib.control.feasibility import check_reference
    p = RIGS[rig]
    c = Coefficients.from_parameters(p)
    for ref in (travel_preset(), elevation_preset()):
        rep = check_reference(p, ref, dt=0.5)
        q2, q3 = rep.flat.q[1], rep.flat.q[2]
        # the factor of u2 in (32) for the extended (27), written out independently
        w = c.a_x * rep.flat.u1 + np.sin(q2) * np.sin(q3) * (c.a3 * np.sin(q3) - c.a4 * np.cos(q3))
        np.testing.assert_allclose(rep.w, w, rtol=1e-12)
        assert rep.max_abs_voltage < 24
        # the thrust difference that holds the pitch level in hover: a4 + a_dy u1 + a_y u2 = 0
        assert rep.flat.u2[0] == pytest.approx(-(c.a4 + c.a_dy * rep.flat.u1[0]) / c.a_y, rel=1e-9)


def test_batch_controller_runs_the_extended_law_like_the_scalar_one():
    from heli_lib.control.batch import BatchFlatnessController
    p = RIGS["y3 = 5 mm, a_y5 = 0.17 m"]
    ref = travel_preset()
    batch = BatchFlatnessController(p, ref, n=3, friction_compensation=True)
    rng = np.random.default_rng(5)
    y = ref.evaluate(20.0)                          # near the reference: no saturation
    Q = np.array([y[0, 0], y[1, 0], 0.0])[:, None] + rng.uniform(-0.01, 0.01, (3, 3))
    DQ = np.array([y[0, 1], y[1, 1], 0.0])[:, None] + rng.uniform(-0.01, 0.01, (3, 3))
    F = batch.step(20.0, Q, DQ)
    assert not batch.saturated.any()
    for j in range(3):
        ctl = FlatnessController(p, ref, friction_compensation=True)
        np.testing.assert_allclose(F[:, j], ctl.step(20.0, Q[:, j], DQ[:, j]), rtol=1e-12, atol=1e-14)
    # the compensation acted: the paper's law gives other thrusts
    plain = FlatnessController(p, ref).step(20.0, Q[:, 0], DQ[:, 0])
    assert abs(plain[0] - F[0, 0]) > 1e-3
