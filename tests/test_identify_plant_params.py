"""--plant-params: the simulated plant has its own parameters, the controller keeps --params."""
from __future__ import annotations

from importlib import resources

import numpy as np

from heli_lib import Parameters
from heli_lib.cli import main
from heli_lib.runlog import read_run


def _heavier_counterweight(tmp_path):
    text = resources.files("heli_lib.params").joinpath("default.toml").read_text()
    assert 'mass = 1.87' in text
    path = tmp_path / "true.toml"
    path.write_text(text.replace("mass = 1.87", "mass = 1.89"))
    return path


def test_heli_sim_plant_params_change_the_plant_not_the_controller(tmp_path, capsys):
    true = _heavier_counterweight(tmp_path)
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    base = ["sim", "--scenario", "elevation", "--duration", "1.5", "--no-plot", "--quiet"]
    assert main(base + ["--out", str(a)]) == 0
    assert main(base + ["--out", str(b), "--plant-params", str(true)]) == 0
    ca, ma = read_run(a)
    cb, mb = read_run(b)
    m2 = Parameters.default().bodies[1].mass
    # the controller's parameters are the defaults in both runs, the plant's only in the first
    assert ma["parameters"]["values"]["m2"] == mb["parameters"]["values"]["m2"] == m2
    assert "plant_parameters" not in ma
    assert mb["plant_parameters"]["values"]["m2"] > m2 + 0.019
    # the default plant stays in hover; the heavier counterweight lifts the body (q2 < 0
    # is up) before the integrator of (28) catches up
    assert np.max(np.abs(ca["q2"])) < 1e-6
    assert np.min(cb["q2"]) < -1e-3 and np.max(cb["q2"]) < 1e-6


def test_heli_run_sim_plant_params_and_refusal_on_the_lab_rig(tmp_path, capsys):
    true = _heavier_counterweight(tmp_path)
    out = tmp_path / "run.csv"
    rc = main(["run", "--rig", "sim", "--scenario", "elevation", "--duration", "0.5",
               "--speedup", "inf", "--quiet", "--plant-params", str(true), "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    _, meta = read_run(out)
    assert meta["parameters"]["values"]["m2"] == Parameters.default().bodies[1].mass
    plant = meta["rig"]["plant_parameters"]["values"]["m2"]
    assert abs(plant - meta["parameters"]["values"]["m2"] - 0.02) < 1e-9
    out2 = tmp_path / "q.csv"
    assert main(["run", "--rig", "quanser", "--scenario", "elevation", "--yes",
                 "--plant-params", str(true), "--out", str(out2)]) == 2
    assert "--plant-params is for --rig sim only" in capsys.readouterr().err
    assert not out2.exists()
