"""Output-error refinement: simulate the full plant with friction on the logged voltages.

The linear step fits accelerations, which filtering distorts a little; the output-error
step compares what matters, the angles. The full model (D(q), C q' + g, B K_f written in the
base parameters, ``heli_lib/generated/identify_numpy.py``) with viscous and Coulomb
friction is simulated from the measured state over short windows (the open-loop plant
drifts: a window must be short enough for the simulation to stay near the measurement)
and the estimated coordinates are moved to make simulated and measured angles agree
(:func:`scipy.optimize.least_squares`, trust region). All windows, and for the Jacobian
all parameter perturbations, are one batch of arrays: one RK4 pass per Jacobian.

The friction is simulated as the plant's: stick-slip with the start file's breakaway ratio
(``static_ratio``; :mod:`heli_lib.sim.friction`, the modes settled between steps). A
smooth law (the sign as tanh(v / v_eps), ``static_ratio=None``) cannot hold a joint still:
on the logs of a rig whose travel and elevation stick between slow reversals, the least
squares made up for it by trading the viscous coefficients for the Coulomb ones (hidden
rig 14: b1 and b2 driven to 0, the lumped ratios from 0.8 % to 1.7 %). With the stick-slip
law the cost at the linear estimate is 14 times smaller there. The rest of the misfit
was the windows' start rates (filtered, a few mrad/s off, growing into angle errors along
a window), which moved the lumped ratios of hidden rig 6 from 0.4 % to 1.4 %: they are
estimated too (``free_rates``, multiple shooting), and the refinement then stays with the
linear step's accuracy.

Standard errors from the Jacobian at the optimum, σ² (JᵀJ)⁻¹; the residuals are
correlated along a window, so these too are optimistic.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..generated import identify_numpy
from .data import FLIGHT, IdentificationError
from .fit import Estimate

__all__ = ["Windows", "make_windows", "simulate_windows", "output_error_fit"]


@dataclass
class Windows:
    """Measured windows: start states, voltages per step, measured angles at check points."""

    q0: np.ndarray       # (3, S)
    dq0: np.ndarray      # (3, S)
    V: np.ndarray        # (steps, 2, S): voltage held over each step
    q_meas: np.ndarray   # (checks, 3, S)
    h: float             # integration step, s
    every: int           # steps between check points
    log: np.ndarray      # (S,) index of the log each window is from
    t0: np.ndarray       # (S,) start time within its log


def make_windows(logs, length_s: float = 2.0, stride_s: float = 3.0, h: float = 0.004,
                 check_s: float = 0.02, cutoff_hz: float = 2.5) -> Windows:
    """Cut the flight phases of ``logs`` into windows; start states from zero-phase filtering.

    ``h``: the integration step, a multiple of the sample time. RK4 at 4 ms is as exact as
    at 2 ms on these motions (the lumped ratios and friction of hidden rigs 6 and 14 the
    same to 0.01 %), and a simulation's cost is mostly per step, not per window.
    """
    from scipy.signal import butter, filtfilt, savgol_filter

    q0s, dq0s, Vs, qms, li, t0s = [], [], [], [], [], []
    for i, lg in enumerate(logs):
        c = lg.columns
        t = np.asarray(c["t"], float)
        Ts = float(np.median(np.diff(t)))
        sub = int(round(h / Ts))
        if sub < 1 or not math.isclose(sub * Ts, h, rel_tol=1e-6):
            raise IdentificationError(f"{lg.path}: step {h} s is not a multiple of the sample "
                                      f"time {Ts} s")
        idx = np.flatnonzero(np.asarray(c["phase"]) == FLIGHT)
        a, b = idx[0], idx[-1] + 1
        q = np.vstack([c["q1"][a:b], c["q2"][a:b], c["q3"][a:b]])
        V = np.vstack([c["V_b"][a:b], c["V_f"][a:b]])
        B, A = butter(4, cutoff_hz, fs=1.0 / Ts)
        qf = filtfilt(B, A, q, axis=1)
        dq = savgol_filter(qf, int(round(0.02 / Ts)) | 1, 3, deriv=1, delta=Ts, axis=1)
        n_len, n_stride = int(round(length_s / Ts)), int(round(stride_s / Ts))
        every = int(round(check_s / h))
        edge = int(round(1.0 / Ts))
        for s in range(edge, q.shape[1] - n_len - edge, n_stride):
            q0s.append(qf[:, s])
            dq0s.append(dq[:, s])
            # the DAC holds sample k's voltage until k + 1: average over each step
            v = V[:, s:s + n_len].reshape(2, -1, sub).mean(axis=2)
            Vs.append(v.T)
            # measured angles at the end of every `every` steps
            k = np.arange(every, n_len // sub + 1, every) * sub
            qms.append(q[:, s + k].T)
            li.append(i)
            t0s.append(t[a + s])
    if not q0s:
        raise IdentificationError("the logs' flight phases are too short for output-error "
                                  f"windows of {length_s} s")
    return Windows(np.array(q0s).T, np.array(dq0s).T, np.stack(Vs, axis=-1),
                   np.stack(qms, axis=-1), h, every, np.array(li), np.array(t0s))


def _terms(q, dq, V, th):
    """D (3, 3, N) and the generalized forces but friction, B K_f V - h (3, N)."""
    one = np.ones(q.shape[1])
    D = np.array([[np.broadcast_to(x, one.shape) for x in row]
                  for row in identify_numpy.mass_matrix(q, th)])
    h = np.array([np.broadcast_to(x, one.shape) for x in identify_numpy.bias_forces(q, dq, th)])
    BK = np.array([[np.broadcast_to(x, one.shape) for x in row]
                   for row in identify_numpy.input_matrix(q, th)])
    return D, np.einsum("ijn,jn->in", BK, V) - h


def _friction(th):
    """Viscous and Coulomb coefficients (3, N) of the parameter sets θ (27, N)."""
    b = np.array([th[identify_numpy.BASE_NAMES.index(n)] for n in identify_numpy.FRICTION_NAMES[:3]])
    c = np.array([th[identify_numpy.BASE_NAMES.index(n)] for n in identify_numpy.FRICTION_NAMES[3:]])
    return b, c


def _acc(q, dq, V, th, v_eps):
    D, rhs = _terms(q, dq, V, th)
    b, c = _friction(th)
    rhs = rhs - b * dq - c * np.tanh(dq / v_eps)
    return np.linalg.solve(D.transpose(2, 0, 1), rhs.T[..., None])[..., 0].T


def _rk4(q, dq, k1a, h, acc):
    """One classical Runge-Kutta step of q'' = acc(q, q') from (q, dq), whose first stage's
    acceleration ``k1a`` the caller has (the friction's modes are settled before it)."""
    k1v = dq
    k2v = dq + 0.5 * h * k1a
    k2a = acc(q + 0.5 * h * k1v, k2v)
    k3v = dq + 0.5 * h * k2a
    k3a = acc(q + 0.5 * h * k2v, k3v)
    k4v = dq + h * k3a
    k4a = acc(q + h * k3v, k4v)
    return (q + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v),
            dq + h / 6 * (k1a + 2 * k2a + 2 * k3a + k4a))


def simulate_windows(w: Windows, th: np.ndarray, v_eps: float = 0.01,
                     static_ratio: float | None = None, dq0=None) -> np.ndarray:
    """Simulated angles at the check points, (checks, 3, M) for θ of shape (27, M) where M
    is a multiple of the number of windows (parameter sets repeat over the windows).

    ``static_ratio`` None: the smooth friction ``b v + c tanh(v / v_eps)``. A number (the
    breakaway over the Coulomb torque, >= 1): the plant's stick-slip friction
    (:mod:`heli_lib.sim.friction`), its modes settled at the start of each step and held
    within it, as the simulator does. ``dq0`` (3, M): start rates instead of the windows'.
    """
    S = w.q0.shape[1]
    M = th.shape[1]
    rep = M // S
    q = np.tile(w.q0, rep)
    dq = np.tile(w.dq0, rep) if dq0 is None else np.asarray(dq0, float)
    out = []
    h = w.h
    if static_ratio is None:
        def step(q, dq, V):
            return _rk4(q, dq, _acc(q, dq, V, th, v_eps), h,
                        lambda q, dq: _acc(q, dq, V, th, v_eps))
    else:
        from ..sim.friction import accel_batch, settle_modes_batch

        b, c = _friction(th)
        b, c = np.maximum(b, 0.0), np.maximum(c, 0.0)
        static = float(static_ratio) * c
        # a joint measured at rest starts stuck; the others slip the way they move
        modes = [dq == 0.0, np.where(dq < 0.0, -1.0, 1.0)]

        def acc(q, dq, V, stuck, dirs):
            D, rhs = _terms(q, dq, V, th)
            return accel_batch(b, c, D, rhs, dq, stuck, dirs)[0]

        def step(q, dq, V):
            D, rhs = _terms(q, dq, V, th)
            stuck, dirs, dq = settle_modes_batch(b, c, static, D, rhs, dq, modes[0], modes[1])
            modes[:] = [stuck, dirs]
            return _rk4(q, dq, accel_batch(b, c, D, rhs, dq, stuck, dirs)[0], h,
                        lambda q, dq: acc(q, dq, V, stuck, dirs))
    for k in range(w.V.shape[0]):
        q, dq = step(q, dq, np.tile(w.V[k], rep))
        if (k + 1) % w.every == 0:
            out.append(q)
    return np.array(out)


def output_error_fit(logs, linear: Estimate, max_nfev: int = 6, progress: bool = False,
                     v_eps: float = 0.01, static_ratio: float | None = None,
                     names=None, free_rates: bool = True, **window_kw) -> Estimate:
    """Refine ``linear`` (a linear-step :class:`~heli_lib.identify.fit.Estimate`).

    ``static_ratio``: simulate the stick-slip friction with this breakaway ratio (the start
    file's ``friction.static_ratio``); None: the smooth friction (see
    :func:`simulate_windows`). ``names``: the coordinates refined (default
    :data:`~heli_lib.identify.model.ESTIMATED`); the others keep the linear estimate.

    ``free_rates``: each window's start rates are estimated too (multiple shooting). The
    filtered rates a window starts from are off by a few mrad/s, and an open-loop
    simulation turns that into an angle error growing along the window, which the least
    squares otherwise puts into the parameters. A window's start rates act on its own
    residuals only, so their Jacobian is block-diagonal: three more simulated sets (each
    rate of all windows moved at once) give all of it.
    """
    from scipy.optimize import least_squares

    w = make_windows(logs, **window_kw)
    coords = linear.coords
    est = coords.est if names is None else [coords.names.index(n) for n in names]
    phi_lin = linear.phi.copy()
    scale = np.maximum(np.abs(phi_lin[est]), 1e-4 * np.abs(phi_lin[est]).max())
    m = len(est)
    S = w.q0.shape[1]
    n_rate = 3 * S if free_rates else 0
    v_scale = 0.01          # rad/s: the size of a filtered rate's error
    weights = 1.0 / np.maximum(np.std(w.q_meas - w.q0[None], axis=(0, 2)), 1e-3)  # per angle

    def thetas(X):  # X (m, P): scaled parameter sets -> θ (27, P * S) repeated per window
        P = X.shape[1]
        phi = np.repeat(phi_lin[:, None], P, axis=1)
        phi[est] = X * scale[:, None]
        th = coords.Winv @ phi
        return np.repeat(th, S, axis=1)

    def residual_sets(X):
        P = X.shape[1]
        dq0 = None
        if free_rates:      # columns p*S + s: window s of set p
            dv = X[m:].reshape(3, S, P).transpose(0, 2, 1).reshape(3, P * S)
            dq0 = np.tile(w.dq0, P) + v_scale * dv
        sim = simulate_windows(w, thetas(X[:m]), v_eps, static_ratio, dq0)
        r = (sim - np.tile(w.q_meas, P)) * weights[None, :, None]
        r = np.nan_to_num(r, nan=1e3, posinf=1e3, neginf=-1e3)
        return r.reshape(r.shape[0], 3, P, S).transpose(2, 0, 1, 3).reshape(P, -1)

    cache = {}
    t0 = time.perf_counter()

    def fun(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = residual_sets(x[:, None])[0]
        return cache[key]

    def jac(x, params=True):
        # sets: x itself, each coordinate moved (if ``params``), each rate of all windows
        eps = 1e-4 * np.maximum(1.0, np.abs(x[:m]))
        k = 3 if free_rates else 0
        mp = m if params else 0
        X = np.repeat(x[:, None], mp + 1 + k, axis=1)
        X[np.arange(mp), np.arange(1, mp + 1)] += eps[:mp]
        eps_v = 1e-3
        for i in range(k):      # rate i of every window at once
            X[m + i * S:m + (i + 1) * S, mp + 1 + i] += eps_v
        R = residual_sets(X)
        if progress:
            import sys
            print(f"  output error: cost {0.5 * float(R[0] @ R[0]):.4g} "
                  f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
        J = np.zeros((R.shape[1], mp + n_rate))
        J[:, :mp] = ((R[1:mp + 1] - R[0]) / eps[:mp, None]).T
        rows = np.arange(R.shape[1])
        for i in range(k):      # each residual belongs to one window: rows % S
            J[rows, mp + i * S + rows % S] = (R[mp + 1 + i] - R[0]) / eps_v
        return J

    x0 = np.concatenate([phi_lin[est] / scale, np.zeros(n_rate)])
    cost0 = 0.5 * float(fun(x0) @ fun(x0))
    if free_rates:
        # first the start rates alone (four sets a Jacobian), at the linear estimate: the
        # joint problem then starts near its optimum in the rates. Their trust region in
        # units of v_scale: scaled by the Jacobian, the first steps were so long that the
        # stick-slip made every one fail
        p0 = x0[:m]
        pre = least_squares(lambda y: fun(np.concatenate([p0, y])), x0[m:],
                            jac=lambda y: jac(np.concatenate([p0, y]), params=False),
                            method="trf", max_nfev=max_nfev, x_scale=1.0, ftol=1e-3)
        x0 = np.concatenate([p0, pre.x])
    sol = least_squares(fun, x0, jac=jac, method="trf", max_nfev=max_nfev, x_scale="jac",
                        ftol=1e-3, xtol=1e-6)
    phi = phi_lin.copy()
    phi[est] = sol.x[:m] * scale
    J = sol.jac
    dof = max(1, J.shape[0] - J.shape[1])
    s2 = float(sol.fun @ sol.fun) / dof
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
        se = np.sqrt(np.abs(np.diag(cov)[:m])) * scale
    except np.linalg.LinAlgError:
        se = np.full(m, math.nan)
    names = [coords.names[i] for i in est]
    out = Estimate(coords, phi, dict(zip(names, se.tolist())), linear.start, linear.sigma,
                   int(sol.fun.size), "output-error")
    out.cost = (cost0, float(sol.cost))
    out.windows = S
    return out
