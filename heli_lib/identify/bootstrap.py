"""The bootstrap: take off and hover with model-free voltage loops, then fit the gravity.

The flatness controller needs the gravity balance of the rig: on a rig much lighter or
heavier than its start file, or with unequal motors, it fails at take-off (too much
thrust drives it to its singularity w = 0, too little lets pitch run off, an off-axis body
tips pitch before its integrator learns the torque g m3 y3). The bootstrap flies first and
needs of the start file only its signs, geometry and limits (the inertias set the loops'
gains; any rig within a factor of two of them flies):

- **elevation**: PID on the voltage sum V_s = V_b + V_f. On the table the integrator rises
  from 0 V at ``lift_rate`` V/s; the body lifts when it reaches what gravity needs at the
  table and hovers ``lift_gap`` above it (inside the supervisor's lift-off angle, so its
  take-off clock has not started); then the plan climbs to the first set point;
- **pitch**: PID on the voltage difference V_d = V_b - V_f; its integral absorbs the pitch
  torque of an off-axis body (a4 = g m3 y3);
- **travel**: held through the pitch set point (PD, the pitch reference limited).

At each elevation set point the elevation is dithered (±1°, 0.5 Hz, whole periods): the
means over the dither of the elevation and pitch equations of (27) have no inertia and no
friction left (both change sign with the motion) and give one row each of a linear least
squares in the gravity coefficients relative to the start file's thrust levers::

    a1 <c2> - a2 <s2> = -<a3 s2 c3 + a4 s2 s3 + K_f a_x c3 V_s>        (elevation)
    a4 <c2 c3>        = <a3 c2 s3> - K_f a_y <V_d> - K_f a_dy <V_s>     (pitch)

(a3, d11..d33 and the levers stay the start file's). :func:`fit_gravity` gives a
parameter file with these in ``[lumped]``; the flatness experiments fly with it. The
bootstrap's log is a rig log like the others (flight phase: the set points) and goes into
the fit with them: its dithered holds at the envelope's elevations add gravity data where
the other experiments have little.

The whole bootstrap flies through the rig runtime (:class:`heli_lib.rig.loop.Loop`: the
safety layer, the supervisor's take-off, saturation and tracking checks, the log), on the
simulated rig and on the Quanser backend alike.

Examples
--------
>>> import math, tempfile, pathlib
>>> from heli_lib.rig import connect
>>> out = pathlib.Path(tempfile.mkdtemp()) / "bootstrap.csv"
>>> run = run_bootstrap(connect("sim", speedup=math.inf), out)
>>> run.result.status, [round(math.degrees(p.q2)) for p in run.points]
('complete', [0, -20, 12])
>>> from heli_lib import Parameters
>>> from heli_lib.control.coefficients import Coefficients
>>> round(run.params.lumped.a1 / Coefficients.from_parameters(Parameters.default()).a1, 2)
1.0
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Callable

import numpy as np

from ..actuator import Command
from ..control.gevrey import Transition
from ..control.reference import Reference, Signal
from ..rig.plan import FlightPlan
from .experiments import ExcitedSignal, Multisine

__all__ = ["BootstrapPlan", "HoverLoop", "HoverGains", "HoverPoint", "BootstrapRun",
           "bootstrap_reference", "bootstrap_plan", "run_bootstrap", "hover_points",
           "fit_gravity", "lift_signal", "check_bootstrap_envelope", "LEVELS_DEG",
           "DITHER_DEG", "DITHER_HZ"]

#: Elevation set points (deg, q2 > 0 is down), in the order flown: level, then near the top
#: and the bottom of the envelope, where the sin q2 and cos q2 terms differ most.
LEVELS_DEG = (0.0, -20.0, 12.0)
#: Amplitude and frequency of the elevation dither at each set point.
DITHER_DEG = 1.0
DITHER_HZ = 0.5
#: Whole dither periods at each set point, the transitions between them (s).
DITHER_PERIODS = 2
TRANSITION_S = 5.0
#: The dither fades in and out over this (s); the means are taken over the periods between.
DITHER_RAMP = 1.0
#: The body counts as lifted this far off the table (rad); its elevation error then fades
#: in over LIFT_FADE seconds.
LIFT_DETECT = math.radians(0.5)
LIFT_FADE = 1.0
#: The pitch reference is dithered at each set point too (the elevation's windows): the
#: pitch's gravity stiffness a3 cos q2 at two elevations or more tells the rest-angle
#: offset (:func:`~heli_lib.identify.rest_offset.rest_offset_fit`).
PITCH_DITHER_DEG = 6.0
PITCH_DITHER_HZ = 0.6
#: The bootstrap's landing ends this far inside the table (rad): the body is pressed onto
#: it before the ramp-down.
LAND_PRESS = math.radians(0.5)
#: Cut-off of the rate filter (:class:`~heli_lib.control.estimator.VelocityEstimator`):
#: low enough that the encoder steps, differentiated, keep the voltages inside the safety
#: layer's slew limit, high enough for the pitch loop's phase.
RATE_CUTOFF_HZ = 5.0


def bootstrap_reference(levels_deg=LEVELS_DEG) -> tuple[Reference, list[tuple[float, float, float]]]:
    """The flight part of the bootstrap and its averaging windows ``(q2, t0, t1)`` (rad, s).

    Travel holds 0; the elevation starts at the first level, moves to each next one in
    :data:`TRANSITION_S` and is dithered there for :data:`DITHER_PERIODS` whole periods
    (faded in and out by Gevrey steps, so the jets stay smooth).

    >>> ref, windows = bootstrap_reference()
    >>> ref.duration, [(round(math.degrees(q)), t0, t1) for q, t0, t1 in windows]
    (29.0, [(0, 1.0, 5.0), (-20, 12.0, 16.0), (12, 23.0, 27.0)])
    """
    levels = [math.radians(float(x)) for x in levels_deg]
    if len(levels) < 2:
        raise ValueError(f"bootstrap: need at least two elevation set points, got {levels_deg!r}")
    period = 1.0 / DITHER_HZ
    hold = DITHER_PERIODS * period + 2 * DITHER_RAMP
    trs, windows, dithers = [], [], []
    t = 0.0
    for i, lv in enumerate(levels):
        if i:
            trs.append(Transition(t, TRANSITION_S, levels[i - 1], lv))
            t += TRANSITION_S
        dithers.append((t, t + hold))
        windows.append((lv, t + DITHER_RAMP, t + hold - DITHER_RAMP))
        t += hold
    base = Signal(levels[0], tuple(trs))
    amp = math.radians(DITHER_DEG)
    y2 = base
    for t0, t1 in dithers:
        # sin from the window's flat start: whole periods between the ramps
        y2 = ExcitedSignal(y2, Multisine((amp,), (DITHER_HZ,), (-2 * math.pi * DITHER_HZ
                                                                 * DITHER_RAMP,), t0, t1,
                                         DITHER_RAMP))
    return Reference(Signal(0.0), y2, t + 1.0, "bootstrap"), windows


def lift_signal(plan) -> Signal:
    """The elevation of a take-off the hover loop flies: ``plan.lift_gap`` off the table
    within 0.5 s, held until ``plan.lift_time``, then a climb of ``plan.climb_time`` to
    the reference's initial elevation (:class:`BootstrapPlan`,
    :class:`~heli_lib.identify.handover.HandoverPlan`)."""
    r, g = plan.rest_elevation, plan.lift_gap
    return Signal(r, (Transition(0.0, 0.5, r, r - g),
                      Transition(plan.lift_time, plan.climb_time, r - g,
                                 plan.preset.y2.initial)))


@dataclass(frozen=True)
class BootstrapPlan(FlightPlan):
    """A :class:`~heli_lib.rig.plan.FlightPlan` whose take-off waits for the body.

    The elevation reference steps ``lift_gap`` off the table within 0.5 s and holds there
    for ``lift_time`` (the hover loop's integrator rises meanwhile and lifts the body),
    then climbs to the first set point in ``climb_time``. ``lift_gap`` lies inside the
    supervisor's lift-off angle, so its take-off clock starts with the climb.
    """

    lift_time: float = 8.0
    climb_time: float = 5.0
    lift_gap: float = math.radians(1.5)

    @cached_property
    def _takeoff(self) -> Signal:
        return lift_signal(self)

    def to_dict(self) -> dict:
        return super().to_dict() | {"lift_time": self.lift_time, "climb_time": self.climb_time,
                                    "lift_gap": self.lift_gap}


@dataclass(frozen=True)
class HoverGains:
    """Pole placement of the three loops, rad/s: elevation and pitch PID with a triple
    pole at ``w_elevation``, ``w_pitch``; travel PD with a double pole at ``w_travel``.
    ``pitch_ref_max``: the travel loop's pitch reference is limited to this (rad)."""

    w_elevation: float = 2.0
    w_pitch: float = 5.0
    w_travel: float = 0.7
    pitch_ref_max: float = math.radians(10.0)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


class HoverLoop:
    """Model-free voltage loops for take-off and hover (see the module docstring).

    A loop controller (:class:`heli_lib.sampling.Controller`): ``reset()``,
    ``sample(t, q, dq, yd=None) -> Command``, ``applied(V_b, V_f)``.

    Parameters
    ----------
    plan : FlightPlan
        The reference (``jets(t, order)``); a soft landing's ``yd`` overrides it.
    params : Parameters
        The start file: only the inertias, the levers and K_f set the gains, and the
        hover thrust the travel loop's scale (none of it decides where the body hovers).
    actuator : Actuator
        The rig's (its K_f and voltage limit).
    rest_elevation : float
        The table, rad.
    lift_rate : float
        Rise of the voltage-sum integrator on the table, V/s.
    """

    def __init__(self, plan, params, actuator, rest_elevation: float,
                 gains: HoverGains | None = None, lift_rate: float = 5.0,
                 lift_gap: float = math.radians(1.5), sample_time: float = 1e-3,
                 pitch_dither=()):
        from ..control.coefficients import Coefficients

        self.plan, self.actuator = plan, actuator
        self.gains = HoverGains() if gains is None else gains
        if not lift_rate > 0:
            raise ValueError(f"HoverLoop: lift_rate must be positive, got {lift_rate!r}")
        c = Coefficients.from_parameters(params)
        K_f = actuator.K_f
        g = self.gains
        # volts per rad/s² of each joint, from the start file's inertias and levers
        self._ks = c.d22 / (K_f * c.a_x)
        self._kd = c.d33 / (K_f * c.a_y)
        self._kt = c.d11 / (c.a_x * c.hover_thrust())     # rad of pitch per rad/s² of travel
        w2, w3, w1 = g.w_elevation, g.w_pitch, g.w_travel
        self._pid2 = (3 * w2 ** 2, 3 * w2, w2 ** 3)
        self._pid3 = (3 * w3 ** 2, 3 * w3, w3 ** 3)
        self._pd1 = (w1 ** 2, 2 * w1)
        self.rest, self.lift_rate, self.lift_gap = float(rest_elevation), float(lift_rate), float(lift_gap)
        self.Ts = float(sample_time)
        #: (t0, t1) windows in which the pitch reference is dithered (:data:`PITCH_DITHER_DEG`)
        self.pitch_dither = tuple((float(a), float(b)) for a, b in pitch_dither)
        self.reset()

    def reset(self) -> None:
        self.I_s = 0.0          # V: the voltage sum's integrator
        self.I_d = 0.0          # V: the voltage difference's
        self.lifted = False
        self.t_lift: float | None = None
        self._e_lift = 0.0
        self._cmd = (0.0, 0.0)

    def sample(self, t: float, q, dq, yd=None) -> Command:
        y1, y2 = (yd[0], yd[1]) if yd is not None else self.plan.jets(t, 2)
        dt = self.Ts
        e2, de2 = y2[0] - q[1], y2[1] - dq[1]
        kp, kd, ki = self._pid2
        on_table = q[1] > self.rest - LIFT_DETECT
        if not self.lifted and not on_table:
            # bumpless: the error at lift-off fades out instead of stepping the thrust
            self.lifted, self.t_lift, self._e_lift = True, t, e2
        if self.lifted:
            e2 -= self._e_lift * math.exp(-(t - self.t_lift) / LIFT_FADE)
            self.I_s -= self._ks * ki * e2 * dt
            V_s = self.I_s - self._ks * (kp * e2 + kd * de2 + y2[2])
        else:   # on the table: only the integrator, rising slowly from 0 V
            self.I_s += self.lift_rate * dt
            V_s = self.I_s
        # travel through the pitch set point: q1'' = -(a_x u1 / d11) q3. Not on the table:
        # there the table holds pitch and travel, and the integrator must not wind up
        q3r = 0.0
        if not on_table:
            kp1, kd1 = self._pd1
            q3r = -self._kt * (kp1 * (y1[0] - q[0]) + kd1 * (y1[1] - dq[0]) + y1[2])
            lim = self.gains.pitch_ref_max
            q3r = lim if q3r > lim else (-lim if q3r < -lim else q3r)
            q3r += self._pitch_dither(t)
        kp, kd, ki = self._pid3
        e3 = q3r - q[2]
        if not on_table:
            self.I_d += self._kd * ki * e3 * dt
        V_d = self.I_d + self._kd * (kp * e3 - kd * dq[2])
        self._cmd = (V_s, V_d)
        K_f = self.actuator.K_f
        return self.actuator.command(0.5 * K_f * (V_s + V_d), 0.5 * K_f * (V_s - V_d))

    def _pitch_dither(self, t: float) -> float:
        for t0, t1 in self.pitch_dither:
            if t0 < t < t1:
                # sin² fade over the window: value and rate start and end at zero
                fade = math.sin(math.pi * (t - t0) / (t1 - t0)) ** 2
                return (math.radians(PITCH_DITHER_DEG) * fade
                        * math.sin(2 * math.pi * PITCH_DITHER_HZ * (t - t0)))
        return 0.0

    def applied(self, V_b: float, V_f: float) -> None:
        # anti-windup by back-calculation: what the limits, the slew and a ramp-down took
        # away from the command is taken from the integrators too
        V_s, V_d = self._cmd
        self.I_s += (V_b + V_f) - V_s
        self.I_d += (V_b - V_f) - V_d

    def to_dict(self) -> dict:
        return {"type": "HoverLoop", "gains": self.gains.to_dict(), "lift_rate": self.lift_rate,
                "lift_gap": self.lift_gap, "volts_per_rad_s2": [self._ks, self._kd],
                "pitch_per_travel_accel": self._kt}


@dataclass(frozen=True)
class HoverPoint:
    """Means over one dither window: angles (rad), voltage sum and difference (V)."""

    q2: float
    q3: float
    V_s: float
    V_d: float
    c2: float
    s2: float
    s2c3: float
    s2s3: float
    c3Vs: float
    c2c3: float
    c2s3: float
    samples: int


def bootstrap_plan(rest_elevation: float, levels_deg=LEVELS_DEG, sample_time: float = 1e-3,
                   lift_time: float = 8.0):
    """The bootstrap's :class:`BootstrapPlan` and its averaging windows (in plan time)."""
    ref, windows = bootstrap_reference(levels_deg)
    # the landing ends on the table, not above it: the motors of a light rig with an
    # off-axis body ramped off in the air would let its pitch tip onto the stop
    plan = BootstrapPlan(ref, float(rest_elevation), takeoff_time=lift_time + 5.0,
                         landing_time=4.0, sample_time=sample_time, lift_time=lift_time,
                         land_margin=-LAND_PRESS)
    shift = plan.takeoff_time
    return plan, [(q2, t0 + shift, t1 + shift) for q2, t0, t1 in windows]


def hover_points(columns, windows) -> list[HoverPoint]:
    """The means of the log ``columns`` over each window ``(q2, t0, t1)``."""
    t = np.asarray(columns["t"], float)
    out = []
    for _, t0, t1 in windows:
        m = (t >= t0) & (t < t1)
        if m.sum() < 10:
            raise ValueError(f"bootstrap: the log has no samples in the window {t0:g}..{t1:g} s")
        q2, q3 = np.asarray(columns["q2"])[m], np.asarray(columns["q3"])[m]
        Vb, Vf = np.asarray(columns["V_b"])[m], np.asarray(columns["V_f"])[m]
        Vs, Vd = Vb + Vf, Vb - Vf
        c2, s2, c3, s3 = np.cos(q2), np.sin(q2), np.cos(q3), np.sin(q3)
        out.append(HoverPoint(*(float(np.mean(x)) for x in (q2, q3, Vs, Vd, c2, s2, s2 * c3,
                                                              s2 * s3, c3 * Vs, c2 * c3, c2 * s3)),
                              int(m.sum())))
    return out


def fit_gravity(points: list[HoverPoint], start, source: str | None = None):
    """``start`` with a1, a2 and a4 of ``[lumped]`` fitted to the hover points.

    The scale is the start file's thrust levers K_f a_x and K_f a_y (the gauges of
    :mod:`heli_lib.identify.model`); a3, the inertias and the levers stay the start file's
    (its ``[lumped]`` if it has one, else composed from its bodies).

    >>> from heli_lib import Parameters
    >>> from heli_lib.control.coefficients import Coefficients
    >>> p = Parameters.default()
    >>> c = Coefficients.from_parameters(p)
    >>> def point(q2):          # the default rig hovering at q2, pitch level
    ...     V = (-c.a1 * math.cos(q2) + (c.a2 - c.a3) * math.sin(q2)) / (p.actuator.K_f * c.a_x)
    ...     return HoverPoint(q2, 0.0, V, 0.0, math.cos(q2), math.sin(q2), math.sin(q2), 0.0,
    ...                       V, math.cos(q2), 0.0, 1000)
    >>> fit = fit_gravity([point(0.0), point(-0.3)], p).lumped
    >>> round(fit.a1 / c.a1, 9), round(fit.a2 / c.a2, 9), fit.a4
    (1.0, 1.0, 0.0)
    """
    from ..control.coefficients import Coefficients
    from ..params import Lumped

    if len(points) < 2:
        raise ValueError("fit_gravity: need hover points at two elevations at least")
    c = Coefficients.from_parameters(start)
    K_f = float(start.actuator.K_f)
    Kax, Kay, Kady = K_f * c.a_x, K_f * c.a_y, K_f * c.a_dy
    # elevation: a1 <c2> - a2 <s2> = -(a3 <s2 c3> + a4 <s2 s3> + K_f a_x <c3 V_s>)
    # pitch:     a4 <c2 c3> = a3 <c2 s3> - K_f a_y <V_d> - K_f a_dy <V_s>
    a4 = c.a4
    for _ in range(3):      # a4's share in the elevation rows is tiny: two passes settle it
        A = np.array([[p.c2, -p.s2] for p in points])
        b = np.array([-(c.a3 * p.s2c3 + a4 * p.s2s3 + Kax * p.c3Vs) for p in points])
        (a1, a2), *_ = np.linalg.lstsq(A, b, rcond=None)
        num = sum(p.c2c3 * (c.a3 * p.c2s3 - Kay * p.V_d - Kady * p.V_s) for p in points)
        a4 = num / sum(p.c2c3 ** 2 for p in points)
    lumped = Lumped(c.d11, c.d22, c.d33, float(a1), float(a2), c.a3, float(a4), c.a_x, c.a_y,
                    c.a_dy)
    return dataclasses.replace(start, lumped=lumped,
                               source=source or f"{start.source} + bootstrap hover fit")


def check_bootstrap_envelope(config, levels_deg=LEVELS_DEG, margin_deg: float = 3.0) -> None:
    """Refuse set points whose dither would come within ``margin_deg`` of the rig file's
    elevation envelope (:class:`~heli_lib.rig.supervisor.PlanError`).

    >>> from heli_lib.rig.config import RigConfig
    >>> check_bootstrap_envelope(RigConfig.example())
    >>> check_bootstrap_envelope(RigConfig.example(), (0.0, -32.0))
    Traceback (most recent call last):
    ...
    heli_lib.rig.supervisor.PlanError: bootstrap: the set point -32° (dither ±1°) leaves the rig file's elevation envelope -33.0..30.0° less a 3° margin; the rig was not started
    """
    from ..rig.supervisor import PlanError

    s = config.safety
    m = math.radians(margin_deg)
    for lv in levels_deg:
        q2 = math.radians(float(lv))
        lo, hi = q2 - math.radians(DITHER_DEG), q2 + math.radians(DITHER_DEG)
        if lo < s.elevation_min + m or hi > s.elevation_max - m:
            raise PlanError(f"bootstrap: the set point {float(lv):g}° (dither ±{DITHER_DEG:g}°) "
                            "leaves the rig file's elevation envelope "
                            f"{math.degrees(s.elevation_min):.1f}..{math.degrees(s.elevation_max):.1f}°"
                            f" less a {margin_deg:g}° margin; the rig was not started")


@dataclass
class BootstrapRun:
    """The flown bootstrap: how the run ended, its log, the hover points and the fitted file."""

    result: object
    path: Path
    points: list = field(default_factory=list)
    params: object = None
    lift_off_time: float | None = None


def run_bootstrap(rig, out="bootstrap.csv", params=None, levels_deg=LEVELS_DEG,
                  gains: HoverGains | None = None, lift_rate: float | None = None,
                  status: Callable[[dict], None] | None = None, overwrite: bool = False,
                  overrun: str = "log") -> BootstrapRun:
    """Fly the bootstrap on ``rig`` (not yet started; closed when done) and fit the gravity.

    Parameters
    ----------
    rig : Rig
        From :func:`heli_lib.rig.connect` ("sim" or "quanser").
    out : path
        The run log (CSV and JSON sidecar).
    params : Parameters, optional
        The start file (default: the defaults). Only its signs, geometry and limits matter.
    levels_deg : floats
        Elevation set points, deg (at least two; the first is climbed to from the table).
    lift_rate : float, optional
        V/s of the integrator on the table. Default: fast enough to reach, within the lift
        window, the most a rig may need by the supervisor's pre-flight rule (``hover_margin``
        of the voltage limit per motor).

    Returns
    -------
    BootstrapRun
        ``params`` is None unless the run completed: then the start file with the fitted
        a1, a2, a4 in ``[lumped]`` (:func:`fit_gravity`).

    Raises
    ------
    PlanError
        The plan leaves the rig file's envelope or needs more than the pre-flight rule
        allows with the start file; raised before the rig is touched.
    """
    from ..control.estimator import VelocityEstimator
    from ..params import Parameters
    from ..rig.experiment import check_output, fly_plan
    from ..rig.supervisor import check_plan
    from ..runlog import read_run

    params = Parameters.default() if params is None else params
    out = Path(out)
    cfg = rig.config
    try:
        check_output(out, overwrite)
        rest = float(cfg.rest_angles[1])
        lift_time = 8.0
        actuator = params.actuator.on_rig(cfg.motors)
        if lift_rate is None:
            lift_rate = 2 * cfg.supervisor.hover_margin * actuator.voltage_limit / (lift_time - 1.0)
        plan, windows = bootstrap_plan(rest, levels_deg, rig.sample_time, lift_time)
        check_bootstrap_envelope(cfg, levels_deg)
        report = check_plan(params, plan, actuator, cfg.supervisor)
    except BaseException:
        rig.close()
        raise
    ctl = HoverLoop(plan, params, actuator, rest, gains, lift_rate, plan.lift_gap,
                    rig.sample_time, pitch_dither=[(t0, t1) for _, t0, t1 in windows])
    est = VelocityEstimator(rig.sample_time, cutoff_hz=RATE_CUTOFF_HZ)
    result, _ = fly_plan(rig, plan, ctl, est, actuator, params, report, out, "bootstrap",
                         overrun=overrun, status=status, overwrite=overwrite,
                         meta={"estimator": {"type": "VelocityEstimator",
                                             "cutoff_hz": est.cutoff_hz},
                               "bootstrap_windows": [list(w) for w in windows]})
    run = BootstrapRun(result, out, lift_off_time=ctl.t_lift)
    if result.status == "complete":
        cols, _ = read_run(out)
        run.points = hover_points(cols, windows)
        run.params = fit_gravity(run.points, params)
    return run
