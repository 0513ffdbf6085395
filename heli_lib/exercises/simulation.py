"""Exercises of chapter 5, simulating the helicopter: accelerations, friction, encoders.

The answers are numbers at one fixed state, so the student works with the generated
numeric model (``heli_lib.HelicopterModel``) and numpy, as the simulator does.
"""
from __future__ import annotations

import numpy as np

from .compare import Mistake, Spec
from .registry import exercise

CH = "05_simulation"

STATE_Q = (0.4, 0.25, -0.3)
"""The state of the numeric exercises: q (rad), dq (rad/s), thrusts F_b, F_f (N)."""
STATE_DQ = (0.8, -0.5, 1.2)
STATE_F = (0.6, 0.45)
ENCODER_Q = (1.0006, -0.25021, 0.10007)


def _model():
    from heli_lib import HelicopterModel, Parameters

    return HelicopterModel(Parameters.default())


def _parts():
    m = _model()
    q, dq, F = (np.array(v) for v in (STATE_Q, STATE_DQ, STATE_F))
    return m, q, dq, F, m.mass_matrix(q), m.coriolis_matrix(q, dq), m.gravity_vector(q), \
        m.input_matrix(q)


@exercise("simulation.acceleration", CH, "Joint accelerations at one state", kind="numeric")
def _acc() -> Spec:
    m, q, dq, F, D, C, g, B = _parts()
    ddq = m.forward_dynamics(q, dq, F)
    return Spec(ddq, kind="numeric", rtol=1e-8, what="acceleration", mistakes=[
        Mistake("no Coriolis", np.linalg.solve(D, B @ F - g),
                "missing Coriolis term: at nonzero velocity C(q, q')q' belongs on the right, "
                "q'' = D⁻¹(B F - C q' - g)."),
        Mistake("gravity sign", np.linalg.solve(D, B @ F - C @ dq + g),
                "g(q) = ∂U/∂q sits on the left of the equation of motion, so it enters with a minus."),
        Mistake("no inverse", B @ F - C @ dq - g,
                "those are the net generalized forces; solve D(q) q'' = ... for q''."),
    ])


@exercise("simulation.slipping_friction", CH, "Accelerations with all three joints slipping", kind="numeric")
def _fric() -> Spec:
    from heli_lib import Parameters
    from heli_lib.sim.friction import StickSlip

    m, q, dq, F, D, C, g, B = _parts()
    fr = StickSlip.from_params(Parameters.default())
    rhs = B @ F - C @ dq - g
    a, f = fr.accel(tuple(D.ravel()), tuple(rhs), tuple(dq), [False] * 3, tuple(np.sign(dq)))
    b, c = np.array(fr.viscous), np.array(fr.coulomb)
    return Spec(np.array(a), kind="numeric", rtol=1e-8, what="acceleration", mistakes=[
        Mistake("friction sign", np.linalg.solve(D, rhs + b * dq + c * np.sign(dq)),
                "friction opposes the motion: τ_f = -b q' - c sign(q')."),
        Mistake("no Coulomb", np.linalg.solve(D, rhs - b * dq),
                "a slipping joint feels the Coulomb torque c sign(q') besides the viscous b q'."),
    ])


@exercise("simulation.encoder_reading", CH, "What the encoders report", kind="numeric")
def _enc() -> Spec:
    from heli_lib.sim.sensors import COUNTS_PER_REV, Encoders

    q = np.array(ENCODER_Q)
    res = 2 * np.pi / np.array(COUNTS_PER_REV)
    return Spec(Encoders().measure(q), kind="numeric", rtol=1e-12, what="reading", mistakes=[
        Mistake("floor", np.floor(q / res) * res,
                "an encoder reading rounds to the *nearest* count (np.rint), it does not truncate."),
        Mistake("travel 4096", np.rint(q / (2 * np.pi / 4096)) * (2 * np.pi / 4096),
                "the travel encoder has 8192 counts per revolution, elevation and pitch 4096."),
    ])


COUPLING_GRID = (np.linspace(-0.5, 0.5, 11), np.linspace(-0.5, 0.5, 11))
"""(q2 values, q3 values) of the grid on which the coupling of D(q) is measured (rad)."""


def coupling(D: np.ndarray) -> float:
    """Largest normalized off-diagonal entry ``|D_ij| / sqrt(D_ii D_jj)`` of a mass matrix.

    >>> coupling(np.diag([1.0, 2.0, 3.0]))
    0.0
    """
    d = np.sqrt(np.diag(D))
    C = np.abs(D) / np.outer(d, d)
    return float((C - np.diag(np.diag(C))).max())


@exercise("simulation.coupling", CH, "How far is D(q) from diagonal?", kind="numeric")
def _coupling() -> Spec:
    m = _model()
    q2s, q3s = COUPLING_GRID
    mats = [m.mass_matrix([0.0, a, b]) for a in q2s for b in q3s]
    worst = max(coupling(D) for D in mats)
    raw = max(float(np.abs(D - np.diag(np.diag(D))).max()) for D in mats)
    only12 = max(abs(D[0, 1]) / np.sqrt(D[0, 0] * D[1, 1]) for D in mats)
    return Spec(worst, kind="numeric", rtol=1e-9, what="coupling", mistakes=[
        Mistake("not normalized", raw, "normalize each entry: |D_ij| / sqrt(D_ii D_jj), so that "
                "the measure does not depend on units or on the size of the inertias."),
        Mistake("only D12", only12, "look at every off-diagonal pair (1,2), (1,3) and (2,3)."),
    ])
