"""The compiled closed loop: the readable simulator's arithmetic, statement for statement.

Each function mirrors a method of the readable path, named in its docstring; the
operations run in the same order on the same numbers, so both paths agree to rounding
(tests compare them). The model and the controller law are the generated functions of
``heli_lib/generated`` compiled as they are: no formula is written here.

A run's state lives in one float array ``S`` (its layout is in :mod:`._plant_kernels`,
with the plant's step); a batch is ``S`` of shape (N, NS) and the runs are spread over the
cores (``numba.prange``).
"""
from __future__ import annotations

import math

import numba
import numpy as np
from numba.np.unsafe.ndarray import to_fixed_tuple

from ._jit import jit
# the state layout, the generated functions and the plant step, by name: the loop below,
# its inlined batch variant (which clones functions into this module's namespace) and the
# engine use them as attributes of this module
from ._plant_kernels import *  # noqa: F401,F403


@jit
def controller_step(S, t, qc, dqc, r1, r2, cp, kc):
    """``FlatnessController.sample`` (anti-windup, the actuator's ``command``); returns
    the command's (F_b, F_f, status), its voltages in S[VB], S[VF], its limit bit in S[SAT].

    ``status`` is SINGULAR when the law meets a configuration the readable controller
    refuses (its inputs are left in S for the caller to raise the same error).
    """
    if S[HASPREV] != 0.0:
        dt = t - S[TPREV]
        if not (cp[C_AW] != 0.0 and S[HOLD] != 0.0):
            S[XI] += dt * S[EPREV]
            S[XI + 1] += dt * S[EPREV + 1]
    out = control_law_fast(qc, dqc, (S[XI], S[XI + 1]), r1, r2, kc)
    u1, u2, w, c2, c3 = out[0], out[1], out[2], out[5], out[6]
    tol = cp[C_TOL]
    if abs(c3) < tol or abs(c2) < tol or not abs(w) >= cp[C_WMIN] or not math.isfinite(u2):
        for j in range(3):
            S[QC + j] = qc[j]
            S[DQC + j] = dqc[j]
        return 0.0, 0.0, SINGULAR
    K_f, vm = cp[C_KF], cp[C_VMAX]
    V_b = 0.5 * (u1 + u2) / K_f
    V_f = 0.5 * (u1 - u2) / K_f
    sat = abs(V_b) > vm or abs(V_f) > vm
    if sat:
        V_b = vm if V_b > vm else (-vm if V_b < -vm else V_b)
        V_f = vm if V_f > vm else (-vm if V_f < -vm else V_f)
    S[TPREV] = t
    S[HASPREV] = 1.0
    S[EPREV] = qc[0] - r1[0]
    S[EPREV + 1] = qc[1] - r2[0]
    S[HOLD] = 1.0 if sat else 0.0
    S[SAT] = S[HOLD]
    S[VB] = V_b
    S[VF] = V_f
    return K_f * V_b, K_f * V_f, OK


@jit(inline="always")
def measure(q, noise, k, use_noise, en):
    """``Encoders.measure_scalar`` with the k-th row of pre-drawn noise (counts)."""
    r1, r2, r3 = en[0], en[1], en[2]
    z1, z2, z3 = en[3], en[4], en[5]
    c1, c2, c3 = (q[0] - z1) / r1, (q[1] - z2) / r2, (q[2] - z3) / r3
    if use_noise:
        c1, c2, c3 = c1 + noise[k, 0], c2 + noise[k, 1], c3 + noise[k, 2]
    return (round(c1) * r1 + z1, round(c2) * r2 + z2, round(c3) * r3 + z3)


