"""The Monte Carlo harness of identification on a few rigs: it identifies, flies and counts."""
from __future__ import annotations

import math

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.identify.montecarlo import (SEED, _fly, default_failures, draw_rigs,
                                          hover_ratio, rig_time, run_study, short_experiments,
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


def test_a_rig_the_start_file_cannot_take_off_is_identified_and_flies(rigs, tmp_path):
    from heli_lib.identify.experiments import ExperimentError
    from heli_lib.identify.run import run_experiments
    # rig 9: 1.7x the default hover voltage, its body 2 mm off the pitch axis; the start
    # file's controller lets pitch run off at take-off, the bootstrap does not
    assert hover_ratio(rigs[9]) > 1.5 and abs(rigs[9].bodies[2].com[1]) > 0.0015
    with pytest.raises(ExperimentError, match="pitch q3 .* left the envelope"):
        run_experiments(tmp_path, plant_params=rigs[9], names=["excite"], bootstrap=False,
                        progress=False)
    r = study_rig(9, rigs[9], compare_true=False)
    assert r.stage == "identified", r.reason
    assert not r.failed and r.failed_flights == []
    assert r.lumped_error < 0.03
    # the identified file tracks the presets about as well as chapter 10's nominal rig
    assert r.tracking["travel"] < 1.5 and r.tracking["elevation"] < 0.3
    assert set(r.tracking) == {"monte carlo", "travel", "elevation"}


def test_a_rig_whose_counterweight_lifts_the_body_does_not_count(rigs):
    from heli_lib.identify.montecarlo import classify_rig
    lifted = [i for i in range(100) if hover_ratio(rigs[i]) < -1.0]
    assert lifted
    d = classify_rig(lifted[0], rigs[lifted[0]])
    assert not d.flyable and d.reason.startswith("does not rest on its table")
    assert d.true_tracking == {}            # not flown: the physical rule decides
    # flown anyway, it does not get past the bootstrap's start-up check
    r = study_rig(lifted[0], rigs[lifted[0]], compare_true=False)
    assert r.stage == "bootstrap" and r.failed
    assert "start-up: elevation reads" in r.reason
    assert math.isnan(r.lumped_error) and r.tracking == {}


def test_a_light_rig_is_identified_with_and_without_the_hand_over(rigs):
    # rig 6: 0.43x the default hover voltage; from the table to hover u1 passes near 0.
    # Without the hand-over the flatness controller takes off from the table itself, as
    # slowly as the plan check asks (test_identify_handover shows the rule refusing the
    # take-off of rig 93); its travel experiment once ran into the pitch stop, before the
    # experiments left room for the travel's friction and kept the believed travel
    # coordinates until the travel had flown
    assert 0.3 < hover_ratio(rigs[6]) < 0.5
    for handover in (False, True):
        r = study_rig(6, rigs[6], compare_true=False, handover=handover)
        assert r.stage == "identified", (handover, r.reason)
        assert not r.failed and r.lumped_error < 0.03 and r.friction_error < 0.25


def test_a_flight_that_reaches_the_singularity_counts_as_failed(rigs):
    # hover thrust about zero: u1 passes through 0 on the elevation preset, true file or not
    i = min(range(100), key=lambda k: abs(hover_ratio(rigs[k])))
    assert abs(hover_ratio(rigs[i])) < 0.05
    assert _fly(rigs[i], rigs[i], "elevation", seed=0) == math.inf
    assert math.isfinite(_fly(Parameters.default(), Parameters.default(), "monte carlo", 0))


def test_the_study_counts_per_rig_and_does_not_depend_on_the_workers(rigs):
    lifted = [i for i in range(100) if hover_ratio(rigs[i]) < -1.0][:2]
    seen = []
    one = run_study(100, SEED, workers=1, rigs=lifted + [6], progress=False,
                    on_result=seen.append)
    assert seen == one.rigs and one.complete and "cut short" not in one.summary()[0]
    two = run_study(100, SEED, workers=2, rigs=lifted + [6], progress=False)
    assert [d.index for d in one.skipped] == [d.index for d in two.skipped] == lifted
    assert [r.index for r in one.rigs] == [r.index for r in two.rigs] == [6]
    assert one.rigs[0].errors == two.rigs[0].errors
    assert one.failed == two.failed == []
    assert one.default_failed == two.default_failed and len(one.default_failed) == 100
    assert "1 flyable rigs" in one.summary()[0] and "of 3 drawn" in one.summary()[0]
    assert "skipped 2: does not rest on its table" in "\n".join(one.summary())


def test_an_interrupted_study_keeps_the_rigs_done_so_far(rigs):
    # Ctrl-C as the first rig's outcome arrives: the study ends with it, the second is
    # never flown
    def interrupt(r):
        raise KeyboardInterrupt

    st = run_study(100, SEED, workers=1, rigs=[6, 9], progress=False, on_result=interrupt)
    assert not st.complete and [r.index for r in st.rigs] == [6]
    assert st.summary()[0] == "cut short: 1 of the 2 counted rigs identified and flown"
    assert st.rigs[0].stage == "identified" and st.rigs[0].true_tracking


def test_the_rigs_that_do_not_count_are_replaced_by_the_next_draws():
    from heli_lib.identify.montecarlo import CHUNK, rig_stream
    s = rig_stream(SEED)
    first = [next(s) for _ in range(CHUNK + 2)]
    assert [i for i, _ in first[:3]] == [0, 1, 2]
    assert np.array_equal(first[41][1].vector(), draw_rigs(100, SEED)[41].vector())
    # the next batch is drawn alike (chapter 10's spreads), at its own seed
    b = ParameterBatch.perturbed(Parameters.default(), CHUNK, seed=[SEED, 1],
                                 include_nominal=False, **__import__(
                                     "heli_lib.identify.montecarlo", fromlist=["SPREAD"]).SPREAD)
    assert first[CHUNK][0] == CHUNK and np.array_equal(first[CHUNK][1].vector(), b.p[:, 0])


def test_the_short_set_flies_in_less_rig_time_than_the_full_one():
    from heli_lib.identify.experiments import MAX_RIG_TIME
    from heli_lib.identify.montecarlo import full_experiments
    assert rig_time() < 0.9 * rig_time(full_experiments) <= MAX_RIG_TIME
    short, full = short_experiments(), full_experiments()
    assert list(short) == list(full) == ["excite", "travel"]
    # the same excitation: equal amplitudes of the multisines, the same travel range
    for name in short:
        t = np.linspace(0, short[name].duration, 4001)
        ts = np.linspace(0, full[name].duration, 4001)
        ys, yf = short[name].evaluate_array(t, 0), full[name].evaluate_array(ts, 0)
        assert np.abs(ys).max() == pytest.approx(np.abs(yf).max(), rel=0.15)


def test_bad_input_gets_a_clear_message():
    with pytest.raises(ValueError, match="at least one rig"):
        draw_rigs(0)
    with pytest.raises(ValueError, match="must be positive"):
        short_experiments(excite_time=0)
