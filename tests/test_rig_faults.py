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
        p.plant.q[1] = math.radians(22.5)
        return p

    fake.plant_factory = held_plant
    result, cols, meta, rig = fly(tmp_path)
    card = fake.last_card
    assert result.status == "fault" and result.fault_kind == "startup"
    assert "elevation moved" in result.reason and "lie still" in result.reason
    assert result.samples == 0 and meta["rows"] == len(cols["t"]) == 0
    assert all(set(v) == {0.0} for _, _, v in card.analog_writes)   # motors never ran
    # the check failed, so the amplifier was never enabled
    assert all(set(v) == {0} for _, _, v in card.digital_writes) and card.digital_writes
    assert not card.watchdog_running and not card.is_valid()


# -- board faults on the Quanser backend (issue: the lab rig for real) -----------------------
def check_board_safe(fake, result, cols, meta, status="error"):
    """After a board fault: motors at 0 V, amplifier off, watchdog stopped, log complete."""
    card = fake.last_card
    assert result.status == status, result.reason
    assert card.motor_voltages == (0.0, 0.0) and not card.amplifier_enabled
    # the enable lines are low (written at shutdown) or tristate (watchdog expiry)
    assert all(card.digital_level(c) in (0, None) for c in range(4))
    assert not card.watchdog_running and card.tasks == [] and not card.is_valid()
    assert meta["status"] == status and meta["result"]["reason"] == result.reason
    assert meta["rows"] == len(cols["t"]) == result.samples + 1
    assert cols["V_b"][-1] == 0.0 and cols["V_f"][-1] == 0.0
    assert cols["t"][-1] == pytest.approx(result.t_end)
    return card


def _stall(seconds):
    def wrap(ctl):
        def fault(t, F):
            card = __import__("quanser.hardware", fromlist=["FAKE"]).FAKE.last_card
            if not getattr(card, "_stalled", False):
                card._stalled = True
                card.stall(seconds)
            return F
        return Faulty(ctl, T_FAULT, fault)
    return wrap


@pytest.mark.parametrize("buffer, stall, expired", [(20, 0.03, False), (None, 0.15, True)])
def test_a_stall_longer_than_the_buffer(fake, tmp_path, buffer, stall, expired):
    kw = {} if buffer is None else {"samples_in_buffer": buffer}
    result, cols, meta, rig = fly(tmp_path, _stall(stall), **kw)
    card = check_board_safe(fake, result, cols, meta)
    ms = 1000 * (buffer or 100) * DT
    assert f"the loop stalled for more than {ms:.0f} ms" in result.reason
    assert "Quanser error 111" in result.reason
    assert result.t_end == pytest.approx(T_FAULT)    # the sample before the failed read
    # a stall shorter than the watchdog timeout: the loop's own 0 V reached the board;
    # a longer one: the watchdog had already set the outputs to 0 V and tristate
    assert card.watchdog_expired == expired
    if not expired:
        assert card.analog_writes[-1][2] == (0.0, 0.0)
        assert card.analog_writes[-1][0] == pytest.approx(card.t)
        assert card.digital_writes[-1][2] == (0, 0, 0, 0)


def test_a_read_returning_zero_samples(fake, tmp_path):
    # the board's task stops by itself at board time 6.0 s (loop time 5.5 s)
    fake.task_stops_at = 6.0
    result, cols, meta, rig = fly(tmp_path)
    card = check_board_safe(fake, result, cols, meta)
    assert "task_read_encoder read 0 samples" in result.reason
    assert result.t_end == pytest.approx(T_FAULT - DT)     # the last sample that was read
    assert card.analog_writes[-1][2] == (0.0, 0.0) and card.digital_writes[-1][2] == (0,) * 4


def test_a_board_left_expired_by_a_stalled_run_flies_the_next_run(fake, tmp_path):
    # run 1 stalls past the watchdog: the board is left expired
    result, cols, meta, rig = fly(tmp_path, _stall(0.07))
    check_board_safe(fake, result, cols, meta)
    assert "watchdog expired" in result.reason and fake.board_state("q8_usb").expired
    # run 2: cleared at start-up, flies to the end
    result, cols, meta, rig = fly(tmp_path / "..")
    assert result.status == "complete", result.reason
    assert rig.board_was_expired and not fake.board_state("q8_usb").expired


def test_an_error_during_cleanup_fails_the_run(fake, tmp_path):
    fake.failures["task_stop"] = 105
    result, cols, meta, rig = fly(tmp_path)
    card = fake.last_card
    assert result.status == "error" and result.fault_kind == "shutdown"
    assert result.reason.startswith("shutdown failed: task_stop: ")
    assert "(Quanser error 105)" in result.reason
    # the other steps were still taken
    assert [e for _, e in card.events][-4:] == ["task_stop failed", "task_delete",
                                                  "watchdog_stop", "close"]
    assert card.motor_voltages == (0.0, 0.0) and card.digital_writes[-1][2] == (0,) * 4
    assert meta["status"] == "error" and meta["result"]["reason"] == result.reason
    assert meta["rig"]["shutdown_errors"] == [result.reason[len("shutdown failed: "):]]
    assert meta["rows"] == len(cols["t"]) == result.samples + 1


def test_an_error_during_cleanup_never_hides_the_fault(fake, tmp_path):
    fake.failures["watchdog_stop"] = 596
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _nan))
    assert result.status == "fault" and result.fault_kind == "nonfinite"
    assert result.reason.startswith("non-finite motor command")
    assert "(then during shutdown: watchdog_stop: " in result.reason
    card = fake.last_card
    assert card.motor_voltages == (0.0, 0.0) and not card.is_valid()
    assert meta["result"]["reason"] == result.reason


def test_without_watchdog_clear_a_board_left_expired_aborts_the_start_up(fake, tmp_path):
    # Why the start-up clears: a board that cannot clear (599, ignored as QUARC does) and
    # was left expired refuses every output, and the first reload reports the expiry.
    fake.board_state("q8_usb", "0").expired = True
    fake.failures["watchdog_clear"] = 599
    result, cols, meta, rig = fly(tmp_path)
    card = fake.last_card
    assert result.status == "error" and "watchdog expired" in result.reason
    assert result.samples == 0 and meta["rows"] == len(cols["t"]) == 0
    assert card.analog_writes == [] and card.digital_writes == [] and card.refused_writes
    assert card.motor_voltages == (0.0, 0.0) and not card.is_valid()
