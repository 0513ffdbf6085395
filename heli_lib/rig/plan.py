"""A whole rig run as one reference: soft take-off from rest, a preset, landing.

The presets of :mod:`heli_lib.control.reference` start and end in hover at q2 = 0; on the
rig the body starts and ends lying on the table (q2 = +27.5°). :class:`FlightPlan` wraps a
preset between

- **take-off**: a Gevrey transition of the elevation from the rest angle to the preset's
  initial elevation (every derivative continuous, so thrust rises smoothly from what the
  body's weight on the table needs);
- **the preset**, shifted by the take-off time and optionally cut short (``duration``; from
  the cut on the outputs are held, so a cut inside a transition steps their derivatives to
  zero: prefer cuts during holds);
- **landing**: a Gevrey transition down to ``land_margin`` above the table, then a
  **ramp-down** in which the motor voltages are scaled linearly to 0 while the body settles.

Examples
--------
>>> import math
>>> from heli_lib.control.reference import elevation_preset
>>> plan = FlightPlan(elevation_preset(), rest_elevation=math.radians(27.5))
>>> plan.duration, plan.phase(1.0), plan.phase(30.0), plan.phase(plan.duration - 0.5)
(83.5, 'takeoff', 'flight', 'rampdown')
>>> round(math.degrees(plan.evaluate(0.0)[1, 0]), 3), round(math.degrees(plan.evaluate(6.0)[1, 0]), 3)
(27.5, 0.0)
>>> plan.output_scale(plan.duration - 0.75)
0.5
>>> bool(np.allclose(plan.evaluate(20.0), plan.evaluate(20.0 + 1e-7)))   # table vs exact
True
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..control.gevrey import Transition
from ..control.reference import Reference

__all__ = ["FlightPlan", "PHASES", "LAND_MARGIN", "LAND_RAMPDOWN"]

#: A landing ends this far above the table (rad), then the voltages ramp to 0 V in
#: ``LAND_RAMPDOWN`` seconds: a plan's own landing and a soft landing after a fault
#: (:class:`heli_lib.rig.supervisor.LandingPath`) alike.
LAND_MARGIN = math.radians(2.0)
LAND_RAMPDOWN = 1.5

#: Phases of a run, in order; the log stores the index. ``soft_landing`` is not a phase of
#: the plan: the loop's ramp to 0 V after a fault of the supervisor. ``pid_takeoff`` and
#: ``pid_landing`` are the take-off and landing of a hand-over run, flown by the model-free
#: PID instead of the flatness controller (:mod:`heli_lib.identify.handover`); appended,
#: so the indices of older logs keep their meaning.
PHASES = ("startup", "takeoff", "flight", "landing", "rampdown", "done", "soft_landing",
          "pid_takeoff", "pid_landing")


@dataclass(frozen=True)
class FlightPlan:
    """Take-off, ``preset``, landing and ramp-down (see the module docstring).

    Parameters
    ----------
    preset : Reference
        The manoeuvre, from hover to hover.
    rest_elevation : float
        q2 of the body lying on the table, rad.
    duration_preset : float, optional
        Fly only the first ``duration`` s of the preset.
    takeoff_time, landing_time, rampdown_time : float
        Lengths of the phases, s.
    land_margin : float
        The landing transition ends this far above the table (rad); the ramp-down covers
        the rest.
    sample_time : float
        The loop's sample time: the plan is tabulated at these instants.
    """

    preset: Reference
    rest_elevation: float
    duration_preset: float | None = None
    takeoff_time: float = 6.0
    landing_time: float = 6.0
    rampdown_time: float = LAND_RAMPDOWN
    land_margin: float = LAND_MARGIN
    sample_time: float = 1e-3

    def __post_init__(self):
        for name in ("takeoff_time", "landing_time", "rampdown_time"):
            if not getattr(self, name) > 0:
                raise ValueError(f"FlightPlan: {name} must be positive, got {getattr(self, name)}")
        cut = self.cut
        if not 0 < cut <= self.preset.duration:
            raise ValueError(f"FlightPlan: duration must lie in (0, {self.preset.duration}] s, "
                             f"got {cut}")
        self._table  # tabulate now, not at the loop's first sample

    # -- derived once (cached_property keeps the dataclass frozen: it fills __dict__ only) ---
    @cached_property
    def cut(self) -> float:
        """Seconds of the preset flown."""
        return float(self.preset.duration if self.duration_preset is None
                     else self.duration_preset)

    @cached_property
    def _y_cut(self) -> np.ndarray:
        return self.preset.evaluate(self.cut, 0)[:, 0]

    @cached_property
    def _takeoff(self) -> Transition:
        return Transition(0.0, self.takeoff_time, self.rest_elevation, self.preset.y2.initial)

    @cached_property
    def _landing(self) -> Transition:
        return Transition(self.takeoff_time + self.cut, self.landing_time, float(self._y_cut[1]),
                          self.rest_elevation - self.land_margin)

    @cached_property
    def _table(self) -> np.ndarray:
        # The Gevrey series cost about half a millisecond per evaluation, too much for a
        # 1 ms loop: tabulate the whole run once at the sample times (vectorised, fast) and
        # look samples up; times off the grid are computed exactly.
        n = int(math.floor(self.duration / self.sample_time)) + 2
        return self._compute(np.arange(n) * self.sample_time, self.order)

    @cached_property
    def _inv_dt(self) -> float:
        return 1.0 / self.sample_time

    # -- Reference interface (what the controller asks) -------------------------------------
    @property
    def order(self) -> int:
        return self.preset.order

    @property
    def name(self) -> str:
        return f"rig-{self.preset.name}"

    @property
    def duration(self) -> float:
        """Whole run: take-off, preset (or its cut), landing, ramp-down."""
        return self.takeoff_time + self.cut + self.landing_time + self.rampdown_time

    @property
    def flight_end(self) -> float:
        return self.takeoff_time + self.cut

    def evaluate(self, t: float, order: int | None = None) -> np.ndarray:
        """Outputs y1, y2 and derivatives 0..order at ``t``: shape ``(2, order+1)``."""
        k = self.order if order is None else order
        t = float(t)
        i = round(t * self._inv_dt)
        table = self._table
        if 0 <= i < table.shape[2] and abs(i * self.sample_time - t) < 1e-9:
            return table[:, : k + 1, i].copy()
        return self._compute(np.array([t]), k)[:, :, 0]

    def jets(self, t: float, order: int = 4) -> tuple[list[float], list[float]]:
        """(y1 jet, y2 jet) at ``t`` as float lists of length order+1 (the controller's path)."""
        y = self.evaluate(t, order)
        return y[0].tolist(), y[1].tolist()

    def evaluate_array(self, t, order: int | None = None) -> np.ndarray:
        """Vectorised :meth:`evaluate`: shape ``(2, order+1, N)``."""
        k = self.order if order is None else order
        return self._compute(np.atleast_1d(np.asarray(t, dtype=float)), k)

    def _compute(self, t: np.ndarray, k: int) -> np.ndarray:
        out = np.zeros((2, k + 1, t.size))
        t_to, t_fl = self.takeoff_time, self.flight_end
        a = t < t_to
        b = (t >= t_to) & (t < t_fl)
        c = t >= t_fl
        if a.any():
            out[0, 0, a] = self.preset.y1.initial
            out[1, :, a] = self._takeoff.evaluate(t[a], k).T
        if b.any():
            out[:, :, b] = self.preset.evaluate_array(t[b] - t_to, k)
        if c.any():
            out[0, 0, c] = self._y_cut[0]
            out[1, :, c] = self._landing.evaluate(t[c], k).T
        return out

    # -- phases ---------------------------------------------------------------------------
    def phase(self, t: float) -> str:
        """Name of the phase at ``t`` (one of :data:`PHASES`)."""
        if t < 0:
            return "startup"
        if t < self.takeoff_time:
            return "takeoff"
        if t < self.flight_end:
            return "flight"
        if t < self.flight_end + self.landing_time:
            return "landing"
        if t < self.duration:
            return "rampdown"
        return "done"

    def output_scale(self, t: float) -> float:
        """Factor on the motor voltages: 1, falling linearly to 0 during the ramp-down."""
        t_ramp = self.flight_end + self.landing_time
        if t <= t_ramp:
            return 1.0
        return max(0.0, 1.0 - (t - t_ramp) / self.rampdown_time)

    def to_dict(self) -> dict:
        """Plain-JSON form for the run log's sidecar."""
        return {"name": self.name, "preset": self.preset.to_dict(),
                "rest_elevation": self.rest_elevation, "preset_duration": self.cut,
                "takeoff_time": self.takeoff_time, "landing_time": self.landing_time,
                "rampdown_time": self.rampdown_time, "land_margin": self.land_margin,
                "duration": self.duration}
