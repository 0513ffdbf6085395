"""``heli rig check``: the pre-flight check on the fake board, and exit codes of board faults."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from rig_support import use_fake_quanser  # noqa: E402

from heli_lib.cli import main  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "heli_lib" / "rig" / "q8_usb_example.toml"
ITEMS = ["start-up", "channel counts", "live angles", "sign of pitch", "watchdog armed",
         "watchdog left to expire", "watchdog reported expired", "watchdog cleared",
         "shutdown"]


class FrontUpByHand:
    """The fake's plant, with a hand that lifts the front motor by 8 deg in the first second."""

    def __init__(self):
        import quanser.hardware.world as world

        self.inner = world.default_plant()
        self.steps = 0

    @property
    def q(self):
        return self.inner.q

    def advance(self, V, dt):
        self.inner.advance(V, dt)
        self.steps += 1
        self.inner.q[2] = math.radians(-8.0 * min(1.0, self.steps * dt))
        self.inner.v[2] = 0.0


@pytest.fixture
def fake():
    f = use_fake_quanser()
    f.plant_factory = FrontUpByHand
    return f


def rig_file(tmp_path, old="", new=""):
    path = tmp_path / "rig.toml"
    path.write_text(EXAMPLE.read_text().replace(old, new) if old else EXAMPLE.read_text())
    return str(path)


def check(capsys, path, *extra):
    rc = main(["rig", "check", "--config", path, "--seconds", "1.5",
               "--expect", "pitch:front up", *extra])
    out = capsys.readouterr()
    lines = [ln for ln in out.out.splitlines() if ln[:4] in ("PASS", "FAIL", "SKIP")]
    return rc, {ln[6:].split(":")[0]: ln[:4] for ln in lines}, out


def test_a_good_rig_passes_every_item_with_the_amplifier_off(fake, tmp_path, capsys):
    rc, items, out = check(capsys, rig_file(tmp_path))
    assert rc == 0, out.out
    assert list(items) == ITEMS and set(items.values()) == {"PASS"}
    assert "the rig may fly" in out.out
    assert "pitch: moved -8.0" in out.out and "expired after 51 ms" in out.out
    # the live angles were shown on stderr, about once a second without a terminal
    assert len([ln for ln in out.err.splitlines() if ln.startswith("t ")]) == 2
    card = fake.last_card
    # the amplifier was never enabled: the enable lines were only ever written 0
    assert card.digital_writes and all(set(v) == {0} for _, _, v in card.digital_writes)
    events = [e for _, e in card.events]
    assert events.index("watchdog_expired") < len(events) - 1 - events[::-1].index(
        "watchdog_clear")
    assert not card.is_valid() and not card.watchdog_expired and not card.watchdog_running


def test_a_wrong_sign_in_the_rig_file_fails(fake, tmp_path, capsys):
    path = rig_file(tmp_path, "sign = -1                  # q3 = -pitch", "sign = 1")
    rc, items, out = check(capsys, path)
    assert rc == 1 and items["sign of pitch"] == "FAIL"
    assert "flip encoders.pitch.sign" in out.out and "may NOT fly: 1 item(s)" in out.out
    assert items["watchdog cleared"] == "PASS"          # the other items still ran


def test_channel_counts_that_differ_from_the_board_fail(fake, tmp_path, capsys):
    path = rig_file(tmp_path, "enable_lines = [0, 1, 2, 3]",
                    "enable_lines = [0, 1, 2, 3]\nencoder_inputs = 4")
    rc, items, out = check(capsys, path)
    assert rc == 1 and items["channel counts"] == "FAIL"
    assert "the board has 8 encoder inputs" in out.out and "fix board.encoder_inputs" in out.out


def test_a_board_left_expired_is_cleared_and_passes(fake, tmp_path, capsys):
    fake.board_state("q8_usb", "0").expired = True
    rc, items, out = check(capsys, rig_file(tmp_path))
    assert rc == 0, out.out
    assert "it had been left expired and was cleared" in out.out


def test_a_watchdog_that_never_expires_fails(fake, tmp_path, capsys, monkeypatch):
    import quanser.hardware.hil as hil

    monkeypatch.setattr(hil.HIL, "_expire", lambda self: None)   # a broken watchdog
    rc, items, out = check(capsys, rig_file(tmp_path))
    assert rc == 1 and items["watchdog left to expire"] == "FAIL"
    assert "still not expired after 150 ms (timeout 50 ms)" in out.out
    assert "watchdog cleared" not in items


def test_a_start_up_the_board_refuses_fails_and_leaves_it_safe(fake, tmp_path, capsys):
    fake.failures["watchdog_start"] = 614
    rc, items, out = check(capsys, rig_file(tmp_path))
    assert rc == 1 and list(items) == ["start-up", "shutdown"]
    assert items["start-up"] == "FAIL" and "watchdog_start failed" in out.out
    assert "(Quanser error 614)" in out.out and not fake.last_card.is_valid()


def test_bad_arguments_exit_2(fake, tmp_path, capsys):
    assert main(["rig", "check", "--config", str(tmp_path / "none.toml")]) == 2
    assert "rig file not found" in capsys.readouterr().err
    assert main(["rig", "check", "--config", rig_file(tmp_path), "--expect", "pitch:up"]) == 2
    assert "expected AXIS:MOTION" in capsys.readouterr().err
    assert main(["rig"]) == 2
    assert fake.cards == []


@pytest.mark.parametrize("setup, words", [
    (lambda f: setattr(f, "task_stops_at", 0.7), "task_read_encoder read 0 samples"),
    (lambda f: f.failures.update(task_stop=105), "shutdown failed: task_stop"),
])
def test_board_faults_exit_nonzero_from_heli_run(tmp_path, capsys, setup, words):
    fake = use_fake_quanser()
    setup(fake)
    out = tmp_path / "q.csv"
    rc = main(["run", "--rig", "quanser", "--scenario", "elevation", "--config", str(EXAMPLE),
               "--duration", "0.5", "--yes", "--quiet", "--out", str(out)])
    printed = capsys.readouterr().out
    assert rc == 1 and words in printed and out.exists()
    assert fake.last_card.motor_voltages == (0.0, 0.0) and not fake.last_card.is_valid()


def test_a_board_that_does_not_report_its_channels_is_skipped_not_failed(fake, tmp_path,
                                                                          capsys):
    fake.failures["get_integer_property"] = 675     # HIL_GET_INTEGER_PROPERTY_NOT_SUPPORTED
    rc, items, out = check(capsys, rig_file(tmp_path))
    assert rc == 0 and items["channel counts"] == "SKIP"
    assert "the board does not report them" in out.out and "(Quanser error 675)" in out.out
