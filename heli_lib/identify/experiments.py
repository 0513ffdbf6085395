"""The identification experiments: references flown in closed loop by the rig runtime.

Each experiment is a :class:`~heli_lib.control.reference.Reference` from hover at q = 0 back
to hover, which :func:`heli_lib.rig.experiment.run_experiment` wraps in take-off and landing
and flies under the safety layer with the flatness controller of the *start* parameters.
Closed loop keeps the rig in its envelope while the references excite what the estimator
needs (:mod:`heli_lib.symbolic.identify` names it):

``balance``
    Hover at four elevations (-20°, -10°, +10°, 0°), 4 s each: the static balance of thrust
    and gravity at several q2 separates a1 (cos q2) from the sin q2 terms and fixes them
    against the thrust lever K_f a_x.
``excite``
    A multisine on the elevation (about ±4°, 0.12-0.9 Hz) and one on the travel (about
    ±5°, 0.07-0.3 Hz) at once, 45 s, faded in and out by Gevrey steps. The travel's acceleration needs
    pitch, so pitch and the thrust difference move too: d22 and the gravity terms from the
    elevation, d11 from the travel, d33, K_f a_y and a3 from the pitch.
``travel``
    Travel out by 160° and back, 16 s each way: a range of travel rates of both signs for
    the viscous and Coulomb friction of the travel joint and more travel inertia data.
``validate``
    15 s of elevation and travel together, held out of the fit: the model identified from
    the others is judged on it.

With 5 s take-off, 5 s landing and 1.5 s ramp-down each, the set takes
:func:`total_rig_time` = 175 s of rig time (at most 3 minutes).

The set is checked before anything flies (:func:`check_envelope`): the flat
parametrization of the start parameters gives pitch and voltages along each reference,
and the elevation and pitch must stay inside the rig file's envelope with a margin.

>>> refs = experiment_set()
>>> list(refs), round(total_rig_time(refs), 1)
(['balance', 'excite', 'travel', 'validate'], 175.0)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.gevrey import Transition
from ..control.reference import Reference, Signal

__all__ = ["Multisine", "ExcitedSignal", "experiment_set", "check_envelope", "ExperimentError", "friction_pitch",
           "short_experiments", "full_experiments", "total_rig_time", "TAKEOFF_TIME", "LANDING_TIME", "RAMPDOWN_TIME", "MAX_RIG_TIME"]

TAKEOFF_TIME = 5.0
LANDING_TIME = 5.0
RAMPDOWN_TIME = 1.5   # the FlightPlan's default
MAX_RIG_TIME = 180.0  # s: the whole set, take-offs and landings included


class ExperimentError(ValueError):
    """An experiment cannot be flown safely; the message names it, the time and the limit."""


@dataclass(frozen=True)
class Multisine:
    """Σ a_k sin(2π f_k (t - t0) + φ_k), multiplied by a window that rises from 0 to 1 by a
    Gevrey step at ``t0`` and falls back at ``t1`` (length ``ramp``), so every derivative
    starts and ends at zero. Derivatives by Leibniz's rule.

    >>> m = Multisine((0.1,), (0.5,), (0.0,), t0=1.0, t1=9.0, ramp=2.0)
    >>> m.evaluate(np.array([0.0, 10.0]), 3).tolist() == [[0.0, 0.0]] * 4
    True
    """

    amplitudes: tuple[float, ...]
    freqs_hz: tuple[float, ...]
    phases: tuple[float, ...]
    t0: float
    t1: float
    ramp: float

    def _window(self) -> Signal:
        return Signal(0.0, (Transition(self.t0, self.ramp, 0.0, 1.0),
                            Transition(self.t1 - self.ramp, self.ramp, 1.0, 0.0)))

    def evaluate(self, t, order: int = 5) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        w = self._window().evaluate(t, order)
        s = np.zeros((order + 1,) + t.shape)
        for a, f, ph in zip(self.amplitudes, self.freqs_hz, self.phases):
            om = 2 * math.pi * f
            x = om * (t - self.t0) + ph
            for n in range(order + 1):
                # d^n/dt^n sin(x) = om^n sin(x + n π/2)
                s[n] += a * om**n * np.sin(x + n * math.pi / 2)
        out = np.zeros_like(s)
        for n in range(order + 1):
            for k in range(n + 1):
                out[n] += math.comb(n, k) * w[k] * s[n - k]
        return out

    def to_dict(self) -> dict:
        return {"amplitudes": list(self.amplitudes), "freqs_hz": list(self.freqs_hz),
                "phases": list(self.phases), "t0": self.t0, "t1": self.t1, "ramp": self.ramp}


@dataclass(frozen=True)
class ExcitedSignal:
    """A :class:`~heli_lib.control.reference.Signal` plus a :class:`Multisine`; the same
    interface, so a :class:`~heli_lib.control.reference.Reference` takes it."""

    base: Signal
    excitation: Multisine

    @property
    def initial(self) -> float:
        return self.base.initial

    @property
    def final(self) -> float:
        return self.base.final

    def evaluate(self, t, order: int = 5) -> np.ndarray:
        return self.base.evaluate(t, order) + self.excitation.evaluate(t, order)

    def evaluate_scalar(self, t: float, order: int = 5) -> list[float]:
        return self.evaluate(np.array([float(t)]), order)[:, 0].tolist()

    def to_dict(self) -> dict:
        return {"base": self.base.to_dict(), "multisine": self.excitation.to_dict()}


def _deg(x: float) -> float:
    return math.radians(x)


def balance(scale: float = 1.0) -> Reference:
    """Hover at -20°, -10°, +10° and 0° elevation, 4 s each (4 s transitions).

    Gentle transitions: a rig lighter than the start file needs less thrust than the
    controller believes, and a quick descent would ask for (nearly) none."""
    levels = tuple(scale * x for x in (-20.0, -10.0, 10.0, 0.0))
    trs, t, prev = [], 2.0, 0.0
    for lv in levels:
        trs.append(Transition(t, 4.0, _deg(prev), _deg(lv)))
        t += 4.0 + 4.0
        prev = lv
    return Reference(Signal(0.0), Signal(0.0, tuple(trs)), t, "balance")


def _schroeder(n):
    return tuple(-math.pi * k * (k + 1) / n for k in range(1, n + 1))


def excite(scale: float = 1.0, travel_scale: float = 1.0, duration: float = 45.0) -> Reference:
    """Elevation and travel multisines around hover (phases by Schroeder's rule: low crest);
    ``scale`` multiplies every amplitude, ``travel_scale`` the travel's once more.

    The pitch the travel's acceleration needs falls as the hover thrust grows
    (q3 ≈ -d11 q1'' / (a_x u1)): a rig that needs more thrust than the start file gets a
    larger travel multisine (``travel_scale`` > 1), so that its pitch still moves enough for
    d33, a3, a4 and the pitch friction, and a lighter one a smaller, so that its pitch
    stays as far from its stops. ``duration``: 45 s in the full set; the Monte Carlo's
    :func:`short_experiments` flies the same lines in less."""
    T = duration
    f2 = (0.12, 0.23, 0.41, 0.63, 0.9)
    a2 = tuple(_deg(scale * x) for x in (2.1, 1.4, 0.7, 0.3, 0.1))
    # the travel's acceleration needs pitch: its 0.55 Hz line makes pitch move quickly
    # (±4°), which the pitch friction's viscous part needs
    f1 = (0.07, 0.13, 0.21, 0.3, 0.55)
    a1 = tuple(_deg(scale * travel_scale * x) for x in (2.4, 1.8, 1.0, 0.5, 0.25))
    y2 = ExcitedSignal(Signal(0.0), Multisine(a2, f2, _schroeder(len(f2)), 1.0, T - 1.0, 4.0))
    y1 = ExcitedSignal(Signal(0.0), Multisine(a1, f1, _schroeder(len(f1)), 1.0, T - 1.0, 4.0))
    return Reference(y1, y2, T, "excite")


def validate(scale: float = 1.0) -> Reference:
    """Held out of the fit: elevation up 8° and back while travel turns by 40° (15 s)."""
    e, a = _deg(-8.0 * scale), _deg(40.0 * scale)
    return Reference(Signal(0.0, (Transition(2.0, 10.0, 0.0, a),)),
                     Signal(0.0, (Transition(1.0, 5.0, 0.0, e), Transition(8.0, 5.0, e, 0.0))),
                     15.0, "validate")


def travel(scale: float = 1.0) -> Reference:
    """Travel out by 160° in 16 s and back in 16 s, at hover elevation.

    Gentle: the pitch that the travel acceleration needs grows as d11 / (a_x u1), by half
    again on a rig that is heavier in travel and lighter in hover than the start file."""
    a = _deg(160.0 * scale)
    return Reference(Signal(0.0, (Transition(1.0, 16.0, 0.0, a), Transition(18.0, 16.0, a, 0.0))),
                     Signal(0.0), 35.0, "travel")


#: The experiments by name, in the order they are flown.
EXPERIMENTS = {"balance": balance, "excite": excite, "travel": travel, "validate": validate}


def experiment_set(names=None, scale: float = 1.0, travel_scale: float = 1.0) -> dict[str, Reference]:
    """The references of the experiments ``names`` (default: all, in order); ``scale``
    multiplies their amplitudes (elevations, travel angles, multisines), ``travel_scale``
    the travel multisine of ``excite`` once more (:func:`excite`)."""
    names = list(EXPERIMENTS) if names is None else list(names)
    for n in names:
        if n not in EXPERIMENTS:
            raise ExperimentError(f"unknown experiment {n!r}: expected one of {', '.join(EXPERIMENTS)}")
    return {n: (EXPERIMENTS[n](scale, travel_scale) if n == "excite" else EXPERIMENTS[n](scale))
            for n in names}


def total_rig_time(refs: dict[str, Reference], handover: bool = False) -> float:
    """Rig time of flying ``refs``: each with take-off, landing and ramp-down (with
    ``handover`` the PID's, :func:`heli_lib.identify.handover.handover_plan`).

    >>> refs = experiment_set()
    >>> round(total_rig_time(refs, handover=True) - total_rig_time(refs), 1)
    2.0
    """
    if handover:
        from .handover import CLIMB_TIME, LIFT_TIME, PID_LANDING_TIME, SETTLE_TIME

        per = LIFT_TIME + CLIMB_TIME + SETTLE_TIME + PID_LANDING_TIME + RAMPDOWN_TIME
    else:
        per = TAKEOFF_TIME + LANDING_TIME + RAMPDOWN_TIME
    return sum(r.duration + per for r in refs.values())


def check_envelope(refs: dict[str, Reference], params, config, margin_deg: float = 3.0,
                   pitch_max_deg: float | None = None, rig_time: bool = True) -> None:
    """Refuse a set that would leave the rig's envelope or take too long.

    Elevation (the reference itself) and pitch (from the flat parametrization of ``params``)
    must stay ``margin_deg`` inside ``config.safety`` (the pitch also within
    ``pitch_max_deg`` if given); voltages inside ``v_max``; with ``rig_time`` the whole
    set within :data:`MAX_RIG_TIME`.
    """
    from ..control.errors import InfeasibleReferenceError, SingularityError
    from ..control.feasibility import check_reference

    s = config.safety
    e_lo, e_hi, p_lim = (math.degrees(x) for x in (s.elevation_min, s.elevation_max,
                                                    s.pitch_limit))
    lo, hi = e_lo + margin_deg, e_hi - margin_deg
    pitch = p_lim - margin_deg if pitch_max_deg is None else min(p_lim - margin_deg, pitch_max_deg)
    for name, ref in refs.items():
        t = np.arange(0.0, ref.duration, 0.01)
        q2 = np.degrees(ref.evaluate_array(t, 0)[1, 0])
        bad = np.flatnonzero((q2 < lo) | (q2 > hi))
        if bad.size:
            j = bad[0]
            raise ExperimentError(f"experiment {name!r} leaves the envelope: elevation "
                                  f"{q2[j]:.1f}° at t = {t[j]:.2f} s, allowed [{lo:g}°, {hi:g}°] "
                                  f"(rig file {e_lo:g}..{e_hi:g}° "
                                  f"less a {margin_deg:g}° margin)")
        try:
            report = check_reference(params, ref, dt=0.02, pitch_limit_deg=pitch,
                                     approximate=True)
        except (InfeasibleReferenceError, SingularityError) as exc:
            raise ExperimentError(f"experiment {name!r} leaves the envelope: {exc} (pitch limit "
                                  f"{p_lim:g}° less a {margin_deg:g}° margin"
                                  + (f", at most {pitch_max_deg:g}°" if pitch_max_deg else "")
                                  + ")") from None
        q3f = np.degrees(friction_pitch(params, report.flat))
        j = int(np.argmax(np.abs(q3f)))
        if abs(q3f[j]) > p_lim - margin_deg:
            raise ExperimentError(
                f"experiment {name!r} leaves the envelope: the pitch that also turns the travel "
                f"against its friction reaches {q3f[j]:.1f}° at t = {report.flat.t[j]:.2f} s "
                f"(the frictionless reference needs {math.degrees(report.flat.q[2, j]):.1f}°), "
                f"allowed ±{p_lim - margin_deg:g}° (pitch limit {p_lim:g}° less a "
                f"{margin_deg:g}° margin)")
    total = total_rig_time(refs)
    if rig_time and total > MAX_RIG_TIME:
        raise ExperimentError(f"the experiments take {total:.1f} s of rig time, more than "
                              f"{MAX_RIG_TIME:g} s")


def friction_pitch(params, flat) -> np.ndarray:
    """Pitch, rad, along the flat trajectory ``flat`` once the travel's friction is overcome too.

    The flat parametrization of (27) knows no friction: its pitch turns the travel with
    ``-a_x u1 cos q2 sin q3 = d11 q1'' + ...``. The rig's travel joint also needs the
    friction torque ``b1 q1' + c1 s`` (``s`` the direction of motion, at rest the direction
    the reference pulls), and the flatness controller gets it, with some lag, from its
    integrators and its observer: the pitch becomes
    ``asin(sin q3 - (b1 q1' + static_1 s) / (a_x u1 cos q2))``. The breakaway torque
    ``static_1`` stands for the Coulomb one throughout: while the controller lags, the
    travel sticks and breaks away again. On a light rig (small u1) this adds 5-7° to the
    travel experiment's pitch.

    >>> from heli_lib.params import Parameters
    >>> from heli_lib.control.feasibility import check_reference
    >>> p = Parameters.default()
    >>> flat = check_reference(p, travel(), dt=0.05).flat
    >>> q3, q3f = np.degrees(np.abs(flat.q[2]).max()), np.degrees(np.abs(friction_pitch(p, flat)).max())
    >>> round(float(q3), 1), bool(q3f > q3 + 2.0)
    (11.2, True)
    """
    from ..control.coefficients import Coefficients

    coeffs = Coefficients.from_parameters(params, True)
    fr = params.friction
    q2, q3, dq1 = flat.q[1], flat.q[2], flat.dq[0]
    # at rest the reference pulls the way its pitch turns the travel (q1'' ~ -sin q3); a
    # reference at rest that does not pull leaves the friction nothing to hold
    pull = np.where(np.abs(q3) > 1e-9, -np.sign(q3), 0.0)
    s = np.where(np.abs(dq1) > 1e-3, np.sign(dq1), pull)
    tau = float(fr.viscous[0]) * dq1 + float(fr.static[0]) * s
    sin_q3 = np.sin(q3) - tau / (coeffs.a_x * flat.u1 * np.cos(q2))
    return np.arcsin(np.clip(sin_q3, -1.0, 1.0))


# -- the shortened set of the Monte Carlo (heli_lib.identify.montecarlo) -----------------

def short_experiments(excite_time: float = 20.0, travel_time: float = 8.0,
                      scale: float = 1.0, travel_scale: float = 1.0) -> dict[str, Reference]:
    """A shortened version of the experiments flown after the bootstrap
    (:data:`heli_lib.identify.run.DEFAULT_SET`).

    The same excitation (multisine lines and amplitudes, travel range) in less time:
    ``excite`` lasts ``excite_time`` s (45 s in the full set) with the same lines;
    ``travel`` turns out by 160° and back in ``travel_time`` s each way (16 s).
    ``validate`` is left out: the Monte Carlo judges the identified file by flying it.
    ``scale`` multiplies the amplitudes of ``excite``, ``travel_scale`` its travel
    multisine once more, as in :func:`~heli_lib.identify.experiments.experiment_set`;
    ``travel`` keeps its range and takes ``travel_time / sqrt(scale)`` each way instead
    (the pitch its acceleration needs falls as ``scale``, its rates, which the friction
    needs, only as ``sqrt(scale)``), down to half the rates (``scale`` 0.25: 16 s); below,
    its range shrinks as ``4 scale``. A light rig gets at most 16 s more rig time.

    The defaults are the shortest set tried that identifies as well as the full one: on
    eight rigs of the study (indices 0-4 and 8-10, seed 2004) the full set (150 s of rig
    time with the bootstrap) recovered the lumped ratios within 1.5 % and the friction
    within 100 % (the pitch's viscous coefficient b3, 0.002 N m s/rad on the defaults,
    estimated at 0 on one rig); these defaults (110 s) within 1.9 % and 25.6 %. Fifteen seconds of
    ``excite`` (104 s) gave 2.0 % and 26.9 %, and three rigs over 25 %; the faster
    travel moves pitch faster, which the pitch friction needs.

    >>> refs = short_experiments()
    >>> {k: r.duration for k, r in refs.items()}
    {'excite': 20.0, 'travel': 19.0}
    """
    if not min(excite_time, travel_time, scale) > 0:
        raise ValueError("short_experiments: the times and the scale must be positive, got "
                         f"{excite_time}, {travel_time}, {scale}")

    excite_ref = excite(scale, travel_scale, duration=excite_time)
    # the travel slows down before it shrinks: its pitch falls with its acceleration
    # (scale), its rates (which the friction needs) only as sqrt(scale) down to half, then
    # the range shrinks
    s = min(scale, 1.0)
    Tt = travel_time * min(1.0 / math.sqrt(s), 2.0)
    a = math.radians(160.0 * min(1.0, 4.0 * s))
    travel = Reference(Signal(0.0, (Transition(1.0, Tt, 0.0, a),
                                    Transition(2.0 + Tt, Tt, a, 0.0))),
                       Signal(0.0), 3.0 + 2 * Tt, "travel")
    return {"excite": excite_ref, "travel": travel}


def full_experiments(scale: float = 1.0, travel_scale: float = 1.0) -> dict[str, Reference]:
    """The full experiments flown after the bootstrap, without ``validate``.

    >>> list(full_experiments())
    ['excite', 'travel']
    """
    from .run import DEFAULT_SET

    return experiment_set([n for n in DEFAULT_SET if n != "validate"], scale=scale,
                          travel_scale=travel_scale)
