"""Stick-slip joint friction (book/notation.md): viscous, Coulomb, and a static breakaway torque.

Each joint is either *slipping*, with friction ``-b v - c s`` (``s`` the direction of motion,
fixed while the joint slips), or *stuck*: its velocity is exactly zero, its acceleration is
zero, and the friction is whatever torque keeps it so, as long as that torque stays within
the breakaway torque ``static = static_ratio * coulomb``. The joints are coupled through the
mass matrix ``D(q)``, so "whatever keeps it stuck" is found from the constrained dynamics

    D a = rhs + f,    a_i = 0 and f_i free for stuck joints,
                      f_i = -b_i v_i - c_i s_i for slipping joints,

where ``rhs = B F - C dq - g`` are all other generalized forces. Mode changes happen only
between integration steps (:func:`settle_modes`), so that within a step the equations are
smooth and a Runge-Kutta step keeps its order:

- a slipping joint whose velocity reached or crossed zero is stuck (velocity set to 0);
- a stuck joint whose holding torque exceeds its breakaway torque slips, in the direction
  of the net torque; with several stuck joints the worst one is freed first and the rest
  re-checked, since freeing one joint changes what the others must hold.

:func:`integrate_hybrid` is the exact, event-located reference (SciPy ``solve_ivp`` with
events on ``v_i = 0`` and ``|f_i| = static_i``) against which the fixed-step simulator is
checked.

Examples
--------
A 1-DOF joint (inertia 0.1) held at rest by friction under 0.025 N m, below the breakaway
of 0.03 N m; at 0.035 N m it slips with the Coulomb torque 0.02 N m opposing the motion:

>>> fr = StickSlip([0.03, 0.03, 0.002], [0.02, 0.02, 0.002], 1.5)
>>> D = (0.1, 0, 0, 0, 1, 0, 0, 0, 1)
>>> stuck, dirs, v = settle_modes(fr, D, (0.025, 0, 0), [0.0, 0.0, 0.0], [True] * 3, [0.0] * 3)
>>> stuck[0], round(fr.accel(D, (0.025, 0, 0), v, stuck, dirs)[0][0], 12)
(True, 0.0)
>>> stuck, dirs, v = settle_modes(fr, D, (0.035, 0, 0), [0.0, 0.0, 0.0], [True] * 3, [0.0] * 3)
>>> stuck[0], dirs[0], round(fr.accel(D, (0.035, 0, 0), v, stuck, dirs)[0][0], 12)
(False, 1.0, 0.15)
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

__all__ = ["StickSlip", "settle_modes", "release_overloaded", "solve3", "integrate_hybrid", "settle_modes_batch",
           "accel_batch"]


def solve3(a11, a12, a13, a21, a22, a23, a31, a32, a33, b1, b2, b3):
    """Solve a 3x3 linear system on plain floats (Cramer's rule; D is well conditioned).

    >>> solve3(2, 0, 0, 0, 4, 0, 1, 0, 1, 2, 4, 2)
    (1.0, 1.0, 1.0)
    """
    c11 = a22 * a33 - a23 * a32
    c12 = a23 * a31 - a21 * a33
    c13 = a21 * a32 - a22 * a31
    inv = 1.0 / (a11 * c11 + a12 * c12 + a13 * c13)
    x1 = (b1 * c11 + b2 * (a13 * a32 - a12 * a33) + b3 * (a12 * a23 - a13 * a22)) * inv
    x2 = (b1 * c12 + b2 * (a11 * a33 - a13 * a31) + b3 * (a13 * a21 - a11 * a23)) * inv
    x3 = (b1 * c13 + b2 * (a12 * a31 - a11 * a32) + b3 * (a11 * a22 - a12 * a21)) * inv
    return x1, x2, x3


class StickSlip:
    """Friction parameters of the three joints and the constrained acceleration.

    Parameters
    ----------
    viscous, coulomb : sequence of 3 float
        Viscous (N m s/rad) and Coulomb (N m) coefficients of travel, elevation, pitch.
    static_ratio : float
        Breakaway torque over Coulomb torque (>= 1).
    v_stick : float
        A slipping joint slower than this (rad/s) counts as stopped, besides a change of
        sign; it only catches a velocity that lands on zero within rounding.
    """

    def __init__(self, viscous: Sequence[float], coulomb: Sequence[float], static_ratio: float,
                 v_stick: float = 1e-9):
        self.viscous = [float(x) for x in viscous]
        self.coulomb = [float(x) for x in coulomb]
        if len(self.viscous) != 3 or len(self.coulomb) != 3:
            raise ValueError("viscous and coulomb need 3 values (travel, elevation, pitch)")
        if min(self.viscous) < 0 or min(self.coulomb) < 0:
            raise ValueError(f"friction coefficients must be >= 0, got {self.viscous}, "
                             f"{self.coulomb}")
        if static_ratio < 1:
            raise ValueError(f"static_ratio must be >= 1, got {static_ratio}")
        self.static_ratio = float(static_ratio)
        self.static = [self.static_ratio * c for c in self.coulomb]
        self.v_stick = float(v_stick)

    @classmethod
    def from_params(cls, p) -> "StickSlip":
        """From :class:`heli_lib.Parameters` (its ``friction`` field)."""
        f = p.friction
        return cls(np.asarray(f.viscous), np.asarray(f.coulomb), f.static_ratio)

    @classmethod
    def none(cls) -> "StickSlip":
        """No friction at all (joints never stick)."""
        return cls([0.0] * 3, [0.0] * 3, 1.0)

    @property
    def active(self) -> bool:
        """False when every coefficient is zero (then nothing can ever stick)."""
        return any(self.coulomb) or any(self.viscous)

    def accel(self, D, rhs, v, stuck, dirs):
        """Accelerations and friction torques for given modes.

        Parameters
        ----------
        D : 9 floats
            The mass matrix, row by row.
        rhs : 3 floats
            Generalized forces other than friction (``B F - C dq - g``).
        v : 3 floats
            Joint velocities (those of stuck joints are 0).
        stuck, dirs : 3 bools, 3 floats
            Modes and the direction (+1/-1) of each slipping joint.

        Returns
        -------
        a : tuple of 3 float
            Joint accelerations (0 for stuck joints).
        f : tuple of 3 float
            Friction torques (for stuck joints: the torque needed to hold them).
        """
        d11, d12, d13, d21, d22, d23, d31, d32, d33 = D
        r1, r2, r3 = rhs
        b, c = self.viscous, self.coulomb
        f1 = 0.0 if stuck[0] else -b[0] * v[0] - c[0] * dirs[0]
        f2 = 0.0 if stuck[1] else -b[1] * v[1] - c[1] * dirs[1]
        f3 = 0.0 if stuck[2] else -b[2] * v[2] - c[2] * dirs[2]
        # A stuck joint's row of D a = rhs + f becomes a_i = 0 (its f_i is found afterwards).
        if stuck[0]:
            d11, d12, d13, r1 = 1.0, 0.0, 0.0, 0.0
        if stuck[1]:
            d21, d22, d23, r2 = 0.0, 1.0, 0.0, 0.0
        if stuck[2]:
            d31, d32, d33, r3 = 0.0, 0.0, 1.0, 0.0
        a = solve3(d11, d12, d13, d21, d22, d23, d31, d32, d33, r1 + f1, r2 + f2, r3 + f3)
        if stuck[0] or stuck[1] or stuck[2]:
            Dfull, rfull = D, rhs
            f = [f1, f2, f3]
            for i in range(3):
                if stuck[i]:
                    f[i] = (Dfull[3 * i] * a[0] + Dfull[3 * i + 1] * a[1]
                            + Dfull[3 * i + 2] * a[2] - rfull[i])
            return a, tuple(f)
        return a, (f1, f2, f3)


def release_overloaded(fr: StickSlip, D, rhs, v, stuck, dirs, free=()):
    """Free stuck joints whose holding torque exceeds the breakaway torque.

    The worst joint (largest holding torque over breakaway torque) is freed first, in the
    direction of the net torque, and the others are re-checked, since freeing one joint
    changes what the others must hold. Joints listed in ``free`` are freed first whatever
    their torque (a breakaway located within a step lands on the limit only to rounding).
    Returns new ``(stuck, dirs)`` lists.
    """
    stuck, dirs = list(stuck), list(dirs)
    if free:
        _, f = fr.accel(D, rhs, v, stuck, dirs)
        for i in free:
            if stuck[i]:
                stuck[i], dirs[i] = False, (-1.0 if f[i] > 0 else 1.0)
    for _ in range(3):
        if not (stuck[0] or stuck[1] or stuck[2]):
            break
        _, f = fr.accel(D, rhs, v, stuck, dirs)
        worst, excess = -1, 1.0
        for i in range(3):
            if stuck[i]:
                lim = fr.static[i]
                ratio = abs(f[i]) / lim if lim > 0 else (np.inf if f[i] != 0 else 0.0)
                if ratio > excess:
                    worst, excess = i, ratio
        if worst < 0:
            break
        # The net torque drives the joint opposite to the torque that would hold it.
        stuck[worst], dirs[worst] = False, (-1.0 if f[worst] > 0 else 1.0)
    return stuck, dirs


def settle_modes(fr: StickSlip, D, rhs, v, stuck, dirs, stop=(), free=()):
    """Mode changes at a step boundary: stick stopped joints, free overloaded ones.

    Parameters
    ----------
    fr : StickSlip
    D, rhs : as in :meth:`StickSlip.accel`, at the current state.
    v : 3 floats
        Velocities at the end of the last step.
    stuck, dirs : 3 bools, 3 floats
        Modes and directions during the last step.
    stop, free : sequences of int
        Joints known to have stopped, or to have reached breakaway, at this instant (events
        located within a step).

    Returns
    -------
    stuck, dirs, v : lists
        New modes, directions, and velocities (stuck joints set to exactly 0).

    Notes
    -----
    A joint freed here has velocity 0; during the next step it accelerates in its
    direction (the net torque exceeds the breakaway torque, hence the Coulomb torque), so
    the stop test ``v * dir <= 0`` does not catch it again.
    """
    stuck, v = list(stuck), list(v)
    for i in range(3):
        if not stuck[i] and (i in stop or v[i] * dirs[i] <= 0.0 or abs(v[i]) < fr.v_stick):
            # stopped (or reversed) within the last step: try to hold it
            stuck[i], v[i] = True, 0.0
    stuck, dirs = release_overloaded(fr, D, rhs, v, stuck, dirs, free)
    return stuck, dirs, v


def accel_batch(fr_viscous, fr_coulomb, D, rhs, v, stuck, dirs):
    """:meth:`StickSlip.accel` for N systems at once (numpy).

    Parameters
    ----------
    fr_viscous, fr_coulomb : arrays (3,) or (3, N)
    D : array (3, 3, N)
    rhs, v, dirs : arrays (3, N)
    stuck : bool array (3, N)

    Returns
    -------
    a, f : arrays (3, N)

    Examples
    --------
    >>> D = np.eye(3)[:, :, None] * np.array([0.1, 0.2])
    >>> a, f = accel_batch(np.zeros(3), np.full(3, 0.02), D, np.full((3, 2), 0.01),
    ...                    np.zeros((3, 2)), np.array([[True, False]] * 3), np.ones((3, 2)))
    >>> a.round(6).tolist(), f.round(6).tolist()
    ([[0.0, -0.05], [0.0, -0.05], [0.0, -0.05]], [[-0.01, -0.02], [-0.01, -0.02], [-0.01, -0.02]])
    """
    b = np.asarray(fr_viscous, float).reshape(3, -1)
    c = np.asarray(fr_coulomb, float).reshape(3, -1)
    fslip = np.where(stuck, 0.0, -b * v - c * dirs)
    A = np.moveaxis(D, 2, 0).copy()                       # (N, 3, 3)
    st = stuck.T                                           # (N, 3)
    eye = np.broadcast_to(np.eye(3), A.shape)
    A = np.where(st[:, :, None], eye, A)                   # stuck rows -> unit rows
    bvec = np.where(st, 0.0, (rhs + fslip).T)
    a = np.linalg.solve(A, bvec[:, :, None])[:, :, 0].T    # (3, N)
    held = np.einsum("ijn,jn->in", D, a) - rhs
    return a, np.where(stuck, held, fslip)


def settle_modes_batch(fr_viscous, fr_coulomb, fr_static, D, rhs, v, stuck, dirs, v_stick=1e-9,
                       stop=None, free=None):
    """:func:`settle_modes` for N systems at once; returns new ``(stuck, dirs, v)`` arrays.

    ``stop``, ``free`` are optional (3, N) masks of joints known to have stopped or to have
    reached breakaway at this instant.
    """
    stuck = stuck | (v * dirs <= 0.0) | (np.abs(v) < v_stick)
    if stop is not None:
        stuck = stuck | stop
    v = np.where(stuck, 0.0, v)
    static = np.broadcast_to(np.asarray(fr_static, float).reshape(3, -1), v.shape)
    dirs = dirs.copy()
    if free is not None and (free & stuck).any():
        _, f = accel_batch(fr_viscous, fr_coulomb, D, rhs, v, stuck, dirs)
        go = free & stuck
        stuck = stuck & ~go
        dirs = np.where(go, np.where(f > 0, -1.0, 1.0), dirs)
    for _ in range(3):
        if not stuck.any():
            break
        _, f = accel_batch(fr_viscous, fr_coulomb, D, rhs, v, stuck, dirs)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(static > 0, np.abs(f) / static, np.where(f != 0, np.inf, 0.0))
        ratio = np.where(stuck, ratio, 0.0)
        worst = np.argmax(ratio, axis=0)
        cols = np.arange(v.shape[1])
        free = ratio[worst, cols] > 1.0
        if not free.any():
            break
        w, cidx = worst[free], cols[free]
        stuck[w, cidx] = False
        dirs[w, cidx] = np.where(f[w, cidx] > 0, -1.0, 1.0)
    return stuck, dirs, v


def integrate_hybrid(forces: Callable, fr: StickSlip, t_span, q0, v0, t_eval=None,
                     modes=None, rtol: float = 1e-10, atol: float = 1e-12,
                     max_events: int = 10000):
    """Reference solution with exactly located stick and slip events (``solve_ivp``).

    Parameters
    ----------
    forces : callable
        ``forces(t, q, v) -> (D, rhs)``: the mass matrix (9 floats, row by row) and the
        non-friction generalized forces, smooth in t (integrate a zero-order-hold input one
        hold interval per call, passing ``modes`` on).
    fr : StickSlip
    t_span : (t0, t1)
    q0, v0 : 3 floats
        Initial state.
    t_eval : array, optional
        Output times within ``t_span`` (default: only ``t1``).
    modes : (stuck, dirs), optional
        Modes at ``t0``; by default joints at zero velocity start stuck (then freed if
        overloaded).

    Returns
    -------
    q, v : arrays (3, len(t_eval))
    modes : (stuck, dirs) at ``t1``
    n_events : int
        Stick and slip events located.
    """
    from scipy.integrate import solve_ivp

    t0, t1 = map(float, t_span)
    t_eval = np.array([t1]) if t_eval is None else np.asarray(t_eval, float)
    q, v = np.array(q0, float), np.array(v0, float)
    if modes is None:
        stuck = [bool(vi == 0.0) for vi in v]
        dirs = [1.0 if vi >= 0 else -1.0 for vi in v]
    else:
        stuck, dirs = [bool(s) for s in modes[0]], [float(d) for d in modes[1]]
    # the forces may have jumped (a new hold interval): free what they overload now
    D, rhs = forces(t0, q, v)
    stuck, dirs = release_overloaded(fr, D, rhs, v, stuck, dirs)
    out_q = np.full((3, t_eval.size), np.nan)
    out_v = np.full((3, t_eval.size), np.nan)
    t, n_events = t0, 0
    while t < t1:
        st, ds = tuple(stuck), tuple(dirs)

        def f(tt, x):
            D, rhs = forces(tt, x[:3], x[3:])
            a, _ = fr.accel(D, rhs, x[3:], st, ds)
            return np.concatenate([x[3:], a])

        events = []
        for i in range(3):
            if st[i]:
                def ev(tt, x, i=i):
                    D, rhs = forces(tt, x[:3], x[3:])
                    _, fh = fr.accel(D, rhs, x[3:], st, ds)
                    return abs(fh[i]) - fr.static[i]
                ev.direction = 1.0
            else:
                def ev(tt, x, i=i):
                    return x[3 + i] * ds[i]
                ev.direction = -1.0
            ev.terminal = True
            events.append(ev)
        sol = solve_ivp(f, (t, t1), np.concatenate([q, v]), method="DOP853", rtol=rtol,
                        atol=atol, events=events, dense_output=True)
        t_end = float(sol.t[-1])
        sel = (t_eval >= t) & (t_eval <= t_end)
        if sel.any():
            y = sol.sol(t_eval[sel])
            out_q[:, sel], out_v[:, sel] = y[:3], y[3:]
        q, v = sol.y[:3, -1].copy(), sol.y[3:, -1].copy()
        t = t_end
        if sol.status != 1:
            break
        n_events += 1
        if n_events > max_events:
            raise RuntimeError(f"more than {max_events} stick/slip events before t = {t}")
        D, rhs = forces(t, q, v)
        for i in range(3):
            if sol.t_events[i].size == 0:
                continue
            if st[i]:    # breakaway: slip in the direction of the net torque
                _, fh = fr.accel(D, rhs, v, st, ds)
                stuck[i], dirs[i] = False, (-1.0 if fh[i] > 0 else 1.0)
            else:        # stopped: hold it, unless the torque reverses it at once
                stuck[i], v[i] = True, 0.0
        stuck, dirs = release_overloaded(fr, D, rhs, v, stuck, dirs)
    return out_q, out_v, (tuple(stuck), tuple(dirs)), n_events
