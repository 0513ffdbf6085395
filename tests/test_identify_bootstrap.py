"""The bootstrap: model-free take-off and hover on rigs the start file does not describe,
its gravity fit, the rest-angle offset, and the hidden rigs at the issue's full spread."""
from __future__ import annotations

import math

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.control.coefficients import Coefficients
from heli_lib.identify.bootstrap import LEVELS_DEG, run_bootstrap
from heli_lib.identify.rest_offset import corrected_config, rest_offset_fit
from heli_lib.identify.experiments import ExperimentError
from heli_lib.identify.hidden import (hidden_rest_offset, hidden_rig, hover_voltage_max,
                                      rests_on_table)
from heli_lib.identify.run import run_experiments
from heli_lib.rig import connect
from heli_lib.rig.config import RigConfig
from heli_lib.sim.plant import FullPlant

#: Heavy (hover 2.7x the defaults' voltage) with unequal motors (14.5 V and 7.2 V at hover:
#: g m3 y3 needs 7 V of difference); the start controller loses its pitch on it
SEED = 14


@pytest.fixture(scope="module")
def boot(tmp_path_factory):
    d = tmp_path_factory.mktemp("boot")
    true, off = hidden_rig(SEED), hidden_rest_offset(SEED)
    run = run_bootstrap(connect("sim", speedup=math.inf, params=true, rest_offset=off),
                        d / "bootstrap.csv")
    return run, true, off, d


def _hover_sum(p, q2):
    return sum(FullPlant(p, friction=False).hover_voltages((0.0, q2, 0.0)))


@pytest.mark.slow
def test_the_rig_is_outside_what_the_start_controller_flies(tmp_path):
    true = hidden_rig(SEED)
    V_b, V_f = FullPlant(true, friction=False).hover_voltages()
    assert _hover_sum(true, 0.0) / _hover_sum(Parameters.default(), 0.0) > 2.0
    assert abs(V_b - V_f) > 5.0
    with pytest.raises(ExperimentError, match="ended by fault: pitch"):
        run_experiments(tmp_path, plant_params=true, names=["validate"], bootstrap=False,
                        progress=False)


@pytest.mark.slow
def test_bootstrap_takes_off_hovers_and_fits_the_gravity(boot):
    run, true, off, _ = boot
    assert run.result.status == "complete", run.result.reason
    assert 0.0 < run.lift_off_time < 8.0
    # one hover point per set point, the measured elevation near it (PI: no offset left)
    got = [math.degrees(p.q2) for p in run.points]
    assert np.allclose(got, LEVELS_DEG, atol=1.0), got
    # the fit predicts the rig's hover voltages where it measured them (true angle: + off)
    c = Coefficients.from_parameters(run.params)
    Kax = run.params.actuator.K_f * c.a_x
    for p in run.points:
        fitted = (-c.a1 * math.cos(p.q2) + (c.a2 - c.a3) * math.sin(p.q2)) / Kax
        assert fitted == pytest.approx(_hover_sum(true, p.q2 + off), rel=0.02)
    # the off-axis body's pitch torque, relative to the thrust lever of the start file
    ct = Coefficients.from_parameters(true)
    ratio = (c.a4 / Kax) / (ct.a4 / (true.actuator.K_f * ct.a_x))
    assert ratio == pytest.approx(1.0, abs=0.05)
    # the start file thought otherwise
    c0 = Coefficients.from_parameters(Parameters.default())
    assert abs(c.a1 / c0.a1) > 2.0 and c0.a4 == 0.0


@pytest.mark.slow
def test_rest_offset_is_recovered_from_the_bootstrap_log(boot):
    run, true, off, d = boot
    assert abs(math.degrees(off)) > 1.0          # a rig whose table is not where the file says
    ro = rest_offset_fit(d / "bootstrap.csv")
    assert abs(ro.value - off) < math.radians(0.25), (math.degrees(ro.value), math.degrees(off))
    assert abs(ro.value - off) < 3 * ro.std + math.radians(0.05)
    fixed = corrected_config(RigConfig.example(), ro.value)
    assert fixed.rest_angles[1] - RigConfig.example().rest_angles[1] == pytest.approx(ro.value)


