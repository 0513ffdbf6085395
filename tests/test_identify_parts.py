"""Pieces of identification checked against something independent."""
from __future__ import annotations

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.cli import main
from heli_lib.identify.experiments import Multisine
from heli_lib.identify.model import Coordinates, theta_of
from heli_lib.identify.output_error import Windows, simulate_windows
from heli_lib.sim.plant import FullPlant


def test_multisine_derivatives_are_those_of_its_values():
    m = Multisine((0.03, 0.02), (0.3, 0.7), (0.1, -1.0), t0=1.0, t1=9.0, ramp=2.0)
    t = np.linspace(0.5, 9.5, 2001)
    y = m.evaluate(t, 3)
    dt = t[1] - t[0]
    for n in range(3):
        fd = np.gradient(y[n], dt)
        assert np.allclose(fd[2:-2], y[n + 1][2:-2], atol=2e-3 * np.abs(y[n + 1]).max())
    # and it starts and ends at rest, every derivative
    ends = m.evaluate(np.array([0.0, 1.0, 9.0, 10.0]), 4)
    assert np.abs(ends).max() < 1e-12


def test_output_error_simulator_equals_the_plant_simulator():
    """The model in θ, integrated by the windows' RK4, against FullPlant (no friction)."""
    p = Parameters.default()
    import dataclasses
    p = dataclasses.replace(p, friction=dataclasses.replace(
        p.friction, viscous=np.zeros(3), coulomb=np.zeros(3)))
    plant = FullPlant(p, friction=False, method="rk4")
    q0, v0 = (0.1, -0.2, 0.15), (0.3, 0.1, -0.2)
    V = (4.5, 3.8)
    plant.reset(q0, v0)
    steps = 500
    for _ in range(steps):
        plant.advance(V, 0.002)
    w = Windows(np.array(q0)[:, None], np.array(v0)[:, None],
                np.tile(np.array(V)[None, :, None], (steps, 1, 1)), np.zeros((1, 3, 1)),
                0.002, steps, np.zeros(1, int), np.zeros(1))
    sim = simulate_windows(w, theta_of(p)[:, None], v_eps=0.01)
    assert np.allclose(sim[-1, :, 0], plant.q, atol=1e-9)


def test_coordinates_are_a_change_of_basis_of_the_base_parameters():
    c = Coordinates()
    th = theta_of(Parameters.default())
    assert np.allclose(c.theta(c.W @ th), th)
    assert len(set(c.names)) == len(c.names) == th.size
    assert set(c.est).isdisjoint(c.gauge) and set(c.fixed).isdisjoint(c.est + c.gauge)


@pytest.mark.parametrize("opt, value", [("--plant-params", "x.toml"),
                                        ("--plant-rest-offset", "2.0")])
def test_identify_run_refuses_plant_params_on_the_lab_rig(tmp_path, capsys, opt, value):
    rc = main(["identify", "run", "--rig", "quanser", opt, value,
               "--out-dir", str(tmp_path / "logs"), "--yes"])
    assert rc == 2
    assert f"{opt} is for --rig sim only" in capsys.readouterr().err
    assert not (tmp_path / "logs").exists()


def test_identify_run_refuses_a_rest_offset_beyond_ten_degrees(tmp_path, capsys):
    rc = main(["identify", "run", "--plant-rest-offset", "12", "--out-dir", str(tmp_path / "l")])
    assert rc == 2 and "must be within ±10 deg" in capsys.readouterr().err
    assert not (tmp_path / "l").exists()


@pytest.mark.parametrize("args, msg", [
    (["--out", "x.txt"], "expected a .toml file name"),
])
def test_identify_fit_bad_arguments(tmp_path, capsys, args, msg):
    rc = main(["identify", "fit", str(tmp_path), *args])
    assert rc == 2 and msg in capsys.readouterr().err
