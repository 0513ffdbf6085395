"""Stick-slip friction: sticking really holds, breakaway really moves, stopping is exact."""
import math

import numpy as np
import pytest

import heli_lib
from heli_lib.sim.friction import (StickSlip, accel_batch, integrate_hybrid, settle_modes,
                                   settle_modes_batch)
from heli_lib.sim.plant import FullPlant

P = heli_lib.Parameters.default()
FR = StickSlip.from_params(P)


def _run(plant, V, seconds, Ts=1e-3):
    traj = []
    for _ in range(int(round(seconds / Ts))):
        plant.advance(V, Ts)
        traj.append(plant.q + plant.v)
    return np.array(traj)


@pytest.mark.parametrize("joint", [0, 1, 2])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_torque_below_breakaway_holds_joint_for_seconds(joint, sign):
    tau = [0.0, 0.0, 0.0]
    tau[joint] = sign * 0.9 * FR.static[joint]       # above Coulomb, below breakaway
    assert abs(tau[joint]) > FR.coulomb[joint]
    plant = FullPlant(P, tau_ext=tau)
    V = FullPlant(P).hover_voltages()                 # gravity balanced: only tau loads
    plant.reset()
    traj = _run(plant, V, 5.0)
    assert np.all(traj == 0.0), "a joint under a load below breakaway must not move at all"
    assert plant.stuck == [True, True, True]