@jit(inline="always")
def estimate(S, qm, ep):
    """``VelocityEstimator.rate_updater``: rates from the filter, then advance it.

    One deliberate difference: a filter state or rate below the smallest normal float
    (2.2e-308) becomes 0. When a joint comes to rest at encoder count 0 its filter state decays into
    the subnormal range, where rounding can hold it for good, and every operation on a
    subnormal costs some hundred cycles: the whole loop ran three times slower. The change
    is below 1e-307 rad/s and vanishes in every sum it enters (tests compare the engines).
    """
    a11, a12, a21, a22 = ep[E_A11], ep[E_A12], ep[E_A21], ep[E_A22]
    b1, b2, c21, c22, d2 = ep[E_B1], ep[E_B2], ep[E_C21], ep[E_C22], ep[E_D2]
    out0, out1, out2 = 0.0, 0.0, 0.0
    for j in range(3):
        y, u, v = qm[j], S[EX1 + j], S[EX2 + j]
        o = c21 * u + c22 * v + d2 * y
        o = o if abs(o) >= TINY else 0.0
        if j == 0:
            out0 = o
        elif j == 1:
            out1 = o
        else:
            out2 = o
        x1 = a11 * u + a12 * v + b1 * y
        x2 = a21 * u + a22 * v + b2 * y
        S[EX1 + j] = x1 if abs(x1) >= TINY else 0.0
        S[EX2 + j] = x2 if abs(x2) >= TINY else 0.0
    return (out0, out1, out2)


@jit(inline="always")
def observer_settle(S, vb, vf, ep):
    """``ModelObserver._settle``: disturbances that hold the model at rest under (vb, vf)."""
    kf = ep[E_KF]
    c = (ep[E_C], ep[E_C + 1], ep[E_C + 2], ep[E_C + 3], ep[E_C + 4], ep[E_C + 5],
         ep[E_C + 6], ep[E_C + 7])
    a = simplified_rhs((S[OX], S[OX + 1], S[OX + 2]), (kf * (vb + vf), kf * (vb - vf)), c)
    S[OX + 6] = -a[0]
    S[OX + 7] = -a[1]
    S[OX + 8] = -a[2]


@jit
def observe(S, qm, vb, vf, ep):
    """``ModelObserver.update``: predict with the voltages (vb, vf) applied over the
    previous sample, correct with the angles ``qm``; returns (angles, rates)."""
    if S[OSTART] < 2.0:
        if S[OSTART] == 0.0:         # the start: correct the angles only
            S[OSTART] = 1.0
            e1, e2, e3 = qm[0] - S[OX], qm[1] - S[OX + 1], qm[2] - S[OX + 2]
            for i in range(9):
                r = E_L + 3 * i
                S[OX + i] = S[OX + i] + ep[r] * e1 + ep[r + 1] * e2 + ep[r + 2] * e3
            for i in range(3, 9):
                S[OX + i] = 0.0
            return (S[OX], S[OX + 1], S[OX + 2]), (S[OX + 3], S[OX + 4], S[OX + 5])
        S[OSTART] = 2.0
        vm = ep[E_VMAX]         # Actuator.clip: NaN is 0 V
        sb = 0.0 if vb != vb else (vm if vb > vm else (-vm if vb < -vm else vb))
        sf = 0.0 if vf != vf else (vm if vf > vm else (-vm if vf < -vm else vf))
        observer_settle(S, sb, sf, ep)
    vm, kf, T = ep[E_VMAX], ep[E_KF], ep[E_DT]
    vb = vm if vb > vm else (-vm if vb < -vm else vb)
    vf = vm if vf > vm else (-vm if vf < -vm else vf)
    c = (ep[E_C], ep[E_C + 1], ep[E_C + 2], ep[E_C + 3], ep[E_C + 4], ep[E_C + 5],
         ep[E_C + 6], ep[E_C + 7])
    x0, x1, x2, x3, x4, x5, x6, x7, x8 = (S[OX], S[OX + 1], S[OX + 2], S[OX + 3], S[OX + 4],
                                          S[OX + 5], S[OX + 6], S[OX + 7], S[OX + 8])
    a1, a2, a3 = simplified_rhs((x0, x1, x2), (kf * (vb + vf), kf * (vb - vf)), c)
    c1, c2, c3 = a1 + x6, a2 + x7, a3 + x8
    h2 = 0.5 * T * T
    p1 = x0 + T * x3 + h2 * c1
    p2 = x1 + T * x4 + h2 * c2
    p3 = x2 + T * x5 + h2 * c3
    e1, e2, e3 = qm[0] - p1, qm[1] - p2, qm[2] - p3
    pred = (p1, p2, p3, x3 + T * c1, x4 + T * c2, x5 + T * c3, x6, x7, x8)
    for i in range(9):
        r = E_L + 3 * i
        S[OX + i] = pred[i] + ep[r] * e1 + ep[r + 1] * e2 + ep[r + 2] * e3
    return (S[OX], S[OX + 1], S[OX + 2]), (S[OX + 3], S[OX + 4], S[OX + 5])


