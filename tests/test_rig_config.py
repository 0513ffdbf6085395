"""Rig configuration: the example file, and clear errors before anything reaches a board."""
from __future__ import annotations

import math
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from rig_support import use_fake_quanser  # noqa: E402

from heli_lib.rig import RigConfig, RigConfigError, connect  # noqa: E402


def example_dict():
    text = resources.files("heli_lib.rig").joinpath("q8_usb_example.toml").read_text()
    return tomllib.loads(text)


def write(tmp_path, data):
    import tomli_w

    path = tmp_path / "rig.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def test_example_follows_the_model_description():
    cfg = RigConfig.example()
    assert cfg.board.type == "q8_usb" and cfg.board.sample_rate == 1000.0
    # encoder channels 0, 1, 2 = travel, pitch, elevation; outputs 0, 1 = front, back
    assert [cfg.encoder(a).channel for a in ("travel", "pitch", "elevation")] == [0, 1, 2]
    assert (cfg.motors.front_channel, cfg.motors.back_channel) == (0, 1)
    assert cfg.motors.amplifier_gain == 3.0 and cfg.motors.voltage_limit == 24.0
    # Quanser's gains K_EC_T = 2pi/8192, K_EC_P = 2pi/4096, K_EC_E = -2pi/4096 and the model's
    # angles are minus Quanser's: model gain = -K_EC
    assert cfg.encoder("travel").gain == pytest.approx(-2 * math.pi / 8192)
    assert cfg.encoder("pitch").gain == pytest.approx(-2 * math.pi / 4096)
    assert cfg.encoder("elevation").gain == pytest.approx(2 * math.pi / 4096)
    # zeroed at rest, q2 = +27.5 deg there
    assert np.degrees(cfg.rest_angles).tolist() == pytest.approx([0.0, 27.5, 0.0])


def test_counts_and_angles_round_trip():
    cfg = RigConfig.example()
    q = np.array([1.0, -0.2, 0.3])
    counts = cfg.angles_to_counts(q)
    assert np.abs(cfg.counts_to_angles(counts) - q).max() <= 0.5 * 2 * math.pi / 4096 + 1e-15
    # raising the body (Quanser elevation up, counts of K_EC_E < 0 go negative) lowers q2
    assert cfg.counts_to_angles([0, -100, 0])[1] < cfg.rest_angles[1]


@pytest.mark.parametrize("change, key, words", [
    (lambda d: d["encoders"].pop("pitch"), "encoders.pitch", "missing"),
    (lambda d: d["encoders"]["travel"].pop("channel"), "encoders.travel.channel", "missing"),
    (lambda d: d["board"].update(type="q9_usb"), "board.type", "unknown board"),
    (lambda d: d["encoders"]["elevation"].update(sign=2), "encoders.elevation.sign", "+1 or -1"),
    (lambda d: d["encoders"]["pitch"].update(quanser_sign=0), "encoders.pitch.quanser_sign",
     "+1 or -1"),
    (lambda d: d["motors"].update(voltage_limit=40.0), "motors.voltage_limit", "exceeds"),
    (lambda d: d["motors"].update(voltage_limit=-1.0), "motors.voltage_limit", "positive"),
    (lambda d: d["safety"].update(elevation_min_deg=40.0), "safety.elevation_min_deg", "need"),
    (lambda d: d["safety"].update(elevation_max_deg=20.0), "safety.elevation_max_deg", "rest"),
    (lambda d: d["safety"].update(pitch_limit_deg=95.0), "safety.pitch_limit_deg", "below 90"),
    (lambda d: d["safety"].update(max_jump_deg=0.1), "safety.max_jump_deg", "two counts"),
    (lambda d: d["encoders"]["pitch"].update(channel=0), "encoders.pitch.channel", "two axes"),
    (lambda d: d["motors"].update(back_channel=0), "motors.back_channel", "share"),
    (lambda d: d["encoders"]["travel"].update(channel=8), "encoders.travel.channel",
     "does not exist"),
    (lambda d: d["board"].update(watchdog_timeout=0.0005), "board.watchdog_timeout", "shorter"),
    (lambda d: d["motors"].update(gain=3), "motors.gain", "unknown key"),
    (lambda d: d["board"].update(watchdog_digital_channels=[0, 1]),
     "board.watchdog_digital_channels", "no longer used"),
    (lambda d: d["board"].update(enable_lines=[0, 0]), "board.enable_lines", "repeated"),
    (lambda d: d["board"].update(enable_lines="all"), "board.enable_lines", "expected a list"),
    (lambda d: d["board"].update(enable_lines=[3, 8]), "board.enable_lines",
     "digital output 8 does not exist on this board (outputs 0..7)"),
    (lambda d: d["board"].pop("enable_lines"), "board.enable_lines", "or [] for an amplifier"),
    (lambda d: d["board"].update(digital_outputs=0), "board.digital_outputs", "at least 1"),
    # a board with fewer channels than the wiring needs
    (lambda d: d["board"].update(type="q2_usb"), "encoders.elevation.channel",
     "channel 2 does not exist on this board (encoder channels 0..1)"),
    (lambda d: d["board"].update(analog_outputs=1), "motors.back_channel",
     "analog output 1 does not exist"),
    # "q8_series" is no board type of Quanser's: refused with the list of theirs
    (lambda d: d["board"].update(type="q8_series"), "board.type",
     "unknown board 'q8_series'; Quanser's board types: q2_usb, q4, q8, q8_usb, qpid, qpid_e"),
])
def test_bad_config_is_refused_before_the_board_is_touched(tmp_path, change, key, words):
    fake = use_fake_quanser()
    data = example_dict()
    change(data)
    path = write(tmp_path, data)
    with pytest.raises(RigConfigError) as err:
        connect("quanser", path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: {key}: "), msg
    assert words in msg, msg
    assert fake.cards == []          # no board was opened, nothing was written


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(RigConfigError, match="rig file not found"):
        RigConfig.from_toml(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[board\n")
    with pytest.raises(RigConfigError, match="not valid TOML"):
        RigConfig.from_toml(bad)


def test_quanser_rig_needs_a_config():
    use_fake_quanser()
    with pytest.raises(RigConfigError, match="needs a rig file"):
        connect("quanser")


def test_board_channel_counts_from_the_table_or_the_rig_file():
    from heli_lib.rig.config import BOARDS

    b = RigConfig.example().board
    assert (b.encoder_inputs, b.analog_outputs, b.digital_outputs) == (8, 8, 8)
    assert b.enable_lines == (0, 1, 2, 3) and b.spec is BOARDS["q8_usb"]
    data = example_dict()
    data["board"].update(type="qpid_e", digital_outputs=40, enable_lines=[])
    b = RigConfig.from_dict(data, source="rig.toml").board
    assert (b.encoder_inputs, b.analog_outputs, b.digital_outputs) == (8, 8, 40)
    assert b.enable_lines == ()          # an amplifier without an enable input