@pytest.mark.parametrize("joint", [0, 1, 2])
def test_torque_above_breakaway_moves_as_the_event_located_reference(joint):
    tau = [0.0, 0.0, 0.0]
    tau[joint] = 1.1 * FR.static[joint]
    plant = FullPlant(P, tau_ext=tau)
    V = FullPlant(P).hover_voltages()
    plant.reset()
    traj = _run(plant, V, 1.0)
    assert plant.q[joint] > 1e-3 and not plant.stuck[joint]
    F = plant.thrusts(V)
    q, v, modes, n = integrate_hybrid(lambda t, q, v: plant.forces(tuple(q), tuple(v), F),
                                      plant.friction, (0.0, 1.0), [0.0] * 3, [0.0] * 3)
    np.testing.assert_allclose(traj[-1, :3], q[:, -1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj[-1, 3:], v[:, -1], rtol=0, atol=1e-9)


def test_slipping_joint_stops_where_the_analytic_solution_stops_and_stays():
    # Travel spins at 0.3 rad/s against a load below Coulomb friction: it decelerates by
    # d11 v' = tau - c - b v, stops at t*, then sticks (|tau| < breakaway) for good.
    d11 = FullPlant(P).mass_matrix([0.0, 0.0, 0.0])[0, 0]
    b, c, tau, v0 = FR.viscous[0], FR.coulomb[0], 0.5 * FR.coulomb[0], 0.3
    kappa = (c - tau) / b
    t_stop = d11 / b * math.log(1 + v0 / kappa)
    q_stop = d11 / b * (v0 + kappa) * (1 - math.exp(-b * t_stop / d11)) - kappa * t_stop
    plant = FullPlant(P, tau_ext=(tau, 0.0, 0.0))
    V = FullPlant(P).hover_voltages()
    plant.reset(v=(v0, 0.0, 0.0))
    traj = _run(plant, V, t_stop + 3.0)
    k_stop = int(t_stop / 1e-3)
    assert traj[k_stop - 5, 3] > 0                           # still turning just before t*
    assert np.all(traj[k_stop + 1:, 3] == 0.0)               # at rest from t* on
    np.testing.assert_allclose(traj[-1, 0], q_stop, rtol=0, atol=1e-10)
    # the other joints never left their stuck mode (the centrifugal load stays small)
    assert np.all(traj[:, 1:3] == 0.0)


def test_stick_slip_cycles_match_event_located_reference():
    # Differential-voltage pulses of 1.2 x the pitch breakaway torque, 0.25 s long, every
    # second with alternating sign: each pulse breaks the pitch loose, it slides, stops and
    # sticks during the pause. The fixed-step plant locates the stops within its steps.
    plant = FullPlant(P)
    Vh = plant.hover_voltages()[0]
    amp = 1.2 * FR.static[2] / (2 * P.a_y4 * P.actuator.K_f)
    Ts, n = 1e-3, 4000
    pulse = {0: 1.0, 4: -1.0}
    volts = [(Vh + amp * pulse.get((k % 2000) // 250, 0.0),
              Vh - amp * pulse.get((k % 2000) // 250, 0.0)) for k in range(n)]
    plant.reset()
    modes, switches = [], 0
    for V in volts:
        plant.advance(V, Ts)
        if modes and plant.stuck[2] != modes[-1]:
            switches += 1
        modes.append(plant.stuck[2])
    assert switches >= 7                   # four slides, each ending stuck
    assert modes[-1] and plant.v[2] == 0.0
    q, v, hyb, stops = np.zeros(3), np.zeros(3), None, 0
    k0 = 0
    while k0 < n:  # one reference solve per run of equal voltages
        k1 = k0
        while k1 < n and volts[k1] == volts[k0]:
            k1 += 1
        F = plant.thrusts(volts[k0])
        qq, vv, hyb, ne = integrate_hybrid(
            lambda t, q, v: plant.forces(tuple(q), tuple(v), F), plant.friction,
            (k0 * Ts, k1 * Ts), q, v, modes=hyb)
        q, v, stops, k0 = qq[:, -1], vv[:, -1], stops + ne, k1
    assert stops >= 4
    np.testing.assert_allclose(plant.q, q, rtol=0, atol=1e-8)
    np.testing.assert_allclose(plant.v, v, rtol=0, atol=1e-8)


def test_batched_modes_and_accelerations_match_scalar():
    rng = np.random.default_rng(3)
    N = 64
    A = rng.normal(size=(N, 3, 3)) * 0.1
    D = np.moveaxis(A @ np.transpose(A, (0, 2, 1)) + 0.05 * np.eye(3), 0, 2)   # SPD (3,3,N)
    rhs = rng.normal(scale=0.03, size=(3, N))
    v = np.where(rng.random((3, N)) < 0.5, 0.0, rng.normal(scale=0.01, size=(3, N)))
    stuck = v == 0.0
    dirs = np.where(rng.random((3, N)) < 0.5, 1.0, -1.0)
    dirs = np.where(stuck, dirs, np.sign(v))
    st_b, dr_b, v_b = settle_modes_batch(FR.viscous, FR.coulomb, FR.static, D, rhs, v, stuck,
                                         dirs)
    a_b, f_b = accel_batch(FR.viscous, FR.coulomb, D, rhs, v_b, st_b, dr_b)
    changed = 0
    for n in range(N):
        Dn = tuple(D[:, :, n].ravel())
        st, dr, vv = settle_modes(FR, Dn, tuple(rhs[:, n]), tuple(v[:, n]), list(stuck[:, n]),
                                  list(dirs[:, n]))
        assert st == list(st_b[:, n]) and dr == list(dr_b[:, n])
        a, f = FR.accel(Dn, tuple(rhs[:, n]), vv, st, dr)
        np.testing.assert_allclose(a, a_b[:, n], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(f, f_b[:, n], rtol=1e-10, atol=1e-12)
        changed += st != list(stuck[:, n])
    assert changed > 0                    # the sample exercised breakaways


def test_held_torque_is_what_keeps_the_constrained_joint_still():
    D = (0.2, 0.05, 0.01, 0.05, 0.1, 0.0, 0.01, 0.0, 0.03)
    rhs = (0.01, -0.02, 0.002)
    a, f = FR.accel(D, rhs, (0.0, 0.1, 0.0), [True, False, True], [1.0, 1.0, 1.0])
    assert a[0] == 0.0 and a[2] == 0.0
    Dm = np.array(D).reshape(3, 3)
    # D a = rhs + f must hold in every row, with the slipping joint's Coulomb + viscous
    np.testing.assert_allclose(Dm @ np.array(a), np.array(rhs) + np.array(f), atol=1e-15)
    assert f[1] == pytest.approx(-FR.viscous[1] * 0.1 - FR.coulomb[1])


def test_bad_friction_parameters_are_refused():
    with pytest.raises(ValueError, match="static_ratio"):
        StickSlip([0.0] * 3, [0.0] * 3, 0.5)
    with pytest.raises(ValueError, match=">= 0"):
        StickSlip([0.0, -1.0, 0.0], [0.0] * 3, 1.5)
    with pytest.raises(ValueError, match="3 values"):
        StickSlip([0.0] * 2, [0.0] * 3, 1.5)
