"""The filter Riccati equation solved in NumPy (doubling) against SciPy's QZ solver."""
import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

import heli_lib
from heli_lib.control.observer import ModelObserver, ObserverTuning
from heli_lib.control.riccati import solve_filter_dare

P0 = heli_lib.Parameters.default()


def _observer_problem(obs: ModelObserver):
    """(A, C, Q, R) of an observer's design, built as the design builds them."""
    C = np.zeros((3, 9))
    C[:, :3] = np.eye(3)
    t = obs.tuning
    Q = np.diag([0.0] * 3 + [(s * s) * obs.dt for s in t.accel_std + t.disturbance_std])
    res = 2 * np.pi / np.asarray(obs.counts_per_rev, float)
    R = np.diag(res ** 2 * (1.0 / 12.0 + t.noise_counts ** 2))
    return obs.A, C, Q, R


@pytest.mark.parametrize("kw", [
    {},
    {"tuning": ObserverTuning().with_noise(1.0)},
    {"tuning": ObserverTuning(accel_std=(0.1, 0.1, 1.0), disturbance_std=(3.0, 0.3, 10.0))},
    {"dt": 2e-3},
    {"params": P0.replace(a_x3=0.7)},
])
def test_observer_designs_agree_with_scipy(kw):
    obs = ModelObserver(kw.pop("params", P0), **kw)
    A, C, Q, R = _observer_problem(obs)
    want = solve_discrete_are(A.T, C.T, Q, R)
    got = solve_filter_dare(A, C, Q, R)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12 * np.abs(want).max())
    np.testing.assert_allclose(obs.P, want, rtol=1e-9, atol=1e-12 * np.abs(want).max())
    # the error map of the resulting filter is stable: every mode decays
    L = got @ C.T @ np.linalg.inv(C @ got @ C.T + R)
    assert np.abs(np.linalg.eigvals((np.eye(9) - L @ C) @ A)).max() < 1.0


def test_random_stabilizable_problems_agree_with_scipy():
    rng = np.random.default_rng(3)
    for n, m in ((2, 1), (4, 2), (6, 3), (9, 3)):
        for _ in range(5):
            A = rng.normal(size=(n, n)) * 0.6          # some modes unstable, some not
            C = rng.normal(size=(m, n))
            G = rng.normal(size=(n, n))
            Q, R = G @ G.T, np.diag(rng.uniform(0.1, 2.0, m))
            want = solve_discrete_are(A.T, C.T, Q, R)
            np.testing.assert_allclose(solve_filter_dare(A, C, Q, R), want, rtol=1e-8,
                                       atol=1e-10 * np.abs(want).max())


def test_without_a_stabilizing_solution_scipy_decides():
    # an unstable mode the measurement cannot see: doubling diverges, SciPy then refuses
    with pytest.raises(np.linalg.LinAlgError, match="finite solution"):
        solve_filter_dare(np.array([[2.0]]), np.array([[0.0]]), np.eye(1), np.eye(1))


def test_design_does_not_load_scipy_linalg():
    # the reason the solver exists: a simulation or rig start need not import scipy.linalg
    code = ("import sys; from heli_lib.control.observer import ModelObserver; ModelObserver(); "
            "print('scipy.linalg' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
