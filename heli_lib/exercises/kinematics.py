"""Exercises of chapter 3, kinematics: product of exponentials and body Jacobians."""
from __future__ import annotations

import sympy as sp

from heli_lib import se3
from heli_lib.symbolic import model

from ._common import model_symbols, q
from .compare import Mistake, Spec
from .registry import exercise

CH = "03_kinematics"


@exercise("kinematics.pose_body", CH, "The pose g_3(q) of the helicopter body")
def _pose() -> Spec:
    g = model.configurations()[2]
    xi, qq, g0 = model.joint_twists(), q(), model.reference_configurations()[2]
    E = [se3.exp_twist(x, v) for x, v in zip(xi, qq)]
    return Spec(g, symbols=model_symbols(), what="pose", mistakes=[
        Mistake("reversed", E[2] * E[1] * E[0] * g0,
                "the product of exponentials runs from the base outwards: "
                "exp(ξ1 q1) exp(ξ2 q2) exp(ξ3 q3) g_3(0)."),
        Mistake("no g0", E[0] * E[1] * E[2],
                "multiply by the reference configuration g_3(0) on the right: without it you "
                "have the motion of K0's origin, not of the body frame."),
    ])


@exercise("kinematics.jacobian_travel_column", CH,
          "The travel column of the helicopter body's body Jacobian")
def _travel_col() -> Spec:
    J = model.body_jacobians()[2]
    xi, qq, g0 = model.joint_twists(), q(), model.reference_configurations()[2]
    tail = se3.product_of_exponentials(xi, qq, g0)
    return Spec(J[:, 0], symbols=model_symbols(), what="column", mistakes=[
        Mistake("spatial", xi[0],
                "that is the spatial Jacobian's column ξ1; the body Jacobian column is "
                "Ad⁻¹ of (exp(ξ1 q1) exp(ξ2 q2) exp(ξ3 q3) g_3(0)) applied to ξ1."),
        Mistake("Ad", se3.adjoint(tail) * xi[0],
                "use the inverse adjoint Ad⁻¹ (se3.adjoint_inv), not Ad."),
    ])


@exercise("kinematics.jacobian_arm", CH, "The body Jacobian of the arm (body 2)")
def _jac_arm() -> Spec:
    J = model.body_jacobians()[1]
    xi, qq, g0 = model.joint_twists(), q(), model.reference_configurations()[1]
    J_sp = sp.Matrix.hstack(xi[0], se3.adjoint(se3.exp_twist(xi[0], qq[0])) * xi[1], sp.zeros(6, 1))
    return Spec(J, symbols=model_symbols(), what="Jacobian", mistakes=[
        Mistake("spatial", J_sp, "that is the spatial Jacobian (columns ξ_j'); the body "
                "Jacobian expresses the twist in the body frame: columns Ad⁻¹(...) ξ_j."),
        Mistake("column order", sp.Matrix.hstack(J[:, 1], J[:, 0], J[:, 2]),
                "columns belong to the joints in order travel, elevation, pitch."),
    ])


@exercise("kinematics.front_motor_position", CH, "Where the front motor is at the configuration q")
def _front_motor() -> Spec:
    xi, qq = model.joint_twists(), q()
    g5 = se3.product_of_exponentials(xi, qq, model.motor_reference_configurations()[1])
    p = model.reduce(g5[:3, 3].applyfunc(sp.expand))
    q2, q3 = qq[1], qq[2]
    return Spec(p, symbols=model_symbols(), what="position", mistakes=[
        Mistake("q2 sign", p.subs(q2, -q2),
                "sign caution: q2 > 0 lowers the helicopter body (elevation axis w2 = [0, -1, 0])."),
        Mistake("no pitch", p.subs(q3, 0),
                "the motor sits off the pitch axis (a_y5 to the side): pitching moves it too."),
    ])
