"""The hand-over in the air: the PID takes off and lands, the flatness controller flies the
experiment; on a light rig whose flatness take-off from the table the plan check refuses."""
from __future__ import annotations

import math

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.identify.experiments import experiment_set
from heli_lib.identify.handover import (PID_PHASES, SETTLE_TIME, check_handover,
                                        handover_plan, run_handover)
from heli_lib.identify.montecarlo import draw_rigs, hover_ratio, short_experiments
from heli_lib.rig import connect
from heli_lib.rig.config import RigConfig
from heli_lib.rig.plan import PHASES, FlightPlan
from heli_lib.rig.supervisor import PlanError, check_plan
from heli_lib.runlog import read_run

#: Chapter 10's rig 93 (seed 2004): 0.31x the default hover voltage, resting on its table
LIGHT = 93


@pytest.fixture(scope="module")
def light():
    return draw_rigs(100, 2004)[LIGHT]


def _phases(cols):
    return np.asarray(PHASES, dtype=object)[np.asarray(cols["phase"], int)]


def _fly(tmp_path, plant=None, params=None, name="validate", **kw):
    ref = experiment_set([name])[name]
    rig = connect("sim", speedup=math.inf, params=plant or Parameters.default(), seed=3,
                  noise_counts=0.2)
    result, path = run_handover(rig, ref, tmp_path / f"{name}.csv", params=params, **kw)
    cols, meta = read_run(path)
    return result, cols, meta


def test_the_phases_say_which_controller_flies_and_the_fit_keeps_the_flatness_part(tmp_path):
    from heli_lib.identify.data import load_logs, prepare
    result, cols, meta = _fly(tmp_path)
    assert result.status == "complete", result.reason
    ph = _phases(cols)
    t = np.asarray(cols["t"])
    plan = meta["trajectory"]
    t_h = plan["takeoff_time"]
    t_b = t_h + plan["preset_duration"]
    # PID before the hand-over and after the hand-back, flatness in between
    assert set(ph[t < t_h]) == {"pid_takeoff"}
    assert set(ph[(t >= t_h) & (t < t_b)]) == {"flight"}
    assert set(ph[(t >= t_b) & (t < t_b + plan["landing_time"])]) == {"pid_landing"}
    assert meta["controller"]["type"] == "Handover" and meta["controller"]["pid_phases"] == list(PID_PHASES)
    # the PID lifted the body off the table and it hovered settled at the reference's start
    settled = (t > t_h - SETTLE_TIME / 2) & (t < t_h)
    assert np.abs(np.degrees(cols["q2"][settled] - cols["q2_ref"][settled])).max() < 2.0
    # the fit takes the flight phase only: no sample of the PID's take-off or landing
    d = prepare(load_logs([tmp_path / "validate.csv"]))
    assert d.t.min() >= t_h and d.t.max() < t_b


def test_the_hand_over_is_bumpless_and_without_it_the_voltages_jump(tmp_path, light, monkeypatch):
    """On the light rig with the defaults as the controllers' file (the model thinks the
    body needs 3x the thrust it does): the flatness controller's integrators are solved so
    that its first command is the voltage pair the PID applied; with the integrators at
    zero its first command is the model's hover thrust less what the observer, warmed in
    the hover, makes up of the model's error: a jump.

    The first command is what the hand-over sets, so that is what is compared. The PID's
    settled hover voltage itself lies anywhere in the elevation's static-friction band
    (about ±0.4 V of the sum on this rig), so what the applied voltages do over the next
    milliseconds depends on where the take-off left it."""
    import heli_lib.identify.handover as ho

    def first_command_step(cols):
        """|first flight command - mean applied over the PID's last 50 ms|, of the voltage
        sum and of the difference."""
        k = int(np.flatnonzero(_phases(cols) == "flight")[0])
        Vb, Vf = np.asarray(cols["V_b"]), np.asarray(cols["V_f"])
        Cb, Cf = np.asarray(cols["V_b_cmd"]), np.asarray(cols["V_f_cmd"])
        return [abs(float(C[k] - V[k - 50:k].mean()))
                for C, V in ((Cb + Cf, Vb + Vf), (Cb - Cf, Vb - Vf))]

    result, cols, _ = _fly(tmp_path, plant=light, name="validate")
    assert result.status == "complete", result.reason
    smooth = first_command_step(cols)
    assert max(smooth) < 0.2, smooth
    monkeypatch.setattr(ho, "bumpless_integrators", lambda *a, **k: (0.0, 0.0))
    (tmp_path / "b").mkdir()
    _, cols, _ = _fly(tmp_path / "b", plant=light, name="validate")
    rough = first_command_step(cols)
    # the sum steps by what is left of the model's hover-thrust error; the difference, whose
    # model is off too (the defaults' a4 = 0), by more than a volt
    assert rough[0] > 3 * smooth[0] and rough[1] > 1.0 and rough[1] > 3 * smooth[1], (rough, smooth)


