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


def test_start_up_follows_quanser_sequence(fake):
    import quanser.hardware as hw

    rig = connect("quanser", RigConfig.example())
    rig.start()
    card = fake.last_card
    names = [e for _, e in card.events]
    order = ["open", "set_encoder_quadrature_mode", "set_encoder_counts",
             "watchdog_set_analog_expiration_state", "watchdog_set_digital_expiration_state",
             "task_create_encoder_reader",
             "watchdog_start", "task_start"]
    assert [n for n in names if n in order] == order
    # 0 V on both motor outputs before anything else is configured
    assert card.analog_writes[0] == (0.0, (1, 0), (0.0, 0.0))
    assert card.quadrature[:3].tolist() == [hw.EncoderQuadratureMode.X4] * 3
    assert card.watchdog_expiration == {0: 0.0, 1: 0.0}
    assert card.watchdog_digital_expiration == {c: hw.DigitalState.TRISTATE for c in range(8)}
    task = card.tasks[0]
    assert task.frequency == 1000.0 and task.clock == hw.Clock.HARDWARE_CLOCK_0
    assert task.num_samples == hw.HIL.INFINITE and sorted(task.channels.tolist()) == [0, 1, 2]
    # every sample reloads the watchdog
    for k in range(5):
        t, q = rig.read()
        assert card.watchdog_last_reload == pytest.approx(card.t) and t == pytest.approx(k * DT)
    rig.close()
    assert not card.is_valid() and not card.watchdog_running and card.tasks == []
    assert card.analog_writes[-1][2] == (0.0, 0.0)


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
    # voltages: motor volts / amplifier gain on outputs 1 (back) and 0 (front)
    rig.write(6.0, -3.0)
    assert card.analog[:2].tolist() == [-1.0, 2.0]
    assert card.motor_voltages == (6.0, -3.0)
    rig.close()


def test_watchdog_expiry_ends_the_run_at_zero_volts(fake, tmp_path):
    from heli_lib.control.reference import elevation_preset
    from rig_support import Faulty

    def stall(ctl):
        # At t = 5.5 s the loop "hangs" for 0.2 s: the board keeps sampling, nobody reloads.
        def fault(t, F):
            card = fake.last_card
            if card.watchdog_running and not card.watchdog_expired:
                buf = np.zeros(3 * 200, dtype=np.int32)
                card.task_read_encoder(card.tasks[0], 200, buf)
            return F
        return Faulty(ctl, 5.5, fault)

    result, cols, meta, rig = flatness_run(tmp_path, elevation_preset(), duration=2.0,
                                           takeoff_time=5.0, wrap=stall)
    card = fake.last_card
    assert result.status == "error" and "watchdog" in result.reason.lower()
    assert ("watchdog_expired" in [e for _, e in card.events])
    assert card.analog[:2].tolist() == [0.0, 0.0]            # expiration state
    assert not card.watchdog_running and not card.is_valid()
    assert meta["status"] == "error" and meta["rows"] == len(cols["t"])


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
