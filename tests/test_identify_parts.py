"""Pieces of identification checked against something independent."""
from __future__ import annotations

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.cli import main
from heli_lib.identify.experiments import Multisine
from heli_lib.identify.hidden import hidden_rig
from heli_lib.identify.model import Coordinates, theta_of
from heli_lib.identify.output_error import Windows, simulate_windows
from heli_lib.sim.plant import FullPlant


def test_multisine_derivatives_are_those_of_its_values():
    m = Multisine((0.03, 0.02), (0.3, 0.7), (0.1, -1.0), t0=1.0, t1=9.0, ramp=2.0)
    t = np.linspace(0.5, 9.5, 2001)
    y = m.evaluate(t, 3)
    dt = t[1] - t[0]
    for n in range(3):
        fd = np.gradient(y[n], dt)
        assert np.allclose(fd[2:-2], y[n + 1][2:-2], atol=2e-3 * np.abs(y[n + 1]).max())
    # and it starts and ends at rest, every derivative
    ends = m.evaluate(np.array([0.0, 1.0, 9.0, 10.0]), 4)
    assert np.abs(ends).max() < 1e-12


def test_output_error_simulator_equals_the_plant_simulator():
    """The model in θ, integrated by the windows' RK4, against FullPlant (no friction)."""
    p = Parameters.default()
    import dataclasses
    p = dataclasses.replace(p, friction=dataclasses.replace(
        p.friction, viscous=np.zeros(3), coulomb=np.zeros(3)))
    plant = FullPlant(p, friction=False, method="rk4")
    q0, v0 = (0.1, -0.2, 0.15), (0.3, 0.1, -0.2)
    V = (4.5, 3.8)
    plant.reset(q0, v0)
    steps = 500
    for _ in range(steps):
        plant.advance(V, 0.002)
    w = Windows(np.array(q0)[:, None], np.array(v0)[:, None],
                np.tile(np.array(V)[None, :, None], (steps, 1, 1)), np.zeros((1, 3, 1)),
                0.002, steps, np.zeros(1, int), np.zeros(1))
    sim = simulate_windows(w, theta_of(p)[:, None], v_eps=0.01)
    assert np.allclose(sim[-1, :, 0], plant.q, atol=1e-9)


def test_coordinates_are_a_change_of_basis_of_the_base_parameters():
    c = Coordinates()
    th = theta_of(Parameters.default())
    assert np.allclose(c.theta(c.W @ th), th)
    assert len(set(c.names)) == len(c.names) == th.size
    assert set(c.est).isdisjoint(c.gauge) and set(c.fixed).isdisjoint(c.est + c.gauge)


@pytest.mark.parametrize("opt, value", [("--plant-params", "x.toml"),
                                        ("--plant-rest-offset", "2.0")])
def test_identify_run_refuses_plant_params_on_the_lab_rig(tmp_path, capsys, opt, value):
    rc = main(["identify", "run", "--rig", "quanser", opt, value,
               "--out-dir", str(tmp_path / "logs"), "--yes"])
    assert rc == 2
    assert f"{opt} is for --rig sim only" in capsys.readouterr().err
    assert not (tmp_path / "logs").exists()


def test_identify_run_refuses_a_rest_offset_beyond_ten_degrees(tmp_path, capsys):
    rc = main(["identify", "run", "--plant-rest-offset", "12", "--out-dir", str(tmp_path / "l")])
    assert rc == 2 and "must be within ±10 deg" in capsys.readouterr().err
    assert not (tmp_path / "l").exists()


@pytest.mark.parametrize("args, msg", [
    (["--out", "x.txt"], "expected a .toml file name"),
])
def test_identify_fit_bad_arguments(tmp_path, capsys, args, msg):
    rc = main(["identify", "fit", str(tmp_path), *args])
    assert rc == 2 and msg in capsys.readouterr().err


