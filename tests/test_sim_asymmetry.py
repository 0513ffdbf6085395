"""The full plant (true D(q), original forces, stick-slip friction, encoders, 1 ms) on rigs
that are not the paper's: a lateral centre of mass, and 1.8 times the default friction."""
import dataclasses
import math

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.control.compensation import FrictionCompensation
from heli_lib.sim.scenarios import make_scenario

LIMITS_DEG = {"travel": 2.0, "elevation": 0.5}
P = Parameters.default()


def shifted(params, dy):
    b1, b2, b3 = params.bodies
    return params.replace(bodies=(b1, b2, dataclasses.replace(b3, com=b3.com + np.array([0.0, dy, 0.0]))))


def scaled_friction(params, k):
    f = params.friction
    return params.replace(friction=dataclasses.replace(f, viscous=k * f.viscous, coulomb=k * f.coulomb))


@pytest.mark.parametrize("name", ["travel", "elevation"])
def test_lateral_centre_of_mass_flies_the_presets_exactly_modelled(name):
    rig = shifted(P, 0.005)
    scn = make_scenario(name, params=rig)
    assert scn.controller.extended and scn.controller.coefficients.a4 > 0.05   # g m3 y3, N m
    res = scn.run()
    e_travel, e_elev = res.max_errors_deg()
    print(f"\ny3 = 5 mm, {name}: max error travel {e_travel:.4f} deg, elevation {e_elev:.4f} deg")
    assert e_travel < LIMITS_DEG["travel"] and e_elev < LIMITS_DEG["elevation"]
    assert np.ptp(res.q_ref, axis=1).max() > math.radians(14.9)
    # without thrust difference the body would hang at atan(a4 / a3) = 21 deg in pitch; the
    # law holds it where the manoeuvre needs it (level throughout the elevation preset)
    c = scn.controller.coefficients
    hang = math.degrees(math.atan2(c.a4, c.a3))
    assert hang > 20 and np.degrees(np.abs(res.q[2])).max() < hang / 3
    if name == "elevation":
        assert np.degrees(np.abs(res.q[2])).max() < 0.1
        # the travel stays stuck by friction, as on the symmetric rig: the pitch torque of
        # the lateral centre of mass is cancelled, not left to the travel integrator
        assert np.all(res.q[0] == 0.0)
        approx = make_scenario(name, params=rig, approximate=True).run()
        e_approx = approx.max_errors_deg()[0]
        print(f"  approximate=True: travel drifts by {e_approx:.3f} deg")
        assert e_approx > 0.5


def test_friction_compensation_on_a_rig_with_more_friction():
    rig = scaled_friction(P, 1.8)
    plain = make_scenario("travel", params=rig).run().max_errors_deg()[0]
    comp = FrictionCompensation.from_parameters(rig)
    scn = make_scenario("travel", params=rig, friction_compensation=comp)
    res = scn.run()
    compensated = res.max_errors_deg()[0]
    print(f"\n1.8 x friction, travel preset: max travel error {plain:.3f} deg without, "
          f"{compensated:.3f} deg with friction compensation")
    assert compensated <= 0.96              # the nominal rig's error without compensation
    assert compensated < 0.5 * plain
    assert np.all(np.abs(res.V) <= 24.0)
    assert scn.meta()["controller"]["friction_compensation"]["joints"] == ["travel", "elevation", "pitch"]
