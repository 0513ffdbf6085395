"""Exercises of chapter 13, the LQR and the observer: the hover linearisation, Bryson's
weights, one step of the observer."""
from __future__ import annotations

import numpy as np

from .compare import Mistake, Spec
from .registry import exercise

CH = "13_lqr_observer"

#: Observer state (q1, q2, q3, q1', q2', q3', d1, d2, d3) before the step of the exercise.
OBSERVER_STATE = (0.10, -0.05, 0.02, 0.05, -0.02, 0.01, 0.0, 0.01, 0.0)
#: Encoder angles read at the new sample, rad.
MEASURED = (0.1006, -0.0506, 0.0202)
#: Voltages (V_b, V_f) held since the previous sample.
VOLTAGES = (4.3, 4.1)


def _observer():
    from heli_lib.control.observer import ModelObserver
    from heli_lib.params import Parameters

    return ModelObserver(Parameters.default())


@exercise("lqr_observer.elevation_stiffness", CH,
          "The elevation row of the hover linearisation")
def _stiffness() -> Spec:
    import sympy as sp

    from heli_lib.symbolic import model
    from heli_lib.symbolic.simplified import (coefficient_symbols, input_symbols,
                                              simplified_dynamics)

    q, _ = model.coordinates()
    c = coefficient_symbols()
    u1, _ = input_symbols()
    f2 = simplified_dynamics()[1]
    at_hover = {q[0]: 0, q[1]: 0, q[2]: 0}
    hover_u1 = sp.solve(f2.subs(at_hover), u1)[0]
    k = sp.simplify(sp.diff(f2, q[1]).subs(at_hover).subs(u1, hover_u1))
    return Spec(k, symbols=list(c.values()), domains={"d22": (0.5, 2.0)}, mistakes=[
        Mistake("sign", -k, "q2 > 0 lowers the body: check the sign of each gravity term."),
        Mistake("no pitch term", c["a2"] / c["d22"],
                "the term a3 sin q2 cos q3 also depends on q2 (with cos q3 = 1 at hover)."),
        Mistake("no inertia", k * c["d22"], "(27b) is divided by d22."),
    ])


@exercise("lqr_observer.bryson_weights", CH, "Bryson's weights of the LQR", kind="numeric")
def _bryson() -> Spec:
    from heli_lib.control.lqr import LQRWeights

    Q, _ = LQRWeights().matrices()
    d = np.diag(Q)
    x = 1 / np.sqrt(d)
    return Spec(d, kind="numeric", rtol=1e-9, what="diagonal of Q", mistakes=[
        Mistake("not squared", 1 / x, "Bryson's rule divides by the square of each excursion."),
        Mistake("degrees", 1 / np.degrees(x) ** 2,
                "the model's states are in rad, rad/s and rad s: convert the excursions."),
    ])


@exercise("lqr_observer.observer_step", CH, "One step of the observer by hand", kind="numeric")
def _step() -> Spec:
    obs = _observer()
    x0 = list(OBSERVER_STATE)
    obs.reset(x0[:3], x0[3:6], voltages=VOLTAGES)   # running (not the start of a run)
    obs.x = x0                                       # with the exercise's disturbances
    obs.update(MEASURED, VOLTAGES)
    new = np.array(obs.x)
    # the typical mistakes, from the same pieces
    from heli_lib.generated import controller_math

    x = np.array(OBSERVER_STATE)
    T, K_f = obs.dt, obs.K_f
    vb, vf = VOLTAGES
    a = np.array(controller_math.simplified_rhs(x[:3], (K_f * (vb + vf), K_f * (vb - vf)), obs._c)) + x[6:]
    pred = np.concatenate([x[:3] + T * x[3:6] + 0.5 * T * T * a, x[3:6] + T * a, x[6:]])
    no_pred = x + obs.L @ (np.array(MEASURED) - x[:3])
    return Spec(new, kind="numeric", rtol=1e-9, atol=1e-12, what="new observer state", mistakes=[
        Mistake("no prediction", no_pred, "first predict one sample with the model and the held "
                "voltages, then correct the prediction with the innovation y - q_pred."),
        Mistake("no correction", pred, "after the prediction, add L (y - q_pred)."),
    ])


__all__ = ["OBSERVER_STATE", "MEASURED", "VOLTAGES", "CH"]
