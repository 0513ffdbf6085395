"""The flight supervisor: before flight, the plan against the voltage limit; during flight,
a take-off that does not happen, a saturation that does not end, a tracking error too large.

(Not to be confused with the rig's own pre-flight check, :mod:`heli_lib.rig.preflight`,
``heli rig check``, which checks the board and the wiring with the amplifier disabled.)

The safety layer (:mod:`heli_lib.rig.safety`) guards each sample against what must never
happen (a NaN, an encoder jump, the envelope, a rate); the supervisor watches whether the
flight goes as planned. Its thresholds are the rig file's optional ``[supervisor]`` table
(:class:`~heli_lib.rig.config.SupervisorConfig`).

**Before flight** (:func:`check_plan`): the hover voltage, the voltage per motor that holds
the body still at each elevation of the plan (gravity balance of the full model with the
given parameters), must stay within ``hover_margin`` of the voltage limit all along the plan,
and the flat parametrization's voltages along the plan within the limit itself
(:func:`heli_lib.control.feasibility.check_reference`). An infeasible plan is refused with
the numbers, before the rig is touched.

**During flight** (:class:`Supervisor`, every sample):

==============  ==========================================================  ============
fault kind      when                                                        then
==============  ==========================================================  ============
``takeoff``     the plan's elevation has left the rest angle by             0 V at once
                ``liftoff_deg`` and the body's has not, ``liftoff_time_s``
                later ("did not take off", with voltage and elevation)
``saturation``  once airborne, the voltage limit holds for more than        soft landing
                ``saturation_time_s`` without a break
``tracking``    once airborne, a travel or elevation error beyond           soft landing
                ``travel_error_deg`` / ``elevation_error_deg``
==============  ==========================================================  ============

A body that never left the table lies on it: switching the motors off is the safe end. A
body in the air with the motors saturated or off its path is still controllable: cutting
the motors would drop it onto the table, so it lands softly. The controller is given a new
reference, :class:`LandingPath`: from the elevation and rate the body has down to rest 2°
above the table in ``soft_landing_time_s``, travel held where it is (a controller that
ignores the reference it is handed keeps flying its plan); then the voltages are ramped to
0 V in 1.5 s, as at the end of every plan (the controller's anti-windup sees the ramp).
During the plan's own ramp-down the supervisor is silent (the ramp takes the thrust away on
purpose). Every other fault (the safety layer's, a board error, the watchdog, an exception,
an overrun, Ctrl-C) cuts to 0 V
at once, during a soft landing too.

Examples
--------
>>> import math
>>> from heli_lib import Parameters
>>> from heli_lib.control.reference import elevation_preset
>>> from heli_lib.rig.config import RigConfig
>>> from heli_lib.rig.plan import FlightPlan
>>> cfg = RigConfig.example()
>>> plan = FlightPlan(elevation_preset(), cfg.rest_angles[1])
>>> act = Parameters.default().actuator.on_rig(cfg.motors)
>>> rep = check_plan(Parameters.default(), plan, act, cfg.supervisor)
>>> round(rep.hover_voltage, 2), round(math.degrees(rep.hover_elevation), 1)
(4.63, -15.0)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..actuator import VOLTAGE
from .plan import LAND_MARGIN, LAND_RAMPDOWN
from .config import SupervisorConfig
from .safety import SafetyFault

__all__ = ["Supervisor", "check_plan", "PlanError", "PlanReport", "LandingPath", "LAND_MARGIN",
           "LAND_RAMPDOWN", "hover_voltages_along"]


class PlanError(ValueError):
    """The plan cannot be flown with these parameters on this rig; the message says why."""


@dataclass(frozen=True)
class PlanReport:
    """What :func:`check_plan` found: the largest hover voltage along the plan and where."""

    hover_voltage: float          # V per motor, the larger of the two
    hover_elevation: float        # rad, where it is needed
    hover_time: float             # s into the plan
    max_voltage: float            # V, the flat parametrization's largest |V| along the plan
    voltage_limit: float
    hover_margin: float

    def to_dict(self) -> dict:
        return {"hover_voltage": self.hover_voltage,
                "hover_elevation_deg": math.degrees(self.hover_elevation),
                "hover_time": self.hover_time, "max_voltage": self.max_voltage,
                "voltage_limit": self.voltage_limit, "hover_margin": self.hover_margin}


def check_plan(params, plan, actuator, config: SupervisorConfig | None = None,
              dt: float = 0.05) -> PlanReport:
    """Check ``plan`` against ``actuator``'s voltage limit with ``params`` (see the module
    docstring); raises :class:`PlanError` naming the voltage needed, returns the
    :class:`PlanReport` otherwise.

    Parameters
    ----------
    params : Parameters
        The parameters the rig is believed to have (the controller's).
    plan : FlightPlan or Reference
        ``duration`` and ``evaluate_array(t, order)``.
    actuator : Actuator
        K_f and the voltage limit (on a rig: with the rig file's limits).
    config : SupervisorConfig, optional
        For ``hover_margin`` (default 0.8).
    dt : float
        Grid step along the plan, s.
    """
    from ..control.errors import InfeasibleReferenceError, SingularityError
    from ..control.feasibility import check_reference

    cfg = SupervisorConfig() if config is None else config
    vlim = actuator.voltage_limit
    where = f"parameters {getattr(params, 'source', '?')}"
    t = np.arange(0.0, plan.duration + 0.5 * dt, dt)
    q2 = np.asarray(plan.evaluate_array(t, 0))[1, 0]
    # hover at every distinct elevation of the plan (gravity balance, pitch level)
    levels, idx = np.unique(np.round(q2, 4), return_index=True)
    V = hover_voltages_along(params, q2[idx], actuator.K_f)
    j = int(np.argmax(V))
    k = int(idx[j])
    hover, q2_h, t_h = float(V[j]), float(q2[k]), float(t[k])
    allowed = cfg.hover_margin * vlim
    if not hover <= allowed:
        raise PlanError(
            f"plan check: the plan needs {hover:.1f} V per motor to hover at elevation "
            f"{math.degrees(q2_h):.1f} deg (t = {t_h:.1f} s) with the {where}, more than "
            f"{cfg.hover_margin:.0%} of the voltage limit {vlim:g} V ({allowed:.1f} V): the "
            "body is too heavy for the motors (or K_f too small); the rig was not started")
    try:
        rep = check_reference(params, plan, dt=dt, voltage_limit=vlim)
    except (InfeasibleReferenceError, SingularityError) as exc:
        raise PlanError(f"plan check: the plan is infeasible with the {where}: {exc}; "
                             "the rig was not started") from None
    return PlanReport(hover, q2_h, t_h, rep.max_abs_voltage, vlim, cfg.hover_margin)


class Supervisor:
    """The during-flight checks (see the module docstring).

    Parameters
    ----------
    config : SupervisorConfig
    rest_elevation : float
        q2 of the body lying on the table, rad.

    ``check(t, phase, q, ref, limited, V)`` is called every sample after the voltages were
    written; it raises :class:`~heli_lib.rig.safety.SafetyFault` with ``land = True`` for a
    soft landing, ``False`` for 0 V at once.
    """

    def __init__(self, config: SupervisorConfig, rest_elevation: float):
        self.config = config
        self.rest = float(rest_elevation)
        self.reset()

    def reset(self) -> None:
        self.airborne = False
        self.t_liftoff: float | None = None
        self._t_ref_left: float | None = None
        self._sat_since: float | None = None

    def check(self, t: float, phase: str, q, ref, limited: int, V) -> None:
        c = self.config
        q2 = q[1]
        if phase == "rampdown":
            return
        if not self.airborne:
            if abs(q2 - self.rest) > c.liftoff_angle:
                self.airborne, self.t_liftoff = True, t
                return
            if self._t_ref_left is None:
                if abs(ref[1] - self.rest) > c.liftoff_angle:
                    self._t_ref_left = t
                return
            if t - self._t_ref_left > c.liftoff_time:
                raise SafetyFault("takeoff", (
                    f"did not take off: the elevation is {math.degrees(q2):.2f} deg, within "
                    f"{math.degrees(c.liftoff_angle):g} deg of its rest {math.degrees(self.rest):.2f}"
                    f" deg, {c.liftoff_time:g} s after the plan's left it (t = "
                    f"{self._t_ref_left:.2f} s; now at {math.degrees(ref[1]):.2f} deg), with "
                    f"V_b = {V[0]:.2f} V, V_f = {V[1]:.2f} V: the motors cannot lift the body "
                    "(too heavy, K_f too small, a motor or the amplifier off?)"), land=False)
            return
        if limited & VOLTAGE:
            if self._sat_since is None:
                self._sat_since = t
            elif t - self._sat_since > c.saturation_time:
                raise SafetyFault("saturation", (
                    f"the voltage limit held for more than {c.saturation_time:g} s (since t = "
                    f"{self._sat_since:.2f} s; V_b = {V[0]:.2f} V, V_f = {V[1]:.2f} V, "
                    f"elevation {math.degrees(q2):.2f} deg): landing softly"), land=True)
        else:
            self._sat_since = None
        e1, e2 = q[0] - ref[0], q2 - ref[1]
        if abs(e1) > c.travel_error or abs(e2) > c.elevation_error:
            axis, e, lim = (("travel", e1, c.travel_error) if abs(e1) > c.travel_error
                            else ("elevation", e2, c.elevation_error))
            raise SafetyFault("tracking", (
                f"{axis} tracking error {math.degrees(e):+.2f} deg beyond the envelope "
                f"+-{math.degrees(lim):g} deg at t = {t:.2f} s: landing softly"), land=True)


def _basis(conditions0, conditions1) -> list[tuple[float, ...]]:
    """The degree-9 polynomial on [0, 1] with derivatives 0..4 given at s = 0 and s = 1,
    as the coefficients of itself and of its first four derivatives."""
    P = np.polynomial.polynomial.Polynomial
    rows, rhs = [], []
    for s, conds in ((0.0, conditions0), (1.0, conditions1)):
        for k, value in enumerate(conds):
            rows.append([P.basis(j).deriv(k)(s) if j >= k else 0.0 for j in range(10)])
            rhs.append(value)
    p = P(np.linalg.solve(np.array(rows), np.array(rhs)))
    return [tuple(float(c) for c in (p.deriv(k) if k else p).coef) for k in range(5)]


#: phi: from 0 to 1, derivatives 1..4 zero at both ends; psi: slope 1 at 0, else all zero.
#: The landing's elevation is y0 + v0 T psi(s) + (y1 - y0) phi(s), s = (t - t0) / T: it
#: starts with the body's elevation and rate, ends at rest at y1, and its jet up to the
#: fourth derivative (what the controller needs) is continuous.
_PHI = _basis((0, 0, 0, 0, 0), (1, 0, 0, 0, 0))
_PSI = _basis((0, 1, 0, 0, 0), (0, 0, 0, 0, 0))


def _horner(c, s):
    v = 0.0
    for a in reversed(c):
        v = v * s + a
    return v


class LandingPath:
    """The reference of a soft landing: from where the body is down to just above the table.

    The elevation starts at ``q2_start`` with the rate ``dq2_start`` at ``t0`` and comes to
    rest at ``q2_end`` at ``t0 + duration`` (then holds), along a polynomial whose jet up to
    the fourth derivative is continuous; travel holds ``q1``. :meth:`jets` gives the
    controller's ``yd`` (shape (2, 5)), cheaply enough for every sample.

    >>> path = LandingPath(10.0, 0.5, 0.0, math.radians(25.5), 3.0)
    >>> [round(math.degrees(path.jets(t)[1][0]), 3) for t in (10.0, 11.5, 13.0, 14.0)]
    [0.0, 12.75, 25.5, 25.5]
    >>> path.jets(10.0)[1][1:] == [0.0] * 4, path.jets(11.0)[0]
    (True, [0.5, 0.0, 0.0, 0.0, 0.0])
    >>> moving = LandingPath(0.0, 0.0, 0.1, 0.4, 3.0, dq2_start=-0.2)   # still rising
    >>> [round(x, 12) for x in moving.jets(0.0)[1][:3]], moving.jets(3.0)[1][0]
    ([0.1, -0.2, 0.0], 0.4)
    """

    def __init__(self, t0: float, q1: float, q2_start: float, q2_end: float, duration: float,
                 dq2_start: float = 0.0):
        if not duration > 0:
            raise ValueError(f"LandingPath: duration must be positive, got {duration!r}")
        self.t0, self.T = float(t0), float(duration)
        self.q1, self.y0, self.dy = float(q1), float(q2_start), float(q2_end) - float(q2_start)
        self.v0T = float(dq2_start) * self.T
        self._travel = [self.q1, 0.0, 0.0, 0.0, 0.0]

    def jets(self, t: float) -> list[list[float]]:
        """``[[q1, 0, 0, 0, 0], [y, dy, ddy, dddy, ddddy]]`` at ``t``."""
        s = (t - self.t0) / self.T
        if s >= 1.0:
            return [self._travel, [self.y0 + self.dy, 0.0, 0.0, 0.0, 0.0]]
        s = max(s, 0.0)
        out, scale = [], 1.0
        for k in range(5):
            v = self.dy * _horner(_PHI[k], s) + self.v0T * _horner(_PSI[k], s)
            out.append((self.y0 if k == 0 else 0.0) + scale * v)
            scale /= self.T
        return [self._travel, out]


def hover_voltages_along(params, q2, K_f: float | None = None) -> np.ndarray:
    """The larger motor voltage, V on ``K_f`` (default ``params``'), that holds the body at
    rest at each elevation of ``q2`` (pitch level): the full plant's gravity balance, or,
    for a fitted file, that of its ``[lumped]`` coefficients of (27), which the controller
    uses (its bodies are the start file's and do not know the rig's balance). The one rule
    of the plan check, the hand-over's climb and the hidden rigs' draw.

    A fitted file of the default rig, then one that found the rig's gravity 30 % stronger:

    >>> import dataclasses
    >>> from heli_lib.control.coefficients import Coefficients
    >>> from heli_lib.params import LUMPED_KEYS, Lumped, Parameters
    >>> p = Parameters.default()
    >>> c = Coefficients.from_parameters(p)
    >>> fitted = dataclasses.replace(p, lumped=Lumped(*(getattr(c, k) for k in LUMPED_KEYS)))
    >>> heavy = dataclasses.replace(p, lumped=dataclasses.replace(fitted.lumped, a1=1.3 * c.a1))
    >>> V, Vf, Vh = (hover_voltages_along(x, np.array([0.0]))[0] for x in (p, fitted, heavy))
    >>> round(float(Vf / V), 3), round(float(Vh / V), 2)
    (1.0, 1.3)
    """
    K_f = float(params.actuator.K_f if K_f is None else K_f)
    if params.lumped is None:
        from ..sim.plant import FullPlant

        plant = FullPlant(params, friction=False)
        return np.array([max(abs(v) for v in plant.hover_voltages((0.0, float(x), 0.0)))
                         for x in q2]) * (params.actuator.K_f / K_f)
    from ..control.coefficients import Coefficients, SimplifiedModel

    model = SimplifiedModel(Coefficients.from_parameters(params))
    out = []
    for x in q2:
        u1 = model.coefficients.hover_thrust(float(x))
        # (27c) is affine in u2: the difference that keeps the pitch level
        a0 = model.accelerations([0.0, float(x), 0.0], [u1, 0.0])[2]
        a1 = model.accelerations([0.0, float(x), 0.0], [u1, 1.0])[2]
        u2 = -a0 / (a1 - a0)
        out.append(0.5 * max(abs(u1 + u2), abs(u1 - u2)) / K_f)
    return np.array(out)
