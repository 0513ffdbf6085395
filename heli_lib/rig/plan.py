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
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.gevrey import Transition
from ..control.reference import Reference

__all__ = ["FlightPlan", "PHASES"]

#: Phases of a run, in order; the log stores the index.
PHASES = ("startup", "takeoff", "flight", "landing", "rampdown", "done")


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
    """

    preset: Reference
    rest_elevation: float
    duration_preset: float | None = None
    takeoff_time: float = 6.0
    landing_time: float = 6.0
    rampdown_time: float = 1.5
    land_margin: float = math.radians(2.0)

    def __post_init__(self):
        for name in ("takeoff_time", "landing_time", "rampdown_time"):
            if not getattr(self, name) > 0:
                raise ValueError(f"FlightPlan: {name} must be positive, got {getattr(self, name)}")
        cut = self.preset.duration if self.duration_preset is None else self.duration_preset
        if not 0 < cut <= self.preset.duration:
            raise ValueError(f"FlightPlan: duration must lie in (0, {self.preset.duration}] s, "
                             f"got {cut}")
        object.__setattr__(self, "cut", float(cut))
        y_cut = self.preset.evaluate(cut, 0)[:, 0]
        object.__setattr__(self, "_y_cut", y_cut)
        object.__setattr__(self, "_takeoff", Transition(
            0.0, self.takeoff_time, self.rest_elevation, self.preset.y2.initial))
        object.__setattr__(self, "_landing", Transition(
            self.takeoff_time + cut, self.landing_time, float(y_cut[1]),
            self.rest_elevation - self.land_margin))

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
        if t < self.takeoff_time:
            out = np.zeros((2, k + 1))
            out[0, 0] = self.preset.y1.initial
            out[1] = self._takeoff.evaluate(t, k)
            return out
        if t < self.flight_end:
            return self.preset.evaluate(t - self.takeoff_time, k)
        out = np.zeros((2, k + 1))
        out[0, 0] = self._y_cut[0]
        out[1] = self._landing.evaluate(t, k)
        return out

    def evaluate_array(self, t, order: int | None = None) -> np.ndarray:
        """Vectorised :meth:`evaluate`: shape ``(2, order+1, N)``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.stack([self.evaluate(ti, order) for ti in t], axis=-1)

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