def _exact_samples(true, n=3000, seed=0):
    """Samples on which the model of ``true`` holds exactly: random states and voltages
    about hover, the accelerations of the identification model (sliding friction)."""
    from heli_lib.identify.data import Prepared
    from heli_lib.identify.output_error import _acc

    rng = np.random.default_rng(seed)
    q = np.vstack([rng.uniform(-3, 3, n), rng.uniform(-0.4, 0.4, n), rng.uniform(-0.4, 0.4, n)])
    dq = rng.choice((-1, 1), (3, n)) * rng.uniform(0.1, 1.0, (3, n))
    V = rng.uniform(4.0, 7.0, (2, n))
    ddq = _acc(q, dq, V, theta_of(true)[:, None], v_eps=1e-12)
    return Prepared(np.arange(n) * 0.01, q, dq, ddq, V, np.zeros(n, int), ["exact"], 0.01)


def test_the_rigs_own_inertias_held_at_the_start_files_bias_d22_and_freed_do_not():
    from heli_lib.identify.fit import identified_parameters, linear_fit
    from heli_lib.identify.hidden import recovery_errors
    from heli_lib.identify.model import INERTIAL

    # a heavy rig: 1.4x the default hover voltage; its I3xy - m3 x3 y3 is -0.010, 0 in the
    # symmetric start file, and I2yy + I3zz + ... 8 % above the start file's
    true, start = hidden_rig(14), Parameters.default()
    data = _exact_samples(true)

    def worst(est):
        err = recovery_errors(identified_parameters(est, start), true)
        return max(abs(v) for k, v in err.items() if "/" in k)

    held = linear_fit(data, start, inertial=False)
    assert not any(n in held.std for n in INERTIAL)
    assert worst(held) > 0.02          # exact data, and still a bias of several percent
    freed = linear_fit(data, start)
    assert set(INERTIAL) <= set(freed.std)
    # what is left is a_z3 m3 y3, still held (-0.0003 on the rig, 0 in the start file);
    # with it at the rig's value too the ratios come out exact to 1e-13
    assert worst(freed) < 0.002
    phi = Coordinates().phi(true)
    scale = freed.value("Kf_ax") / phi["Kf_ax"]
    assert freed.value("I3xy - m3*x3*y3") == pytest.approx(scale * phi["I3xy - m3*x3*y3"],
                                                            rel=0.01)


def test_the_filtered_equations_hold_with_the_filtered_coulomb_sign():
    """A smooth motion whose elevation and pitch turn back often, the voltages that make the
    elevation and pitch equations hold exactly (Coulomb torque c sgn q' with its steps):
    after :func:`prepare`'s filtering the true parameters leave a residual several times
    smaller with the filtered sign than with the sign of the filtered rate."""
    from pathlib import Path

    from heli_lib.identify.data import FLIGHT, Log, prepare

    true = hidden_rig(14)
    c = Coordinates()
    phi = c.phi_vector(true)
    Ts = 1e-3
    t = np.arange(0.0, 20.0, Ts)
    w = 2 * np.pi * np.array([0.2, 0.4, 0.9, 0.3])
    amp = np.array([0.3, 0.07, 0.03, 0.1])
    q = np.vstack([amp[0] * np.sin(w[0] * t), amp[1] * np.sin(w[1] * t) + amp[2] * np.sin(w[2] * t),
                   amp[3] * np.sin(w[3] * t)])
    dq = np.vstack([amp[0] * w[0] * np.cos(w[0] * t),
                    amp[1] * w[1] * np.cos(w[1] * t) + amp[2] * w[2] * np.cos(w[2] * t),
                    amp[3] * w[3] * np.cos(w[3] * t)])
    ddq = -np.vstack([amp[0] * w[0]**2 * np.sin(w[0] * t),
                      amp[1] * w[1]**2 * np.sin(w[1] * t) + amp[2] * w[2]**2 * np.sin(w[2] * t),
                      amp[3] * w[3]**2 * np.sin(w[3] * t)])
    sgn = np.sign(dq)

    def E(V):
        return np.einsum("ikn,k->in", c.regressor(q, dq, ddq, V, sgn), phi)

    zero = np.zeros((2, t.size))
    E0 = E(zero)
    M = np.stack([E(zero + np.eye(2)[:, [j]]) - E0 for j in range(2)], axis=-1)  # (3, N, 2)
    V = np.linalg.solve(M[1:].transpose(1, 0, 2), -E0[1:].T[..., None])[..., 0].T
    assert np.abs(E(V)[1:]).max() < 1e-9          # elevation and pitch hold exactly
    cols = {"t": t, "q1": q[0], "q2": q[1], "q3": q[2], "V_b": V[0], "V_f": V[1],
            "phase": np.full(t.size, FLIGHT)}
    data = prepare([Log(Path("synthetic.csv"), cols, {})])
    keep = np.abs(data.dq[1]) >= 0.02           # as the fit does: moving elevation rows only

    def rms(directions):
        r = np.einsum("ikn,k->in", c.regressor(data.q, data.dq, data.ddq, data.V, directions), phi)
        return float(np.sqrt(np.mean(r[1, keep] ** 2)))

    filtered, hard = rms(data.directions()), rms(np.sign(data.dq))
    assert filtered < 0.3 * hard, (filtered, hard)


