"""The Quanser backend on the fake HIL board: start-up sequence, signs, watchdog, whole runs."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from rig_support import FAKE_PATH, flatness_run, use_fake_quanser  # noqa: E402

from heli_lib.rig import RigConfig, connect  # noqa: E402

DT = 1e-3


@pytest.fixture
def fake():
    return use_fake_quanser()


def test_start_up_follows_quanser_and_quarc(fake):
    import quanser.hardware as hw

    rig = connect("quanser", RigConfig.example())
    rig.start()
    card = fake.last_card
    names = [e for _, e in card.events]
    order = ["open", "watchdog_clear", "set_analog_output_ranges", "set_digital_directions",
             "set_encoder_quadrature_mode", "set_encoder_counts",
             "watchdog_set_analog_expiration_state", "watchdog_set_digital_expiration_state",
             "task_create_encoder_reader", "watchdog_start", "task_start"]
    assert [n for n in names if n in order] == order
    # 0 V on every analog output before the encoders and the watchdog are configured,
    # within the +-10 V range QUARC sets
    assert card.analog_writes[0] == (0.0, tuple(range(8)), (0.0,) * 8)
    assert card.ao_range.tolist() == [[-10.0, 10.0]] * 8
    # the enable lines are outputs driven low: the amplifier is off until enable_motors()
    assert card.digital_writes[0] == (0.0, (0, 1, 2, 3), (0, 0, 0, 0))
    assert [card.digital_level(c) for c in range(8)] == [0, 0, 0, 0] + [None] * 4
    assert not card.amplifier_enabled and not rig.amplifier_enabled
    assert card.quadrature[:3].tolist() == [hw.EncoderQuadratureMode.X4] * 3
    # the Q8 rule: every analog output 0 V and every digital output tristate on expiry
    assert card.watchdog_expiration == {c: 0.0 for c in range(8)}
    assert card.watchdog_digital_expiration == {c: hw.DigitalState.TRISTATE for c in range(8)}
    task = card.tasks[0]
    assert task.frequency == 1000.0 and task.clock == hw.Clock.HARDWARE_CLOCK_0
    assert task.num_samples == 0x7FFFFFFF and sorted(task.channels.tolist()) == [0, 1, 2]
    # every sample reloads the watchdog
    for k in range(5):
        t, q = rig.read()
        assert card.watchdog_last_reload == pytest.approx(card.t) and t == pytest.approx(k * DT)
    rig.enable_motors()
    assert card.amplifier_enabled and card.digital_writes[-1][2] == (1, 1, 1, 1)
    rig.write(6.0, 3.0)
    n_events = len(card.events)
    rig.close()
    # shutdown order: 0 V, enable lines low, task stop and delete, watchdog stop, close;
    # no watchdog_clear on the way down
    last_zero = max(i for i, w in enumerate(card.analog_writes) if w[2] == (0.0, 0.0))
    assert last_zero == len(card.analog_writes) - 1
    assert card.digital_writes[-1][2] == (0, 0, 0, 0) and not card.amplifier_enabled
    down = [e for _, e in card.events[n_events:]]
    assert down == ["task_stop", "task_delete", "watchdog_stop", "close"]
    assert not card.is_valid() and not card.watchdog_running and card.tasks == []
    assert card.motor_voltages == (0.0, 0.0)
    rig.close()                        # twice: nothing happens


def test_signs_offsets_and_volts_follow_the_model_description(fake):
    rig = connect("quanser", RigConfig.example())
    rig.start()
    card = fake.last_card
    t, q = rig.read()
    assert np.degrees(q) == pytest.approx([0.0, 27.5, 0.0])
    # move the simulated body by hand: the fake reports Quanser's -q angles as counts with
    # Quanser's gains; the backend must give back the model's angles
    target = [0.7, math.radians(-10.0), math.radians(12.0)]
    card.plant.q[:] = target
    card.plant.v[:] = [0.0, 0.0, 0.0]
    raw = np.zeros(3, dtype=np.int32)
    card.read_encoder(np.array([0, 1, 2], dtype=np.uint32), 3, raw)
    # Quanser conventions: travel counts = -q1 / (2pi/8192); raising the body is Quanser's
    # elevation going up, which K_EC_E < 0 counts downwards; q3 > 0 is Quanser pitch < 0
    assert raw[0] == round(-0.7 / (2 * math.pi / 8192))
    assert raw[2] == round(math.radians(37.5) / (-2 * math.pi / 4096))
    assert raw[1] == round(math.radians(-12.0) / (2 * math.pi / 4096))
    assert rig.config.counts_to_angles(raw[[0, 2, 1]]) == pytest.approx(target, abs=1.6e-3)
    t, q = rig.read()           # the same through the hardware-timed task
    assert q == pytest.approx(target, abs=1.6e-3)
    # voltages: motor volts / amplifier gain on outputs 1 (back) and 0 (front), reaching
    # the motors only once the amplifier is enabled
    rig.write(6.0, -3.0)
    assert card.analog[:2].tolist() == [-1.0, 2.0]
    assert card.motor_voltages == (0.0, 0.0)
    rig.enable_motors()
    assert card.motor_voltages == (6.0, -3.0)
    rig.close()


def _stall_at(t_fault, seconds):
    """A controller wrapper whose loop "hangs" at ``t_fault`` for ``seconds``: the board keeps
    sampling (and its watchdog counting), nobody reads or reloads."""
    from rig_support import Faulty

    import quanser.hardware as hw

    def wrap(ctl):
        def fault(t, F):
            card = hw.FAKE.last_card
            if not getattr(card, "_stalled", False):
                card._stalled = True
                card.stall(seconds)
            return F
        return Faulty(ctl, t_fault, fault)
    return wrap


def test_watchdog_expiry_ends_the_run_at_zero_volts_and_cuts_the_amplifier(fake, tmp_path):
    from heli_lib.control.reference import elevation_preset

    # 70 ms: longer than the 50 ms watchdog timeout, shorter than the 100 ms task buffer
    result, cols, meta, rig = flatness_run(tmp_path, elevation_preset(), duration=2.0,
                                           takeoff_time=5.0, wrap=_stall_at(5.5, 0.07))
    card = fake.last_card
    assert result.status == "error" and "watchdog expired" in result.reason
    assert "watchdog_expired" in [e for _, e in card.events]
    assert card.analog.tolist() == [0.0] * 8                 # expiration state
    # the enable lines went tristate with the expiry: the amplifier is off by hardware
    assert [card.digital_level(c) for c in range(4)] == [None] * 4
    assert not card.amplifier_enabled and card.motor_voltages == (0.0, 0.0)
    # the board refused the shutdown's writes (it is expired) and was not cleared
    assert {w for _, w in card.refused_writes} == {"write_analog", "write_digital"}
    assert "watchdog_clear" not in [e for _, e in card.events[1:]] or \
        [e for _, e in card.events].index("watchdog_clear") < [
            e for _, e in card.events].index("task_start")
    assert not card.watchdog_running and not card.is_valid() and card.watchdog_expired
    assert meta["status"] == "error" and meta["rows"] == len(cols["t"])
    assert fake.board_state("q8_usb", "0").expired      # left expired for the next run

    # The next run on the same board clears the expiry at start-up and flies.
    result2, cols2, meta2, rig2 = flatness_run(tmp_path, elevation_preset(), duration=0.5,
                                               takeoff_time=5.0)
    assert result2.status == "complete", result2.reason
    assert rig2.board_was_expired is True and meta2["rig"]["board_was_expired"] is True
    card2 = fake.last_card
    assert card2 is not card and not card2.watchdog_expired
    assert max(abs(v) for v in cols2["V_b"]) > 1.0          # the motors ran


def test_a_board_left_expired_starts_normally(fake, tmp_path):
    from heli_lib.control.reference import travel_preset

    fake.board_state("q8_usb", "0").expired = True     # a crashed run left it so
    result, cols, meta, rig = flatness_run(tmp_path, travel_preset(), duration=0.5,
                                           takeoff_time=5.0)
    assert result.status == "complete", result.reason
    card = fake.last_card
    assert rig.board_was_expired and card.refused_writes == []
    assert card.events[1][1] == "watchdog_clear"          # right after open


def test_missing_sdk_says_how_to_install():
    # A fresh interpreter without the fake: the real SDK is not installed here.
    code = ("from heli_lib.rig import connect, RigError\n"
            "try:\n    connect('quanser', None if False else __import__('heli_lib.rig.config',"
            " fromlist=['RigConfig']).RigConfig.example())\n"
            "except RigError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "Quanser SDK" in out.stdout and "pip install" in out.stdout
    assert "--rig sim" in out.stdout
    assert FAKE_PATH not in out.stdout


def _simulator_errors(preset):
    """Flight tracking errors (deg) of the simulator's own closed loop on the same preset."""
    from heli_lib import Parameters
    from heli_lib.control.controller import FlatnessController
    from heli_lib.control.estimator import VelocityEstimator
    from heli_lib.sim.closed_loop import simulate
    from heli_lib.sim.plant import FullPlant

    p = Parameters.default()
    res = simulate(FullPlant(p), FlatnessController(p, preset), preset,
                   estimator=VelocityEstimator(DT))
    return np.array(res.max_errors_deg())


