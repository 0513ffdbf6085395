"""Gevrey transitions and references: derivatives against SymPy, smoothness, ends, presets."""
import math

import numpy as np
import pytest
import sympy as sp

from heli_lib.control.gevrey import Transition, step_function
from heli_lib.control.reference import (Reference, Signal, elevation_preset,
                                        travel_preset)


@pytest.mark.parametrize("sigma", [0.7, 1.1])
def test_derivatives_match_sympy(sigma):
    # independent: symbolic differentiation of the closed formula, evaluated at 40 digits
    # (high-order derivatives cancel badly at 15 digits)
    import mpmath
    tau = sp.Symbol("tau")
    s = sp.Rational(str(sigma))
    phi = (1 + sp.tanh(2 * (2 * tau - 1) / (4 * tau * (1 - tau)) ** s)) / 2
    pts = [0.05, 0.2, 0.37, 0.5, 0.81, 0.95]
    got = step_function(np.array(pts), sigma, order=5)
    expr = phi
    with mpmath.workdps(40):
        for k in range(6):
            f = sp.lambdify(tau, expr, "mpmath")
            want = np.array([float(f(mpmath.mpf(p))) for p in pts])
            scale = np.abs(want).max()
            np.testing.assert_allclose(got[k], want, rtol=1e-12, atol=1e-14 * scale)
            expr = sp.diff(expr, tau)
    # the value keeps full relative precision near the ends
    assert got[0, 0] == pytest.approx(float(sp.N(phi.subs(tau, sp.Rational(1, 20)), 30)),
                                      rel=1e-13)


def test_ends_finite_flat_and_bounded():
    t = np.concatenate([[-1.0, 0.0, 1e-300, 1e-100, 1e-12], np.linspace(0, 1, 2001),
                        [1 - 1e-12, 1 - 1e-16, 1.0, 3.0]])
    for sigma in (0.5, 1.1, 3.0):
        with np.errstate(all="raise"):
            d = step_function(t, sigma, order=8)
        assert np.isfinite(d).all()
        assert d[0].min() == 0.0 and d[0].max() == 1.0
        assert np.all(np.diff(d[0][5:2006]) >= 0)          # monotone step
        ends = (t <= 1e-12) | (t >= 1 - 1e-12)
        assert np.all(np.abs(d[1:, ends]) < 1e-12)          # derivatives vanish at the ends
        assert np.all(d[0, t <= 0] == 0) and np.all(d[0, t >= 1] == 1)


def test_transition_derivatives_by_finite_differences():
    tr = Transition(t0=2.0, duration=10.0, start=1.0, end=-2.0, sigma=1.1)
    t = np.linspace(1.0, 13.0, 4001)
    d = tr.evaluate(t, order=5)
    h = t[1] - t[0]
    for k in range(5):
        fd = np.gradient(d[k], h)
        scale = np.abs(d[k + 1]).max()
        assert np.abs(fd[2:-2] - d[k + 1][2:-2]).max() < 1e-3 * scale


def test_transition_rejects_bad_input():
    with pytest.raises(ValueError, match="duration"):
        Transition(0.0, 0.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="sigma"):
        Transition(0.0, 1.0, 0.0, 1.0, sigma=-1)
    with pytest.raises(ValueError, match="finite"):
        Transition(0.0, 1.0, 0.0, float("nan"))


def test_signal_rejects_overlap_and_jumps():
    with pytest.raises(ValueError, match="before the previous"):
        Signal(0.0, (Transition(0, 5, 0, 1), Transition(3, 5, 1, 0)))
    with pytest.raises(ValueError, match="holds"):
        Signal(0.0, (Transition(0, 5, 0, 1), Transition(6, 5, 2, 0)))


@pytest.mark.parametrize("ref", [travel_preset(), elevation_preset()], ids=["travel", "elev"])
def test_presets_scalar_and_vector_agree(ref):
    t = np.linspace(-1, ref.duration + 1, 3001)
    A = ref.evaluate_array(t)
    assert A.shape == (2, 6, t.size)
    assert np.isfinite(A).all()
    for j in range(0, t.size, 97):
        np.testing.assert_allclose(ref.evaluate(t[j]), A[:, :, j], rtol=1e-13, atol=1e-15)
    # steady hover at q = 0 at the start: all derivatives zero
    assert np.all(ref.evaluate(0.0) == 0.0)
    assert np.all(ref.evaluate(ref.duration)[:, 1:] == 0.0)


def test_presets_reach_targets():
    tr, el = travel_preset(), elevation_preset()
    assert tr.evaluate(70.0)[0, 0] == pytest.approx(2 * math.pi, abs=1e-15)
    assert np.abs(tr.evaluate_array(np.linspace(0, 70, 701))[1]).max() == 0.0
    y2 = el.evaluate_array(np.linspace(0, 70, 701))[1, 0]
    assert math.degrees(y2.min()) == pytest.approx(-15.0, abs=1e-12)
    assert y2[-1] == 0.0
    assert np.abs(el.evaluate_array(np.linspace(0, 70, 701))[0]).max() == 0.0


def test_to_dict_roundtrip_is_json():
    import json
    for ref in (travel_preset(), elevation_preset()):
        d = json.loads(json.dumps(ref.to_dict()))
        assert Reference.from_dict(d) == ref


def test_scalar_fast_path_equals_vectorised():
    from heli_lib.control.gevrey import step_scalar
    taus = [-0.5, 0.0, 1e-300, 1e-3, 0.02, 0.3, 0.5, 0.77, 0.999, 1 - 1e-15, 1.0, 2.0]
    for sigma in (0.6, 1.1, 2.5):
        vec = step_function(np.array(taus), sigma, order=7)
        for j, tau in enumerate(taus):
            s = np.array(step_scalar(tau, sigma, 7))
            assert np.isfinite(s).all()
            np.testing.assert_allclose(s, vec[:, j], rtol=1e-12, atol=1e-13 * np.abs(vec[:, j]).max())
