"""The model observer: its Kalman gain, its estimates, and the voltage chatter it removes.

The closed-loop checks are the issue's acceptance numbers, measured side by side with the
filtered differentiator on the same plant, presets and encoders.
"""
import math
import subprocess
import sys

import numpy as np
import pytest

import heli_lib
from heli_lib.control.observer import BatchModelObserver, ModelObserver, ObserverTuning
from heli_lib.sim.compare import hold_ripple
from heli_lib.sim.scenarios import make_scenario

P = heli_lib.Parameters.default()
DELTA = 2 * math.pi / 4096           # elevation and pitch encoder step, rad


def test_gain_is_the_kalman_gain_of_python_control():
    # an independent design: python-control's dlqe on the same discrete model and noises
    import control

    obs = ModelObserver(P)
    C = np.zeros((3, 9))
    C[:, :3] = np.eye(3)
    t = obs.tuning
    Q = np.diag([(s * s) * obs.dt for s in t.accel_std + t.disturbance_std])
    G = np.zeros((9, 6))
    G[3:, :] = np.eye(6)
    res = 2 * math.pi / np.array([8192, 4096, 4096])
    R = np.diag(res ** 2 / 12)
    L_pred, P_prior, _ = control.dlqe(obs.A, G, C, Q, R)
    # dlqe gives the predictor gain A P C'(C P C' + R)^-1; ours is the filter gain P C'(...)^-1
    np.testing.assert_allclose(P_prior, obs.P, rtol=1e-6, atol=1e-14)
    np.testing.assert_allclose(obs.A @ obs.L, L_pred, rtol=1e-6, atol=1e-9)
    assert np.all(obs.poles.real < 0)


def test_noise_lowers_the_observer_bandwidth():
    quiet, noisy = ModelObserver(P), ModelObserver(P, tuning=ObserverTuning().with_noise(1.0))
    assert np.abs(noisy.poles).max() < np.abs(quiet.poles).max()
    assert noisy.L[4, 1] < quiet.L[4, 1]           # less trust in the elevation reading


def _free_flight(estimator: str):
    """Rate errors (rms per joint) of an estimator on the simplified model driven by known,
    varying voltages, from quantized angles; and the rms of the true rates."""
    from heli_lib.control.estimator import VelocityEstimator
    from heli_lib.generated import controller_math as g

    obs, diff = ModelObserver(P), VelocityEstimator(1e-3)
    c, T, K_f = obs._c, obs.dt, obs.K_f
    q, v = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    obs.reset(q), diff.reset(np.zeros(3))
    res = [2 * math.pi / n for n in (8192, 4096, 4096)]
    errs, rates, qerr = [], [], []
    V = (obs.v_hover, obs.v_hover)
    for k in range(4000):
        t = k * T
        qm = [round(x / r) * r for x, r in zip(q, res)]
        if estimator == "observer":
            qe, ve = obs.update(qm, V)
        else:
            qe, ve = qm, diff.update(qm)[1]
        if k > 1000:
            errs.append([a - b for a, b in zip(ve, v)])
            qerr.append([a - b for a, b in zip(qe, q)])
            rates.append(list(v))
        V = (obs.v_hover + 0.3 * math.sin(2 * t), obs.v_hover + 0.3 * math.sin(3 * t))
        a = g.simplified_rhs(q, (K_f * (V[0] + V[1]), K_f * (V[0] - V[1])), c)
        q = [x + T * y + 0.5 * T * T * z for x, y, z in zip(q, v, a)]
        v = [y + T * z for y, z in zip(v, a)]
    rms = lambda x: np.sqrt((np.asarray(x) ** 2).mean(axis=0))  # noqa: E731
    return rms(errs), rms(rates), np.abs(qerr).max(axis=0)


