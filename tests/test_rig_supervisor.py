"""The supervisor's rules one by one (its faults on whole runs are in test_rig_faults.py)."""
from __future__ import annotations

import math

import pytest

from heli_lib import Parameters
from heli_lib.actuator import RAMP, VOLTAGE
from heli_lib.control.reference import elevation_preset, travel_preset
from heli_lib.rig.config import RigConfig, RigConfigError
from heli_lib.rig.plan import FlightPlan
from heli_lib.rig.safety import SafetyFault
from heli_lib.rig.supervisor import PlanError, Supervisor, check_plan

CFG = RigConfig.example()
REST = float(CFG.rest_angles[1])
P = Parameters.default()


@pytest.mark.parametrize("preset", [travel_preset, elevation_preset])
def test_plan_check_passes_the_presets_with_their_numbers(preset):
    plan = FlightPlan(preset(), REST)
    rep = check_plan(P, plan, P.actuator.on_rig(CFG.motors), CFG.supervisor)
    assert 4.0 < rep.hover_voltage < 0.8 * 24.0 and rep.max_voltage < 24.0
    assert rep.voltage_limit == 24.0 and rep.to_dict()["hover_margin"] == 0.8


def test_plan_check_refuses_a_take_off_too_fast_for_the_controller():
    # a 3 s take-off asks the thrust to nearly vanish at its end: the coefficient w of the
    # travel law goes to zero (in flight: a SingularityError); refused before the rig starts
    plan = FlightPlan(elevation_preset(), REST, duration_preset=1.0, takeoff_time=3.0)
    with pytest.raises(PlanError, match=r"plan check: the plan is infeasible .* w = "):
        check_plan(P, plan, P.actuator, CFG.supervisor)
    check_plan(P, FlightPlan(elevation_preset(), REST, duration_preset=1.0, takeoff_time=4.0),
              P.actuator, CFG.supervisor)


def test_plan_check_uses_the_margin_of_the_rig_file():
    plan = FlightPlan(elevation_preset(), REST, duration_preset=1.0)
    # a rig whose amplifier gives only 5 V: 4.07 V of hover is more than 80 % of it
    low = P.actuator.on_rig(type(CFG.motors)(0, 1, 3.0, 10.0, 5.0))
    with pytest.raises(PlanError, match=r"needs 4\.1 V per motor .* 80% of the voltage "
                                             r"limit 5 V \(4\.0 V\)"):
        check_plan(P, plan, low, CFG.supervisor)


def test_plan_check_hovers_a_fitted_file_on_its_lumped_coefficients():
    # a fitted file keeps the start file's bodies; its [lumped] gravity is what the rig needs.
    # Found 2.5x heavier than the defaults (a1), it needs 2.5 x 4.07 V: more than 80 % of 12 V
    import dataclasses

    from heli_lib.control.coefficients import Coefficients
    from heli_lib.params import LUMPED_KEYS, Lumped

    c = Coefficients.from_parameters(P)
    fitted = dataclasses.replace(P, lumped=Lumped(*(getattr(c, k) for k in LUMPED_KEYS)),
                                 source="fitted")
    heavy = dataclasses.replace(fitted, lumped=dataclasses.replace(fitted.lumped, a1=2.5 * c.a1))
    plan = FlightPlan(elevation_preset(), REST, duration_preset=1.0)
    act = P.actuator.on_rig(type(CFG.motors)(0, 1, 3.0, 10.0, 12.0))
    same = check_plan(fitted, plan, act, CFG.supervisor)
    assert same.hover_voltage == pytest.approx(check_plan(P, plan, act, CFG.supervisor).hover_voltage,
                                               rel=1e-6)
    with pytest.raises(PlanError, match=r"needs 10\.\d V per motor .* parameters fitted"):
        check_plan(heavy, plan, act, CFG.supervisor)


def _fly(sup, samples):
    """Feed ``(t, phase, q2, ref2, limited)`` samples; return the fault or None."""
    try:
        for t, phase, q2, r2, limited in samples:
            sup.check(t, phase, (0.0, q2, 0.0), (0.0, r2), limited, (24.0, 24.0))
    except SafetyFault as exc:
        return exc
    return None


