"""Feasibility of a reference before anything runs: thrusts, voltages and pitch along it.

The flat parametrization (:mod:`heli_lib.control.flat`) gives q3, u1, u2 at every point of a
time grid; :func:`check_reference` refuses a reference that needs a motor voltage beyond
``±voltage_limit``, a pitch beyond the rig's ±32°, or comes near a singularity of the controller
(cos q3 = 0, cos q2 = 0, or a vanishing coefficient ``w = a_x u1 + a3 sin q2 sin² q3`` of u2).
The error names the first time and the limit.

>>> from heli_lib import Parameters
>>> from heli_lib.control.reference import travel_preset
>>> rep = check_reference(Parameters.default(), travel_preset(), dt=0.5)
>>> bool(rep.max_abs_voltage < 24), round(rep.max_abs_pitch_deg, 2) < 32
(True, True)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..generated import controller_numpy
from ..params import Parameters
from ..stand import PITCH_STOP_DEG
from .coefficients import Coefficients
from .errors import InfeasibleReferenceError, SingularityError
from .flat import FlatParametrization, FlatTrajectory

__all__ = ["FeasibilityReport", "check_reference", "PITCH_LIMIT_DEG"]

PITCH_LIMIT_DEG = PITCH_STOP_DEG   # the rig's mechanical pitch range (heli_lib.stand)


@dataclass(frozen=True)
class FeasibilityReport:
    """Everything the check computed, for plots and logs."""

    flat: FlatTrajectory
    voltages: np.ndarray       # (2, N): V_b, V_f
    w: np.ndarray              # coefficient factor of u2
    voltage_limit: float

    @property
    def max_abs_voltage(self) -> float:
        """Largest ``|V|`` of both motors along the reference."""
        return float(np.abs(self.voltages).max())

    @property
    def max_abs_pitch_deg(self) -> float:
        """Largest ``|q3|`` along the reference, in degrees."""
        return float(np.degrees(np.abs(self.flat.q[2]).max()))


def check_reference(params: Parameters, reference, dt: float = 0.01,
                    pitch_limit_deg: float = PITCH_LIMIT_DEG, min_cos_elevation: float = 0.1,
                    min_cos_pitch: float = 0.1,
                    min_w_ratio: float = 0.2, voltage_limit: float | None = None,
                    approximate: bool = False) -> FeasibilityReport:
    """Check ``reference`` on a grid of step ``dt`` over ``[0, reference.duration]``.

    Parameters
    ----------
    params : Parameters
    reference : Reference
    dt : float
        Grid step, s. The Gevrey transitions of the presets vary on the scale of seconds.
    pitch_limit_deg : float
        Largest allowed ``|q3|``.
    min_cos_elevation : float
        Smallest allowed ``|cos q2|`` (the travel torque vanishes at q2 = ±90°).
    min_cos_pitch : float
        Smallest allowed ``|cos q3|`` (matters only with a pitch limit near 90°).
    min_w_ratio : float
        Smallest allowed ``|w|`` relative to its hover value a_x u1(hover).
    voltage_limit : float, optional
        Voltage limit; default ``params.actuator.voltage_limit``.

    Raises
    ------
    InfeasibleReferenceError
        A voltage or pitch limit is exceeded; the message names the first time.
    SingularityError, NoPitchSolutionError
        The reference comes near a singularity or the pitch equation has no root.
    """
    if not dt > 0:
        raise ValueError(f"check_reference: dt must be positive, got {dt!r}")
    coeffs = Coefficients.from_parameters(params, approximate)
    flat = FlatParametrization(coeffs)
    n = max(2, int(math.ceil(reference.duration / dt)) + 1)
    t = np.linspace(0.0, reference.duration, n)
    traj = flat.along(reference, t)
    K_f = float(params.actuator.K_f)
    vm = float(params.actuator.voltage_limit if voltage_limit is None else voltage_limit)
    V = traj.thrusts / K_f
    q2, q3 = traj.q[1], traj.q[2]
    qs, us = (traj.q[0], q2, q3), (traj.u1, traj.u2)
    w = np.asarray(controller_numpy.u2_factor(qs, us, coeffs.as_tuple()) if coeffs.is_symmetric
                   else controller_numpy.u2_factor_ext(qs, us, coeffs.as_extended_tuple()), dtype=float)
    w = np.broadcast_to(w, q3.shape)
    w_name = ("w = a_x u1 + a3 sin q2 sin² q3" if coeffs.is_symmetric
              else "w = a_x u1 + sin q2 sin q3 (a3 sin q3 - a4 cos q3)")
    w_min = min_w_ratio * abs(coeffs.a_x * coeffs.hover_thrust())
    pitch_lim = math.radians(pitch_limit_deg)

    # (index of the first violation, exception) per limit; the earliest in time is raised
    checks = [
        (np.abs(np.cos(q3)) < min_cos_pitch, lambda j: SingularityError(
            t[j], "cos q3", math.cos(q3[j]), f"|cos q3| >= {min_cos_pitch:g}",
            "pitch near ±90°: the thrust has no vertical part")),
        (np.abs(np.cos(q2)) < min_cos_elevation, lambda j: SingularityError(
            t[j], "cos q2", math.cos(q2[j]), f"|cos q2| >= {min_cos_elevation:g}",
            "elevation near ±90°")),
        (np.abs(w) < w_min, lambda j: SingularityError(
            t[j], w_name, w[j], f"|w| >= {w_min:.3g} N m",
            "the coefficient of u2 vanishes")),
        (np.abs(q3) > pitch_lim, lambda j: InfeasibleReferenceError(
            t[j], "pitch q3 [deg]", math.degrees(q3[j]), f"|q3| <= {pitch_limit_deg:g}°")),
        (np.abs(V[0]) > vm, lambda j: InfeasibleReferenceError(
            t[j], "V_b", V[0, j], f"|V| <= {vm:g} V")),
        (np.abs(V[1]) > vm, lambda j: InfeasibleReferenceError(
            t[j], "V_f", V[1, j], f"|V| <= {vm:g} V")),
    ]
    first = [(int(np.argmax(bad)), make) for bad, make in checks if bad.any()]
    if first:
        j, make = min(first, key=lambda x: x[0])
        raise make(j)
    return FeasibilityReport(traj, V, w, vm)
