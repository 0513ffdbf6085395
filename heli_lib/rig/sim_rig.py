"""The ``sim`` rig: the full-plant simulator behind the rig interface, built like the lab rig.

The plant is the simulator's full plant (:class:`heli_lib.sim.plant.FullPlant`: the full
Lagrangian model with stick-slip joint friction, integrated over each sample with the
voltage held as the rig's DAC holds it) on the mechanical stops of the stand
(:class:`heli_lib.sim.plant.EndStops`, from the rig file: :meth:`RigConfig.end_stops`): the
table under the body at the rest elevation, the top of the elevation range and the pitch
stops. Its parameters may differ
from the controller's (``params``: the *true* plant).

The angles pass through the encoders as on the lab rig: the simulated encoders count in the
directions Quanser wires them (:data:`WIRING`), zeroed at rest, quantized and slightly
noisy, and the counts become angles by the rig file's map
(:meth:`~heli_lib.rig.config.RigConfig.counts_to_angles`: its signs, resolutions and rest
angles). A wrong sign in the rig file therefore shows here as it would on the lab rig: the
controller sees the body move the wrong way.

**The rest angle.** The encoders are zeroed with the body on its table, and the angles are
the counts converted plus the rig file's rest angle. If the table of the rig is not where
the rig file says (``rest_offset``: the true rest elevation minus the rig file's, rad),
every measured elevation is off by that much, as on a lab rig whose rest angle was
never measured: ``q2_measured = q2_true - rest_offset``. While the body lies on its table
the table also holds its pitch level (:class:`TableStops`): a body whose motors differ
lies on the table as the rig file's rest pitch says, not tipped on its pitch stop.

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
>>> rig = SimRig(speedup=math.inf, noise_counts=0.0, rest_offset=math.radians(2.0))
>>> with rig:
...     _, q = rig.read()
>>> round(math.degrees(q[1]), 3), round(math.degrees(rig.plant.q[1]), 3)   # reads the file's
(27.5, 29.5)
"""
from __future__ import annotations

import math
import time

import numpy as np

from .base import Rig
from .config import RigConfig

__all__ = ["SimRig", "stand_plant", "TableStops", "WIRING"]

#: Model radians per count, in sign, of Quanser's encoders as wired on the 3-DOF helicopter
#: (travel, elevation, pitch): Quanser's angles are -q1, -q2, -q3 of the model and its
#: encoder gains K_EC_T = +2 pi/8192, K_EC_E = -2 pi/4096, K_EC_P = +2 pi/4096.
WIRING = (-1, 1, -1)


class TableStops:
    """End stops of the stand whose table, while the body lies on it, holds it.

    The elevation's upper stop is the table; while the body rests on it (at the stop and
    not moving up) its pitch and travel stay where it touched down, at zero rate: the body
    lies on the table on its motor housings, and the table's friction holds it. In the air
    the stops are the plain :class:`~heli_lib.sim.plant.EndStops`.

    >>> from heli_lib.sim.plant import EndStops
    >>> s = TableStops(EndStops((-0.6, 0.48), (-0.56, 0.56)))
    >>> q, v = [0.1, 0.5, 0.2], [0.2, 0.1, 0.3]
    >>> s.apply(q, v); q, v
    ([0.1, 0.48, 0.2], [0.0, 0.0, 0.0])
    >>> q, v = [0.15, 0.48, 0.25], [0.1, 0.0, 0.1]     # still on the table: held
    >>> s.apply(q, v); q, v
    ([0.1, 0.48, 0.2], [0.0, 0.0, 0.0])
    """

    def __init__(self, stops):
        self.stops = stops
        self.elevation, self.pitch = stops.elevation, stops.pitch
        self._held: float | None = None

    def apply(self, q: list, v: list) -> None:
        self.stops.apply(q, v)
        if q[1] >= self.elevation[1] and v[1] >= 0.0:
            if self._held is None:
                self._held = (q[0], q[2])
            q[0], q[2] = self._held
            v[0] = v[2] = 0.0
        else:
            self._held = None


