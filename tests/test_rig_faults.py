"""Fault injection: whatever goes wrong, 0 V within one sample, watchdog stopped, log complete."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from rig_support import Faulty, flatness_run, use_fake_quanser  # noqa: E402

DT = 1e-3
T_FAULT = 5.5      # s after the start-up check: hovering, just after the 5 s take-off


@pytest.fixture
def fake():
    return use_fake_quanser()


def _raise(exc):
    def fault(t, F):
        raise exc
    return fault


class ComputeClock:
    """The loop's compute-time clock in tests: it advances only when a controller "works",
    so a loaded test machine cannot add deadline misses of its own."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def _work(clock, seconds):
    def fault(t, F):
        clock.now += seconds
        return F
    return fault


def _envelope(t, F):
    return 1.5, 0.0          # all thrust on the back motor: the body pitches over


def _nan(t, F):
    return math.nan, F[1]


def fly(tmp_path, wrap=None, **kw):
    from heli_lib.control.reference import elevation_preset

    return flatness_run(tmp_path, elevation_preset(), duration=2.0, takeoff_time=5.0,
                        wrap=wrap, **kw)


def check_shutdown(fake, result, cols, meta, status):
    """The common promises after a fault."""
    card = fake.last_card
    assert result.status == status, result.reason
    # The loop time of the failing sample is t_end; on the board that is t_end + the
    # start-up check. The last write is 0 V and happened at that very sample (no sample
    # passed with the motors on after the fault was seen).
    t_board = result.t_end + result.startup["samples"] * DT
    assert card.t == pytest.approx(t_board, abs=DT / 2)
    t_last, _, volts = card.analog_writes[-1]
    assert volts == (0.0, 0.0) and t_last == pytest.approx(card.t)
    zero_after = [w for w in card.analog_writes if w[0] >= card.t - 1e-9 and w[2] == (0.0, 0.0)]
    assert zero_after, "no 0 V write at the failing sample"
    assert card.motor_voltages == (0.0, 0.0)
    # watchdog stopped, task stopped and deleted, board closed
    events = [e for _, e in card.events]
    assert "watchdog_stop" in events and not card.watchdog_running
    assert card.tasks == [] and not card.is_valid()
    # the log is complete: every flown sample plus the final 0 V row, readable, with reason
    assert meta["status"] == status and meta["result"]["reason"] == result.reason
    assert meta["rows"] == len(cols["t"]) == result.samples + 1
    assert cols["V_b"][-1] == 0.0 and cols["V_f"][-1] == 0.0
    assert cols["t"][-1] == pytest.approx(result.t_end)
    assert np.all(np.diff(cols["t"][:-1]) > 0) and cols["t"][-1] >= cols["t"][-2]
    return card


def test_exception_in_the_controller(fake, tmp_path):
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT,
                                                             _raise(RuntimeError("boom"))))
    check_shutdown(fake, result, cols, meta, "error")
    assert result.reason == "RuntimeError: boom" and result.t_end == pytest.approx(T_FAULT)


def test_nan_thrust(fake, tmp_path):
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _nan))
    check_shutdown(fake, result, cols, meta, "fault")
    assert result.fault_kind == "nonfinite" and "non-finite motor command" in result.reason
    assert result.t_end == pytest.approx(T_FAULT)
    # no NaN ever reached the board
    assert all(math.isfinite(v) for _, _, vs in fake.last_card.analog_writes for v in vs)


def test_encoder_jump(fake, tmp_path):
    import quanser.hardware.world as world

    # pitch encoder (channel 1) gains 300 counts (26 deg) at board time 6.0 s, which is
    # loop time 5.5 s (after the 0.5 s start-up check)
    fake.encoder_jumps.append(world.EncoderJump(t=6.0, channel=1, counts=300))
    result, cols, meta, rig = fly(tmp_path)
    check_shutdown(fake, result, cols, meta, "fault")
    assert result.fault_kind == "encoder_jump" and "pitch moved 26.37 deg" in result.reason
    assert result.t_end == pytest.approx(T_FAULT, abs=DT / 2)


