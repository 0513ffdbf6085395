"""Velocity estimation from quantized samples: accuracy, delay and the noise trade-off."""
import math

import numpy as np
import pytest

from heli_lib.control.estimator import VelocityEstimator

DT = 1e-3
Q = 2 * math.pi / 4096


def quantize(x, step=Q):
    return np.round(x / step) * step


def test_sine_rate_with_quantization_and_predicted_delay():
    est = VelocityEstimator(DT, cutoff_hz=10.0)
    t = np.arange(0, 6, DT)
    w = 2 * math.pi * 0.5
    q = 0.3 * np.sin(w * t)
    qm = np.vstack([quantize(q), quantize(0.5 * q), np.zeros_like(q)])
    _, dq = est.filter_array(qm)
    true = 0.3 * w * np.cos(w * t)
    settle = t > 1.0
    lagged = 0.3 * w * np.cos(w * (t - est.delay))
    rms_true = np.sqrt(np.mean((dq[0, settle] - true[settle]) ** 2))
    rms_lag = np.sqrt(np.mean((dq[0, settle] - lagged[settle]) ** 2))
    # what remains after the predicted lag is quantization noise of the predicted size
    assert rms_lag < 1.2 * est.noise_std(Q) + 1e-3
    assert rms_true > 3 * rms_lag              # the delay 2 zeta / omega explains the error
    assert np.abs(dq[2]).max() == 0.0


def test_noise_gain_matches_simulation_and_tradeoff():
    rng = np.random.default_rng(3)
    n = 40000
    noise = rng.uniform(-Q / 2, Q / 2, (1, n))
    slow = VelocityEstimator(DT, cutoff_hz=10.0, n=1)
    fast = VelocityEstimator(DT, cutoff_hz=20.0, n=1)
    _, dq = slow.filter_array(noise)
    assert np.std(dq[0, 2000:]) == pytest.approx(slow.noise_std(Q), rel=0.05)
    # halving the delay multiplies the noise by about 2^(3/2)
    assert fast.delay == pytest.approx(slow.delay / 2)
    assert fast.noise_gain() / slow.noise_gain() == pytest.approx(2 ** 1.5, rel=0.1)


def test_reset_means_no_startup_transient_and_bad_input():
    est = VelocityEstimator(DT)
    est.reset([1.0, -2.0, 0.5])
    q, dq = est.update([1.0, -2.0, 0.5])
    np.testing.assert_allclose(q, [1.0, -2.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(dq, 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="Nyquist"):
        VelocityEstimator(DT, cutoff_hz=600.0)
    with pytest.raises(ValueError, match="3 angles"):
        est.reset([0.0, 0.0])


def test_filter_array_is_the_sample_by_sample_filter():
    rng = np.random.default_rng(1)
    q = np.cumsum(rng.normal(0, 1e-3, (3, 3000)), axis=1) + np.array([[0.1], [-0.2], [0.3]])
    est = VelocityEstimator(DT, cutoff_hz=15.0)
    qf, dqf = est.filter_array(q)
    est.reset(q[:, 0])
    loop = np.array([np.concatenate(est.update(q[:, k])) for k in range(q.shape[1])]).T
    np.testing.assert_allclose(qf, loop[:3], rtol=0, atol=1e-11)
    np.testing.assert_allclose(dqf, loop[3:], rtol=0, atol=1e-9)
    assert np.abs(dqf).max() > 0.1                     # a signal that moves, not zeros


@pytest.mark.parametrize("cutoff_hz, damping, dt", [(10.0, 1 / np.sqrt(2), 1e-3), (3.0, 1.0, 5e-3)])
def test_discretisation_equals_scipy_cont2discrete(cutoff_hz, damping, dt):
    from scipy.signal import cont2discrete

    est = VelocityEstimator(dt, cutoff_hz=cutoff_hz, damping=damping)
    w = 2 * np.pi * cutoff_hz
    A = np.array([[0.0, 1.0], [-w * w, -2 * damping * w]])
    B = np.array([[0.0], [w * w]])
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), dt, method="bilinear")
    for got, want in ((est.Ad, Ad), (est.Bd, Bd[:, 0]), (est.Cd, Cd), (est.Dd, Dd[:, 0])):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15)
