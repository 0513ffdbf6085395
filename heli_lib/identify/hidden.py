"""Simulated rigs whose parameters the estimator does not know: the identification's test bed.

:func:`hidden_rig` perturbs a parameter set part by part, as real rigs differ from the
shipped defaults: every part's mass off by 5-10 % (random sign), every part's centre of
mass (motors excepted: the geometry fixes them) shifted by up to 5 mm per axis, K_f off by
10 %, each friction coefficient scaled by 0.5 to 2 (log-uniform). Lateral shifts of the
body's parts give y3 ≠ 0, as on real rigs.

Two restrictions keep the rigs flyable by the start controller, which does not know them:

- the body must rest on the table with the motors off and need between 75 % and 133 %
  of the default hover voltage; other draws are discarded and redrawn. A rig whose counterweight
  lifts the body is not a rig one flies; on a much lighter one the start controller's
  take-off from the table, answering single encoder counts with a thrust it overestimates,
  drives the thrust to zero (the controller's singularity w = 0) before the integrator
  has learnt the hover; on a much heavier one it lifts too little and pitch runs off
  before the integrator catches up;
- with ``equal_motors=True`` (default) both motors' masses change by one factor. Unequal
  motors (5-10 % of 0.5 kg at ±0.178 m) move the body's centre of mass by about 10 mm
  sideways; the pitch torque g m3 y3 then needs several volts of thrust difference, which
  the default controller, not knowing it, does not give before pitch leaves its
  envelope during take-off.

>>> from heli_lib import Parameters
>>> p = hidden_rig(1)
>>> d = Parameters.default()
>>> bool(0.05 <= abs(p.parts[1][0].mass / d.parts[1][0].mass - 1) <= 0.10)
True
>>> round(abs(p.actuator.K_f / d.actuator.K_f - 1), 3)
0.1
"""
from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["hidden_rig", "recovery_errors", "MIN_HOVER_RATIO"]

#: Least hover voltage of a hidden rig relative to the start file's (the most is its inverse).
MIN_HOVER_RATIO = 0.75


def hidden_rig(seed: int, base=None, mass=(0.05, 0.10), com_m: float = 0.005,
               K_f: float = 0.10, friction=(0.5, 2.0), equal_motors: bool = True):
    """A perturbed copy of ``base`` (default: the defaults); reproducible by ``seed``."""
    from ..params import Parameters

    base = Parameters.default() if base is None else base
    rng = np.random.default_rng(seed)
    v0 = _hover_voltage(base)
    for _ in range(100):
        p = _draw(base, rng, mass, com_m, K_f, friction, equal_motors, seed)
        v = _hover_voltage(p)
        if MIN_HOVER_RATIO * v0 <= v <= v0 / MIN_HOVER_RATIO:
            return p
    raise RuntimeError(f"hidden_rig({seed}): no rig that rests on its table in 100 draws")


def _hover_voltage(p) -> float:
    from ..sim.plant import FullPlant

    return float(sum(FullPlant(p, friction=False).hover_voltages()))


def _draw(base, rng, mass, com_m, K_f, friction, equal_motors, seed):
    from ..params import Parameters
    from ..params.writer import to_dict

    d = to_dict(base)
    motor = 1 + rng.choice((-1, 1)) * rng.uniform(*mass)
    for i in (1, 2, 3):
        for part in d[f"body{i}"]:
            if part.get("role") and equal_motors:
                part["mass"] *= motor
            else:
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
