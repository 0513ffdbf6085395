"""Exercises of chapter 2, rigid motions: twists, the exponential map, adjoints, wrenches."""
from __future__ import annotations

import sympy as sp

from heli_lib import se3
from heli_lib.symbolic import model

from ._common import P, model_symbols, q, thrusts
from .compare import Mistake, Spec
from .registry import exercise

CH = "02_rigid_motions"


@exercise("rigid_motions.twist_elevation", CH, "The twist of the elevation joint")
def _twist() -> Spec:
    xi = model.joint_twists()[1]
    w, a = model.joint_axes()[1]
    a_z3 = P()["a_z3"]
    v_wrong = se3.hat3(w) * a  # w × a instead of -w × a
    return Spec(xi, symbols=model_symbols(), what="twist", mistakes=[
        Mistake("v = w x a", sp.Matrix([*v_wrong, *w]),
                "the linear part is v = -w × a (MLS), not w × a: check the sign of v."),
        Mistake("pitch point", se3.revolute_twist(w, a - sp.Matrix([0, 0, a_z3])),
                "the elevation axis passes through the pivot [0, 0, a_h], not through the pitch-axis point."),
    ])


@exercise("rigid_motions.exp_pitch", CH, "The exponential of the pitch twist")
def _exp_pitch() -> Spec:
    xi = model.joint_twists()[2]
    q3 = q()[2]
    g = se3.exp_twist(xi, q3)
    no_shift = se3.transform(se3.rotation_of(g), [0, 0, 0])
    return Spec(g, symbols=model_symbols(), what="matrix", mistakes=[
        Mistake("angle sign", g.subs(q3, -q3),
                "the rotation goes the wrong way: the pitch axis is w3 = [-1, 0, 0], not +x."),
        Mistake("no translation", no_shift,
                "the pitch axis does not pass through the origin, so exp(ξ̂ q3) also translates: "
                "p = (I - R)(w × v) + w wᵀ v q3."),
    ])


@exercise("rigid_motions.adjoint_pitched_body", CH, "The adjoint of the pitched body frame")
def _adjoint() -> Spec:
    q3 = q()[2]
    g = se3.exp_twist(model.joint_twists()[2], q3) * model.reference_configurations()[2]
    Ad = se3.adjoint(g)
    R, p = se3.rotation_of(g), se3.translation_of(g)
    Z = sp.zeros(3, 3)
    swapped = sp.Matrix(sp.BlockMatrix([[R, R * se3.hat3(p)], [Z, R]]).as_explicit())
    lower = sp.Matrix(sp.BlockMatrix([[R, Z], [se3.hat3(p) * R, R]]).as_explicit())
    return Spec(Ad, symbols=model_symbols(), what="adjoint", mistakes=[
        Mistake("inverse", se3.adjoint_inv(g),
                "this is the inverse adjoint Ad_g⁻¹ = Ad_{g⁻¹}; the exercise asks for Ad_g."),
        Mistake("R p^", swapped, "the upper-right block is p̂R (skew of p first), not Rp̂."),
        Mistake("lower block", lower,
                "for twists ordered [v; w] the p̂R block sits top right; bottom left is the "
                "ordering [w; v] (or the transpose used for wrenches)."),
    ])


@exercise("rigid_motions.thrust_wrench", CH, "The back thrust as a wrench at the origin of K0")
def _wrench() -> Spec:
    F_b, _ = thrusts()
    g4 = model.motor_reference_configurations()[0]
    F4 = [0, 0, F_b, 0, 0, 0]
    W = se3.transform_wrench(se3.inverse_transform(g4), F4)
    # the usual slips: Ad instead of Adᵀ, and g instead of g⁻¹ (torque -r × f)
    no_T = se3.adjoint(se3.inverse_transform(g4)) * sp.Matrix(F4)
    flipped = se3.transform_wrench(g4, F4)
    return Spec(W, symbols=model_symbols(), what="wrench", mistakes=[
        Mistake("Ad not transposed", no_T, "wrenches map with the *transposed* adjoint, F_0 = Ad_{g_40}ᵀ F_4."),
        Mistake("torque sign", flipped,
                "the torque about the origin is r × f with r the motor position; you have -r × f "
                "(g_04 used where g_40 = g_04⁻¹ belongs)."),
    ])
