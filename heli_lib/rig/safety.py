"""The safety layer between controller and motors.

Every sample the loop asks :class:`Safety` to

- check the measurement: finite angles, no encoder jump (an angle step no motion can make in
  one sample), elevation and pitch inside the envelope of the rig file, angular rates below
  ``max_rate``;
- limit the command: finite voltages (a NaN or infinite thrust is a fault, never a number
  sent to a DAC), at most ``voltage_limit`` in magnitude, changed by at most
  ``slew_rate * dt`` per sample (this also softens take-off and landing).

A violated check raises :class:`SafetyFault`; the loop then writes 0 V at once, shuts the rig
down and records ``fault.reason``. :func:`startup_check` runs before the motors may spin: the
body must lie still at its rest angles with plausible encoder readings.

Examples
--------
>>> from heli_lib.rig.config import RigConfig
>>> cfg = RigConfig.example()
>>> s = Safety(cfg, dt=1e-3)
>>> s.limit(5.0, 5.0)              # slew limit: 100 V/s allows 0.1 V in the first sample
(0.1, 0.1)
>>> s.check_measurement(cfg.rest_angles)
>>> s.check_measurement(cfg.rest_angles + [0.0, 0.0, 0.3])
Traceback (most recent call last):
...
heli_lib.rig.safety.SafetyFault: encoder jump: pitch moved 17.19 deg in one sample (limit 5.00 deg)
"""
from __future__ import annotations

import math

import numpy as np

from ..actuator import SLEW, VOLTAGE
from .config import AXES, RigConfig

__all__ = ["Safety", "SafetyFault", "startup_check"]


class SafetyFault(RuntimeError):
    """A safety check failed; ``kind`` is a short tag, ``reason`` the full text.

    ``land``: the loop lands softly (the supervisor's faults of a body in the air) instead
    of writing 0 V at once (every other fault).
    """

    def __init__(self, kind: str, reason: str, land: bool = False):
        super().__init__(reason)
        self.kind = kind
        self.reason = reason
        self.land = bool(land)


