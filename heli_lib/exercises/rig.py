"""Exercises of chapter 1, the laboratory helicopter: where things are, and what holds it up."""
from __future__ import annotations

import numpy as np
import sympy as sp

from heli_lib.symbolic import model

from ._common import P, at_rest, model_symbols, q
from .compare import Mistake, Spec
from .registry import exercise

CH = "01_rig"


@exercise("rig.back_motor_position", CH, "Where the back motor sits at q = 0")
def _back_motor() -> Spec:
    p = model.motor_reference_configurations()[0][:3, 3]
    a_z3, a_y4 = P()["a_z3"], P()["a_y4"]
    return Spec(p, symbols=model_symbols(), what="position", mistakes=[
        Mistake("pitch axis above", p + sp.Matrix([0, 0, 2 * a_z3]),
                "the pitch axis lies a_z3 *below* the elevation pivot: its height is a_h - a_z3."),
        Mistake("wrong side", p + sp.Matrix([0, 2 * a_y4, 0]),
                "the back motor is on the -y side of the pitch axis (at -a_y4), the front motor at +a_y5."),
    ])


@exercise("rig.body_height", CH, "Height of the helicopter body's centre of mass")
def _body_height() -> Spec:
    z = model.configurations()[2][2, 3]
    q1, q2, q3 = q()
    return Spec(z, symbols=model_symbols(), what="height", mistakes=[
        Mistake("q2 sign", z.subs(q2, -q2),
                "sign caution: with the twists of the model q2 > 0 *lowers* the helicopter body "
                "(the elevation axis is w2 = [0, -1, 0])."),
        Mistake("no pitch", z.subs(q3, 0),
                "the centre of mass is offset from the pitch axis, so the pitch angle q3 moves it as well."),
    ])


@exercise("rig.hover_thrust", CH, "Total thrust that holds the arm level")
def _hover_thrust() -> Spec:
    g = at_rest(model.gravity_vector())
    B = at_rest(model.input_matrix())
    u1 = sp.Symbol("u1")
    # equilibrium of the elevation row: B[1, :] (F_b, F_f) = g_2 with F_b + F_f = u1
    sol = sp.solve(sp.Eq(B[1, 0] * u1, g[1]), u1)[0]
    assert sp.simplify(B[1, 0] - B[1, 1]) == 0  # both thrusts act alike on elevation
    P_ = P()
    return Spec(sol, symbols=model_symbols(), what="thrust", mistakes=[
        Mistake("sign", -sol, "the thrust must be positive: gravity pulls q2 positive (body "
                "down), thrust drives q2 negative. Mind the sign of the generalized force -a_x3 u1."),
        Mistake("no arm", sol.subs(P_["m2"], 0),
                "the arm with the counterweight (body 2) also has a gravity torque about the elevation axis."),
    ])


@exercise("rig.hover_voltage", CH, "Motor voltage for hover with the default parameters", kind="numeric")
def _hover_voltage() -> Spec:
    from heli_lib import HelicopterModel, Parameters

    p = Parameters.default()
    m = HelicopterModel(p)
    zero = np.zeros(3)
    g2 = m.gravity_vector(zero)[1]
    B = m.input_matrix(zero)
    u1 = g2 / B[1, 0]
    v = u1 / 2 / p.actuator.K_f
    return Spec(v, kind="numeric", rtol=1e-6, what="voltage", mistakes=[
        Mistake("one motor", 2 * v, "two motors share the thrust: each gives u1 / 2."),
        Mistake("dac", v / p.actuator.amplifier_gain,
                "that is the DAC command; the question asks for the motor voltage (amplifier gain 3)."),
    ])
