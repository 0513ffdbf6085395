"""Helpers of the rig tests: the fake Quanser package on sys.path and a stand-in controller."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

FAKE_PATH = str(Path(__file__).resolve().parent / "fake_quanser")


def use_fake_quanser():
    """Put the fake ``quanser`` package first on sys.path; return its ``FAKE`` world, reset."""
    if FAKE_PATH not in sys.path:
        sys.path.insert(0, FAKE_PATH)
    import quanser.hardware as hw

    assert Path(hw.__file__).resolve().is_relative_to(Path(FAKE_PATH)), hw.__file__
    hw.FAKE.reset()
    return hw.FAKE


class HoverPD:
    """A computed-torque PD on elevation and pitch (travel left free), tracking the plan's q2.

    Independent of heli_lib.control: it lets the rig tests exercise the loop and the safety
    layer with a controller whose behaviour they can reason about.
    """

    def __init__(self, plan, params=None, w2=3.0, w3=12.0, zeta=1.0):
        import heli_lib

        self.model = heli_lib.HelicopterModel(params or heli_lib.Parameters.default())
        self.plan = plan
        self.k2 = (w2 * w2, 2 * zeta * w2)
        self.k3 = (w3 * w3, 2 * zeta * w3)

    def reset(self):
        pass

    def step(self, t, q, dq):
        m = self.model
        y = self.plan.evaluate(t, 2)
        e2, de2 = q[1] - y[1, 0], dq[1] - y[1, 1]
        a = np.zeros(3)
        a[1] = y[1, 2] - self.k2[0] * e2 - self.k2[1] * de2
        a[2] = -self.k3[0] * q[2] - self.k3[1] * dq[2]
        Q = m.mass_matrix(q) @ a + m.gravity_vector(q) + m.coriolis_matrix(q, dq) @ dq
        B = m.input_matrix(q)[1:, :]
        F = np.linalg.solve(B, Q[1:])
        return float(F[0]), float(F[1])
