"""The Monte Carlo harness of identification on a few rigs: it identifies, flies and counts."""
from __future__ import annotations

import math

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.identify.montecarlo import (SEED, _fly, default_failures, draw_rigs,
                                          hover_ratio, run_study, settled_rig, short_experiments,
                                          study_rig)
from heli_lib.sim.batched import ParameterBatch


@pytest.fixture(scope="module")
def rigs():
    return draw_rigs(100, SEED)


def test_the_rigs_are_chapter_10s_batch_at_a_five_percent_mass_spread(rigs):
    from heli_lib.identify.montecarlo import SPREAD
    b = ParameterBatch.perturbed(Parameters.default(), 100, seed=SEED, include_nominal=False,
                                 **SPREAD)
    assert SPREAD["mass"] == 0.05
    for i in (0, 41, 99):
        assert np.array_equal(rigs[i].vector(), b.p[:, i])
        assert rigs[i].actuator.K_f == b.K_f[i]
        assert np.array_equal(rigs[i].friction.coulomb, b.coulomb[:, i])
    masses = np.array([r.bodies[2].mass for r in rigs]) / Parameters.default().bodies[2].mass
    assert 0.03 < np.std(masses) < 0.07


def test_the_default_file_fails_on_many_rigs_as_in_chapter_10():
    res = default_failures(100, SEED)
    assert 30 <= int(res.failed.sum()) <= 70


def test_a_rig_near_the_defaults_is_identified_and_flies(rigs):
    r = study_rig(2, rigs[2], compare_true=False)
    assert r.stage == "identified", r.reason
    assert not r.failed and r.failed_flights == []
    assert r.lumped_error < 0.03
    assert r.friction_error < 0.5
    # the identified file tracks the presets about as well as chapter 10's nominal rig
    assert r.tracking["travel"] < 1.5 and r.tracking["elevation"] < 0.3
    assert set(r.tracking) == {"monte carlo", "travel", "elevation"}


def test_a_rig_whose_counterweight_lifts_the_body_is_counted_failed(rigs):
    lifted = [i for i in range(100) if hover_ratio(rigs[i]) < -1.0]
    assert lifted
    r = study_rig(lifted[0], rigs[lifted[0]], compare_true=False)
    assert r.stage == "experiments" and r.failed
    assert "lifts the body off the table" in r.reason and math.isnan(r.lumped_error)


def test_a_flight_that_reaches_the_singularity_counts_as_failed(rigs):
    # hover thrust about zero: u1 passes through 0 on the elevation preset, true file or not
    i = min(range(100), key=lambda k: abs(hover_ratio(rigs[k])))
    assert abs(hover_ratio(rigs[i])) < 0.05
    assert _fly(rigs[i], rigs[i], "elevation", seed=0) == math.inf
    assert math.isfinite(_fly(Parameters.default(), Parameters.default(), "monte carlo", 0))


def test_the_study_counts_per_rig_and_does_not_depend_on_the_workers(rigs):
    lifted = [i for i in range(100) if hover_ratio(rigs[i]) < -1.0][:2]
    one = run_study(100, SEED, workers=1, rigs=lifted, progress=False)
    two = run_study(100, SEED, workers=2, rigs=lifted, progress=False)
    assert one.failed == two.failed == lifted
    assert [r.reason for r in one.rigs] == [r.reason for r in two.rigs]
    assert int(one.default_failed.sum()) == int(two.default_failed.sum())
    assert "identified file fails on 2" in one.summary()[0]


def test_bad_input_gets_a_clear_message():
    with pytest.raises(ValueError, match="at least one rig"):
        draw_rigs(0)
    with pytest.raises(ValueError, match="must be positive"):
        short_experiments(excite_time=0)


def test_a_body_off_its_pitch_axis_rests_tilted_and_the_rig_file_says_so(rigs):
    from heli_lib.rig.sim_rig import stand_plant
    i = max(range(12), key=lambda k: abs(rigs[k].bodies[2].com[1]))
    plant, cfg, why = settled_rig(rigs[i])
    assert why == ""
    # the stand puts the body at pitch 0, where it does not stay ...
    moved = stand_plant(rigs[i])
    for _ in range(2000):
        moved.advance((0.0, 0.0), 1e-3)
    assert abs(math.degrees(moved.q[2])) > 2.0
    # ... the settled plant lies still where the calibrated rig file says it rests
    assert cfg.rest_angles[2] == pytest.approx(plant.q[2]) and abs(plant.q[2]) > math.radians(2)
    q0 = list(plant.q)
    for _ in range(500):
        plant.advance((0.0, 0.0), 1e-3)
    assert plant.q == pytest.approx(q0, abs=1e-9)