@pytest.mark.parametrize("preset_name", ["travel", "elevation"])
def test_whole_preset_through_the_quanser_backend_tracks_like_the_simulator(fake, tmp_path,
                                                                            preset_name):
    from heli_lib.control import reference

    preset = getattr(reference, f"{preset_name}_preset")()
    result, cols, meta, rig = flatness_run(tmp_path, preset)
    assert result.status == "complete", result.reason
    assert meta["status"] == "complete" and meta["rows"] == result.samples == len(cols["t"])
    flight = cols["phase"] == 2
    assert flight.sum() == round(preset.duration / DT)
    e = np.degrees([np.abs(cols["q1"] - cols["q1_ref"])[flight].max(),
                    np.abs(cols["q2"] - cols["q2_ref"])[flight].max()])
    sim = _simulator_errors(preset)
    # the same controller on the same plant, through encoders, watchdog and safety layer:
    # tracking within the simulator's errors plus two encoder counts (0.18 deg)
    assert (e <= sim + 0.18).all(), (e, sim)
    # the manoeuvre happened: travel reached 2 pi, or elevation -15 deg
    q_end_flight = cols["q1"][flight][-1] if preset_name == "travel" else \
        cols["q2"][flight][np.argmin(cols["q2_ref"][flight])]
    goal = 2 * math.pi if preset_name == "travel" else math.radians(-15)
    assert q_end_flight == pytest.approx(goal, abs=math.radians(0.5))
    # soft landing and clean shutdown on the board
    card = fake.last_card
    assert cols["q2"][-1] == pytest.approx(math.radians(27.5), abs=math.radians(1.0))
    assert card.analog_writes[-1][2] == (0.0, 0.0) and not card.watchdog_running
    assert not card.watchdog_expired and not card.is_valid()
    # the amplifier was enabled once, right after the start-up check at 0 V, and disabled
    # at the end
    on = [w for w in card.digital_writes if w[2] == (1, 1, 1, 1)]
    assert len(on) == 1 and on[0][1] == (0, 1, 2, 3)
    assert on[0][0] == pytest.approx((result.startup["samples"] - 1) * DT)
    assert all(set(w[2]) == {0.0} for w in card.analog_writes if w[0] < on[0][0] - 1e-9)
    assert card.digital_writes[-1][2] == (0, 0, 0, 0) and card.motor_voltages == (0.0, 0.0)
