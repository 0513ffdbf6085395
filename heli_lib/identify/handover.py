"""Hand over in the air: a model-free take-off and landing around a flatness flight.

The identification experiments start before the rig is known well. The flatness
controller's take-off from the table is the hard part for a light rig: its thrust sum
along a climb from the table falls towards 0 where the climb slows down (the controller's
singularity w = a_x u1 + ... = 0), and the plan check refuses it
(:func:`heli_lib.rig.supervisor.check_plan`) although the rig hovers well from hover on.
So the experiments are flown in three parts, one run and one log:

- **take-off** (phase ``pid_takeoff``): the bootstrap's model-free
  :class:`~heli_lib.identify.bootstrap.HoverLoop` lifts the body from the table (its
  voltage-sum integrator, preloaded with what the parameters so far say the table needs,
  rises until the body lifts), climbs to the reference's initial elevation and hovers
  there for :data:`SETTLE_TIME`;
- **flight** (phase ``flight``): at the hand-over the flatness controller takes over,
  bumpless: its integrators are set so that its first command is the voltage pair the
  PID applies (averaged over :data:`AVERAGE_TIME`; :func:`bumpless_integrators`), and
  its estimator (the model-based observer) has run in the background since the hover
  settled, started there from the measured angles and the filtered rates, with the
  disturbances that hold the model at rest under the PID's voltages
  (:meth:`~heli_lib.control.observer.ModelObserver.reset`). A hover that has not settled
  (:data:`SETTLED_ERROR`, :data:`SETTLED_RATE`) is not handed over: a ``handover`` fault,
  and the PID, still flying, lands the body softly (the rig loop's soft landing);
- **landing** (phase ``pid_landing``, then ``rampdown``): the PID takes the body back,
  its integrators shifted so that its first command is the flatness controller's last
  one, and lands it onto the table, pressed onto it for the last :data:`PRESS_TIME`.

The phase column of the log says which controller flies (:data:`PID_PHASES`); the fit
uses the ``flight`` phase only (:func:`heli_lib.identify.data.prepare`), where the
flatness controller flew. It all goes through one :class:`heli_lib.rig.loop.Loop`: the
safety layer, the supervisor (its take-off and tracking rules, a soft landing after a
fault, flown by whichever controller flies then), the log; on the simulated rig and the
Quanser backend alike.

The checks before the rig starts follow the parts: the flight part with the flatness
controller's plan check (:func:`heli_lib.rig.supervisor.check_plan` on the reference
alone, from hover to hover), the take-off and landing with the bootstrap's rules (the
hover levels inside the envelope less a margin,
:func:`~heli_lib.identify.bootstrap.check_bootstrap_envelope`; the hover voltage from the
table up within the pre-flight rule), :func:`check_handover`.

Examples
--------
>>> import math, tempfile, pathlib
>>> from heli_lib.rig import connect
>>> from heli_lib.identify.experiments import experiment_set
>>> out = pathlib.Path(tempfile.mkdtemp()) / "validate.csv"
>>> ref = experiment_set(["validate"])["validate"]
>>> result, path = run_handover(connect("sim", speedup=math.inf), ref, out)
>>> result.status, path.name
('complete', 'validate.csv')
>>> from heli_lib.runlog import read_run
>>> cols, meta = read_run(path)
>>> sorted({PHASES[int(i)] for i in cols["phase"]})
['flight', 'pid_landing', 'pid_takeoff', 'rampdown']
>>> meta["controller"]["type"]
'Handover'
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Callable

import numpy as np

from ..control.gevrey import Transition
from ..control.reference import Signal
from ..rig.plan import PHASES, FlightPlan

__all__ = ["HandoverPlan", "HandoverController", "HandoverEstimator", "handover_plan",
           "check_handover", "run_handover", "bumpless_integrators", "PID_PHASES",
           "LIFT_TIME", "CLIMB_TIME", "SETTLE_TIME", "PID_LANDING_TIME", "PRESS_TIME",
           "PHASES", "lift_voltages"]

#: The phases flown by the model-free PID (:class:`~heli_lib.identify.bootstrap.HoverLoop`).
PID_PHASES = ("pid_takeoff", "pid_landing")
#: The take-off's parts, s: on the table (the integrator rises from its preload until the
#: body lifts), the climb to the reference's start, the settled hover before the hand-over.
LIFT_TIME = 2.0
CLIMB_TIME = 3.0
SETTLE_TIME = 2.0
#: The PID's landing from the reference's end onto the table, s: a descent, then the last
#: :data:`PRESS_TIME` held pressed onto the table (:class:`HandoverPlan`).
PID_LANDING_TIME = 3.5
#: Of the landing, the time the reference is held inside the table before the ramp-down, s.
PRESS_TIME = 0.5
#: The voltage-sum integrator starts at this fraction of what the parameters say gravity
#: needs at the table, and rises so that it reaches :data:`LIFT_MARGIN` times what lifts
#: the body (gravity and the elevation's breakaway torque) half a second before the climb.
PRELOAD = 0.7
LIFT_MARGIN = 1.2
#: Least lift rate, V/s (a near-balanced rig needs almost nothing on the table).
MIN_LIFT_RATE = 0.5
#: Time constant of the average of the PID's voltages the flatness controller starts from, s.
AVERAGE_TIME = 0.05
#: At the hand-over the hover must have settled: elevation error and rates below these.
SETTLED_ERROR = math.radians(2.0)
SETTLED_RATE = math.radians(5.0)


@dataclass(frozen=True)
class HandoverPlan(FlightPlan):
    """A :class:`~heli_lib.rig.plan.FlightPlan` whose take-off and landing the PID flies.

    The take-off (``takeoff_time = lift_time + climb_time + settle_time``) steps
    ``lift_gap`` off the table within 0.5 s (inside the supervisor's lift-off angle: its
    take-off clock starts with the climb), climbs to the reference's initial elevation in
    ``climb_time`` and holds it; the landing ends ``-land_margin`` inside the table (pressed
    onto it). Its phases are :data:`PID_PHASES` instead of ``takeoff`` and ``landing``.
    """

    lift_time: float = LIFT_TIME
    climb_time: float = CLIMB_TIME
    settle_time: float = SETTLE_TIME
    lift_gap: float = math.radians(1.5)

    def __post_init__(self):
        want = self.lift_time + self.climb_time + self.settle_time
        if not math.isclose(self.takeoff_time, want, rel_tol=1e-12):
            raise ValueError(f"HandoverPlan: takeoff_time must be lift + climb + settle = "
                             f"{want:g} s, got {self.takeoff_time:g} s")
        if not self.landing_time > PRESS_TIME:
            raise ValueError(f"HandoverPlan: landing_time must exceed the {PRESS_TIME:g} s "
                             f"pressed onto the table, got {self.landing_time:g} s")
        super().__post_init__()

    @cached_property
    def _takeoff(self) -> Signal:
        from .bootstrap import lift_signal

        return lift_signal(self)

    @cached_property
    def _landing(self) -> Transition:
        # the descent ends PRESS_TIME early, and the reference waits inside the table: the
        # PID's integrator unloads the thrust until the body lies on it. Without the wait a
        # body held just above the table by the elevation's static friction (hidden rig
        # 15) was ramped off in the air, and its off-axis weight tipped its pitch onto the
        # stop
        return Transition(self.takeoff_time + self.cut, self.landing_time - PRESS_TIME,
                          float(self._y_cut[1]), self.rest_elevation - self.land_margin)

    @property
    def handover_time(self) -> float:
        """When the flatness controller takes over (the flight's start), s."""
        return self.takeoff_time

    def phase(self, t: float) -> str:
        p = super().phase(t)
        return {"takeoff": "pid_takeoff", "landing": "pid_landing"}.get(p, p)

    def to_dict(self) -> dict:
        return super().to_dict() | {"handover": True, "lift_time": self.lift_time,
                                    "climb_time": self.climb_time,
                                    "settle_time": self.settle_time, "lift_gap": self.lift_gap}


def handover_plan(ref, rest_elevation: float, sample_time: float = 1e-3) -> HandoverPlan:
    """The :class:`HandoverPlan` of reference ``ref`` (from hover to hover) with the
    default times.

    >>> from heli_lib.identify.experiments import experiment_set
    >>> plan = handover_plan(experiment_set(["validate"])["validate"], math.radians(27.5))
    >>> plan.takeoff_time, plan.phase(1.0), plan.phase(10.0), plan.phase(23.0)
    (7.0, 'pid_takeoff', 'flight', 'pid_landing')
    """
    from .bootstrap import LAND_PRESS

    return HandoverPlan(ref, float(rest_elevation),
                        takeoff_time=LIFT_TIME + CLIMB_TIME + SETTLE_TIME,
                        landing_time=PID_LANDING_TIME, sample_time=sample_time,
                        land_margin=-LAND_PRESS)


def bumpless_integrators(ctl, t: float, q, target, yd=None, dq=None) -> tuple[float, float]:
    """Integrator states ``xi`` of the flatness controller ``ctl`` whose law gives the
    thrusts ``target = (u1, u2)`` (N) at ``t`` in ``q`` with the rates ``dq`` (default: at
    rest).

    The law is affine in ``xi``; two Newton steps on a finite-difference Jacobian solve it
    to rounding. A singular Jacobian (no integrator reaches a thrust) gives ``(0, 0)``.

    >>> from heli_lib import Parameters
    >>> from heli_lib.control.controller import FlatnessController
    >>> from heli_lib.control.reference import preset
    >>> ctl = FlatnessController(Parameters.default(), preset("travel"))
    >>> u = ctl.law(0.0, [0, 0, 0], [0, 0, 0], (0.0, 0.0))
    >>> xi = bumpless_integrators(ctl, 0.0, [0, 0, 0], (1.1 * u.u1, 0.01))
    >>> v = ctl.law(0.0, [0, 0, 0], [0, 0, 0], xi)
    >>> round(v.u1 / u.u1, 9), round(v.u2, 9)
    (1.1, 0.01)
    """
    dq = [0.0, 0.0, 0.0] if dq is None else [float(v) for v in dq]
    q = [float(v) for v in q]

    def f(xi):
        o = ctl.law(t, q, dq, xi, yd)
        return np.array([o.u1 - target[0], o.u2 - target[1]])

    xi = np.zeros(2)
    for _ in range(2):
        r = f(xi)
        h = 1e-3
        J = np.column_stack([(f(xi + h * e) - r) / h for e in np.eye(2)])
        try:
            step = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            return 0.0, 0.0
        if not np.all(np.isfinite(step)):
            return 0.0, 0.0
        xi = xi + step
    return float(xi[0]), float(xi[1])


class HandoverEstimator:
    """The loop's estimator of a hand-over run: the PID's rate filter (always running, so
    it is warm when the PID takes the body back) and the flatness controller's estimator,
    started in the settled hover before the hand-over (:meth:`warm`: it converges in the
    background while the PID flies) and in charge from the hand-over to the hand-back."""

    def __init__(self, rates, flight):
        from ..sampling import as_estimator

        self.rates = as_estimator(rates)
        self.flight = flight
        self._flight_step = as_estimator(flight)
        self.mode = "pid"
        self.warmed = False
        self.last_flight = None

    def reset(self, q0) -> None:
        self.rates.reset(q0)
        self.mode = "pid"
        self.warmed = False
        self.last_flight = None

    def warm(self, q, dq, voltages) -> None:
        """Start the flatness part's estimator from ``q``, ``dq`` under ``voltages``."""
        if getattr(self.flight, "uses_inputs", False):   # the model observer
            self.flight.reset(q, dq, voltages=voltages)
        else:
            self._flight_step.reset(q)
        self.warmed = True

    def start(self) -> None:
        """The flatness controller flies: its estimator's output from the next sample on."""
        self.mode = "flight"

    def stop(self) -> None:
        """Back to the PID's rates."""
        self.mode = "pid"

    def update(self, q_meas, V_applied=(0.0, 0.0)):
        out = self.rates.update(q_meas, V_applied)
        if self.warmed and self.mode != "done":
            self.last_flight = self._flight_step.update(q_meas, V_applied)
            if self.mode == "flight":
                return self.last_flight
        return out

    def to_dict(self) -> dict:
        f = self.flight.to_dict() if hasattr(self.flight, "to_dict") else type(self.flight).__name__
        r = self.rates.to_dict() if hasattr(self.rates, "to_dict") else type(self.rates).__name__
        return {"type": "HandoverEstimator", "pid": r, "flight": f}


class HandoverController:
    """The PID in :data:`PID_PHASES`, the flatness controller in between (module docstring).

    Parameters
    ----------
    plan : HandoverPlan
    hover : HoverLoop
        The model-free loops (:class:`~heli_lib.identify.bootstrap.HoverLoop`).
    flatness : FlatnessController
        Designed on the parameters so far, for ``plan`` (its time axis).
    estimator : HandoverEstimator
        Switched at the hand-over and the hand-back.
    actuator : Actuator
    preload : float
        The voltage-sum integrator at the start, V.
    """

    def __init__(self, plan, hover, flatness, estimator, actuator, preload: float = 0.0):
        self.plan, self.hover, self.flatness = plan, hover, flatness
        self.estimator, self.actuator = estimator, actuator
        self.preload = float(preload)
        self.reset()

    def reset(self) -> None:
        self.hover.reset()
        self.hover.I_s = self.preload
        self.flatness.reset()
        self.active = "pid"
        #: what the hand-over found: time, elevation error, rates, the integrators set
        self.handover: dict = {}
        self.handback: dict = {}
        self.refused = False
        self._last_V = (0.0, 0.0)
        self._avg = (0.0, 0.0)
        self._alpha = min(1.0, getattr(self.hover, "Ts", 1e-3) / AVERAGE_TIME)

    def sample(self, t: float, q, dq, yd=None):
        phase = self.plan.phase(t)
        if (not self.estimator.warmed and phase == "pid_takeoff" and self.hover.lifted
                and t >= self.plan.takeoff_time - self.plan.settle_time):
            # the settled hover: the flatness part's estimator starts in the background
            self.estimator.warm(list(q), list(dq), self._avg)
        if self.refused:        # the PID flies the soft landing the refusal asked for
            return self.hover.sample(t, q, dq, yd)
        if self.active == "pid" and phase == "flight" and not self.handover:
            y2 = self.plan.jets(t, 0)[1][0] if yd is None else yd[1][0]
            e2 = abs(q[1] - y2)
            rate = max(abs(float(dq[1])), abs(float(dq[2])))
            if not (e2 < SETTLED_ERROR and rate < SETTLED_RATE and self.hover.lifted):
                from ..rig.safety import SafetyFault

                # no hand-over to a body that does not hover where the flight starts: the
                # flight's first sample would be a jump. The PID, flying, lands it softly
                self.refused = True
                raise SafetyFault("handover", (
                    f"hand-over at t = {t:.2f} s refused: the PID's hover has not settled "
                    f"(elevation error {math.degrees(e2):.2f} deg, rates "
                    f"{math.degrees(rate):.1f} deg/s; at most "
                    f"{math.degrees(SETTLED_ERROR):g} deg and "
                    f"{math.degrees(SETTLED_RATE):g} deg/s)"), land=True)
            q, dq = self._hand_over(t, q, dq, yd)
        elif self.active == "flight" and phase in PID_PHASES + ("rampdown",):
            return self._hand_back(t, q, dq, yd)
        if self.active == "flight":
            return self.flatness.sample(t, q, dq, yd)
        return self.hover.sample(t, q, dq, yd)

    def _hand_over(self, t, q, dq, yd):
        K_f = self.actuator.K_f
        # what the PID applies (its integrators and its proportional part on what is left
        # of the error), averaged over AVERAGE_TIME: the encoder steps make each sample's
        # derivative part noise
        V = self._avg
        V_s, V_d = V[0] + V[1], V[0] - V[1]
        est = self.estimator
        if est.last_flight is None:      # not warmed (a settle phase shorter than a sample)
            est.warm(list(q), list(dq), V)
        else:                            # the flatness controller's own estimate from now on
            q, dq = est.last_flight
        xi = bumpless_integrators(self.flatness, t, q, (K_f * V_s, K_f * V_d), yd, dq)
        self.flatness.reset(xi)
        est.start()
        self.active = "flight"
        self.handover = {"t": t, "q2": float(q[1]), "q3": float(q[2]), "V_s": V_s,
                         "V_d": V_d, "xi": list(xi)}
        return q, dq

    def _hand_back(self, t, q, dq, yd):
        # the PID's integrators shifted so that its first command is the last applied one
        self.estimator.stop()
        self.active = "pid"
        self.hover.sample(t, q, dq, yd)
        V_s, V_d = self.hover._cmd
        Vb, Vf = self._last_V
        self.hover.I_s += (Vb + Vf) - V_s
        self.hover.I_d += (Vb - Vf) - V_d
        self.hover._cmd = (Vb + Vf, Vb - Vf)
        self.handback = {"t": t, "q2": float(q[1]), "V_s": Vb + Vf, "V_d": Vb - Vf}
        K_f = self.actuator.K_f
        return self.actuator.command(K_f * Vb, K_f * Vf)

    def applied(self, V_b: float, V_f: float) -> None:
        self._last_V = (V_b, V_f)
        a = self._alpha
        self._avg = (self._avg[0] + a * (V_b - self._avg[0]), self._avg[1] + a * (V_f - self._avg[1]))
        if self.active == "flight":
            self.flatness.applied(V_b, V_f)
        elif self.hover.lifted:
            # on the table the integrator's rise is scheduled, not fed back: the safety
            # layer's slew limit must not take the preload away again
            self.hover.applied(V_b, V_f)

    @property
    def gains(self):
        return self.flatness.gains

    def to_dict(self) -> dict:
        return {"type": "Handover", "pid": self.hover.to_dict(),
                "flatness": self.flatness.to_dict(), "preload": self.preload,
                "pid_phases": list(PID_PHASES)}


def _takeoff_hover_max(params, actuator, rest: float, y0: float) -> tuple[float, float]:
    """Largest hover voltage per motor from the table to ``y0`` (V) and where (rad)
    (:func:`heli_lib.rig.supervisor.hover_voltages_along`: a fitted file's ``[lumped]``)."""
    from ..rig.supervisor import hover_voltages_along

    grid = np.linspace(y0, rest, 12)
    V = hover_voltages_along(params, grid, actuator.K_f)
    j = int(np.argmax(V))
    return float(V[j]), float(grid[j])


def lift_voltages(params, actuator, rest: float, lift_time: float = LIFT_TIME):
    """``(need, rate)``: the voltage sum that holds the body at the table against gravity,
    V, from the coefficients of (27) (a fitted file's ``[lumped]``: the bootstrap's
    gravity) on this rig's K_f, and the rate, V/s, at which the take-off's integrator
    rises from :data:`PRELOAD` of it.

    The body lifts only once the thrust also overcomes the elevation's breakaway torque
    (``friction.static[1]`` over the arm a_x): on a light rig that is a large part of
    what lifts it (rig 118 of the Monte Carlo: 1.26 V of gravity, 0.55 V of friction). A
    rate that is a share of the gravity alone lifted that body only after the climb had
    begun, and the climb's error grew past the supervisor's 8°; this rate reaches
    :data:`LIFT_MARGIN` times the sum half a second before the climb.

    >>> from heli_lib.params import Parameters
    >>> import math
    >>> p = Parameters.default()
    >>> need, rate = lift_voltages(p, p.actuator, math.radians(27.5))
    >>> round(need, 2), round(rate, 2)
    (4.74, 1.89)
    """
    from ..control.coefficients import Coefficients

    c = Coefficients.from_parameters(params)
    need = max(c.hover_thrust(rest), 0.0) / actuator.K_f
    lift = need + float(params.friction.static[1]) / (c.a_x * actuator.K_f)
    rate = (LIFT_MARGIN * lift - PRELOAD * need) / max(lift_time - 0.5, 0.5)
    return need, max(rate, MIN_LIFT_RATE)


def check_handover(params, plan: HandoverPlan, actuator, config):
    """The checks of a hand-over run before the rig starts (see the module docstring);
    returns the flight part's :class:`~heli_lib.rig.supervisor.PlanReport`, raises
    :class:`~heli_lib.rig.supervisor.PlanError`."""
    from ..rig.supervisor import PlanError, check_plan
    from .bootstrap import check_bootstrap_envelope

    ref = plan.preset
    y0 = float(ref.y2.initial)
    y_end = float(ref.evaluate(plan.cut, 0)[1, 0])
    try:
        check_bootstrap_envelope(config, (math.degrees(y0), math.degrees(y_end)))
    except PlanError as exc:
        raise PlanError(str(exc).replace("bootstrap:", "hand-over: take-off or landing:")) from None
    V, q2 = _takeoff_hover_max(params, actuator, plan.rest_elevation, y0)
    allowed = config.supervisor.hover_margin * actuator.voltage_limit
    if not V <= allowed:
        raise PlanError(f"hand-over: the PID's climb needs {V:.1f} V per motor to hover at "
                        f"{math.degrees(q2):.1f} deg with the parameters "
                        f"{getattr(params, 'source', '?')}, more than {allowed:.1f} V; the rig "
                        "was not started")
    # the flight part: what the flatness controller flies, from hover to hover
    return check_plan(params, ref if plan.duration_preset is None else _cut(ref, plan.cut),
                      actuator, config.supervisor)


def _cut(ref, T):
    import dataclasses

    return dataclasses.replace(ref, duration=float(T))


def run_handover(rig, ref, out="run.csv", params=None, overrun: str = "log",
                 status: Callable[[dict], None] | None = None, overwrite: bool = False,
                 estimator: str = "observer", gains=None):
    """Fly reference ``ref`` on ``rig`` with the PID's take-off and landing around it;
    returns ``(RunResult, csv path)`` as :func:`heli_lib.rig.experiment.run_experiment`.

    ``params``: what the controllers believe (the PID takes only its gains' scale and the
    preload from it, the flatness controller everything). The checks of
    :func:`check_handover` run before the rig is touched (a refusal closes it untouched).
    """
    from ..control.estimator import VelocityEstimator
    from ..control.select import make_controller, make_estimator
    from ..params import Parameters
    from ..rig.experiment import check_output, fly_plan
    from .bootstrap import RATE_CUTOFF_HZ, HoverLoop

    params = Parameters.default() if params is None else params
    try:
        check_output(Path(out), overwrite)
        cfg = rig.config
        rest = float(cfg.rest_angles[1])
        plan = handover_plan(ref, rest, rig.sample_time)
        actuator = params.actuator.on_rig(cfg.motors)
        report = check_handover(params, plan, actuator, cfg)
    except BaseException:
        rig.close()
        raise
    need, lift_rate = lift_voltages(params, actuator, rest, plan.lift_time)
    hover = HoverLoop(plan, params, actuator, rest, gains, lift_rate, plan.lift_gap,
                      rig.sample_time)
    flat = make_controller("flatness", params, plan, actuator=actuator)
    flight_est = make_estimator(estimator, params, rig.sample_time,
                                noise_counts=float(getattr(rig, "noise_counts", 0.0) or 0.0),
                                counts_per_rev=[e.counts_per_rev for e in cfg.encoders],
                                actuator=actuator)
    est = HandoverEstimator(VelocityEstimator(rig.sample_time, cutoff_hz=RATE_CUTOFF_HZ),
                            flight_est)
    ctl = HandoverController(plan, hover, flat, est, actuator, preload=PRELOAD * need)
    name = getattr(ref, "name", "handover")
    return fly_plan(rig, plan, ctl, est, actuator, params, report, Path(out), name,
                    overrun=overrun, status=status, overwrite=overwrite)
