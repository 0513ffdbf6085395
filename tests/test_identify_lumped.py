"""An identified parameter file: [lumped] coefficients that the controller uses as given."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.control.coefficients import Coefficients
from heli_lib.control.controller import FlatnessController
from heli_lib.control.reference import travel_preset
from heli_lib.params import Lumped, ParameterError
from heli_lib.params.writer import to_dict, write_toml

P = Parameters.default()


def _lumped_of(p: Parameters, scale: float = 1.0) -> Lumped:
    c = Coefficients.from_parameters(p)
    return Lumped(scale * c.d11, scale * c.d22, scale * c.d33, scale * c.a1, scale * c.a2,
                  scale * c.a3, 0.0, c.a_x, c.a_y)


def test_lumped_section_round_trips_and_the_controller_uses_it_as_given(tmp_path):
    lumped = Lumped(1.1, 1.2, 0.04, -0.5, 0.2, 0.1, 0.0, 0.6, 0.17)
    path = tmp_path / "id.toml"
    write_toml(dataclasses.replace(P, lumped=lumped), path, header="identified\nsecond line")
    assert path.read_text().startswith("# identified\n# second line\n")
    q = Parameters.from_toml(path)
    assert q.lumped == lumped
    # the bodies stay the start file's, the controller's (27) is the file's [lumped]
    assert np.array_equal(q.vector(), P.vector())
    c = Coefficients.from_parameters(q)
    assert (c.d11, c.d22, c.d33, c.a1, c.a2, c.a3, c.a_x, c.a_y) == (
        1.1, 1.2, 0.04, -0.5, 0.2, 0.1, 0.6, 0.17)
    assert c != Coefficients.from_parameters(P)


def test_a_common_scale_of_the_lumped_values_and_K_f_changes_no_voltage():
    """What identification cannot see the controller does not need: the scale."""
    lam = 1.37
    base = dataclasses.replace(P, lumped=_lumped_of(P))
    scaled = dataclasses.replace(P, lumped=_lumped_of(P, lam),
                                 actuator=dataclasses.replace(P.actuator, K_f=lam * P.actuator.K_f))
    ref = travel_preset()
    rng = np.random.default_rng(0)
    for _ in range(5):
        t = float(rng.uniform(0, 60))
        q, dq = rng.uniform(-0.2, 0.2, 3), rng.uniform(-0.3, 0.3, 3)
        a, b = FlatnessController(base, ref), FlatnessController(scaled, ref)
        ca, cb = a.sample(t, q, dq), b.sample(t, q, dq)
        assert np.allclose((ca.V_b, ca.V_f), (cb.V_b, cb.V_f), rtol=1e-12)
        assert not np.allclose((ca.F_b, ca.F_f), (cb.F_b, cb.F_f))  # thrusts scale, volts do not


def test_bad_lumped_sections_are_refused():
    d = to_dict(P)
    d["lumped"] = {"d11": 1.0}
    with pytest.raises(ParameterError, match="lumped.d22: missing key"):
        Parameters.from_dict(d, "x.toml")
    d["lumped"] = _lumped_of(P).to_dict() | {"d33": -1.0}
    with pytest.raises(ParameterError, match="lumped.d33: must be positive"):
        Parameters.from_dict(d, "x.toml")
    d["lumped"] = _lumped_of(P).to_dict() | {"m3": 1.0}
    with pytest.raises(ParameterError, match="lumped.m3: unknown key"):
        Parameters.from_dict(d, "x.toml")
    d["lumped"] = _lumped_of(P).to_dict() | {"a4": 0.05, "a_dy": 0.002}
    q = Parameters.from_dict(d, "x.toml")
    c = Coefficients.from_parameters(q)               # an off-axis rig, carried exactly
    assert (c.a4, c.a_dy) == (0.05, 0.002) and not c.is_symmetric
    assert Coefficients.from_parameters(q, approximate=True).is_symmetric
