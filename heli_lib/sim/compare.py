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
           "flight_of_log"]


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
    """Largest |V| of either motor over the run, V."""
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

    def step(self, t, q, dq, yd=None):
        if t >= self.t_step:
            self.plant.tau_ext = [b + x for b, x in zip(self._base, self.tau)]
        return self.inner.step(t, q, dq, yd)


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
