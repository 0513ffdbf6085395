"""The fake HIL board refuses what Quanser's board refuses, and the backend obeys each rule.

Each rule of the SDK (``quanser/hardware/hil.py`` docstrings, ``quanser.common.ErrorCode``)
is shown biting on the fake: a call sequence that breaks it fails there as it would on the
board, and the backend's own sequence passes.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from rig_support import use_fake_quanser  # noqa: E402

from heli_lib.rig import RigConfig, RigError, connect  # noqa: E402

U = np.uint32


@pytest.fixture
def fake():
    return use_fake_quanser()


@pytest.fixture
def hw(fake):
    import quanser.hardware as hw

    return hw


def ch(*c):
    return np.array(c, dtype=U)


def code(excinfo) -> int:
    return -excinfo.value.error_code


def tristate(hw, n):
    return np.full(n, hw.DigitalState.TRISTATE, dtype=np.int32)


def previous_start_up(hw, card, digital=range(8)):
    """The start-up heli_lib used before: expiration states of the two motor outputs only
    (and of the digital lines listed in the rig file)."""
    card.write_analog(ch(1, 0), 2, np.zeros(2))
    card.set_encoder_quadrature_mode(ch(0, 2, 1), 3, np.full(3, 4, dtype=np.int32))
    card.set_encoder_counts(ch(0, 2, 1), 3, np.zeros(3, dtype=np.int32))
    card.watchdog_set_analog_expiration_state(ch(1, 0), 2, np.zeros(2))
    dig = np.array(list(digital), dtype=U)
    if dig.size:
        card.watchdog_set_digital_expiration_state(dig, dig.size, tristate(hw, dig.size))
    task = card.task_create_encoder_reader(100, ch(0, 2, 1), 3)
    card.watchdog_start(0.05)
    return task


# -- the watchdog's expiration states ----------------------------------------------------
@pytest.mark.parametrize("digital", [range(8), range(0), range(4)])
def test_previous_partial_watchdog_setup_fails_with_614(hw, digital):
    card = hw.HIL("q8_usb", "0")
    with pytest.raises(hw.HILError) as err:
        previous_start_up(hw, card, digital)
    assert code(err) == 614
    assert "Q8 series" in err.value.get_error_message()
    assert not card.watchdog_running


def test_q8_wants_every_output_or_none(hw):
    card = hw.HIL("q8_usb", "0")
    card.watchdog_set_analog_expiration_state(ch(*range(8)), 8, np.zeros(8))
    with pytest.raises(hw.HILError) as err:            # all analog, no digital
        card.watchdog_start(0.05)
    assert code(err) == 614
    card.watchdog_set_digital_expiration_state(ch(*range(8)), 8, tristate(hw, 8))
    card.watchdog_start(0.05)                          # all of both: armed
    assert card.watchdog_running
    fresh = hw.HIL("q8_usb", "1")
    fresh.watchdog_start(0.05)                         # none at all is allowed too
    assert fresh.watchdog_running


def test_q8_accepts_only_zero_volts_and_tristate(hw):
    card = hw.HIL("q8_usb", "0")
    with pytest.raises(hw.HILError) as err:
        card.watchdog_set_analog_expiration_state(ch(0), 1, np.array([0.5]))
    assert code(err) == 601
    with pytest.raises(hw.HILError) as err:
        card.watchdog_set_digital_expiration_state(ch(0), 1, np.array([0], dtype=np.int32))
    assert code(err) == 602


def test_other_boards_want_all_analog_and_all_digital_states(hw):
    card = hw.HIL("qpid_e", "0")
    card.watchdog_set_analog_expiration_state(ch(0, 1), 2, np.array([0.0, 1.0]))  # no 601
    with pytest.raises(hw.HILError) as err:
        card.watchdog_start(0.05)
    assert code(err) == 604
    card.watchdog_set_analog_expiration_state(ch(*range(8)), 8, np.zeros(8))
    card.watchdog_set_digital_expiration_state(ch(0, 1), 2, tristate(hw, 2))
    with pytest.raises(hw.HILError) as err:
        card.watchdog_start(0.05)
    assert code(err) == 605


def _expire(card, hw, volts=2.0):
    card.set_digital_directions(None, 0, ch(0, 1, 2, 3), 4)
    card.write_digital(ch(0, 1, 2, 3), 4, np.ones(4, dtype=np.int8))
    card.write_analog(ch(0, 1), 2, np.array([volts, volts]))
    task = card.task_create_encoder_reader(100, ch(0, 1, 2), 3)
    card.watchdog_start(0.05)
    card.task_start(task, hw.Clock.HARDWARE_CLOCK_0, 1000.0, hw.HIL.INFINITE)
    card.stall(0.06)
    assert card.watchdog_is_expired()


def test_without_expiration_states_a_q8_keeps_driving_on_expiry(hw):
    card = hw.HIL("q8_usb", "0")
    _expire(card, hw)
    assert card.analog[:2].tolist() == [2.0, 2.0] and card.amplifier_enabled
    assert card.motor_voltages == (6.0, 6.0)          # the expiry did not stop the motors


def test_with_every_expiration_state_the_expiry_stops_the_motors_twice(hw):
    card = hw.HIL("q8_usb", "0")
    card.watchdog_set_analog_expiration_state(ch(*range(8)), 8, np.zeros(8))
    card.watchdog_set_digital_expiration_state(ch(*range(8)), 8, tristate(hw, 8))
    _expire(card, hw)
    assert card.analog.tolist() == [0.0] * 8                         # 0 V ...
    assert [card.digital_level(c) for c in range(4)] == [None] * 4   # ... and amplifier off
    assert not card.amplifier_enabled and card.motor_voltages == (0.0, 0.0)


# -- digital directions and the amplifier's enable lines ---------------------------------
def test_motor_voltage_reaches_the_plant_only_while_the_enable_lines_are_high(hw, fake):
    card = hw.HIL("q8_usb", "0")
    card.write_analog(ch(0, 1), 2, np.array([1.0, 2.0]))
    assert card.motor_voltages == (0.0, 0.0)
    card.write_digital(ch(0, 1, 2, 3), 4, np.ones(4, dtype=np.int8))
    assert card.motor_voltages == (0.0, 0.0)          # the lines are not outputs yet
    card.set_digital_directions(None, 0, ch(0, 1, 2, 3), 4)
    assert card.motor_voltages == (6.0, 3.0)          # (V_b, V_f) = 3 x (AO1, AO0)
    card.write_digital(ch(2), 1, np.zeros(1, dtype=np.int8))
    assert card.motor_voltages == (0.0, 0.0)          # one enable line low is enough
    with pytest.raises(hw.HILError) as err:
        card.set_digital_directions(ch(2), 1, ch(2), 1)
    assert code(err) == 143
    with pytest.raises(hw.HILError) as err:
        card.set_digital_directions(None, 0, ch(8), 1)
    assert code(err) == 139
    fake.enable_lines = ()                            # an amplifier without enable input
    assert card.motor_voltages == (6.0, 3.0)


def test_backend_drives_the_enable_lines_only_between_enable_and_stop(fake):
    rig = connect("quanser", RigConfig.example())
    rig.start()
    card = fake.last_card
    rig.write(6.0, 3.0)
    assert card.analog[:2].tolist() == [1.0, 2.0] and card.motor_voltages == (0.0, 0.0)
    rig.enable_motors()
    assert card.motor_voltages == (6.0, 3.0)
    rig.close()
    assert card.motor_voltages == (0.0, 0.0)
    assert [card.digital_level(c) for c in range(4)] == [0, 0, 0, 0]


def test_an_empty_enable_list_means_no_enable_input(fake):
    data = RigConfig.example()
    import dataclasses

    cfg = dataclasses.replace(data, board=dataclasses.replace(data.board, enable_lines=()))
    fake.enable_lines = ()
    rig = connect("quanser", cfg)
    rig.start()
    rig.enable_motors()
    card = fake.last_card
    assert card.digital_writes == [] and "set_digital_directions" not in [e for _, e in
                                                                         card.events]
    rig.write(3.0, 3.0)
    assert card.motor_voltages == (3.0, 3.0)
    rig.close()


# -- a board left expired ------------------------------------------------------------------
def test_a_board_left_expired_refuses_access_until_cleared(hw, fake):
    card = hw.HIL("q8_usb", "0")
    card.watchdog_set_analog_expiration_state(ch(*range(8)), 8, np.zeros(8))
    card.watchdog_set_digital_expiration_state(ch(*range(8)), 8, tristate(hw, 8))
    _expire(card, hw)
    card.watchdog_stop()
    assert card.watchdog_is_expired()                 # stopping does not clear an expiry
    card.close()
    card = hw.HIL("q8_usb", "0")                      # the next program opens the board
    assert card.watchdog_is_expired() and not card.watchdog_reload()
    card.set_digital_directions(None, 0, ch(0, 1, 2, 3), 4)
    card.write_analog(ch(0, 1), 2, np.array([1.0, 1.0]))
    assert card.analog[:2].tolist() == [0.0, 0.0] and card.refused_writes
    card.watchdog_clear()
    assert not card.watchdog_is_expired() and card.watchdog_reload()
    card.write_analog(ch(0, 1), 2, np.array([1.0, 1.0]))
    assert card.analog[:2].tolist() == [1.0, 1.0]


def test_clear_restores_the_enable_lines_as_they_were(hw):
    # Why the backend never clears before its last 0 V and enable-low writes: a cleared
    # board drives the enable lines with the values written before the expiry again.
    card = hw.HIL("q8_usb", "0")
    card.watchdog_set_analog_expiration_state(ch(*range(8)), 8, np.zeros(8))
    card.watchdog_set_digital_expiration_state(ch(*range(8)), 8, tristate(hw, 8))
    _expire(card, hw)
    assert not card.amplifier_enabled
    card.watchdog_clear()
    assert card.amplifier_enabled


@pytest.mark.parametrize("failure, starts", [(599, True), (88, False)])
def test_backend_ignores_only_error_599_of_watchdog_clear(fake, failure, starts):
    fake.failures["watchdog_clear"] = failure
    rig = connect("quanser", RigConfig.example())
    if starts:
        rig.start()
        assert rig.started and fake.last_card.watchdog_running
        rig.close()
        return
    with pytest.raises(RigError, match=r"watchdog_clear failed: .*\(Quanser error 88\)"):
        rig.start()
    card = fake.last_card
    assert not card.is_valid() and card.tasks == [] and not rig.started


@pytest.mark.parametrize("failure, starts", [(461, True), (133, False)])
def test_backend_sets_output_ranges_where_the_board_supports_them(fake, failure, starts):
    fake.failures["set_analog_output_ranges"] = failure
    rig = connect("quanser", RigConfig.example())
    if starts:
        rig.start()
        rig.close()
    else:
        with pytest.raises(RigError, match="set_analog_output_ranges failed"):
            rig.start()
    assert not fake.last_card.is_valid()


# -- HIL.INFINITE ------------------------------------------------------------------------
def test_infinite_is_0x7fffffff_and_num_samples_unsigned(hw):
    assert hw.HIL.INFINITE == 0x7FFFFFFF
    card = hw.HIL("q8_usb", "0")
    task = card.task_create_encoder_reader(10, ch(0, 1, 2), 3)
    with pytest.raises(OverflowError):
        card.task_start(task, hw.Clock.HARDWARE_CLOCK_0, 1000.0, -1)


def test_backend_falls_back_to_0x7fffffff_when_the_sdk_lacks_infinite(fake, hw, monkeypatch):
    monkeypatch.delattr(hw.HIL, "INFINITE")
    rig = connect("quanser", RigConfig.example())
    rig.start()
    assert fake.last_card.tasks[0].num_samples == 0x7FFFFFFF
    rig.close()


def test_an_exception_in_start_up_never_skips_the_teardown(fake, hw, monkeypatch):
    monkeypatch.delattr(hw.DigitalState, "TRISTATE")     # an SDK without the name
    rig = connect("quanser", RigConfig.example())
    with pytest.raises(RigError, match="watchdog expiration states failed: AttributeError"):
        rig.start()
    card = fake.last_card
    assert not card.is_valid() and card.motor_voltages == (0.0, 0.0)
    assert [e for _, e in card.events][-2:] == ["watchdog_stop", "close"]


# -- task reads ----------------------------------------------------------------------------
def _reader(hw, buffer=10):
    card = hw.HIL("q8_usb", "0")
    task = card.task_create_encoder_reader(buffer, ch(0, 1, 2), 3)
    card.task_start(task, hw.Clock.HARDWARE_CLOCK_0, 1000.0, hw.HIL.INFINITE)
    return card, task


def test_task_read_encoder_counts_samples_and_overflows(hw):
    card, task = _reader(hw, buffer=10)
    buf = np.zeros(3 * 11, dtype=np.int32)
    with pytest.raises(hw.HILError) as err:             # more than the task buffers
        card.task_read_encoder(task, 11, buf)
    assert code(err) == 159
    assert card.task_read_encoder(task, 1, buf) == 1 and card.t == 0.0
    assert card.task_read_encoder(task, 1, buf) == 1 and card.t == pytest.approx(1e-3)
    card.stall(0.008)                                   # behind by 8 samples: buffered
    assert card.task_read_encoder(task, 8, buf) == 8 and card.t == pytest.approx(9e-3)
    card.stall(0.011)                                   # behind by more than the buffer
    with pytest.raises(hw.HILError) as err:
        card.task_read_encoder(task, 1, buf)
    assert code(err) == 111


def test_a_stopped_task_reads_zero_samples_and_a_deleted_one_is_invalid(hw):
    card, task = _reader(hw)
    buf = np.zeros(3, dtype=np.int32)
    card.task_read_encoder(task, 1, buf)
    card.task_stop(task)
    assert card.task_read_encoder(task, 1, buf) == 0
    card.task_delete(task)
    with pytest.raises(hw.HILError) as err:
        card.task_read_encoder(task, 1, buf)
    assert code(err) == 105


def test_close_of_a_closed_card_is_silent_everything_else_fails_with_88(hw):
    card = hw.HIL("q8_usb", "0")
    card.close()
    card.close()
    for call in (lambda: card.watchdog_stop(), lambda: card.watchdog_clear(),
                 lambda: card.write_digital(ch(0), 1, np.zeros(1, dtype=np.int8))):
        with pytest.raises(hw.HILError) as err:
            call()
        assert code(err) == 88


@pytest.mark.parametrize("board", ["q8_series", "Q8_USB", "q9"])
def test_only_quanser_board_names_open(hw, board):
    with pytest.raises(hw.HILError) as err:
        hw.HIL(board, "0")
    assert code(err) == 179


# -- the backend's reads -------------------------------------------------------------------
def test_backend_read_of_zero_samples_is_a_fault_not_the_last_counts(fake):
    rig = connect("quanser", RigConfig.example())
    rig.start()
    rig.read()
    fake.task_stops_at = 0.0015
    rig.read()
    with pytest.raises(RigError, match="read 0 samples instead of 1: .* not reused"):
        rig.read()
    rig.close()


def test_backend_read_of_zero_samples_names_an_expired_watchdog(fake):
    rig = connect("quanser", RigConfig.example())
    rig.start()
    card = fake.last_card
    card.stall(0.06)                               # expired; then the task stops as well
    card.task_read_encoder(card.tasks[0], 61, np.zeros(183, dtype=np.int32))  # all buffered
    card.tasks[0].running = False
    with pytest.raises(RigError, match="read 0 samples .* after the HIL watchdog expired"):
        rig.read()
    rig.close()


def test_backend_buffer_overflow_says_how_long_the_loop_stalled(fake):
    rig = connect("quanser", RigConfig.example(), samples_in_buffer=20)
    rig.start()
    rig.read()
    fake.last_card.stall(0.03)          # longer than the buffer, shorter than the watchdog
    with pytest.raises(RigError, match=r"the loop stalled for more than 20 ms: .*"
                                       r"\(Quanser error 111\)"):
        rig.read()
    rig.close()
    assert fake.last_card.analog_writes[-1][2] == (0.0, 0.0)


def test_backend_shutdown_attempts_every_step(fake):
    fake.failures.update(task_stop=105, watchdog_stop=596)
    rig = connect("quanser", RigConfig.example())
    rig.start()
    rig.enable_motors()
    rig.close()                                     # does not raise
    card = fake.last_card
    assert [e.split(":")[0] for e in rig.shutdown_errors] == ["task_stop", "watchdog_stop"]
    events = [e for _, e in card.events]
    assert events[-4:] == ["task_stop failed", "task_delete", "watchdog_stop failed", "close"]
    assert card.digital_writes[-1][2] == (0, 0, 0, 0) and card.analog_writes[-1][2] == (0, 0)
    assert not card.is_valid()