def test_a_light_rig_the_flatness_take_off_is_refused_for_is_flown_with_the_hand_over(light, tmp_path):
    from heli_lib.identify.run import run_experiments
    assert 0.25 < hover_ratio(light) < 0.35
    cfg = RigConfig.example()
    ref = short_experiments(scale=0.3)["excite"]     # what its pitch allows from hover
    act = light.actuator.on_rig(cfg.motors)
    # the rule that refuses the flatness take-off: from the table to hover the thrust sum
    # passes near 0 where the climb slows down (the decoupling w = a_x u1 + ... too small)
    with pytest.raises(PlanError, match="w = a_x u1"):
        check_plan(light, FlightPlan(ref, float(cfg.rest_angles[1]), takeoff_time=5.0,
                                     landing_time=5.0, sample_time=0.01), act, cfg.supervisor)
    # the hand-over's checks: the flight part from hover, the PID's take-off and landing
    rep = check_handover(light, handover_plan(ref, float(cfg.rest_angles[1]), 0.01), act, cfg)
    assert rep.hover_voltage < 3.0
    # the same experiment set, flown with and without the hand-over
    from heli_lib.identify.experiments import ExperimentError
    with pytest.raises(ExperimentError, match="w = a_x u1"):
        run_experiments(tmp_path / "flat", plant_params=light, experiments=short_experiments,
                        names=["excite"], handover=False, progress=False)
    runs = run_experiments(tmp_path / "ho", plant_params=light, experiments=short_experiments,
                           names=["excite"], progress=False)
    assert [(r.name, r.result.status) for r in runs] == [("bootstrap", "complete"),
                                                         ("excite", "complete")]


@pytest.mark.slow
def test_the_light_rig_is_identified_and_flies(light):
    from heli_lib.identify.montecarlo import study_rig
    r = study_rig(LIGHT, light, compare_true=False)
    assert r.stage == "identified", r.reason
    assert not r.failed and r.lumped_error < 0.03 and r.friction_error < 0.25


def test_a_hover_that_has_not_settled_is_not_handed_over(tmp_path, monkeypatch):
    import heli_lib.identify.handover as ho
    monkeypatch.setattr(ho, "SETTLED_ERROR", math.radians(0.001))
    result, cols, _ = _fly(tmp_path)
    assert result.status == "fault" and result.fault_kind == "handover"
    assert "hand-over at t = 7.00 s refused" in result.reason
    assert cols["V_b"][-1] == 0.0 and cols["V_f"][-1] == 0.0
    ph = _phases(cols)
    assert "flight" not in set(ph[:-1])
    # the PID, which was flying, lands the body softly onto its table: no drop from hover
    t, q2 = np.asarray(cols["t"]), np.degrees(np.asarray(cols["q2"]))
    assert "soft_landing" in set(ph) and t[-1] > 7.0 + 3.0
    assert q2[-1] > 26.5 and np.abs(np.diff(q2)).max() < 0.2


def test_the_checks_of_the_take_off_and_landing_bite(tmp_path):
    import dataclasses
    cfg = RigConfig.example()
    act = Parameters.default().actuator.on_rig(cfg.motors)
    low = dataclasses.replace(cfg, safety=dataclasses.replace(cfg.safety,
                                                              elevation_min=math.radians(-2.0)))
    plan = handover_plan(experiment_set(["validate"])["validate"], float(cfg.rest_angles[1]), 0.01)
    with pytest.raises(PlanError, match="hand-over: take-off or landing: the set point 0°"):
        check_handover(Parameters.default(), plan, act, low)
    import heli_lib.params.writer as writer
    d = writer.to_dict(Parameters.default())
    d["actuator"]["K_f"] *= 0.2
    weak = dataclasses.replace(Parameters.from_dict(d, source="weak"), lumped=None)
    with pytest.raises(PlanError, match="the PID's climb needs .* V per motor"):
        check_handover(weak, plan, weak.actuator.on_rig(cfg.motors), cfg)
    # refused before the rig is touched: nothing written
    with pytest.raises(PlanError):
        run_handover(connect("sim", low, speedup=math.inf), plan.preset, tmp_path / "x.csv")
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.slow
def test_the_hand_over_flies_on_the_quanser_backend_too(tmp_path, light):
    """The same run through the Quanser backend (the fake HIL board of tests/fake_quanser,
    whose plant is the light rig on its stand)."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).parent))
    from rig_support import use_fake_quanser
    from heli_lib.rig.sim_rig import stand_plant

    fake = use_fake_quanser()
    fake.plant_factory = lambda: stand_plant(light, table_holds_pitch=True)
    ref = experiment_set(["validate"])["validate"]
    result, path = run_handover(connect("quanser", RigConfig.example()), ref,
                                tmp_path / "validate.csv")
    assert result.status == "complete", result.reason
    assert fake.last_card.motor_voltages == (0.0, 0.0)
    cols, _ = read_run(path)
    assert {"pid_takeoff", "flight", "pid_landing"} <= set(_phases(cols))


def test_a_refused_hand_over_is_flown_once_more(tmp_path, monkeypatch):
    """The first take-off's hover is refused (a settle rule no hover meets), the second one
    flies; a rig whose hover never settles is refused twice and the run stops there."""
    import heli_lib.identify.handover as ho
    from heli_lib.identify.experiments import ExperimentError
    from heli_lib.identify.run import run_experiments

    real, calls = ho.run_handover, []

    def flaky(*a, **k):
        calls.append(k["out"])
        monkeypatch.setattr(ho, "SETTLED_ERROR", math.radians(0.001 if len(calls) == 1 else 2.0))
        return real(*a, **k)

    monkeypatch.setattr(ho, "run_handover", flaky)
    runs = run_experiments(tmp_path / "a", names=["validate"], progress=False)
    assert [(r.name, r.result.status) for r in runs] == [("bootstrap", "complete"),
                                                         ("validate", "complete")]
    assert len(calls) == 2 and calls[0] == calls[1]          # the same log, flown again
    _, meta = read_run(runs[1].path)
    assert meta["result"]["status"] == "complete"
    calls.clear()
    monkeypatch.setattr(ho, "run_handover", lambda *a, **k: (
        calls.append(1), monkeypatch.setattr(ho, "SETTLED_ERROR", math.radians(0.001)),
        real(*a, **k))[-1])
    with pytest.raises(ExperimentError, match="'validate' ended by fault: hand-over at "
                       "t = 7.00 s refused"):
        run_experiments(tmp_path / "b", names=["validate"], progress=False)
    assert len(calls) == 2
