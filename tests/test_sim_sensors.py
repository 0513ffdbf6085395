"""Simulated encoders: resolution, half-count error bound, noise, scalar path."""
import math

import numpy as np
import pytest

from heli_lib.sim.sensors import COUNTS_PER_REV, Encoders


def test_quantization_error_is_at_most_half_a_count():
    enc = Encoders()
    rng = np.random.default_rng(0)
    q = rng.uniform(-7, 7, size=(3, 5000))
    err = enc.measure(q) - q
    res = 2 * np.pi / np.array(COUNTS_PER_REV, float)
    assert np.all(np.abs(err) <= res[:, None] / 2 * (1 + 1e-12))
    # the error really uses the whole half-count band (uniform quantization error)
    assert np.all(np.abs(err).max(axis=1) > 0.45 * res)
    # readings are whole counts
    c = enc.counts(q)
    np.testing.assert_allclose(enc.angles(c) / res[:, None], c, atol=1e-9)


def test_resolutions_are_the_rigs():
    enc = Encoders()
    assert enc.counts([2 * math.pi, 2 * math.pi, 2 * math.pi]).tolist() == [8192, 4096, 4096]
    assert enc.counts([-math.pi / 2, 0.0, math.pi]).tolist() == [-2048, 0, 2048]


def test_scalar_path_equals_array_path_with_zero_offset():
    enc = Encoders(zero=(0.1, 0.48, -0.05))
    rng = np.random.default_rng(1)
    for q in rng.uniform(-3, 3, size=(200, 3)):
        assert enc.measure_scalar(*q) == tuple(enc.measure(q))
    # the reading is exact at the zero position
    assert enc.measure_scalar(0.1, 0.48, -0.05) == (0.1, 0.48, -0.05)


def test_noise_is_seeded_and_of_the_requested_size():
    a, b = Encoders(noise_counts=2.0, seed=5), Encoders(noise_counts=2.0, seed=5)
    q = np.zeros((3, 20000))
    ca, cb = a.counts(q), b.counts(q)
    assert np.array_equal(ca, cb)
    # rounded N(0, 2²) counts: standard deviation sqrt(4 + 1/12)
    np.testing.assert_allclose(ca.std(axis=1), math.sqrt(4 + 1 / 12), rtol=0.03)
    assert np.array_equal(Encoders().counts(q), np.zeros((3, 20000), dtype=np.int64))


def test_bad_encoder_settings():
    with pytest.raises(ValueError, match="counts_per_rev"):
        Encoders(counts_per_rev=(8192, 0, 4096))
    with pytest.raises(ValueError, match="noise_counts"):
        Encoders(noise_counts=-1)
