"""Exercises of chapter 12, identifying the rig: base parameters, hover balance, fit percent."""
from __future__ import annotations

import math

import numpy as np

from .compare import Mistake, Spec
from .registry import exercise

CH = "12_identify"

#: Identified coefficients of (27) (kg m², N m) and the thrust lever K_f a_x (N m / V) of the
#: hover exercise, and the elevation at which the rig hovers.
LUMPED = {"d22": 1.05, "a1": -0.64, "a2": -0.27, "a3": 0.15, "Kf_ax": 0.0784}
HOVER_ELEVATION_DEG = -10.0


def fit_data() -> tuple[np.ndarray, np.ndarray]:
    """(measured, simulated) elevation over one validation window, rad."""
    t = np.linspace(0.02, 2.0, 100)
    y = 0.05 * np.sin(1.3 * t) + 0.01 * t
    return y, y + 0.002 * np.cos(5 * t)


@exercise("identify.base_parameters", CH, "How many numbers the logs can give", kind="integer")
def _base() -> Spec:
    from heli_lib.generated import identify_numpy

    return Spec(identify_numpy.N_BASE, kind="integer", mistakes=[
        Mistake("standard parameters", 47,
                "47 is the number of parameter monomials; several columns of Y are "
                "combinations of others, so fewer numbers are identifiable: the rank."),
        Mistake("no friction", identify_numpy.N_BASE - 6,
                "friction (viscous and Coulomb on three joints) is in the regressor too."),
    ])


@exercise("identify.hover_voltage", CH, "The voltage sum that holds a hover", kind="numeric")
def _hover() -> Spec:
    # (27b) at rest with q3 = 0: K_f a_x (V_b + V_f) = -a1 cos q2 + a2 sin q2 - a3 sin q2
    L = LUMPED
    q2 = math.radians(HOVER_ELEVATION_DEG)
    v = (-L["a1"] * math.cos(q2) + L["a2"] * math.sin(q2) - L["a3"] * math.sin(q2)) / L["Kf_ax"]
    v_deg = (-L["a1"] * math.cos(HOVER_ELEVATION_DEG) + (L["a2"] - L["a3"])
             * math.sin(HOVER_ELEVATION_DEG)) / L["Kf_ax"]
    return Spec(v, kind="numeric", rtol=1e-9, what="V_b + V_f", mistakes=[
        Mistake("degrees", v_deg, "sin and cos take radians: convert the elevation first."),
        Mistake("no a3", (-L["a1"] * math.cos(q2) + L["a2"] * math.sin(q2)) / L["Kf_ax"],
                "the body's own weight below the pitch axis, a3 sin q2 cos q3, counts too."),
        Mistake("per motor", v / 2, "that is one motor's voltage; the question asks for the sum."),
    ])


@exercise("identify.fit_percent", CH, "The normalized fit of a validation window", kind="numeric")
def _fit() -> Spec:
    y, yh = fit_data()
    y0 = y[0]
    fit = 100 * (1 - np.linalg.norm(y - yh) / np.linalg.norm(y - y0))
    mean_fit = 100 * (1 - np.linalg.norm(y - yh) / np.linalg.norm(y - y.mean()))
    return Spec(fit, kind="numeric", rtol=1e-9, what="fit in percent", mistakes=[
        Mistake("mean", mean_fit, "the windows are judged against standing still at their "
                "start value y[0], not against the mean."),
        Mistake("ratio", 100 - fit, "that is the error in percent; the fit is 100 minus it."),
    ])
