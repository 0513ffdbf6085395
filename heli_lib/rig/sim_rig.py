"""The ``sim`` rig: the full-plant simulator behind the rig interface.

The plant is the full Lagrangian model (:class:`heli_lib.HelicopterModel`) with joint
friction and the mechanical stops of the rig: the table under the body at rest
(q2 = +27.5°), the elevation range of 63.5° and the pitch stops at ±32°. It is integrated
with a fixed-step Runge-Kutta scheme at the sample time, the thrust held constant over a
sample (the rig's DAC holds the voltage). The angles pass through quantizing, slightly
noisy encoders (:class:`heli_lib.sim.sensors.Encoders`), zeroed at rest like the lab rig.

``speedup`` paces the simulation against the wall clock: 1 is real time (a lab rehearsal),
10 ten times faster, ``math.inf`` as fast as the computer goes (tests, the book).

Examples
--------
>>> rig = SimRig(speedup=math.inf, noise_counts=0.0)
>>> with rig:
...     t0, q0 = rig.read()
...     rig.write(0.0, 0.0)
...     t1, q1 = rig.read()
>>> t0, t1, round(math.degrees(q1[1]), 3)       # at rest on the table
(0.0, 0.001, 27.5)
"""
from __future__ import annotations

import math
import time

import numpy as np

from .base import Rig
from .config import RigConfig

__all__ = ["Plant", "SimRig", "REST", "STOPS"]

#: Model angles of the body lying on the table (where the encoders are zeroed).
REST = (0.0, math.radians(27.5), 0.0)
#: Mechanical stops (lower, upper) of elevation and pitch in rad; travel has none.
STOPS = {1: (math.radians(27.5 - 63.5), math.radians(27.5)),
         2: (math.radians(-32.0), math.radians(32.0))}


class Plant:
    """The simulated helicopter: state, motor voltages in, one sample step at a time.

    Parameters
    ----------
    params : Parameters, optional
        Rig parameters (default: ``Parameters.default()``).
    q0, dq0 : sequence of 3 float, optional
        Initial angles (default :data:`REST`) and velocities (default 0).
    friction : bool
        Viscous and (smoothed) Coulomb friction per joint from ``params.friction``.
    stops : bool
        Inelastic mechanical stops (:data:`STOPS`).

    Examples
    --------
    >>> p = Plant()
    >>> p.step(0.0, 0.0, 1e-3)           # no thrust: the body stays on the table
    >>> round(math.degrees(p.q[1]), 6), p.t
    (27.5, 0.001)
    """

    def __init__(self, params=None, q0=None, dq0=None, friction: bool = True, stops: bool = True):
        from .. import HelicopterModel, Parameters

        self.params = Parameters.default() if params is None else params
        self.model = HelicopterModel(self.params)
        self.K_f = float(self.params.actuator.K_f)
        self.v_max = float(self.params.actuator.v_max)
        self.q = np.array(REST if q0 is None else q0, dtype=float)
        self.dq = np.zeros(3) if dq0 is None else np.array(dq0, dtype=float)
        self.t = 0.0
        fr = self.params.friction
        self.viscous = np.asarray(fr.viscous, float) if friction else np.zeros(3)
        self.coulomb = np.asarray(fr.coulomb, float) if friction else np.zeros(3)
        self.stops = stops

    def _accel(self, q, dq, F):
        # Coulomb friction smoothed over 1 mrad/s: a stiff but integrable stand-in for stiction.
        tau = -self.viscous * dq - self.coulomb * np.tanh(dq / 1e-3)
        return self.model.forward_dynamics(q, dq, F, tau)

    def step(self, v_b: float, v_f: float, dt: float) -> None:
        """Advance by ``dt`` with motor voltages ``v_b``, ``v_f`` held (V)."""
        lim = self.v_max
        F = np.array([self.K_f * min(max(v_b, -lim), lim), self.K_f * min(max(v_f, -lim), lim)])
        q, dq = self.q, self.dq
        # Classical RK4 on (q, dq); the stops act between steps.
        k1q, k1v = dq, self._accel(q, dq, F)
        k2q, k2v = dq + 0.5 * dt * k1v, self._accel(q + 0.5 * dt * k1q, dq + 0.5 * dt * k1v, F)
        k3q, k3v = dq + 0.5 * dt * k2v, self._accel(q + 0.5 * dt * k2q, dq + 0.5 * dt * k2v, F)
        k4q, k4v = dq + dt * k3v, self._accel(q + dt * k3q, dq + dt * k3v, F)
        self.q = q + dt / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        self.dq = dq + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if self.stops:
            for j, (lo, hi) in STOPS.items():
                if self.q[j] > hi:
                    self.q[j], self.dq[j] = hi, min(self.dq[j], 0.0)
                elif self.q[j] < lo:
                    self.q[j], self.dq[j] = lo, max(self.dq[j], 0.0)
        self.t += dt


class SimRig(Rig):
    """A simulated rig with the lab rig's interface (the default of :func:`heli_lib.rig.connect`).

    Parameters
    ----------
    config : RigConfig, optional
        Rig file for encoder resolution and rest angles (default: the shipped example).
    params : Parameters, optional
        Plant parameters (default: ``Parameters.default()``).
    speedup : float
        Simulated seconds per wall-clock second (1 = real time, ``math.inf`` = no waiting).
    noise_counts : float
        Encoder noise, standard deviation in counts before quantization.
    seed : int
        Seed of the encoder noise.
    plant : object, optional
        A ready plant (``q``, ``dq``, ``t``, ``step(v_b, v_f, dt)``) instead of :class:`Plant`.
    """

    kind = "sim"

    def __init__(self, config: RigConfig | None = None, params=None, speedup: float = 1.0,
                 noise_counts: float = 0.2, seed: int = 0, plant=None, sample_time=None):
        from ..sim.sensors import Encoders

        self.config = RigConfig.example() if config is None else config
        super().__init__(sample_time or 1.0 / self.config.board.sample_rate)
        if not speedup > 0:
            raise ValueError(f"speedup must be positive, got {speedup!r}")
        self.speedup = float(speedup)
        self.params = params
        self.plant = plant if plant is not None else Plant(params)
        cpr = [e.counts_per_rev for e in self.config.encoders]
        self.encoders = Encoders(cpr, noise_counts=noise_counts, seed=seed,
                                 zero=self.config.rest_angles)
        self.noise_counts = noise_counts
        self._v = (0.0, 0.0)
        self._k = -1

    def _start(self) -> None:
        self._v = (0.0, 0.0)
        self._k = -1
        self._wall0 = time.perf_counter()

    def _read(self):
        self._k += 1
        if self._k > 0:
            self.plant.step(self._v[0], self._v[1], self.sample_time)
        t = self._k * self.sample_time
        if math.isfinite(self.speedup):
            # Sleep most of the way, then spin: sleep alone overshoots by a scheduler tick.
            due = self._wall0 + t / self.speedup
            while (left := due - time.perf_counter()) > 0:
                if left > 2e-3:
                    time.sleep(left - 1e-3)
        q = self.plant.q
        return t, np.array(self.encoders.measure_scalar(q[0], q[1], q[2]))

    def _write(self, v_b: float, v_f: float) -> None:
        self._v = (v_b, v_f)

    def info(self) -> dict:
        return super().info() | {"speedup": self.speedup, "noise_counts": self.noise_counts,
                                 "config": self.config.source}