class Safety:
    """Checks and limits of one run (see the module docstring).

    Parameters
    ----------
    config : RigConfig
        Limits (``config.safety``; the voltage limit ``config.motors.voltage_limit``).
    dt : float
        Sample time, s (for the slew limit).
    actuator : Actuator, optional
        Whose voltage limit applies (on a rig the rig file's, :meth:`Actuator.on_rig`).
    """

    def __init__(self, config: RigConfig, dt: float, actuator=None):
        s = config.safety
        self.config = config
        self.dt = float(dt)
        self.v_limit = float(config.motors.voltage_limit if actuator is None
                             else actuator.voltage_limit)
        self.dv = float(s.slew_rate) * self.dt
        self.q2_lo, self.q2_hi = s.elevation_min, s.elevation_max
        self.q3_lim = s.pitch_limit
        self.max_rate = s.max_rate
        self.max_jump = s.max_jump
        self.last_q: tuple[float, float, float] | None = None
        self.last_v = (0.0, 0.0)

    def reset(self) -> None:
        """Forget the previous sample and voltages (start of a run)."""
        self.last_q = None
        self.last_v = (0.0, 0.0)

    def check_measurement(self, q) -> None:
        """Finite angles, no jump since the last sample, inside the envelope."""
        q1, q2, q3 = float(q[0]), float(q[1]), float(q[2])
        if not (math.isfinite(q1) and math.isfinite(q2) and math.isfinite(q3)):
            raise SafetyFault("nonfinite", f"non-finite angle measured: q = {[q1, q2, q3]}")
        last = self.last_q
        self.last_q = (q1, q2, q3)
        if last is not None:
            for axis, new, old in zip(AXES, (q1, q2, q3), last):
                if abs(new - old) > self.max_jump:
                    raise SafetyFault("encoder_jump", f"encoder jump: {axis} moved "
                                      f"{math.degrees(abs(new - old)):.2f} deg in one sample "
                                      f"(limit {math.degrees(self.max_jump):.2f} deg)")
        if not self.q2_lo <= q2 <= self.q2_hi:
            raise SafetyFault("envelope", f"elevation q2 = {math.degrees(q2):.2f} deg left the "
                              f"envelope [{math.degrees(self.q2_lo):.1f}, "
                              f"{math.degrees(self.q2_hi):.1f}] deg")
        if abs(q3) > self.q3_lim:
            raise SafetyFault("envelope", f"pitch q3 = {math.degrees(q3):.2f} deg left the "
                              f"envelope +-{math.degrees(self.q3_lim):.1f} deg")

    def check_rates(self, dq) -> None:
        """Estimated angular rates finite and below ``max_rate``."""
        for axis, w in zip(AXES, dq):
            w = float(w)
            if not math.isfinite(w):
                raise SafetyFault("nonfinite", f"non-finite {axis} rate estimated: {w}")
            if abs(w) > self.max_rate:
                raise SafetyFault("rate", f"{axis} rate {math.degrees(w):.1f} deg/s exceeds "
                                  f"{math.degrees(self.max_rate):.1f} deg/s")

    def limit(self, v_b: float, v_f: float) -> tuple[float, float]:
        """The voltages to apply: finite, within ``voltage_limit``, slew-rate limited."""
        return self.limit_bits(v_b, v_f)[:2]

    def limit_bits(self, v_b: float, v_f: float) -> tuple[float, float, int]:
        """:meth:`limit` and the bits (:data:`heli_lib.actuator.VOLTAGE`, ``SLEW``) of
        what limited the voltages."""
        v_b, v_f = float(v_b), float(v_f)
        if not (math.isfinite(v_b) and math.isfinite(v_f)):
            raise SafetyFault("nonfinite", f"non-finite motor command: V_b = {v_b}, V_f = {v_f}")
        lim, dv = self.v_limit, self.dv
        (lb, lf), bits = self.last_v, 0
        if v_b > lim or v_b < -lim or v_f > lim or v_f < -lim:
            bits = VOLTAGE
            v_b = min(max(v_b, -lim), lim)
            v_f = min(max(v_f, -lim), lim)
        if v_b > lb + dv or v_b < lb - dv or v_f > lf + dv or v_f < lf - dv:
            bits |= SLEW
            v_b = min(max(v_b, lb - dv), lb + dv)
            v_f = min(max(v_f, lf - dv), lf + dv)
        self.last_v = (v_b, v_f)
        return v_b, v_f, bits


def startup_check(rig, safety: Safety, samples: int = 100) -> dict:
    """Before the motors spin: the body lies still at rest and the encoders are sane.

    Reads ``samples`` samples with 0 V applied. Fails (:class:`SafetyFault`) when an angle is
    non-finite, farther than ``rest_tolerance`` from the rest angles of the rig file, or
    moves by more than the tolerance during the check (someone holds or pushes the body,
    or an encoder is loose or miswired). Returns what it saw, for the log.
    """
    cfg = safety.config
    rest = cfg.rest_angles
    tol = cfg.safety.rest_tolerance
    qs = []
    for _ in range(samples):
        _, q = rig.read()
        rig.write(0.0, 0.0)
        q = np.asarray(q, dtype=float)
        if not np.isfinite(q).all():
            raise SafetyFault("startup", f"start-up: non-finite encoder reading {q.tolist()}")
        qs.append(q)
    qs = np.array(qs)
    dev = np.abs(qs - rest).max(axis=0)
    span = qs.max(axis=0) - qs.min(axis=0)
    for i, axis in enumerate(AXES):
        if dev[i] > tol:
            raise SafetyFault("startup", f"start-up: {axis} reads {math.degrees(qs[-1, i]):.2f} "
                              f"deg, {math.degrees(dev[i]):.2f} deg from its rest angle "
                              f"{math.degrees(rest[i]):.2f} deg (tolerance "
                              f"{math.degrees(tol):.2f} deg): is the body at rest and the "
                              "encoder wired and signed as the rig file says?")
        if span[i] > tol / 2:
            raise SafetyFault("startup", f"start-up: {axis} moved {math.degrees(span[i]):.2f} deg "
                              "while the motors were off: the body must lie still")
    safety.last_q = tuple(float(x) for x in qs[-1])
    return {"samples": samples, "max_deviation_deg": np.degrees(dev).tolist(),
            "span_deg": np.degrees(span).tolist()}