@jit(inline="always")
def jets(yd, k):
    """The reference jets (y, ..., y⁽⁴⁾) of both outputs at sample k."""
    return ((yd[0, 0, k], yd[0, 1, k], yd[0, 2, k], yd[0, 3, k], yd[0, 4, k]),
            (yd[1, 0, k], yd[1, 1, k], yd[1, 2, k], yd[1, 3, k], yd[1, 4, k]))


@jit(inline="always")
def plant_volts(Vb, Vf, vm):
    """``Plant.saturate``: clip to ±v_max, NaN to 0 V."""
    a = 0.0 if Vb != Vb else (vm if Vb > vm else (-vm if Vb < -vm else Vb))
    b = 0.0 if Vf != Vf else (vm if Vf > vm else (-vm if Vf < -vm else Vf))
    return a, b


@jit
def run_single(S, k0, k1, Ts, n_sub, yd, noise, use_noise, exact, en, ep, cp, kc, fp, K, L,
               dg, out):
    """``closed_loop.simulate`` for samples k0 <= k < k1; rows into ``out`` (NCOL, n), in
    the order of ``closed_loop.COLUMNS``;
    ``noise`` holds the encoder noise (counts) of these samples, row 0 for sample k0.

    Returns the first sample not done (k1, or the sample where the law was refused).
    """
    fp, K, L, dg = (to_fixed_tuple(fp, NF), to_fixed_tuple(K, NK), to_fixed_tuple(L, NL),
                    to_fixed_tuple(dg, 3))
    en, ep, cp, kc = (to_fixed_tuple(en, 6), to_fixed_tuple(ep, NE), to_fixed_tuple(cp, 5),
                      to_fixed_tuple(kc, NKC))
    vm, kf = fp[F_VMAX], fp[F_KF]
    h = Ts / n_sub
    observer = ep[E_KIND] == EST_OBSERVER
    for k in range(k0, k1):
        t = k * Ts
        q = (S[Q], S[Q + 1], S[Q + 2])
        v = (S[V], S[V + 1], S[V + 2])
        qm = measure(q, noise, k - k0, use_noise, en)
        if exact:
            qc, dqc = q, v
        elif observer:
            qc, dqc = observe(S, qm, S[PVB], S[PVF], ep)
        else:
            dqc = estimate(S, qm, ep)
            qc = qm
        r1, r2 = jets(yd, k)
        Fb, Ff, status = controller_step(S, t, qc, dqc, r1, r2, cp, kc)
        if status != OK:
            return k
        # the plant's actuator takes the command; the controller hears what it applied
        Vb, Vf = plant_volts(S[VB], S[VF], vm)
        if Vb != S[VB] or Vf != S[VF]:
            S[HOLD] = 1.0
        S[PVB] = Vb           # what the estimator hears at the next sample
        S[PVF] = Vf
        Fpb = kf * min(max(Vb, -vm), vm)
        Fpf = kf * min(max(Vf, -vm), vm)
        row = (t, q[0], q[1], q[2], v[0], v[1], v[2], yd[0, 0, k], yd[1, 0, k], Fpb, Fpf, Vb,
               Vf, Fb, Ff, S[VB], S[VF], S[SAT], qm[0], qm[1], qm[2], dqc[0], dqc[1], dqc[2])
        for j in range(NCOL):
            out[j, k] = row[j]
        for _ in range(n_sub):
            plant_step(S, Fpb, Fpf, h, fp, K, L, dg)
            apply_stops(S, fp)
    return k1


