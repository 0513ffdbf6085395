"""Friction compensation in the feed-forward of the flatness controller (no SymPy).

The plant's joints have viscous and Coulomb friction (:mod:`heli_lib.sim.friction`),
``tau_i = b_i v_i + c_i sign(v_i)`` while they slip. The controller's design model (27)
has none; the extended (27) (:mod:`heli_lib.symbolic.simplified`) has known torques
``tau_i`` opposing the motion, and the laws (29), (32) derived from it cancel them exactly,
given ``tau1, tau2`` with their first two time derivatives and ``tau3``.

Which velocity to put in? Travel and elevation are flat outputs: their desired velocities
and derivatives come with the reference, so the friction is evaluated there, as a pure
feed-forward that no encoder noise reaches. The sign is smoothed,
``sign(v) ~ tanh(v / v_smooth)``, so that tau1 and tau2 have the two derivatives the law
needs. The pitch is no flat output; its friction, if compensated, is evaluated at the
estimated pitch rate (it needs no derivative). The stiction above the Coulomb level
(``static_ratio``) is not compensated: it acts only at rest, where the integrators hold
the joint.

>>> comp = FrictionCompensation(viscous=(0.03, 0.03, 0.002), coulomb=(0.02, 0.02, 0.002))
>>> tau = comp.torques([0, 0.5, 0, 0, 0], [0, 0, 0, 0, 0], 0.0)
>>> round(tau[0], 6), tau[3:]                       # travel at 0.5 rad/s, elevation at rest
(0.035, (0.0, 0.0, 0.0, 0.0))
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import Parameters

__all__ = ["FrictionCompensation", "JOINTS"]

JOINTS = ("travel", "elevation", "pitch")


def _jet(b: float, c: float, eps: float, v: float, a: float, j: float) -> tuple[float, float, float]:
    """tau = b v + c tanh(v/eps) and its first two time derivatives, for v' = a, v'' = j."""
    s = math.tanh(v / eps)
    ds = (1.0 - s * s) / eps                 # d tanh(v/eps) / dv
    dds = -2.0 * s * ds / eps                # second derivative in v
    g = b + c * ds
    return b * v + c * s, g * a, g * j + c * dds * a * a


@dataclass(frozen=True)
class FrictionCompensation:
    """Viscous and Coulomb friction of the joints, to be cancelled by the control law.

    Parameters
    ----------
    viscous, coulomb : 3 floats
        b_i (N m s/rad) and c_i (N m) of travel, elevation, pitch, as identified.
    joints : tuple of names
        The joints compensated, of :data:`JOINTS`; the others get 0.
    v_smooth : float
        rad/s: the Coulomb sign is ``tanh(v / v_smooth)``.
    """

    viscous: tuple[float, float, float]
    coulomb: tuple[float, float, float]
    joints: tuple[str, ...] = JOINTS
    v_smooth: float = 0.002

    def __post_init__(self):
        b = tuple(float(x) for x in self.viscous)
        c = tuple(float(x) for x in self.coulomb)
        if len(b) != 3 or len(c) != 3:
            raise ValueError("FrictionCompensation: viscous and coulomb need 3 values (travel, elevation, pitch)")
        if not all(math.isfinite(x) and x >= 0 for x in b + c):
            raise ValueError(f"FrictionCompensation: coefficients must be finite and >= 0, got {b}, {c}")
        bad = [j for j in self.joints if j not in JOINTS]
        if bad:
            raise ValueError(f"FrictionCompensation: unknown joint(s) {bad}; expected some of {JOINTS}")
        if not (math.isfinite(self.v_smooth) and self.v_smooth > 0):
            raise ValueError(f"FrictionCompensation: v_smooth must be positive, got {self.v_smooth!r}")
        object.__setattr__(self, "viscous", b)
        object.__setattr__(self, "coulomb", c)
        object.__setattr__(self, "joints", tuple(self.joints))

    @classmethod
    def from_parameters(cls, params: Parameters, joints=JOINTS,
                        v_smooth: float = 0.002) -> "FrictionCompensation":
        """The friction of a rig's parameter file (its ``[friction]`` table)."""
        f = params.friction
        return cls(tuple(np.asarray(f.viscous, dtype=float)), tuple(np.asarray(f.coulomb, dtype=float)),
                   tuple(joints), v_smooth)

    def _on(self, i: int) -> bool:
        return JOINTS[i] in self.joints

    def torques(self, r1, r2, dq3) -> tuple:
        """(tau1, tau1', tau1'', tau2, tau2', tau2'', tau3), as the extended laws take them.

        ``r1``, ``r2`` are the reference jets (y, y', y'', y⁽³⁾, ...); ``dq3`` the estimated
        pitch rate (a float, or an array for a batch of runs).
        """
        b, c, eps = self.viscous, self.coulomb, self.v_smooth
        z = (0.0, 0.0, 0.0)
        t1 = _jet(b[0], c[0], eps, r1[1], r1[2], r1[3]) if self._on(0) else z
        t2 = _jet(b[1], c[1], eps, r2[1], r2[2], r2[3]) if self._on(1) else z
        if self._on(2):
            tanh = np.tanh if isinstance(dq3, np.ndarray) else math.tanh
            t3 = b[2] * dq3 + c[2] * tanh(dq3 / eps)
        else:
            t3 = 0.0
        return (*t1, *t2, t3)

    def to_dict(self) -> dict:
        """Plain-JSON form (for run logs)."""
        return {"viscous": list(self.viscous), "coulomb": list(self.coulomb),
                "joints": list(self.joints), "v_smooth": self.v_smooth}
