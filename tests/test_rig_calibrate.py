"""Calibration by hand: a sign error or a wrong channel in the rig file is found."""
from __future__ import annotations

import math
import sys
import tomllib
from importlib import resources
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from rig_support import use_fake_quanser  # noqa: E402

from heli_lib.rig import RigConfig, connect  # noqa: E402
from heli_lib.rig.calibrate import CalibrationError, check_move, record  # noqa: E402


def config(changes=()):
    data = tomllib.loads(resources.files("heli_lib.rig").joinpath("q8_usb_example.toml")
                         .read_text())
    for (axis, key), value in dict(changes).items():
        data["encoders"][axis][key] = value
    return RigConfig.from_dict(data, source="test.toml")


def lift_front(fake):
    # the hand on the fake board's plant: pitch the front motor up by 8 deg (q3 < 0)
    def hand(k):
        plant = fake.last_card.plant
        plant.q[2] = math.radians(-8.0 * k / 199)
        plant.v[2] = 0.0
    return hand


def test_example_signs_pass_on_the_fake_board():
    fake = use_fake_quanser()
    samples = record(connect("quanser", config()), 200, hand=lift_front(fake))
    assert "as expected" in check_move(samples, "pitch", "front up")


def test_wrong_sign_is_found():
    fake = use_fake_quanser()
    samples = record(connect("quanser", config({("pitch", "sign"): 1})), 200,
                     hand=lift_front(fake))
    with pytest.raises(CalibrationError, match=r"pitch: moved \+8\.0\d deg .* flip "
                                               r"encoders\.pitch\.sign"):
        check_move(samples, "pitch", "front up")


def test_wrong_channel_is_found():
    fake = use_fake_quanser()
    # pitch read from channel 3, where nothing is connected
    samples = record(connect("quanser", config({("pitch", "channel"): 3})), 200,
                     hand=lift_front(fake))
    with pytest.raises(CalibrationError, match=r"encoders\.pitch\.channel"):
        check_move(samples, "pitch", "front up")


def test_a_hand_moves_the_body_the_sim_rigs_table_holds():
    # The sim rig's table holds pitch and travel while the body lies on it, against the
    # dynamics; a hand that moves the body moves where it is held, as on the lab rig.
    rig = connect("sim", speedup=math.inf, noise_counts=0.0)

    def hand(k):
        rig.plant.q[2] = math.radians(-8.0 * k / 199)
        rig.plant.v[2] = 0.0

    samples = record(rig, 200, hand=hand)
    assert math.degrees(samples[-1, 2] - samples[0, 2]) == pytest.approx(-8.0, abs=0.05)
    assert "as expected" in check_move(samples, "pitch", "front up")
    still = record(connect("sim", speedup=math.inf, noise_counts=0.0), 200)
    assert abs(still[:, 2] - still[0, 2]).max() == 0.0       # untouched, it stays level
