"""Flat parametrization details and the feasibility check: clear errors, never NaN thrusts."""
import math

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.control.errors import (InfeasibleReferenceError, NoPitchSolutionError,
                                     SingularityError)
from heli_lib.control.feasibility import check_reference
from heli_lib.control.flat import FlatParametrization
from heli_lib.control.reference import elevation_preset, travel_preset

P = Parameters.default()


def test_pitch_root_solves_implicit_equation_and_matches_27a():
    flat = FlatParametrization.from_parameters(P)
    c = flat.coefficients
    ref = travel_preset()
    for t in (10.0, 20.0, 40.0, 50.0):   # not 30 s: the inflection point, where q3 = 0
        pt = flat.point(ref.evaluate(t), t)
        y = ref.evaluate(t)
        s3, c2 = math.sin(pt.q[2]), math.cos(pt.q[1])
        # (27a): q1'' = -(a_x/d11) c2 s3 u1 holds at the root, (27b) with q2'' = y2''
        assert -(c.a_x / c.d11) * c2 * s3 * pt.u1 == pytest.approx(y[0, 2], rel=1e-10, abs=1e-15)
        assert abs(pt.q[2]) > 1e-4   # a real pitch during the transition


def test_pitch_rates_by_finite_differences():
    flat = FlatParametrization.from_parameters(P)
    ref = travel_preset()
    t = np.linspace(14.0, 16.0, 2001)
    tr = flat.along(ref, t)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(tr.q[2], h)[5:-5], tr.dq[2][5:-5], rtol=0, atol=1e-7)
    np.testing.assert_allclose(np.gradient(tr.dq[2], h)[5:-5], tr.ddq3[5:-5], rtol=0, atol=1e-7)


def test_presets_are_feasible_with_margins():
    for ref in (travel_preset(), elevation_preset()):
        rep = check_reference(P, ref, dt=0.05)
        assert rep.max_abs_voltage < 0.5 * P.actuator.voltage_limit
        assert rep.max_abs_pitch_deg < 10
        assert np.isfinite(rep.voltages).all()


@pytest.mark.parametrize("ref,exc,pattern", [
    (travel_preset(duration=8.0), InfeasibleReferenceError, r"at t = \d+\.\d+ s: pitch q3 .* 32°"),
    (travel_preset(duration=2.0), InfeasibleReferenceError, r"at t = \d+\.\d+ s: V_[bf] .* 24 V"),
    (elevation_preset(duration=1.0), SingularityError, r"at t = \d+\.\d+ s: w = .*coefficient of u2"),
    (elevation_preset(amplitude=-1.5, duration=10.0), SingularityError, r"at t = \d+\.\d+ s: cos q2"),
], ids=["pitch", "voltage", "w", "cos q2"])
def test_infeasible_references_are_refused_with_time_and_limit(ref, exc, pattern):
    with pytest.raises(exc, match=pattern) as info:
        check_reference(P, ref, dt=0.01)
    _check_info(info, ref)


def test_near_vertical_pitch_is_singular_even_without_pitch_limit():
    ref = travel_preset(duration=2.0)
    with pytest.raises(SingularityError, match=r"at t = \d+\.\d+ s: cos q3") as info:
        check_reference(P, ref, dt=0.01, pitch_limit_deg=90.0, voltage_limit=1e6, min_w_ratio=0.0)
    _check_info(info, ref)


def _check_info(info, ref):
    # the reported time lies inside the manoeuvre
    assert 5.0 <= info.value.t <= ref.duration
    assert isinstance(info.value, ValueError)


def test_no_pitch_root_is_a_clear_error():
    flat = FlatParametrization.from_parameters(P)
    # at q2 = 90° below horizontal no thrust direction gives travel acceleration:
    y = np.zeros((2, 6))
    y[0, 2] = 1.0          # demanded travel acceleration
    y[1, 0] = math.pi / 2  # cos q2 = 0
    with pytest.raises(NoPitchSolutionError, match="t = 7.0000 s"):
        flat.point(y, 7.0)
    with pytest.raises(ValueError, match="shape"):
        flat.point(np.zeros((2, 3)))


def test_pitch_root_nearest_level_is_chosen_among_several():
    from heli_lib.control.coefficients import Coefficients
    from heli_lib.generated import controller_math
    base = FlatParametrization.from_parameters(P).coefficients
    # a strong pendulum term a3 gives R(q3) extra roots near ±70° at this elevation
    c = Coefficients(**{**base.__dict__, "a3": 5.0})
    flat = FlatParametrization(c)
    y = np.zeros((2, 6))
    y[0, 2], y[1, 0] = 0.01, 0.3
    grid = np.linspace(-1.55, 1.55, 400)
    R = np.array([controller_math.flat_residual((x,), y[0, :5].tolist(), y[1, :5].tolist(), c.as_tuple())
                  for x in grid])
    assert np.count_nonzero(np.diff(np.sign(R))) == 3
    q3 = flat.pitch(y)
    assert abs(q3) < 0.05
    assert controller_math.flat_residual((q3,), y[0, :5].tolist(), y[1, :5].tolist(), c.as_tuple()) == pytest.approx(0, abs=1e-15)


def test_controller_checks_its_reference():
    from heli_lib.control.controller import FlatnessController
    assert FlatnessController(P, elevation_preset()).check_feasibility(dt=0.1).max_abs_voltage < 24
    with pytest.raises(InfeasibleReferenceError, match="V_"):
        FlatnessController(P, travel_preset(duration=2.0)).check_feasibility()