def test_takeoff_check_times_from_the_plan_leaving_the_rest():
    c = CFG.supervisor
    d = c.liftoff_angle
    # the plan leaves the rest by liftoff_deg at t = 1; the body stays: fault right after 3 s
    sup = Supervisor(c, REST)
    ts = [k * 1e-3 for k in range(4000)]
    samples = [(t, "takeoff", REST, REST - (2 * d if t >= 1.0 else 0.0), 0) for t in ts]
    fault = _fly(sup, samples)
    assert fault is not None and fault.kind == "takeoff" and not fault.land
    assert "did not take off" in fault.reason and "(t = 1.00 s" in fault.reason
    assert "V_b = 24.00 V" in fault.reason
    # the body follows after 1.5 s: no fault, and it counts as airborne from then on
    sup = Supervisor(c, REST)
    follow = [(t, "takeoff", REST - (2 * d if t >= 2.5 else 0.0), REST - 2 * d * (t >= 1.0), 0)
              for t in ts]
    assert _fly(sup, follow) is None and sup.airborne and sup.t_liftoff == pytest.approx(2.5)


def test_saturation_needs_an_unbroken_second_and_lands_softly():
    c = CFG.supervisor
    sup = Supervisor(c, REST)
    sup.airborne = True
    # saturated 0.9 s, one free sample, 0.9 s again: no fault; then an unbroken 1.0 s+
    pattern = ([VOLTAGE] * 900 + [0] + [VOLTAGE | RAMP] * 900 + [0] + [VOLTAGE] * 1100)
    samples = [(k * 1e-3, "flight", 0.0, 0.0, b) for k, b in enumerate(pattern)]
    fault = _fly(sup, samples)
    assert fault is not None and fault.kind == "saturation" and fault.land
    assert "(since t = 1.80 s" in fault.reason
    # the plan's own ramp-down is never judged
    sup = Supervisor(c, REST)
    sup.airborne = True
    assert _fly(sup, [(k * 1e-3, "rampdown", 0.3, 0.0, VOLTAGE) for k in range(3000)]) is None


def test_tracking_envelope_lands_softly():
    c = CFG.supervisor
    sup = Supervisor(c, REST)
    sup.airborne = True
    inside = c.elevation_error * 0.99
    assert _fly(sup, [(0.0, "flight", inside, 0.0, 0)]) is None
    fault = _fly(sup, [(0.001, "flight", -1.01 * c.elevation_error, 0.0, 0)])
    assert fault.kind == "tracking" and fault.land and "elevation tracking error -8.08" in fault.reason


def test_supervisor_table_of_the_rig_file_is_checked():
    import tomllib
    from importlib import resources

    data = tomllib.loads(resources.files("heli_lib.rig").joinpath("q8_usb_example.toml").read_text())
    data["supervisor"]["hover_margin"] = 1.5
    with pytest.raises(RigConfigError, match="supervisor.hover_margin: must be at most 1.0"):
        RigConfig.from_dict(data, source="rig.toml")
    data["supervisor"] = {"liftoff_time_s": 3.0}
    cfg = RigConfig.from_dict(data, source="rig.toml")
    assert cfg.supervisor.liftoff_time == 3.0 and cfg.supervisor.saturation_time == 1.0
    del data["supervisor"]
    assert RigConfig.from_dict(data).supervisor == CFG.supervisor
    data["supervisor"] = {"lift_off": 1}
    with pytest.raises(RigConfigError, match="supervisor.lift_off: unknown key"):
        RigConfig.from_dict(data, source="rig.toml")
    assert math.degrees(CFG.supervisor.travel_error) == pytest.approx(15.0)


def test_landing_path_starts_with_the_body_and_ends_at_rest():
    from heli_lib.rig.supervisor import LandingPath

    path = LandingPath(2.0, 0.3, 0.05, 0.44, 3.0, dq2_start=-0.4)     # rising at 0.4 rad/s
    y0, y1 = path.jets(2.0)[1], path.jets(5.0)[1]
    assert y0 == pytest.approx([0.05, -0.4, 0.0, 0.0, 0.0], abs=1e-12)
    assert y1 == pytest.approx([0.44, 0.0, 0.0, 0.0, 0.0], abs=1e-12)
    # each derivative is the rate of the one before (central differences)
    h = 1e-5
    for t in (2.4, 3.3, 4.6):
        a, b, c = path.jets(t - h)[1], path.jets(t)[1], path.jets(t + h)[1]
        for k in range(4):
            assert (c[k] - a[k]) / (2 * h) == pytest.approx(b[k + 1], rel=1e-6, abs=1e-6)
    assert path.jets(9.0) == [[0.3, 0.0, 0.0, 0.0, 0.0], [0.44, 0.0, 0.0, 0.0, 0.0]]
    with pytest.raises(ValueError, match="duration must be positive"):
        LandingPath(0.0, 0.0, 0.0, 0.1, 0.0)
