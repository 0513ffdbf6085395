"""Reference trajectories for the flat outputs y = (q1, q2): Gevrey transitions and holds.

A :class:`Signal` is an initial value followed by non-overlapping :class:`Transition` s
(holds in between and after); a :class:`Reference` pairs a travel and an elevation signal
over a fixed duration. The presets reproduce the manoeuvres of the paper's Figs. 3 and 4,
both starting in steady hover at q = 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .gevrey import Transition

__all__ = ["Signal", "Reference", "travel_preset", "elevation_preset", "preset", "PRESETS",
           "DEFAULT_ORDER"]

DEFAULT_ORDER = 5  # derivatives 0..5: the controller needs 4, one more for checks


@dataclass(frozen=True)
class Signal:
    """One output: ``initial`` value, then ``transitions`` in time order, holds between.

    Examples
    --------
    >>> s = Signal(0.0, (Transition(1.0, 2.0, 0.0, 1.0), Transition(5.0, 1.0, 1.0, -1.0)))
    >>> s.evaluate(np.array([0.0, 4.0, 9.0]), order=0)[0].tolist()
    [0.0, 1.0, -1.0]
    """

    initial: float
    transitions: tuple[Transition, ...] = ()

    def __post_init__(self):
        if not isinstance(self.transitions, tuple):  # a frozen value: no list to mutate
            raise TypeError(f"Signal: transitions must be a tuple of Transition, got "
                            f"{type(self.transitions).__name__}")
        value, t_end = float(self.initial), -math.inf
        for i, tr in enumerate(self.transitions):
            if tr.t0 < t_end:
                raise ValueError(f"Signal: transition {i} starts at t = {tr.t0} s, before the "
                                 f"previous one ends at t = {t_end} s")
            if not math.isclose(tr.start, value, rel_tol=0, abs_tol=1e-12):
                raise ValueError(f"Signal: transition {i} starts from {tr.start}, but the "
                                 f"signal holds {value} there")
            value, t_end = tr.end, tr.t1

    @property
    def final(self) -> float:
        """Value after the last transition."""
        return self.transitions[-1].end if self.transitions else float(self.initial)

    def evaluate(self, t, order: int = DEFAULT_ORDER) -> np.ndarray:
        """Value and derivatives 0..order at times ``t``: shape ``(order+1,) + shape(t)``."""
        t = np.asarray(t, dtype=float)
        out = np.zeros((order + 1,) + t.shape)
        out[0] = self.initial
        for tr in self.transitions:
            # each transition adds its increment (end - start) * phi; holds add nothing
            d = tr.evaluate(t, order)
            d[0] -= tr.start
            out += d
        return out

    def evaluate_scalar(self, t: float, order: int = DEFAULT_ORDER) -> list[float]:
        """Fast path for one time, as a list of floats: only a running transition is evaluated."""
        value = float(self.initial)
        for tr in self.transitions:
            if t <= tr.t0:
                break
            if t >= tr.t1:
                value = tr.end
                continue
            return tr.evaluate_scalar(t, order)
        return [value] + [0.0] * order

    def to_dict(self) -> dict:
        """Plain-JSON form."""
        return {"initial": float(self.initial),
                "transitions": [tr.to_dict() for tr in self.transitions]}

    @classmethod
    def from_dict(cls, d: dict) -> "Signal":
        """Inverse of :meth:`to_dict`."""
        return cls(float(d["initial"]), tuple(Transition(**tr) for tr in d["transitions"]))


@dataclass(frozen=True)
class Reference:
    """Desired travel ``y1`` and elevation ``y2`` (rad) over ``[0, duration]`` s.

    Examples
    --------
    >>> ref = travel_preset()
    >>> ref.evaluate(0.0).shape                    # rows y1, y2; columns derivatives 0..5
    (2, 6)
    >>> round(float(ref.evaluate(ref.duration)[0, 0]), 6)   # 2 pi after the manoeuvre
    6.283185
    >>> ref.evaluate_array(np.linspace(0, 70, 5)).shape
    (2, 6, 5)
    """

    y1: Signal
    y2: Signal
    duration: float
    name: str = "custom"
    order: int = field(default=DEFAULT_ORDER)

    def __post_init__(self):
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"Reference: duration must be positive, got {self.duration!r}")
        if self.order < 4:
            raise ValueError("Reference: order must be at least 4 (the controller needs y⁽⁴⁾)")

    def evaluate(self, t: float, order: int | None = None) -> np.ndarray:
        """Both outputs and their derivatives at one time ``t``: shape ``(2, order+1)``."""
        k = self.order if order is None else order
        t = float(t)
        return np.array([self.y1.evaluate_scalar(t, k), self.y2.evaluate_scalar(t, k)])

    def jets(self, t: float, order: int = 4) -> tuple[list[float], list[float]]:
        """(y1 jet, y2 jet) at one time as float lists of length order+1 (the fast path)."""
        return self.y1.evaluate_scalar(t, order), self.y2.evaluate_scalar(t, order)

    def evaluate_array(self, t, order: int | None = None) -> np.ndarray:
        """Vectorised: shape ``(2, order+1, N)`` for a time array of length N."""
        k = self.order if order is None else order
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.stack([self.y1.evaluate(t, k), self.y2.evaluate(t, k)])

    def to_dict(self) -> dict:
        """Plain-JSON form for a run log's sidecar."""
        return {"name": self.name, "duration": float(self.duration), "order": self.order,
                "y1": self.y1.to_dict(), "y2": self.y2.to_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> "Reference":
        """Inverse of :meth:`to_dict`.

        >>> r = elevation_preset()
        >>> Reference.from_dict(r.to_dict()) == r
        True
        """
        return cls(Signal.from_dict(d["y1"]), Signal.from_dict(d["y2"]), float(d["duration"]),
                   d.get("name", "custom"), int(d.get("order", DEFAULT_ORDER)))


def travel_preset(angle: float = 2 * math.pi, t0: float = 5.0, duration: float = 50.0,
                  total: float = 70.0, elevation: float = 0.0, sigma: float = 1.1) -> Reference:
    """Fig. 3: travel from 0 to ``angle`` (default 2π) at constant elevation, 70 s in all.

    >>> r = travel_preset()
    >>> r.name, r.duration
    ('travel', 70.0)
    """
    return Reference(Signal(0.0, (Transition(t0, duration, 0.0, angle, sigma),)),
                     Signal(elevation), total, "travel")


def elevation_preset(amplitude: float = math.radians(-15.0), t0: float = 5.0,
                     duration: float = 15.0, back: float = 40.0, total: float = 70.0,
                     travel: float = 0.0, sigma: float = 1.1) -> Reference:
    """Fig. 4: elevation from 0 to ``amplitude`` and back, travel held; 70 s in all.

    The default -15° raises the body (q2 > 0 lowers it), inside Fig. 4's -20°..5° axis.

    >>> r = elevation_preset()
    >>> round(math.degrees(float(r.evaluate(30.0)[1, 0])), 6)
    -15.0
    """
    return Reference(Signal(travel),
                     Signal(0.0, (Transition(t0, duration, 0.0, amplitude, sigma),
                                  Transition(back, duration, amplitude, 0.0, sigma))),
                     total, "elevation")


#: The paper's manoeuvres by name: the scenarios of ``heli sim`` and ``heli run``.
PRESETS = {"travel": travel_preset, "elevation": elevation_preset}


def preset(name: str) -> Reference:
    """The preset reference ``name`` ("travel": Fig. 3, "elevation": Fig. 4).

    >>> preset("travel").name
    'travel'
    >>> preset("hover")
    Traceback (most recent call last):
    ...
    ValueError: unknown scenario 'hover': expected one of travel, elevation
    """
    if name not in PRESETS:
        raise ValueError(f"unknown scenario {name!r}: expected one of {', '.join(PRESETS)}")
    return PRESETS[name]()