def test_output_error_stick_slip_simulator_equals_the_plant_simulator():
    """With ``static_ratio`` the windows' RK4 sticks and slips as FullPlant does: the
    travel, started slowly against a small torque, stops and stays stuck; the smooth law
    lets it creep on."""
    p = Parameters.default()
    plant = FullPlant(p, friction=True, method="rk4")
    q0, v0 = (0.1, -0.2, 0.0), (0.01, 0.1, 0.0)
    V = (4.1, 4.1)
    plant.reset(q0, v0)
    steps, track = 500, []
    for _ in range(steps):
        plant.advance(V, 0.002)
        track.append(plant.v[0])
    assert np.count_nonzero(np.array(track) == 0.0) > 100     # the travel did stick
    w = Windows(np.array(q0)[:, None], np.array(v0)[:, None],
                np.tile(np.array(V)[None, :, None], (steps, 1, 1)), np.zeros((1, 3, 1)),
                0.002, steps, np.zeros(1, int), np.zeros(1))
    th = theta_of(p)[:, None]
    sim = simulate_windows(w, th, static_ratio=p.friction.static_ratio)
    assert np.allclose(sim[-1, :, 0], plant.q, atol=1e-9)
    smooth = simulate_windows(w, th, v_eps=0.01)
    assert abs(smooth[-1, 0, 0] - plant.q[0]) > 1e-4


def _synthetic(true, start, n=4000, q2max=0.002, noise=2.0, seed=0):
    """Samples on which the model of ``true`` holds exactly (in ``start``'s gauge): random
    states, each sample's travel acceleration and voltages solved from the three
    equations, then noise on the voltages. Elevations within ``q2max`` leave the
    q2-dependence of the travel inertia barely excited."""
    from heli_lib.identify.data import Prepared

    c = Coordinates()
    rng = np.random.default_rng(seed)
    phi = c.phi_vector(true)
    k = c.names.index("Kf_ax")
    phi *= c.phi_vector(start)[k] / phi[k]
    q = np.vstack([rng.uniform(-3, 3, n), rng.uniform(-q2max, q2max, n),
                   rng.uniform(-0.2, 0.2, n)])
    dq = rng.uniform(0.1, 0.6, (3, n)) * rng.choice((-1, 1), (3, n))
    ddq = rng.uniform(-1, 1, (3, n))

    def E(ddq1, Vb, Vf):    # the equations are affine in q1'' and the voltages
        dd = ddq.copy()
        dd[0] = ddq1
        Y = c.regressor(q, dq, dd, np.vstack([Vb, Vf]), np.sign(dq))
        return np.einsum("ijn,j->in", Y, phi)

    z, o = np.zeros(n), np.ones(n)
    E0 = E(z, z, z)
    M = np.stack([E(o, z, z) - E0, E(z, o, z) - E0, E(z, z, o) - E0], axis=-1)
    x = np.linalg.solve(M.transpose(1, 0, 2), -E0.T[..., None])[..., 0].T
    ddq[0] = x[0]
    V = x[1:] + rng.normal(0.0, noise, (2, n))
    return Prepared(np.arange(n) * 0.01, q, dq, ddq, V, np.zeros(n, int), ["synthetic"]), phi