def test_estimates_a_free_flight_of_the_model_from_quantized_angles():
    e_obs, rates, q_obs = _free_flight("observer")
    e_diff, _, _ = _free_flight("differentiator")
    print(f"\nrate error rms (travel, elevation, pitch): observer {np.round(e_obs, 4)}, "
          f"differentiator {np.round(e_diff, 4)}; true rates rms {np.round(rates, 3)}")
    assert rates.min() > 0.015                          # every joint moved
    assert np.all(e_obs < 0.25 * rates)                 # the rates are followed
    assert e_obs[1] < e_diff[1] / 3                     # elevation: far smoother
    assert np.all(e_obs < 1.5 * e_diff)                 # nowhere much worse
    res = np.array([2 * math.pi / n for n in (8192, 4096, 4096)])
    assert np.all(q_obs < res)                          # angles within one count


def test_rate_estimate_does_not_amplify_one_count_dither():
    # the body at rest on a count boundary: the reading toggles by one count at random
    from heli_lib.control.estimator import VelocityEstimator

    rng = np.random.default_rng(0)
    y = DELTA * rng.integers(0, 2, 5000)
    obs, diff = ModelObserver(P), VelocityEstimator(1e-3)
    obs.reset([0.0, 0.0, 0.0]), diff.reset(np.zeros(3))
    V = (obs.v_hover, obs.v_hover)
    r_obs = [obs.update([0.0, yk, 0.0], V)[1][1] for yk in y]
    r_diff = [float(diff.update([0.0, yk, 0.0])[1][1]) for yk in y]
    s_obs, s_diff = np.std(r_obs[1000:]), np.std(r_diff[1000:])
    assert s_obs < s_diff / 3, (s_obs, s_diff)
    # above about 10 Hz (what the 51-sample moving average removes) it is ten times less
    k = np.ones(51) / 51

    def hf(r):
        r = np.asarray(r)
        return (r - np.convolve(r, k, mode="same"))[1000:-100].std()
    assert hf(r_obs) < hf(r_diff) / 8, (hf(r_obs), hf(r_diff))


def test_batch_observer_equals_the_scalar_one():
    obs = ModelObserver(P)
    batch = BatchModelObserver(ModelObserver(P), 3)
    q0 = np.array([[0.0, 0.1, -0.2], [0.05, 0.0, 0.1], [0.0, 0.01, 0.0]])
    rng = np.random.default_rng(1)
    for j in range(3):
        one = ModelObserver(P)
        one.reset(q0[:, j])
        batch.reset(q0)
        for k in range(200):
            qm = q0 + 1e-3 * np.sin(0.01 * k) + DELTA * rng.integers(-1, 2, (3, 3)) * 0
            V = np.array([[4.0, 4.1, 4.2], [4.0, 3.9, 4.3]])
            qb, vb = batch.update(qm, None if k == 0 else V)
            qs, vs = one.update(qm[:, j], None if k == 0 else V[:, j])
        np.testing.assert_allclose(qb[:, j], qs, rtol=0, atol=1e-12)
        np.testing.assert_allclose(vb[:, j], vs, rtol=0, atol=1e-10)