def stand_plant(params=None, rest=None, friction: bool = True, config: RigConfig | None = None,
                table_holds_pitch: bool = False):
    """The full plant standing on the stand of a rig file, at rest on the table.

    Parameters
    ----------
    params : Parameters, optional
        The true plant (default ``Parameters.default()``).
    rest : 3 floats, optional
        Rest angles, rad; the table is at the rest elevation (default: the rig file's).
    friction : bool
        Stick-slip joint friction.
    config : RigConfig, optional
        The rig file with the stand's stops (default: the shipped example, Quanser's stand).
    table_holds_pitch : bool
        The table holds the pitch while the body lies on it (:class:`TableStops`).

    >>> p = stand_plant()
    >>> p.advance((0.0, 0.0), 1e-3)           # no thrust: the body stays on the table
    >>> round(math.degrees(p.q[1]), 6)
    27.5
    """
    from ..params import Parameters
    from ..sim.plant import EndStops, FullPlant

    config = RigConfig.example() if config is None else config
    rest = [float(x) for x in (config.rest_angles if rest is None else rest)]
    stops = config.end_stops()
    lo, hi = stops.elevation
    stops = EndStops((lo + rest[1] - hi, rest[1]), stops.pitch)    # the table at ``rest``
    if table_holds_pitch:
        stops = TableStops(stops)
    plant = FullPlant(Parameters.default() if params is None else params, friction=friction,
                      stops=stops)
    plant.reset(rest)
    return plant


class SimRig(Rig):
    """A simulated rig with the lab rig's interface (the default of :func:`heli_lib.rig.connect`).

    Parameters
    ----------
    config : RigConfig, optional
        The rig file: encoder signs, resolutions and rest angles, sample rate (default: the
        shipped example).
    params : Parameters, optional
        The true plant's parameters (default: ``Parameters.default()``).
    speedup : float
        Simulated seconds per wall-clock second (1 = real time, ``math.inf`` = no waiting).
    noise_counts : float
        Encoder noise, standard deviation in counts before quantization.
    seed : int
        Seed of the encoder noise.
    plant : ModelPlant, optional
        A ready plant (``q``, ``advance((V_b, V_f), dt)``) instead of :func:`stand_plant`.
    wiring : 3 signs
        Directions the simulated encoders count in (default :data:`WIRING`).
    rest_offset : float
        The true rest elevation (the table) minus the rig file's, rad (module docstring).
    """

    kind = "sim"

    def __init__(self, config: RigConfig | None = None, params=None, speedup: float = 1.0,
                 noise_counts: float = 0.2, seed: int = 0, plant=None, sample_time=None,
                 wiring=WIRING, rest_offset: float = 0.0):
        from ..sim.sensors import Encoders

        self.config = RigConfig.example() if config is None else config
        super().__init__(sample_time or 1.0 / self.config.board.sample_rate)
        if not speedup > 0:
            raise ValueError(f"speedup must be positive, got {speedup!r}")
        self.speedup = float(speedup)
        self.params = params
        if not math.isfinite(rest_offset) or abs(rest_offset) > math.radians(10.0):
            raise ValueError(f"rest_offset must be finite and at most 10 deg, got {rest_offset!r} rad")
        self.rest_offset = float(rest_offset)
        rest = self.config.rest_angles
        true_rest = [float(rest[0]), float(rest[1]) + self.rest_offset, float(rest[2])]
        self.plant = plant if plant is not None else stand_plant(
            params, rest=true_rest, config=self.config, table_holds_pitch=True)
        cpr = [e.counts_per_rev for e in self.config.encoders]
        # counts of the encoders as built (zeroed with the body on its table) ...
        self.encoders = Encoders(cpr, noise_counts=noise_counts, seed=seed, zero=true_rest)
        self.wiring = tuple(int(w) for w in wiring)
        # ... and the rig file's map from counts to angles
        self._gains = [float(e.gain) for e in self.config.encoders]
        self._rest = [float(x) for x in rest]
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
            self.plant.advance(self._v, self.sample_time)
        t = self._k * self.sample_time
        if math.isfinite(self.speedup):
            # Sleep most of the way, then spin: sleep alone overshoots by a scheduler tick.
            due = self._wall0 + t / self.speedup
            while (left := due - time.perf_counter()) > 0:
                if left > 2e-3:
                    time.sleep(left - 1e-3)
        q = self.plant.q
        c = self.encoders.counts_scalar(q[0], q[1], q[2])
        (w1, w2, w3), (g1, g2, g3), (z1, z2, z3) = self.wiring, self._gains, self._rest
        return t, np.array((z1 + g1 * (w1 * c[0]), z2 + g2 * (w2 * c[1]), z3 + g3 * (w3 * c[2])))

    def _write(self, v_b: float, v_f: float) -> None:
        self._v = (v_b, v_f)

    def info(self) -> dict:
        """The log's record of this rig; with ``plant_parameters`` when the true plant's
        parameters were given (they may differ from the controller's)."""
        out = super().info() | {"speedup": self.speedup, "noise_counts": self.noise_counts,
                                "config": self.config.source}
        if self.rest_offset:
            out["rest_offset"] = self.rest_offset
        if self.params is not None:
            from ..runlog import params_meta

            out["plant_parameters"] = params_meta(self.params)
        return out