def test_a_barely_excited_inertial_parameter_stays_near_its_prior(monkeypatch):
    """The q2-dependence of the travel inertia passes the excitation test on these samples
    but is all noise: without the prior it came out 0.76 off (rig -1.06, start -1.08);
    with it within 0.1. A well-excited product of inertia is the data's either way."""
    from heli_lib.identify import fit

    start, true = Parameters.default(), hidden_rig(7)
    data, phi = _synthetic(true, start)
    c = Coordinates()
    weak = next(n for n in c.names if n.startswith("I2xx"))
    strong = next(n for n in c.names if n.startswith("I3xz"))
    est = fit.linear_fit(data, start)
    assert weak in est.std and strong in est.std                  # both estimated
    assert abs(est.value(weak) - phi[c.names.index(weak)]) < 0.1
    assert abs(est.value(strong) - phi[c.names.index(strong)]) < 3 * est.std[strong]
    assert est.value("d11") == pytest.approx(phi[c.names.index("d11")], rel=0.01)
    monkeypatch.setattr(fit, "INERTIAL_PRIOR", (1e12, 1e12))     # no prior
    loose = fit.linear_fit(data, start)
    assert abs(loose.value(weak) - phi[c.names.index(weak)]) > 0.5
    assert abs(loose.value(strong) - est.value(strong)) < 0.2 * est.std[strong]


def test_output_error_with_free_start_rates_stays_at_the_plant():
    """A log of the stick-slip plant itself: simulated from the filtered start rates, the
    window misses the measured angles (they are a few mrad/s off); with the start rates
    estimated too (multiple shooting) the misfit is gone and the parameters stay where
    the plant has them."""
    import math

    from heli_lib.identify.data import FLIGHT, Log
    from heli_lib.identify.fit import Estimate
    from heli_lib.identify.output_error import output_error_fit

    p = Parameters.default()
    plant = FullPlant(p, friction=True, method="rk4")
    Vh = plant.hover_voltages((0.0, 0.0, 0.0))
    n = 4000
    t = np.arange(n) * 1e-3
    cols = {k: np.zeros(n) for k in ("q1", "q2", "q3", "V_b", "V_f")}
    for k in range(n):
        a, b = 0.4 * math.sin(4.4 * t[k]), 0.3 * math.sin(8.2 * t[k])
        cols["q1"][k], cols["q2"][k], cols["q3"][k] = plant.q
        cols["V_b"][k], cols["V_f"][k] = Vh[0] + a + b, Vh[1] + a - b
        plant.advance((cols["V_b"][k], cols["V_f"][k]), 1e-3)
    cols |= {"t": t, "phase": np.full(n, FLIGHT)}
    c = Coordinates()
    phi = c.phi_vector(p)
    start = Estimate(c, phi.copy(), {}, phi.copy(), np.ones(3))
    oe = output_error_fit([Log(None, cols, {})], start, static_ratio=p.friction.static_ratio,
                          max_nfev=3, length_s=1.0)
    cost0, cost = oe.cost
    assert cost < 0.2 * cost0
    for name in ("d11", "d22", "d33", "a1", "a2", "a3", "b2", "c2", "b3", "c3"):
        assert oe.value(name) == pytest.approx(phi[c.names.index(name)], rel=5e-3), name