def test_runtime_does_not_import_sympy():
    code = ("import sys, heli_lib\n"
            "from heli_lib.control.observer import ModelObserver\n"
            "from heli_lib.control.lqr import LQRController\n"
            "from heli_lib.control.reference import travel_preset\n"
            "p = heli_lib.Parameters.default()\n"
            "ModelObserver(p).update([0, 0, 0], (4.0, 4.0))\n"
            "LQRController(p, travel_preset()).step(0.0, [0, 0, 0], [0, 0, 0])\n"
            "print('sympy' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# -- the acceptance numbers, side by side -------------------------------------------------------

def _run(name, estimator, noise=0.0):
    res = make_scenario(name, noise_counts=noise, estimator=estimator).run()
    return res, hold_ripple(res)


@pytest.fixture(scope="module")
def elevation_runs():
    return {e: _run("elevation", e) for e in ("differentiator", "observer")}


def test_elevation_preset_chatter_is_gone(elevation_runs):
    (res_d, rip_d), (res_o, rip_o) = elevation_runs["differentiator"], elevation_runs["observer"]
    print(f"\nelevation preset, hold ripple std: differentiator {rip_d['std']:.3f} V "
          f"(p2p {rip_d['p2p']:.2f} V), observer {rip_o['std']:.3f} V (p2p {rip_o['p2p']:.2f} V); "
          f"elevation error {res_d.max_errors_deg()[1]:.3f} / {res_o.max_errors_deg()[1]:.3f} deg")
    assert rip_d["std"] > 0.4                       # what the issue measured (0.47 V)
    assert rip_o["std"] <= 0.1
    assert res_o.max_errors_deg()[1] <= 0.1


def test_travel_preset_no_worse_than_with_the_differentiator():
    res_d, _ = _run("travel", "differentiator")
    res_o, _ = _run("travel", "observer")
    e_d, e_o = res_d.max_errors_deg()[0], res_o.max_errors_deg()[0]
    print(f"\ntravel preset, travel error: differentiator {e_d:.4f} deg, observer {e_o:.4f} deg")
    assert e_o <= e_d


def test_noisy_encoders_elevation_preset():
    res_d, rip_d = _run("elevation", "differentiator", noise=1.0)
    res_o, rip_o = _run("elevation", "observer", noise=1.0)
    print(f"\nnoise 1 count: hold ripple std differentiator {rip_d['std']:.3f} V, observer "
          f"{rip_o['std']:.3f} V; elevation error {res_o.max_errors_deg()[1]:.3f} deg")
    assert rip_d["std"] > 0.6                       # the 0.73 V
    assert rip_o["std"] <= 0.15
    assert res_o.max_errors_deg()[1] <= 0.1


def test_rig_loop_with_noisy_encoders_does_not_fault(tmp_path):
    from heli_lib.rig import connect
    from heli_lib.rig.experiment import run_experiment
    from heli_lib.sim.compare import flight_of_log

    rig = connect("sim", speedup=math.inf, noise_counts=1.0)
    result, path = run_experiment(rig, "elevation", duration=25.0, out=tmp_path / "r.csv")
    assert result.status == "complete", result.reason
    flight = flight_of_log(path)
    assert flight.meta["estimator"]["tuning"]["noise_counts"] == 1.0
    assert hold_ripple(flight)["std"] <= 0.15


def test_design_is_read_back_from_disk_bit_for_bit(tmp_path, monkeypatch):
    from heli_lib.control import observer as ob

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    tuning = ObserverTuning(noise_counts=0.37)           # inputs no other test designs for
    first = ModelObserver(P, tuning=tuning)
    files = list((tmp_path / "heli_lib-observer").glob("observer-*.npy"))
    assert len(files) == 1
    solved = ob._solve_design(first._c, first.K_f, first.v_hover, first.dt, tuning,
                              first.counts_per_rev)
    monkeypatch.setattr(ob, "_solve_design", lambda *a: pytest.fail("solved again"))
    again = ModelObserver(P, tuning=tuning)
    for got, want in zip((again.L, again.A, again.P), solved):
        assert got.flags.c_contiguous and np.array_equal(got, want)
    # other inputs are another design; a damaged file is solved again, not trusted
    monkeypatch.undo()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    other = ModelObserver(P, tuning=tuning.with_noise(0.5))
    assert not np.array_equal(other.L, again.L)
    assert len(list((tmp_path / "heli_lib-observer").glob("observer-*.npy"))) == 2
    files[0].write_bytes(files[0].read_bytes()[:100])
    assert np.array_equal(ModelObserver(P, tuning=tuning).L, solved[0])


def test_design_without_a_writable_cache_is_solved(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(blocker / "a"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker / "b"))
    monkeypatch.setenv("HOME", str(blocker / "c"))
    monkeypatch.setattr(sys, "platform", "linux")
    obs = ModelObserver(P, tuning=ObserverTuning(noise_counts=0.41))
    assert obs.L.shape == (9, 3) and np.all(obs.poles.real < 0)