@pytest.mark.slow
def test_rest_offset_with_the_pitch_couplings_held(tmp_path):
    """Hidden rig 9 (products of inertia the symmetric start file has as zeros, rest angle
    0.90° off). Fitted to its bootstrap log alone, with the pitch row's inertial terms
    free, δ comes out 0.48° off; with the pitch inertia and the products of inertia held
    at the rig's own (in the start file's scale, as a linear fit gives them) within
    0.05°."""
    from heli_lib.identify.model import Coordinates

    true, off = hidden_rig(9), hidden_rest_offset(9)
    log = tmp_path / "bootstrap.csv"
    run = run_bootstrap(connect("sim", speedup=math.inf, params=true, rest_offset=off), log)
    assert run.result.status == "complete"
    c = Coordinates()
    phi = c.phi_vector(true)
    k = c.names.index("Kf_ay")
    phi *= c.phi_vector(Parameters.default())[k] / phi[k]       # the start file's gauge
    held = rest_offset_fit(log, couplings=phi)
    assert abs(held.value - off) < math.radians(0.05), math.degrees(held.value - off)
    assert abs(held.value - off) < 3 * held.std
    alone = rest_offset_fit(log)
    assert abs(alone.value - off) > math.radians(0.3), math.degrees(alone.value - off)


@pytest.mark.slow
def test_rest_offset_needs_a_bootstrap_log(tmp_path):
    run_experiments(tmp_path, names=["validate"], bootstrap=False, progress=False)
    with pytest.raises(ValueError, match="not a bootstrap log"):
        rest_offset_fit(tmp_path / "validate.csv")


def test_a_rig_that_the_motors_cannot_hold_does_not_take_off(tmp_path):
    """Heavier than the pre-flight rule allows: the integrator reaches the voltage limit on
    the table, the plan climbs, and the supervisor's take-off rule switches off."""
    import dataclasses
    from heli_lib.params.writer import to_dict
    d = to_dict(Parameters.default())
    d["actuator"]["K_f"] *= 0.08     # leaving the table needs more than both motors give
    weak = dataclasses.replace(Parameters.from_dict(d, source="weak motors"), lumped=None)
    run = run_bootstrap(connect("sim", speedup=math.inf, params=weak), tmp_path / "b.csv")
    assert run.result.status == "fault" and run.result.fault_kind == "takeoff"
    assert "did not take off" in run.result.reason
    assert run.params is None and run.lift_off_time is None


def test_hidden_rigs_span_the_issue_and_keep_only_what_physics_needs():
    cfg = RigConfig.example()
    allowed = cfg.supervisor.hover_margin * cfg.motors.voltage_limit
    v0 = _hover_sum(Parameters.default(), 0.0)
    ratios, motor_ratio, offsets = [], [], []
    for seed in range(20):
        p = hidden_rig(seed)
        assert rests_on_table(p, float(cfg.rest_angles[1]))
        assert hover_voltage_max(p) <= allowed
        ratios.append(_hover_sum(p, 0.0) / v0)
        b, f = [part.mass for part in p.parts[2] if part.role in ("back_motor", "front_motor")]
        motor_ratio.append(b / f)
        offsets.append(math.degrees(hidden_rest_offset(seed)))
    # beyond the old 75-133 % restriction on both sides, and unequal motors
    assert min(ratios) < 0.75 and max(ratios) > 1.33
    assert max(abs(r - 1.0) for r in motor_ratio) > 0.1
    assert max(np.abs(offsets)) <= 3.0 and max(np.abs(offsets)) > 2.0


@pytest.mark.slow
def test_bootstrap_flies_on_the_quanser_backend_too(tmp_path):
    """The same bootstrap through the Quanser backend (the fake HIL board of
    tests/fake_quanser, whose plant is the hidden rig on its stand)."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).parent))
    from rig_support import use_fake_quanser
    from heli_lib.rig.sim_rig import stand_plant

    fake = use_fake_quanser()
    true = hidden_rig(SEED)
    fake.plant_factory = lambda: stand_plant(true, table_holds_pitch=True)
    run = run_bootstrap(connect("quanser", RigConfig.example()), tmp_path / "b.csv")
    assert run.result.status == "complete", run.result.reason
    assert fake.last_card.motor_voltages == (0.0, 0.0)
    c = Coefficients.from_parameters(run.params)
    Kax = run.params.actuator.K_f * c.a_x
    p = run.points[0]
    fitted = (-c.a1 * math.cos(p.q2) + (c.a2 - c.a3) * math.sin(p.q2)) / Kax
    assert fitted == pytest.approx(_hover_sum(true, p.q2), rel=0.02)
