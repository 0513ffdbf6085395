"""The ``sim`` rig: the full-plant simulator behind the rig interface.

The plant is the simulator's full plant (:class:`heli_lib.sim.plant.FullPlant`: the full
Lagrangian model with stick-slip joint friction, integrated over each sample with the voltage held
as the rig's DAC holds it) plus the mechanical stops of the rig: the table under the body at
rest (q2 = +27.5°), the elevation range of 63.5° and the pitch stops at ±32°. The angles
pass through quantizing, slightly noisy encoders (:class:`heli_lib.sim.sensors.Encoders`),
zeroed at rest like the lab rig.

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

from ..control.feasibility import PITCH_LIMIT_DEG
from .base import Rig
from .config import RigConfig

__all__ = ["Plant", "SimRig", "REST", "STOPS"]

#: Model angles of the body lying on the table (where the encoders are zeroed).
REST = (0.0, math.radians(27.5), 0.0)
#: Mechanical stops (lower, upper) of elevation and pitch in rad; travel has none.
STOPS = {1: (math.radians(27.5 - 63.5), math.radians(27.5)),
         2: (math.radians(-PITCH_LIMIT_DEG), math.radians(PITCH_LIMIT_DEG))}


class Plant:
    """The simulated helicopter on its stand: the full plant plus the mechanical stops.

    Wraps :class:`heli_lib.sim.plant.FullPlant` (full model, stick-slip friction, fixed-step
    integration over each sample) and adds what a free model lacks: the table under the body and the stops
    of elevation and pitch (:data:`STOPS`), inelastic, acting between steps.

    Parameters
    ----------
    params : Parameters, optional
        Rig parameters (default: ``Parameters.default()``).
    q0, dq0 : sequence of 3 float, optional
        Initial angles (default :data:`REST`) and velocities (default 0).
    friction : bool
        Stick-slip joint friction from ``params.friction``.
    stops : bool
        The mechanical stops.

    Examples
    --------
    >>> p = Plant()
    >>> p.step(0.0, 0.0, 1e-3)           # no thrust: the body stays on the table
    >>> round(math.degrees(p.q[1]), 6), p.t
    (27.5, 0.001)
    """

    def __init__(self, params=None, q0=None, dq0=None, friction: bool = True, stops: bool = True):
        from ..params import Parameters
        from ..sim.plant import FullPlant

        self.params = Parameters.default() if params is None else params
        self.plant = FullPlant(self.params, friction=friction)
        self.plant.reset(REST if q0 is None else q0, (0.0, 0.0, 0.0) if dq0 is None else dq0)
        self.stops = stops
        self.t = 0.0

    @property
    def q(self) -> list[float]:
        """True angles [q1, q2, q3], rad."""
        return self.plant.q

    @property
    def dq(self) -> list[float]:
        """True velocities, rad/s."""
        return self.plant.v

    def step(self, v_b: float, v_f: float, dt: float) -> None:
        """Advance by ``dt`` with motor voltages ``v_b``, ``v_f`` held (V)."""
        pl = self.plant
        pl.advance((v_b, v_f), dt)
        if self.stops:
            q, v = pl.q, pl.v
            for j, (lo, hi) in STOPS.items():
                if q[j] > hi and v[j] >= 0.0 or q[j] < lo and v[j] <= 0.0:
                    # Inelastic stop: the joint rests against it; friction re-decides the
                    # mode at the next step (a zero velocity is a stick/slip boundary).
                    q[j] = hi if q[j] > hi else lo
                    v[j] = 0.0
                elif q[j] > hi or q[j] < lo:
                    q[j] = min(max(q[j], lo), hi)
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
