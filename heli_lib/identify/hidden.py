"""Simulated rigs whose parameters the estimator does not know: the identification's test bed.

:func:`hidden_rig` perturbs a parameter set part by part, as real rigs differ from the
shipped defaults: every part's mass off by 5-10 % (random sign, each part its own, the two
motors too), every part's centre of mass (motors excepted: the geometry fixes them)
shifted by up to 5 mm per axis, K_f off by 10 %, each friction coefficient scaled by 0.5
to 2 (log-uniform). Lateral shifts of the body's parts and unequal motors give y3 ≠ 0
(a4 = g m3 y3), as on real rigs. :func:`hidden_rest_offset` draws the rig's rest angle:
its table lies up to 3° from where the rig file says
(:class:`heli_lib.rig.sim_rig.SimRig`'s ``rest_offset``).

Only what physics and the safety rules demand is kept; other draws are redrawn:

- the body rests on its table with the motors off (gravity presses it down there): a
  rig whose counterweight lifts the body is not a rig one flies;
- the hover voltage per motor, anywhere from the table up to the top of the experiments'
  envelope (-25°), passes the supervisor's pre-flight rule: at most ``hover_margin``
  (0.8) of the voltage limit.

The start controller need not fly these rigs: the bootstrap
(:mod:`heli_lib.identify.bootstrap`) takes off with model-free loops and fits the gravity
first.

>>> from heli_lib import Parameters
>>> p = hidden_rig(1)
>>> d = Parameters.default()
>>> bool(0.05 <= abs(p.parts[1][0].mass / d.parts[1][0].mass - 1) <= 0.10)
True
>>> round(abs(p.actuator.K_f / d.actuator.K_f - 1), 3)
0.1
>>> bool(abs(math.degrees(hidden_rest_offset(1))) <= 3.0)
True
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ["hidden_rig", "hidden_rest_offset", "recovery_errors", "rests_on_table",
           "hover_voltage_max"]

#: Elevations (deg) over which a hidden rig's hover voltage must pass the pre-flight rule:
#: the top of the experiments' envelope down to the table.
HOVER_CHECK_DEG = (-25.0, 27.5)


def hidden_rig(seed: int, base=None, mass=(0.05, 0.10), com_m: float = 0.005,
               K_f: float = 0.10, friction=(0.5, 2.0), equal_motors: bool = False,
               config=None):
    """A perturbed copy of ``base`` (default: the defaults); reproducible by ``seed``.

    ``equal_motors=True`` changes both motors' masses by one factor (a body on its pitch
    axis but for the centres of mass). ``config``: the rig file whose table, voltage limit
    and pre-flight rule the rig must satisfy (default: the shipped example).
    """
    from ..params import Parameters
    from ..rig.config import RigConfig

    base = Parameters.default() if base is None else base
    cfg = RigConfig.example() if config is None else config
    rng = np.random.default_rng(seed)
    allowed = cfg.supervisor.hover_margin * cfg.motors.voltage_limit
    for _ in range(100):
        p = _draw(base, rng, mass, com_m, K_f, friction, equal_motors, seed)
        if rests_on_table(p, float(cfg.rest_angles[1])) and hover_voltage_max(p) <= allowed:
            return p
    raise RuntimeError(f"hidden_rig({seed}): no rig that rests on its table and hovers within "
                       f"{allowed:g} V per motor in 100 draws")


def hidden_rest_offset(seed: int, max_deg: float = 3.0) -> float:
    """The rest-angle error of hidden rig ``seed`` (rad, uniform within ``±max_deg``): its
    table lies this much lower (q2 larger) than the rig file says."""
    rng = np.random.default_rng([seed, 7])     # its own stream: hidden_rig(seed) unchanged
    return math.radians(float(rng.uniform(-max_deg, max_deg)))


def rests_on_table(p, rest_elevation: float) -> bool:
    """With the motors off, gravity presses the body onto its table (q2'' > 0 there)."""
    from ..sim.plant import FullPlant

    V = FullPlant(p, friction=False).hover_voltages((0.0, rest_elevation, 0.0))
    return sum(V) > 0.0


def hover_voltage_max(p, elevations_deg=HOVER_CHECK_DEG) -> float:
    """The largest hover voltage per motor over ``elevations_deg`` (a grid between them;
    :func:`heli_lib.rig.supervisor.hover_voltages_along`)."""
    from ..rig.supervisor import hover_voltages_along

    return float(hover_voltages_along(p, np.radians(np.linspace(*elevations_deg, 8))).max())


def _draw(base, rng, mass, com_m, K_f, friction, equal_motors, seed):
    from ..params import Parameters
    from ..params.writer import to_dict

    d = to_dict(base)
    motor = 1 + rng.choice((-1, 1)) * rng.uniform(*mass)
    for i in (1, 2, 3):
        for part in d[f"body{i}"]:
            if part.get("role") and equal_motors:
                part["mass"] *= motor
            else:   # each part its own factor, the motors too
                part["mass"] *= 1 + rng.choice((-1, 1)) * rng.uniform(*mass)
            if not part.get("role"):
                part["position"] = (np.array(part["position"])
                                    + rng.uniform(-com_m, com_m, 3)).tolist()
    d["actuator"]["K_f"] *= 1 + rng.choice((-1, 1)) * K_f
    lo, hi = np.log(friction[0]), np.log(friction[1])
    for k in ("viscous", "coulomb"):
        d["friction"][k] = (np.array(d["friction"][k]) * np.exp(rng.uniform(lo, hi, 3))).tolist()
    p = Parameters.from_dict(d, source=f"hidden rig {seed}")
    return dataclasses.replace(p, lumped=None)


#: Scale-free coefficients of (27) in volts (:func:`heli_lib.symbolic.identify.controller_ratios`),
#: as (numerator, denominator) of the coordinates of :mod:`heli_lib.identify.model`.
RATIOS = {"Kf_ax/d11": ("Kf_ax", "d11"), "Kf_ax/d22": ("Kf_ax", "d22"),
          "Kf_ay/d33": ("Kf_ay", "d33"), "a1/d22": ("a1", "d22"), "a2/d22": ("a2", "d22"),
          "a3/d22": ("a3", "d22"), "a3/d33": ("a3", "d33")}
#: a4 / d22 and a4 / d33 vanish on a symmetric rig: judged against a3's ratio instead.
OFF_AXIS = {"a4/d22": ("a4", "d22", "a3/d22"), "a4/d33": ("a4", "d33", "a3/d33")}


def recovery_errors(identified, true) -> dict[str, float]:
    """Relative errors of what the controller uses, and of friction, free of the scale.

    ``identified``, ``true``: Parameters (the first with ``[lumped]``). The ratios of
    :data:`RATIOS` are compared directly; a4's (zero on a symmetric rig) relative to a3's;
    friction (torques, so in the identified file's scale) after undoing the scale
    K_f a_x(identified) / K_f a_x(true).
    """
    from .model import Coordinates

    c = Coordinates()
    t = c.phi(true)
    lu = identified.lumped
    K_f = identified.actuator.K_f
    e = {"d11": lu.d11, "d22": lu.d22, "d33": lu.d33, "a1": lu.a1, "a2": lu.a2, "a3": lu.a3,
         "a4": lu.a4, "Kf_ax": K_f * lu.a_x, "Kf_ay": K_f * lu.a_y}
    out = {}
    for name, (n, d) in RATIOS.items():
        rt = t[n] / t[d]
        out[name] = (e[n] / e[d] - rt) / abs(rt)
    for name, (n, d, ref) in OFF_AXIS.items():
        rn, rd = RATIOS[ref]
        out[name] = (e[n] / e[d] - t[n] / t[d]) / abs(t[rn] / t[rd])
    scale = e["Kf_ax"] / t["Kf_ax"]
    fr = identified.friction
    for i in range(3):
        out[f"b{i + 1}"] = fr.viscous[i] / (scale * t[f"b{i + 1}"]) - 1
        out[f"c{i + 1}"] = fr.coulomb[i] / (scale * t[f"c{i + 1}"]) - 1
    return out
