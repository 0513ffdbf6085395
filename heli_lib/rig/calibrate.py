"""Calibration: confirm each encoder's sign and offset by moving the axis by hand.

With the motors off, lab staff move one axis in a known direction while :func:`record`
reads the angles; :func:`check_move` then says whether the model angle moved the way the
model's conventions say it must (book/notation.md, "The lab rig"):

=========  ===================================  =====================
axis       hand motion                          model angle must
=========  ===================================  =====================
travel     turn the arm counter-clockwise,      increase (q1 > 0)
           seen from above
elevation  lift the helicopter body             decrease (q2 < rest)
pitch      lift the front motor                 decrease (q3 < 0)
=========  ===================================  =====================

A move the wrong way means a wrong ``sign`` (or ``quanser_sign``) in the rig file; no move
at all means a wrong ``channel``.

Examples
--------
On the simulated rig the "hand" is the plant's state:

>>> import math
>>> from heli_lib.rig import connect
>>> rig = connect("sim", speedup=math.inf, noise_counts=0.0)
>>> def lift(k):                            # lift the body by 10 deg over the recording
...     rig.plant.q[1] = math.radians(27.5 - 10.0 * k / 299)
...     rig.plant.v[1] = 0.0
>>> samples = record(rig, 300, hand=lift)
>>> check_move(samples, "elevation", "up")
'elevation: moved -10.02 deg for "up": as expected (the model angle must decrease)'
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .config import AXES

__all__ = ["record", "check_move", "EXPECTED", "CalibrationError"]

#: For each axis and named hand motion, the sign the model angle's change must have.
EXPECTED = {
    ("travel", "counter-clockwise"): +1, ("travel", "clockwise"): -1,
    ("elevation", "up"): -1, ("elevation", "down"): +1,
    ("pitch", "front up"): -1, ("pitch", "front down"): +1,
}


class CalibrationError(ValueError):
    """The axis did not move, or moved the wrong way: the rig file needs fixing."""


def record(rig, samples: int, hand: Callable[[int], None] | None = None,
           on_sample: Callable[[int, np.ndarray], None] | None = None) -> np.ndarray:
    """Read ``samples`` samples with 0 V on the motors; returns angles, shape (samples, 3).

    ``hand(k)`` moves a simulated plant before sample k (for rehearsals and tests); on the
    lab rig a person moves the axis instead. ``on_sample(k, q)`` sees every sample (e.g. to
    show the live angles). A rig that is not started yet is started here and closed at the
    end; a started one (``heli rig check``) is left running. The amplifier is never enabled.
    """
    out = np.empty((samples, 3))

    def run():
        for k in range(samples):
            if hand is not None:
                hand(k)
            _, q = rig.read()
            rig.write(0.0, 0.0)
            out[k] = q
            if on_sample is not None:
                on_sample(k, out[k])

    if rig.started:
        run()
    else:
        with rig:
            run()
    return out


def check_move(samples: np.ndarray, axis: str, motion: str, min_deg: float = 2.0) -> str:
    """Did ``axis`` move by at least ``min_deg`` in the direction ``motion`` requires?

    Returns a one-line report; raises :class:`CalibrationError` when not.
    """
    key = (axis, motion)
    if key not in EXPECTED:
        raise ValueError(f"unknown axis/motion {key}; known: {sorted(EXPECTED)}")
    j = AXES.index(axis)
    delta = math.degrees(float(samples[-1, j] - samples[0, j]))
    want = EXPECTED[key]
    words = "increase" if want > 0 else "decrease"
    if abs(delta) < min_deg:
        raise CalibrationError(f"{axis}: moved only {delta:.2f} deg for {motion!r}: is encoder "
                               f"channel encoders.{axis}.channel right?")
    if delta * want < 0:
        raise CalibrationError(f"{axis}: moved {delta:+.2f} deg for {motion!r}, but the model "
                               f"angle must {words}: flip encoders.{axis}.sign")
    return (f'{axis}: moved {delta:.2f} deg for "{motion}": as expected '
            f"(the model angle must {words})")
