"""The simulated rig: plant on its stand, quantizing encoders, pacing, and the fake's strictness."""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from rig_support import use_fake_quanser  # noqa: E402

from heli_lib.rig import RigError, connect  # noqa: E402
from heli_lib.rig.sim_rig import REST, STOPS, Plant  # noqa: E402

RES_ELEV = 2 * math.pi / 4096


def test_body_rests_on_the_table_and_hits_the_stops():
    plant = Plant()
    for _ in range(500):
        plant.step(0.0, 0.0, 1e-3)          # no thrust: gravity pushes it onto the table
    assert plant.q[1] == pytest.approx(REST[1], abs=1e-12) and plant.dq[1] == 0.0
    for _ in range(3000):
        plant.step(20.0, 20.0, 1e-3)        # full thrust: up to the upper elevation stop
    assert plant.q[1] == pytest.approx(STOPS[1][0]) and plant.dq[1] == pytest.approx(0.0)
    plant = Plant(q0=(0.0, 0.0, 0.0))
    for _ in range(3000):
        plant.step(6.0, 0.0, 1e-3)          # back motor only: pitch onto its stop
    assert abs(plant.q[2]) == pytest.approx(STOPS[2][1])


def test_encoders_quantize_around_rest_and_noise_is_seeded():
    def readings(seed, noise):
        rig = connect("sim", speedup=math.inf, noise_counts=noise, seed=seed)
        with rig:
            rig.plant.plant.q[1] = REST[1] - 0.3 * RES_ELEV     # between two counts
            out = []
            for _ in range(200):
                _, q = rig.read()
                rig.write(0.0, 0.0)
                out.append(q[1])
        return np.array(out)

    clean = readings(0, 0.0)
    steps = (clean - REST[1]) / RES_ELEV
    assert np.allclose(steps, np.round(steps), atol=1e-9)   # whole counts from the rest angle
    noisy_a, noisy_b, noisy_c = readings(1, 0.5), readings(1, 0.5), readings(2, 0.5)
    assert len(set(np.round((noisy_a - REST[1]) / RES_ELEV).tolist())) >= 2  # flickers
    assert np.array_equal(noisy_a, noisy_b) and not np.array_equal(noisy_a, noisy_c)


def test_speedup_paces_against_the_wall_clock():
    rig = connect("sim", speedup=10.0)
    with rig:
        t0 = time.perf_counter()
        for _ in range(201):
            t, _ = rig.read()
            rig.write(0.0, 0.0)
        wall = time.perf_counter() - t0
    assert t == pytest.approx(0.2)
    assert wall >= 0.2 / 10.0 * 0.99        # never faster than asked (a lower bound only)


def test_rig_state_errors():
    rig = connect("sim", speedup=math.inf)
    with pytest.raises(RigError, match="read\\(\\) before start\\(\\)"):
        rig.read()
    rig.close()
    with pytest.raises(RigError, match="already closed"):
        rig.start()
    with pytest.raises(ValueError, match="speedup"):
        connect("sim", speedup=0.0)


def test_fake_board_is_as_strict_as_the_sdk_buffers():
    fake = use_fake_quanser()
    import quanser.hardware as hw

    card = hw.HIL("q8_usb", "0")
    with pytest.raises(TypeError, match="uint32"):
        card.write_analog(np.array([0, 1]), 2, np.zeros(2))            # int64 channels
    with pytest.raises(TypeError, match="float64"):
        card.write_analog(np.array([0, 1], dtype=np.uint32), 2, np.zeros(2, dtype=np.float32))
    with pytest.raises(hw.HILError) as err:
        card.write_analog(np.array([9], dtype=np.uint32), 1, np.zeros(1))
    assert err.value.error_code == -133 and "not valid" in err.value.get_error_message()
    with pytest.raises(hw.HILError) as err:
        hw.HIL("q9_usb", "0")
    assert err.value.error_code == -179         # UNRECOGNIZED_BOARD_TYPE
    card.close()
    with pytest.raises(hw.HILError) as err:
        card.write_analog(np.array([0], dtype=np.uint32), 1, np.zeros(1))
    assert err.value.error_code == -88          # INVALID_CARD_HANDLE
    assert len(fake.cards) == 1
