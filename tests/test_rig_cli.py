"""heli run / plot / replay, and the rig loop's promise never to import SymPy."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from figure_check import assert_png_is_figure  # noqa: E402
from rig_support import FAKE_PATH, use_fake_quanser  # noqa: E402

from heli_lib.cli import main  # noqa: E402
from heli_lib.runlog import read_run  # noqa: E402

EXAMPLE = str(Path(__file__).resolve().parents[1] / "heli_lib" / "rig" / "q8_usb_example.toml")


def test_run_plot_replay_on_the_sim_rig(tmp_path, capsys):
    out = tmp_path / "run.csv"
    rc = main(["run", "--rig", "sim", "--scenario", "elevation", "--duration", "1",
               "--speedup", "inf", "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert "complete after" in captured.out and "deadline misses" in captured.out
    # the status line (not a terminal here: one line per simulated second)
    status = [ln for ln in captured.err.splitlines() if ln.startswith("t ")]
    assert len(status) >= 10 and "e_elev" in status[0] and "misses" in status[0]
    cols, meta = read_run(out)
    assert meta["status"] == "complete" and meta["kind"] == "rig-sim"
    assert meta["scenario"] == "elevation" and meta["trajectory"]["preset_duration"] == 1.0
    assert meta["rows"] == len(cols["t"]) == round(meta["trajectory"]["duration"] * 1000)
    assert {"compute_us", "deadline_misses", "phase", "F_b_cmd"} <= set(cols)

    assert main(["plot", str(out)]) == 0
    from heli_lib.plots import plot_log
    from heli_lib.rig.experiment import replay

    assert_png_is_figure(tmp_path / "run.png", plot_log(out))
    assert main(["replay", str(out)]) == 0
    printed = capsys.readouterr().out
    assert_png_is_figure(tmp_path / "run-replay.png", replay(out).plot())
    # model and simulated measurement differ only by encoder steps and noise
    d = [float(x) for x in printed.split("elevation ")[1].split(" deg")[0].split()]
    assert d[0] < 0.5


def test_run_refuses_bad_arguments_and_configuration(tmp_path, capsys):
    fake = use_fake_quanser()
    assert main(["run", "--scenario", "travel", "--out", str(tmp_path / "x.txt")]) == 2
    assert "expected a file name ending in .csv" in capsys.readouterr().err
    bad = tmp_path / "rig.toml"
    bad.write_text(Path(EXAMPLE).read_text().replace('type = "q8_usb"', 'type = "q3_usb"'))
    assert main(["run", "--rig", "quanser", "--scenario", "travel", "--config", str(bad),
                 "--yes", "--out", str(tmp_path / "r.csv")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: board.type: unknown board 'q3_usb'" in err
    assert fake.cards == [] and not (tmp_path / "r.csv").exists()


def test_real_motors_need_confirmation(tmp_path, capsys, monkeypatch):
    fake = use_fake_quanser()
    monkeypatch.setattr(sys, "stdin", open("/dev/null"))
    rc = main(["run", "--rig", "quanser", "--scenario", "travel", "--config", EXAMPLE,
               "--out", str(tmp_path / "r.csv")])
    assert rc == 1 and "pass --yes" in capsys.readouterr().err
    assert fake.cards == []            # the board was never opened


def test_run_on_the_quanser_fake_with_yes(tmp_path, capsys):
    fake = use_fake_quanser()
    out = tmp_path / "q.csv"
    rc = main(["run", "--rig", "quanser", "--scenario", "elevation", "--config", EXAMPLE,
               "--duration", "0.5", "--yes", "--quiet", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    cols, meta = read_run(out)
    assert meta["kind"] == "rig-quanser" and meta["rig"]["board"] == "q8_usb"
    assert meta["rig_config"]["motors"]["amplifier_gain"] == 3.0
    card = fake.last_card
    assert card.analog_writes[-1][2] == (0.0, 0.0) and not card.is_valid()
    # the DAC saw motor volts / 3
    dac_b = np.array([w[2][0] for w in card.analog_writes[1:]])
    assert np.abs(dac_b).max() <= 8.0 and np.abs(dac_b).max() * 3 == pytest.approx(
        np.abs(cols["V_b"]).max(), rel=1e-9)


@pytest.mark.parametrize("kind", ["sim", "quanser"])
def test_the_rig_loop_never_imports_sympy(tmp_path, kind):
    code = f"""
import math, sys
sys.path.insert(0, {FAKE_PATH!r})
from heli_lib.rig import connect
from heli_lib.rig.experiment import run_experiment
kw = {{"speedup": math.inf}} if {kind!r} == "sim" else {{"config": {EXAMPLE!r}}}
res, path = run_experiment(connect({kind!r}, **kw), "travel", duration=0.2,
                           out={str(tmp_path / 'r.csv')!r}, takeoff_time=5.0, landing_time=5.0)
assert res.status == "complete", res.traceback or res.reason
print(sorted(m for m in sys.modules if m.split(".")[0] == "sympy"))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