def test_leaving_the_envelope(fake, tmp_path):
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _envelope, use_inner=False))
    check_shutdown(fake, result, cols, meta, "fault")
    assert result.fault_kind == "envelope" and "pitch q3" in result.reason
    # the last logged flight sample was still inside the envelope, the failing one outside
    assert abs(cols["q3"][-2]) <= math.radians(30.0) < abs(cols["q3"][-1])


def test_deadline_overrun_stop_policy(fake, tmp_path):
    clock = ComputeClock()
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _work(clock, 2e-3)),
                                  overrun="stop", clock=clock)
    check_shutdown(fake, result, cols, meta, "fault")
    assert result.fault_kind == "overrun" and result.t_end == pytest.approx(T_FAULT)
    assert result.deadline_misses == 1 and cols["deadline_misses"][-1] == 1


def test_deadline_misses_logged_under_log_policy(fake, tmp_path):
    clock, calls = ComputeClock(), []

    def slow_three(t, F):
        if len(calls) < 3:
            calls.append(t)
            clock.now += 1.5e-3
        return F

    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, slow_three),
                                  overrun="log", clock=clock)
    assert result.status == "complete", result.reason
    assert result.deadline_misses == 3 and cols["deadline_misses"][-1] == 3
    missed = cols["t"][cols["compute_us"] > 1000.0]
    assert missed == pytest.approx([T_FAULT, T_FAULT + DT, T_FAULT + 2 * DT])
    assert meta["result"]["deadline_misses"] == 3


def test_deadline_overruns_in_a_row_fault_under_log_policy(fake, tmp_path):
    from heli_lib.rig import RigConfig

    # max_overruns = 10 in the example file: the 11th miss in a row is a fault
    clock = ComputeClock()
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _work(clock, 1.2e-3)),
                                  overrun="log", clock=clock)
    check_shutdown(fake, result, cols, meta, "fault")
    assert RigConfig.example().safety.max_overruns == 10
    assert result.deadline_misses == 11 and "11 in a row" in result.reason
    assert result.t_end == pytest.approx(T_FAULT + 10 * DT)


def test_keyboard_interrupt(fake, tmp_path):
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT,
                                                             _raise(KeyboardInterrupt())))
    check_shutdown(fake, result, cols, meta, "interrupted")
    assert "Ctrl-C" in result.reason


def test_faults_on_the_sim_rig_too(tmp_path):
    import heli_lib.rig.sim_rig as sim_rig

    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _nan), kind="sim",
                                  speedup=math.inf)
    assert isinstance(rig, sim_rig.SimRig) and result.status == "fault", result.reason
    assert rig.last_voltages == (0.0, 0.0) and rig._v == (0.0, 0.0)
    assert meta["rows"] == len(cols["t"]) == result.samples + 1 and cols["V_b"][-1] == 0.0


def test_start_up_refuses_a_body_that_is_not_at_rest(fake, tmp_path):
    import quanser.hardware.world as world

    # someone holds the body 5 deg up while the rig starts: the encoders are zeroed there
    # (so the reading is the rest angle), but it falls back when let go during the check
    def held_plant():
        p = world.default_plant()
        p.q[1] = math.radians(22.5)
        return p

    fake.plant_factory = held_plant
    result, cols, meta, rig = fly(tmp_path)
    card = fake.last_card
    assert result.status == "fault" and result.fault_kind == "startup"
    assert "elevation moved" in result.reason and "lie still" in result.reason
    assert result.samples == 0 and meta["rows"] == len(cols["t"]) == 0
    assert all(v == (0.0, 0.0) for _, _, v in card.analog_writes)   # motors never ran
    assert not card.watchdog_running and not card.is_valid()
