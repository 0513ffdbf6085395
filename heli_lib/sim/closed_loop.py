"""Sampled closed loop: encoders, velocity estimate, controller, zero-order hold, plant.

Every sample time ``Ts`` (1 ms, as on the paper's rig) the loop

1. reads the encoders at the plant's true angles (quantized, optionally noisy),
2. estimates the velocities from those angles (the rig measures angles only),
3. asks the controller for a command (thrusts and motor voltages, :class:`~heli_lib.actuator.Command`),
4. holds the voltages the plant's actuator takes constant while the plant is integrated to
   the next sample.

Steps 2 to 4 are the sample step the rig loop takes too (:class:`heli_lib.sampling.SampleStep`).
The log keeps the plant's true state in ``q1..dq3``, what the encoders gave in
``q1_meas..q3_meas``, the voltages applied in ``V_b, V_f`` (and their thrusts in ``F_b,
F_f``) and the command in ``*_cmd`` (:data:`heli_lib.runlog.COMMAND_COLUMNS`).

Examples
--------
A plant left in hover stays there:

>>> import heli_lib
>>> from heli_lib.sampling import ThrustLaw
>>> from heli_lib.sim.plant import FullPlant
>>> plant = FullPlant(heli_lib.Parameters.default())
>>> hover = [plant.actuator.K_f * v for v in plant.hover_voltages()]
>>> res = simulate(plant, ThrustLaw(lambda t, q, dq: hover, plant.actuator), duration=0.5)
>>> res.t.size, float(abs(res.q).max()) < 1e-12
(500, True)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..runlog import BASE_COLUMNS, COMMAND_COLUMNS
from ..sampling import ExactState, SampleStep, as_estimator
from .plant import ModelPlant
from .sensors import Encoders

__all__ = ["SimResult", "simulate", "FiniteDifference", "EXTRA_COLUMNS", "COLUMNS"]

EXTRA_COLUMNS = ("q1_meas", "q2_meas", "q3_meas", "dq1_est", "dq2_est", "dq3_est")
#: The simulator's log columns: the standard ones (voltages and thrusts applied), the
#: command, and what the encoders and the estimator gave.
COLUMNS = BASE_COLUMNS + COMMAND_COLUMNS + EXTRA_COLUMNS


class FiniteDifference:
    """The plainest velocity estimate: backward difference of successive encoder angles,
    low-pass filtered (first order, time constant ``tau``). A stand-in used only when no
    estimator is given; :mod:`heli_lib.control.estimator` has the rig's.

    >>> est = FiniteDifference(1e-3, tau=0.0)
    >>> est.reset([0.0, 0.0, 0.0]); est.update([1e-3, 0.0, 0.0], (0.0, 0.0))[1]
    [1.0, 0.0, 0.0]
    """

    def __init__(self, Ts: float, tau: float = 0.01):
        self.Ts = float(Ts)
        self.alpha = self.Ts / (self.Ts + float(tau))
        self.reset()

    def reset(self, q0: Sequence[float] | None = None, dq0: Sequence[float] | None = None):
        self._q = None if q0 is None else [float(x) for x in q0]
        self._dq = [0.0, 0.0, 0.0] if dq0 is None else [float(x) for x in dq0]

    def update(self, q: Sequence[float], V_applied=(0.0, 0.0)):
        """``(q, rates)``: the measured angles and their filtered difference."""
        if self._q is None:
            self._q = list(q)
            return q, list(self._dq)
        a, Ts = self.alpha, self.Ts
        self._dq = [d + a * ((x - x0) / Ts - d) for d, x, x0 in zip(self._dq, q, self._q)]
        self._q = list(q)
        return q, list(self._dq)


@dataclass
class SimResult:
    """Sampled signals of a closed-loop run; arrays are (3, N) or (2, N) over samples.

    ``q``, ``dq`` are the plant's true state at the sample instants, ``q_meas`` the encoder
    readings, ``dq_est`` the velocity estimates, ``q_ref`` the desired travel and elevation,
    ``V`` the voltages applied and ``F`` their thrusts (by the plant's K_f), ``V_cmd`` and
    ``F_cmd`` the controller's command, ``limited`` the bits of what limited it
    (:data:`heli_lib.actuator.VOLTAGE`, ...).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_meas: np.ndarray
    dq_est: np.ndarray
    q_ref: np.ndarray
    F: np.ndarray
    V: np.ndarray
    F_cmd: np.ndarray
    V_cmd: np.ndarray
    limited: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def errors(self) -> np.ndarray:
        """Tracking errors ``q[:2] - q_ref`` of travel and elevation (true state), rad."""
        return self.q[:2] - self.q_ref

    def max_errors_deg(self) -> tuple[float, float]:
        """Largest travel and elevation tracking errors, degrees."""
        e = np.abs(self.errors).max(axis=1)
        return float(np.degrees(e[0])), float(np.degrees(e[1]))

    def columns(self) -> dict[str, np.ndarray]:
        """The run-log columns :data:`COLUMNS` as arrays."""
        rows = np.vstack([self.t[None], self.q, self.dq, self.q_ref, self.F, self.V,
                          self.F_cmd, self.V_cmd, self.limited[None], self.q_meas,
                          self.dq_est])
        return dict(zip(COLUMNS, rows))

    @classmethod
    def from_columns(cls, o: dict[str, np.ndarray], meta: dict[str, Any]) -> "SimResult":
        """The result whose :meth:`columns` are ``o`` (the inverse of :meth:`columns`)."""
        def rows_of(*names):
            return np.array([o[c] for c in names])

        return cls(t=o["t"], q=rows_of("q1", "q2", "q3"), dq=rows_of("dq1", "dq2", "dq3"),
                   q_meas=rows_of(*EXTRA_COLUMNS[:3]), dq_est=rows_of(*EXTRA_COLUMNS[3:]),
                   q_ref=rows_of("q1_ref", "q2_ref"), F=rows_of("F_b", "F_f"),
                   V=rows_of("V_b", "V_f"), F_cmd=rows_of("F_b_cmd", "F_f_cmd"),
                   V_cmd=rows_of("V_b_cmd", "V_f_cmd"), limited=o["limited"].astype(int),
                   meta=meta)


def simulate(plant: ModelPlant, controller, reference=None, duration: float | None = None,
             Ts: float = 1e-3, encoders: Encoders | None = None, estimator=None,
             exact_state: bool = False, n_sub: int = 1, q0: Sequence[float] = (0.0, 0.0, 0.0),
             dq0: Sequence[float] = (0.0, 0.0, 0.0), log=None, progress: bool = False) -> SimResult:
    """Run the sampled closed loop.

    Each sample is :class:`heli_lib.sampling.SampleStep` (estimate, control, actuate), the
    step the rig loop takes too; here "actuate" is the plant's actuator taking the command's
    voltages, held over the sample.

    Parameters
    ----------
    plant : ModelPlant
        :class:`~heli_lib.sim.plant.FullPlant` or :class:`~heli_lib.sim.plant.SimplifiedPlant`;
        reset to ``q0, dq0`` here. It may have parameters other than the controller's.
    controller : Controller
        ``reset()``, ``sample(t, q, dq, yd) -> Command``, ``applied(V_b, V_f)``
        (:class:`heli_lib.sampling.Controller`), e.g. the flatness controller; a plain
        thrust function becomes one through :class:`heli_lib.sampling.ThrustLaw`.
    reference : Reference, optional
        Desired outputs: the log's ``q1_ref``, ``q2_ref``, the default duration, and the
        jets handed to ``controller.sample`` precomputed (vectorised).
    duration : float, optional
        Simulated time; default ``reference.duration``.
    Ts : float
        Sample time of the controller and the hold.
    encoders : Encoders, optional
        Default: noise-free quantizing encoders with the rig's resolutions.
    estimator : Estimator or VelocityEstimator, optional
        ``reset(q0)``, ``update(q_meas, V_applied) -> (q, dq)``
        (:func:`heli_lib.sampling.as_estimator`); default :class:`FiniteDifference`.
    exact_state : bool
        Give the controller the true state instead of encoder angles and estimates (for
        checks of the controller itself).
    n_sub : int
        Integration steps per sample.
    log : heli_lib.runlog.RunLog, optional
        Receives every sample (columns :data:`COLUMNS`).
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    SimResult
    """
    if duration is None:
        if reference is None:
            raise ValueError("simulate: give a duration or a reference")
        duration = float(reference.duration)
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"simulate: duration must be positive, got {duration!r}")
    if not Ts > 0:
        raise ValueError(f"simulate: Ts must be positive, got {Ts!r}")
    if log is not None and tuple(log.columns) != COLUMNS:
        raise ValueError(f"simulate: the log's columns must be {COLUMNS}, got {log.columns}")
    n = int(round(duration / Ts))
    encoders = Encoders() if encoders is None else encoders
    plant.reset(q0, dq0)
    t_arr = np.arange(n) * Ts
    yd_all = None
    if reference is not None:
        # the whole reference at once (vectorised): values for the log, and the jets the
        # controller gets precomputed
        yd_all = np.asarray(reference.evaluate_array(t_arr, 4))
        q_ref = yd_all[:, 0, :]
    else:
        q_ref = np.zeros((2, n))
    if exact_state:
        est = ExactState(lambda: (plant.q, plant.v))
    else:
        est = as_estimator(FiniteDifference(Ts) if estimator is None else estimator)
    clip = plant.actuator.clip

    def actuate(t, cmd):
        V_b, V_f = clip(cmd.V_b, cmd.V_f)
        return V_b, V_f, cmd.limited

    sample = SampleStep(est, controller, actuate)
    sample.reset(list(q0))
    thrusts = plant.actuator.thrusts
    rows = []
    keep = rows.append
    measure = encoders.measure_scalar
    advance = plant.advance
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=round(duration, 3), unit="s sim", desc=f"sim {plant.name}",
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")
    chunk = max(1, int(round(1.0 / Ts)))
    write = log.write if log is not None else None
    for k in range(n):
        t = k * Ts
        q, v = plant.q, plant.v
        qm = measure(q[0], q[1], q[2])
        if yd_all is not None:
            yd = yd_all[:, :, k].tolist()
            r1, r2 = yd[0][0], yd[1][0]
        else:
            yd = None
            r1, r2 = float(q_ref[0, k]), float(q_ref[1, k])
        s = sample(t, qm, yd)
        dqc, c = s.dq, s.cmd
        F_b, F_f = thrusts(s.V_b, s.V_f)
        # in the order of COLUMNS
        row = (t, q[0], q[1], q[2], v[0], v[1], v[2], r1, r2, F_b, F_f, s.V_b, s.V_f,
               c.F_b, c.F_f, c.V_b, c.V_f, s.limited,
               qm[0], qm[1], qm[2], dqc[0], dqc[1], dqc[2])
        keep(row)
        if write is not None:
            write(row)
        advance((s.V_b, s.V_f), Ts, n_sub)
        if bar is not None and (k + 1) % chunk == 0:
            bar.update(chunk * Ts)
    if bar is not None:
        bar.close()
    o = dict(zip(COLUMNS, np.array(rows, dtype=float).reshape(n, len(COLUMNS)).T))
    return SimResult.from_columns(o, {"plant": plant.name, "Ts": Ts, "n_sub": n_sub,
                                      "exact_state": exact_state})