@jit
def batch_run(S, k, k1, Ts, yd, noise, use_noise, en, ep, cp, kc, fp, K, L, dg, rec_every,
              q_rec, max_err, max_v):
    """One run of ``simulate_batch`` over samples k <= sample < k1 (noise rows from k)."""
    fp, K, L, dg = (to_fixed_tuple(fp, NF), to_fixed_tuple(K, NK), to_fixed_tuple(L, NL),
                    to_fixed_tuple(dg, 3))
    en, ep, cp, kc = (to_fixed_tuple(en, 6), to_fixed_tuple(ep, NE), to_fixed_tuple(cp, 5),
                      to_fixed_tuple(kc, NKC))
    vm, kf = fp[F_VMAX], fp[F_KF]
    observer = ep[E_KIND] == EST_OBSERVER
    k0 = k
    for kk in range(k, k1):
        t = kk * Ts
        q = (S[Q], S[Q + 1], S[Q + 2])
        qm = measure(q, noise, kk - k0, use_noise, en)
        if observer:
            qc, dqc = observe(S, qm, S[PVB], S[PVF], ep)
        else:
            dqc = estimate(S, qm, ep)
            qc = qm
        r1, r2 = jets(yd, kk)
        Fb, Ff, status = controller_step(S, t, qc, dqc, r1, r2, cp, kc)
        if status != OK:
            S[FAILED] = 1.0
        if S[FAILED] != 0.0:
            # a failed run gets 0 V from then on; its controller memory goes on as in the
            # batched controller (integrators grow with the error, nothing saturates)
            S[TPREV] = t
            S[HASPREV] = 1.0
            S[EPREV] = qc[0] - yd[0, 0, kk]
            S[EPREV + 1] = qc[1] - yd[1, 0, kk]
            S[HOLD] = 0.0
            S[SAT] = 0.0
            S[VB] = 0.0
            S[VF] = 0.0
        Vb, Vf = S[VB], S[VF]
        e1 = abs(q[0] - yd[0, 0, kk])
        e2 = abs(q[1] - yd[1, 0, kk])
        if e1 > max_err[0]:
            max_err[0] = e1
        if e2 > max_err[1]:
            max_err[1] = e2
        m = max(abs(Vb), abs(Vf))
        if m > max_v[0]:
            max_v[0] = m
        if kk % rec_every == 0:
            j = kk // rec_every
            for i in range(3):
                q_rec[i, j] = q[i]
        Vb, Vf = plant_volts(Vb, Vf, vm)
        S[PVB] = Vb           # what the estimator hears at the next sample
        S[PVF] = Vf
        plant_step(S, kf * Vb, kf * Vf, Ts, fp, K, L, dg)
        apply_stops(S, fp)


@jit(parallel=True)
def run_batch(S, k0, k1, Ts, yd, noise, use_noise, en, ep, cp, kc, FP, K, L, dg, rec_every,
              q_rec, max_err, max_v):
    """All runs of a batch over samples k0 <= k < k1, spread over the cores."""
    n = S.shape[0]
    for i in numba.prange(n):
        # a private copy of the run's state: views of S would share one reference count,
        # which the threads would then fight over at every call
        s = S[i].copy()
        batch_run(s, k0, k1, Ts, yd, noise[:, :, i], use_noise, en, ep, cp, kc, FP[i],
                  K[i], L, dg, rec_every, q_rec[:, i, :], max_err[:, i], max_v[i:i + 1])
        S[i] = s


# -- the batch: everything inlined into one loop ----------------------------------------------
def _inlined(helpers, drivers, parallel):
    """Variants of ``drivers`` in which the ``helpers`` are inlined (Numba's IR inlining).

    Inlined, the whole sample step is one function that LLVM optimises as a unit (the run's
    state stays in registers across what were calls): about a third faster per sample,
    but about three times the compile time. The batch, where throughput counts, takes the
    inlined variant; a single run (``heli sim``), where the first call's compile time
    counts, takes the plain functions above. Same source, same arithmetic.
    """
    import types

    g = dict(globals())

    def clone(name):
        f = globals()[name].py_func
        return types.FunctionType(f.__code__, g, f.__name__, f.__defaults__, f.__closure__)

    for name in helpers:
        g[name] = jit(clone(name), inline="always")
    for name in drivers:
        g[name] = jit(clone(name), parallel=name in parallel)
    return [g[name] for name in drivers]


batch_run, run_batch = _inlined(
    ("terms", "acc", "holding", "bs3", "rk_step", "find_event", "plant_step",
     "controller_step"),
    ("batch_run", "run_batch"), parallel=("run_batch",))
