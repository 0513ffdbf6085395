"""Parameters: the shipped defaults, composition by parts, and clear errors for bad files."""
import tomllib
from importlib import resources

import numpy as np
import pytest

from heli_lib import ParameterError, Parameters
from heli_lib.params import PARAM_NAMES


def default_text():
    return resources.files("heli_lib.params").joinpath("default.toml").read_text()


def test_defaults_match_the_specification():
    p = Parameters.default()
    assert p.bodies[2].mass == pytest.approx(1.15)          # Quanser m_h
    assert p.bodies[1].mass == pytest.approx(1.87 + 0.40 + 0.25)
    assert (p.a_h, p.a_x3, p.a_y4, p.actuator.K_f) == (0.5, 0.66, 0.178, 0.1188)
    assert np.allclose(p.friction.static, 1.5 * np.array([0.02, 0.02, 0.002]))
    assert len(p.vector()) == len(PARAM_NAMES)


def test_parallel_axis_composition_against_a_direct_sum():
    p = Parameters.default()
    parts = p.parts[2]
    m = sum(x.mass for x in parts)
    com = sum(x.mass * x.position for x in parts) / m
    assert np.allclose(p.bodies[2].com, com)
    # inertia about the common centre from the point-mass formula sum m (|r|^2 I - r r^T)
    direct = sum(x.inertia + x.mass * ((x.position - com) @ (x.position - com) * np.eye(3)
                                       - np.outer(x.position - com, x.position - com)) for x in parts)
    assert np.allclose(p.bodies[2].inertia, direct)
    # cylinder formula of the counterweight: m r^2 / 2 about its axis
    cw = p.parts[1][0]
    assert cw.inertia[0, 0] == pytest.approx(1.87 * 0.04**2 / 2)


def test_from_toml_round_trip(tmp_path):
    f = tmp_path / "rig.toml"
    f.write_text(default_text())
    assert np.allclose(Parameters.from_toml(f).vector(), Parameters.default().vector())


def write(tmp_path, text):
    f = tmp_path / "rig.toml"
    f.write_text(text)
    return f


@pytest.mark.parametrize("edit, match", [
    (lambda t: t.replace("a_h = 0.50", ""), r"geometry\.a_h: missing key"),
    (lambda t: t.replace("a_h = 0.50", "a_h = 0.50\nb_h = 1.0"), r"geometry\.b_h: unknown key"),
    (lambda t: t.replace("a_x3 = 0.66", 'a_x3 = "long"'), r"geometry\.a_x3: expected a number"),
    (lambda t: t.replace("a_x3 = 0.66", "a_x3 = -0.66"), r"geometry\.a_x3: must be positive"),
    (lambda t: t.replace("a_z3 = 0.02", "a_z3 = -0.02"), r"geometry\.a_z3: length must not be negative"),
    (lambda t: t.replace("mass = 1.87", "mass = -1.87"), r"body2\[0\] \(counterweight\)\.mass: mass must be positive"),
    (lambda t: t.replace("inertia = [3e-3, 3e-3, 4e-3]", "inertia = [[3e-3, 1e-3, 0], [0, 3e-3, 0], [0, 0, 4e-3]]"),
     r"body1\[0\] \(yoke\)\.inertia: inertia not symmetric"),
    (lambda t: t.replace("inertia = [3e-3, 3e-3, 4e-3]", "inertia = [3e-3, -3e-3, 4e-3]"),
     r"yoke\)\.inertia: inertia not positive definite"),
    (lambda t: t.replace("position = [-0.66, 0.178, 0.0]", "position = [-0.60, 0.178, 0.0]"),
     r"front motor with propeller\)\.position: motor positions inconsistent"),
    (lambda t: t.replace('role = "back_motor"\n', ""), r"body3: expected exactly one part with role = 'back_motor'"),
    (lambda t: t.replace("radius = 0.03", "radius = 0.0"), r"shape\.radius: length must be positive"),
    (lambda t: t.replace("static_ratio = 1.5", "static_ratio = 0.5"), r"friction\.static_ratio"),
    (lambda t: t.replace("[environment]", "[environmnet]"), r"environmnet: unknown section"),
    (lambda t: t + "\n[[body4]]\nname='x'\n", r"body4: unknown section"),
])
def test_bad_files_name_the_file_key_and_problem(tmp_path, edit, match):
    f = write(tmp_path, edit(default_text()))
    with pytest.raises(ParameterError, match=match) as err:
        Parameters.from_toml(f)
    assert str(f) in str(err.value)


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(ParameterError, match="file not found"):
        Parameters.from_toml(tmp_path / "nope.toml")
    with pytest.raises(ParameterError, match="not valid TOML"):
        Parameters.from_toml(write(tmp_path, "a = = 1"))


def test_default_file_parses_as_plain_toml():
    data = tomllib.loads(default_text())
    assert {"geometry", "body1", "body2", "body3"} <= set(data)
