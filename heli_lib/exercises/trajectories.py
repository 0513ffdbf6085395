"""Exercises of chapter 9, flat parametrization and trajectory planning."""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from heli_lib.symbolic import flat as symbolic_flat
from heli_lib.symbolic.jets import reference_jets
from heli_lib.symbolic.simplified import coefficient_symbols, input_symbols

from ._common import model_symbols, q
from .compare import Mistake, Spec
from .registry import exercise

CH = "09_trajectories"

TRANSITION = dict(t0=5.0, duration=50.0, start=0.0, end=2 * math.pi)
"""The travel transition of the numeric exercises (Fig. 3) and the time asked about."""
TRANSITION_TIME = 20.0
FEASIBILITY = dict(duration=20.0, total=30.0)   # travel_preset(**FEASIBILITY)
FEASIBILITY_POINTS = 601                          # grid np.linspace(0, total, 601)


def symbols() -> list[sp.Symbol]:
    r1, r2 = reference_jets()
    return [*model_symbols(), *coefficient_symbols().values(), *input_symbols(), *r1, *r2,
            symbolic_flat.pitch_rate_symbol()]


@exercise("trajectories.flat_thrust", CH, "The thrust sum from the flat outputs")
def _u1() -> Spec:
    u1 = symbolic_flat.flat_thrust_sum()
    c = coefficient_symbols()
    r2 = reference_jets()[1]
    return Spec(u1, symbols=symbols(), what="thrust", mistakes=[
        Mistake("no d22", u1.subs(c["d22"], 1),
                "(27b) is q2'' = (...)/d22: multiply y2'' by d22 before solving for u1."),
        Mistake("q2 kept", u1.subs(r2[0], q()[1]),
                "express everything in the flat outputs: q2 = y2 (the symbol r2_0), q2'' = y2'' (r2_2)."),
    ])


@exercise("trajectories.pitch_rate", CH, "The pitch rate by implicit differentiation")
def _q3d() -> Spec:
    q3d, _ = symbolic_flat.pitch_derivatives()
    R = symbolic_flat.implicit_equation()
    r1, r2 = reference_jets()
    # typical slip: differentiating only through y1 (forgetting that y2 moves too)
    partial = -(R.diff(r1[2]) * r1[3]) / R.diff(q()[2])
    return Spec(q3d, symbols=symbols(), what="pitch rate", mistakes=[
        Mistake("only y1", partial,
                "R depends on time through y1'' *and* through y2, y2'': the total derivative "
                "needs every jet r_k with its rate r_(k+1)."),
        Mistake("inverted", -R.diff(q()[2]) / sp.Add(*[R.diff(s) * r for s, r in
                                                        ((r1[2], r1[3]), (r2[0], r2[1]), (r2[2], r2[3]))]),
                "implicit differentiation: q3' = -(∂R/∂t) / (∂R/∂q3), not its reciprocal."),
    ])


@exercise("trajectories.transition_acceleration", CH, "The acceleration of a Gevrey transition", kind="numeric")
def _acc() -> Spec:
    from heli_lib.control.gevrey import Transition, step_function

    tr = Transition(**TRANSITION)
    a = float(tr.evaluate(TRANSITION_TIME, order=2)[2])
    tau = (TRANSITION_TIME - tr.t0) / tr.duration
    phi = step_function(tau, tr.sigma, 2)
    h = tr.end - tr.start
    return Spec(a, kind="numeric", rtol=1e-6, what="acceleration", mistakes=[
        Mistake("no 1/T^2", float(h * phi[2]),
                "φ is a function of τ = (t - t0)/T: d²/dt² = (1/T²) d²/dτ²."),
        Mistake("1/T", float(h * phi[2] / tr.duration),
                "the chain rule gives one factor 1/T per derivative: 1/T² for the acceleration."),
    ])


def _feasibility():
    from heli_lib import Parameters
    from heli_lib.control.feasibility import check_reference
    from heli_lib.control.reference import travel_preset

    p = Parameters.default()
    ref = travel_preset(**FEASIBILITY)
    dt = ref.duration / (FEASIBILITY_POINTS - 1)
    return p, check_reference(p, ref, dt=dt)


@exercise("trajectories.max_voltage", CH, "Is the travel manoeuvre within the voltage limit?", kind="numeric")
def _vmax() -> Spec:
    p, rep = _feasibility()
    K_f = p.actuator.K_f
    traj = rep.flat
    return Spec(rep.max_abs_voltage, kind="numeric", rtol=1e-6, what="voltage", mistakes=[
        Mistake("thrust", float(np.abs(traj.thrusts).max()),
                "that is the largest thrust in N; the voltage is F / K_f."),
        Mistake("u1 only", float(np.abs(traj.u1 / 2 / K_f).max()),
                "each motor gives F_b = (u1 + u2)/2, F_f = (u1 - u2)/2: u2 matters too."),
    ])
