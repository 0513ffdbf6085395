"""Measures for comparing controllers and estimators on the same runs.

- :func:`hold_ripple`: the high-frequency part of the motor voltages while the reference
  holds still (the chatter of quantized encoders): ``V`` minus its 51-sample moving
  average, on the samples whose whole window lies in a hold.
- :func:`with_step_torque`: a step of external torque on one joint at a given time, for
  disturbance rejection.
- :func:`tune_lqr_weights`: the LQR's weights scaled until it uses the flatness
  controller's peak voltage on the presets (how the default :class:`LQRWeights` were found).

>>> from heli_lib.sim.scenarios import make_scenario
>>> res = make_scenario("elevation").run(duration=2.0)
>>> r = hold_ripple(res)
>>> sorted(r), bool(r["std"] < 0.1)
(['p2p', 'samples', 'std'], True)
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["hold_ripple", "hold_mask", "with_step_torque", "tune_lqr_weights", "peak_voltage",
           "flight_of_log", "travel_move", "elevation_step", "run_reference", "summary"]


def hold_mask(q_ref: np.ndarray, window: int = 51, t=None, after: float = 0.0) -> np.ndarray:
    """Samples whose whole ``window`` (centred) lies where both references are constant,
    and (with ``t``) at or after ``after`` seconds."""
    ref = np.asarray(q_ref, float)
    const = np.zeros(ref.shape[1], dtype=bool)
    const[1:] = (np.abs(np.diff(ref, axis=1)) < 1e-12).all(axis=0)
    const[0] = const[1] if const.size > 1 else True
    half = window // 2
    # a sample is in a hold if every sample within ±half is (erosion by a running count)
    c = np.concatenate([[0], np.cumsum(~const)])
    idx = np.arange(const.size)
    lo, hi = np.clip(idx - half, 0, const.size), np.clip(idx + half + 1, 0, const.size)
    mask = (c[hi] - c[lo] == 0) & (idx >= half) & (idx < const.size - half)
    if t is not None:
        mask &= np.asarray(t) >= after
    return mask


def hold_ripple(res, window: int = 51, after: float = 0.0) -> dict:
    """High-frequency voltage during holds: the larger over both motors of the standard
    deviation and of the peak-to-peak of ``V - moving_average(V, window)``, V.

    ``res`` has ``t``, ``V`` (2, N) and ``q_ref`` (2, N) (a :class:`SimResult`, or any
    object with these, e.g. from a rig log); ``after`` skips a take-off.
    """
    V = np.asarray(res.V, float)
    mask = hold_mask(res.q_ref, window, res.t, after)
    if not mask.any():
        raise ValueError("hold_ripple: the run has no hold as long as the window")
    k = np.ones(window) / window
    hf = [(V[i] - np.convolve(V[i], k, mode="same"))[mask] for i in range(2)]
    return {"std": float(max(h.std() for h in hf)), "p2p": float(max(np.ptp(h) for h in hf)),
            "samples": int(mask.sum())}


def peak_voltage(res) -> float:
    """Largest ``abs(V)`` of either motor over the run, V."""
    return float(np.abs(res.V).max())


class _StepTorque:
    """Wraps a controller; from ``t_step`` on the plant feels the extra joint torque."""

    def __init__(self, controller, plant, t_step: float, tau):
        self.inner, self.plant, self.t_step = controller, plant, float(t_step)
        self.tau = [float(x) for x in tau]
        self._base = list(plant.tau_ext)

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def reset(self, *a):
        self.plant.tau_ext = list(self._base)
        self.inner.reset(*a)

    def sample(self, t, q, dq, yd=None):
        if t >= self.t_step:
            self.plant.tau_ext = [b + x for b, x in zip(self._base, self.tau)]
        return self.inner.sample(t, q, dq, yd)

    def applied(self, V_b, V_f):
        self.inner.applied(V_b, V_f)


def with_step_torque(scenario, joint: int, torque: float, t_step: float = 2.0):
    """Make ``scenario`` (from :func:`~heli_lib.sim.scenarios.make_scenario`) feel a step
    torque ``torque`` (N m) on ``joint`` (0 travel, 1 elevation, 2 pitch) from ``t_step``.

    >>> from heli_lib.sim.scenarios import make_scenario
    >>> scn = with_step_torque(make_scenario("elevation"), 1, 0.05, t_step=0.1)
    >>> res = scn.run(duration=0.3)
    >>> scn.plant.tau_ext
    [0.0, 0.05, 0.0]
    """
    tau = [0.0, 0.0, 0.0]
    tau[joint] = float(torque)
    scenario.controller = _StepTorque(scenario.controller, scenario.plant, t_step, tau)
    return scenario


def tune_lqr_weights(params=None, base=None, rel_tol: float = 0.02, iterations: int = 12,
                     estimator: str = "observer", verbose: bool = False):
    """Scale :class:`~heli_lib.control.lqr.LQRWeights` until the LQR's peak voltage equals
    the flatness controller's on each preset, on the full plant.

    The travel states' excursions (q1, q1', ξ1) are scaled by bisection on the travel
    preset, then the elevation states' (q2, q2', ξ2) on the elevation preset (which does not
    move the travel). Smaller excursions mean larger gains and more voltage. Returns
    ``(weights, report)``; ``report`` has the scales and the peak voltages of both.
    """
    from ..control.lqr import LQRWeights
    from .. import Parameters
    from .scenarios import make_scenario

    params = Parameters.default() if params is None else params
    w = LQRWeights() if base is None else base
    report = {}
    scales = {"travel": 1.0, "elevation": 1.0}
    for name in ("travel", "elevation"):
        target = peak_voltage(make_scenario(name, params=params, estimator=estimator).run())
        lo, hi = math.log(0.1), math.log(10.0)
        best = None
        for _ in range(iterations):
            mid = 0.5 * (lo + hi)
            trial = w.scaled(**{name: math.exp(mid)})
            v = peak_voltage(make_scenario(name, params=params, estimator=estimator,
                                           controller="lqr", lqr_weights=trial).run())
            if verbose:
                print(f"{name}: scale {math.exp(mid):.4f} -> peak {v:.3f} V (target {target:.3f} V)")
            best = (math.exp(mid), v)
            if abs(v - target) <= rel_tol * target:
                break
            if v > target:      # too much voltage: accept larger excursions
                lo = mid
            else:
                hi = mid
        scales[name] = best[0]
        w = w.scaled(**{name: best[0]})
        report[name] = {"scale": best[0], "peak_lqr": best[1], "peak_flatness": target}
    return w, report


def flight_of_log(path):
    """The flight phase (after take-off, before landing) of a rig run log, as an object with
    ``t``, ``q`` (3, N, measured), ``q_ref`` (2, N) and ``V`` (2, N) for :func:`hold_ripple`.
    """
    from types import SimpleNamespace

    from ..rig.plan import PHASES
    from ..runlog import read_run

    cols, meta = read_run(path)
    fl = np.asarray(cols["phase"]) == PHASES.index("flight")
    if not fl.any():
        raise ValueError(f"{path}: the log has no flight phase")

    def rows(*names):
        return np.array([np.asarray(cols[n], float)[fl] for n in names])

    q, q_ref = rows("q1", "q2", "q3"), rows("q1_ref", "q2_ref")
    return SimpleNamespace(t=np.asarray(cols["t"], float)[fl], q=q, q_ref=q_ref,
                           V=rows("V_b", "V_f"), errors=q[:2] - q_ref, meta=meta)


def travel_move(angle: float, transition: float, t0: float = 1.0, hold: float = 3.0):
    """A travel move by ``angle`` (rad) in ``transition`` seconds at constant elevation,
    starting at ``t0`` and held ``hold`` seconds after."""
    from ..control.gevrey import Transition
    from ..control.reference import Reference, Signal

    return Reference(Signal(0.0, (Transition(t0, transition, 0.0, angle),)), Signal(0.0),
                     t0 + transition + hold, f"travel {math.degrees(angle):.0f} deg in {transition:g} s")


def elevation_step(amplitude: float, transition: float, t0: float = 1.0, hold: float = 3.0):
    """An elevation change by ``amplitude`` (rad; negative raises the body) in
    ``transition`` seconds, travel held."""
    from ..control.gevrey import Transition
    from ..control.reference import Reference, Signal

    return Reference(Signal(0.0), Signal(0.0, (Transition(t0, transition, 0.0, amplitude),)),
                     t0 + transition + hold,
                     f"elevation {math.degrees(amplitude):.0f} deg in {transition:g} s")


def run_reference(reference, controller: str = "flatness", estimator: str = "observer",
                  params=None, noise_counts: float = 0.0, seed: int = 0, plant: str = "full"):
    """Fly ``reference`` on the simulated plant from steady hover; returns a
    :class:`~heli_lib.sim.closed_loop.SimResult` (``meta["failure"]`` says why a run stopped
    early: a singular configuration of the flatness controller, for instance; the result
    then holds the samples up to there)."""
    from .. import Parameters
    from ..control.errors import ControlError
    from ..control.select import make_controller, make_estimator
    from .closed_loop import simulate
    from .plant import make_plant
    from .sensors import Encoders

    params = Parameters.default() if params is None else params
    pl = make_plant(plant, params)
    ctl = make_controller(controller, params, reference)
    enc = Encoders(noise_counts=noise_counts, seed=seed)
    est = make_estimator(estimator, params, 1e-3, noise_counts, counts_per_rev=enc.counts_per_rev)
    try:
        res = simulate(pl, ctl, reference, encoders=enc, estimator=est)
        res.meta["failure"] = ""
    except ControlError as exc:
        # run again up to the failure, so the figure shows where it went
        t_fail = getattr(exc, "t", None)
        if t_fail is None or not t_fail > 2e-3:
            raise
        res = simulate(make_plant(plant, params), make_controller(controller, params, reference),
                       reference, duration=float(t_fail) - 1e-3,
                       encoders=Encoders(noise_counts=noise_counts, seed=seed),
                       estimator=make_estimator(estimator, params, 1e-3, noise_counts,
                                                counts_per_rev=enc.counts_per_rev))
        res.meta["failure"] = f"{type(exc).__name__}: {exc}"
    return res


def summary(res, v_max: float = 24.0) -> dict:
    """Largest tracking errors (deg), peak voltage (V), the share of samples at the voltage
    limit, and whether the run was *feasible*: it flew to the end, without touching the
    voltage limit, and ended within 1° of the reference."""
    e_t, e_e = res.max_errors_deg()
    sat = float(np.mean(np.abs(res.V).max(axis=0) >= v_max - 1e-9))
    failure = res.meta.get("failure", "")
    end = float(np.degrees(np.abs(res.errors[:, -1]).max()))
    return {"travel_error": e_t, "elevation_error": e_e, "peak_voltage": peak_voltage(res),
            "saturated": sat, "final_error": end, "failure": failure,
            "feasible": not failure and sat == 0.0 and end < 1.0}
