"""The compiled closed loop: the readable simulator's arithmetic, statement for statement.

Each function mirrors a method of the readable path, named in its docstring; the
operations run in the same order on the same numbers, so both paths agree to rounding
(tests compare them). The model and the controller law are the generated functions of
``heli_lib/generated`` compiled as they are: no formula is written here.

A run's state lives in one float array ``S`` (its layout is in :mod:`._plant_kernels`,
with the plant's step); a batch is ``S`` of shape (N, NS). The batch steps its runs in
blocks of ``BLOCK`` side by side (:func:`batch_block`): the model terms with the
Runge-Kutta stages' accelerations, the controller law and the observer's update, most of
the arithmetic, are evaluated for a whole block in loops that the compiler turns into
vector instructions, bit for bit the scalar arithmetic (branches on the friction modes
become selects: :func:`acc_lockstep`);
the blocks are spread over the cores (``numba.prange``).
"""
from __future__ import annotations

import math

import numba
import numpy as np
from numba.core import cgutils, types
from numba.extending import intrinsic
from numba.np.unsafe.ndarray import to_fixed_tuple

from ._jit import jit
# the state layout, the generated functions and the plant step, by name: the loop below,
# its inlined batch variant (which clones functions into this module's namespace) and the
# engine use them as attributes of this module
from ._plant_kernels import *  # noqa: F401,F403


@jit
def controller_integrate(S, t, cp):
    """``FlatnessController.sample``, its first part: the integrators up to time t."""
    if S[HASPREV] != 0.0:
        dt = t - S[TPREV]
        if not (cp[C_AW] != 0.0 and S[HOLD] != 0.0):
            S[XI] += dt * S[EPREV]
            S[XI + 1] += dt * S[EPREV + 1]


@jit
def controller_command(S, t, qc, dqc, r1, r2, cp, u1, u2, w, c2, c3):
    """``FlatnessController.sample``, its last part: the law's output (u1, u2, w, cos q2,
    cos q3) checked and turned into the actuator's command (see :func:`controller_step`)."""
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


@jit
def controller_step(S, t, qc, dqc, r1, r2, cp, kc):
    """``FlatnessController.sample`` (anti-windup, the actuator's ``command``); returns
    the command's (F_b, F_f, status), its voltages in S[VB], S[VF], its limit bit in S[SAT].

    ``status`` is SINGULAR when the law meets a configuration the readable controller
    refuses (its inputs are left in S for the caller to raise the same error). The batch
    calls its two parts around the law evaluated for a block of runs at once.
    """
    controller_integrate(S, t, cp)
    out = control_law_fast(qc, dqc, (S[XI], S[XI + 1]), r1, r2, kc)
    return controller_command(S, t, qc, dqc, r1, r2, cp, out[0], out[1], out[2], out[5],
                              out[6])


@jit(inline="always")
def measure(q, nz, use_noise, en):
    """``Encoders.measure_scalar`` with pre-drawn noise ``nz`` (counts of the 3 joints)."""
    r1, r2, r3 = en[0], en[1], en[2]
    z1, z2, z3 = en[3], en[4], en[5]
    c1, c2, c3 = (q[0] - z1) / r1, (q[1] - z2) / r2, (q[2] - z3) / r3
    if use_noise:
        c1, c2, c3 = c1 + nz[0], c2 + nz[1], c3 + nz[2]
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
def observer_settle(S, vb, vf, ep, trig):
    """``ModelObserver._settle``: disturbances that hold the model at rest under (vb, vf)
    (``trig``: :func:`observer_trig`)."""
    kf = ep[E_KF]
    c = (ep[E_C], ep[E_C + 1], ep[E_C + 2], ep[E_C + 3], ep[E_C + 4], ep[E_C + 5],
         ep[E_C + 6], ep[E_C + 7])
    a = simplified_rhs_trig(trig, (S[OX], S[OX + 1], S[OX + 2]),
                            (kf * (vb + vf), kf * (vb - vf)), c)
    S[OX + 6] = -a[0]
    S[OX + 7] = -a[1]
    S[OX + 8] = -a[2]


@jit
def observer_trig(S):
    """(sin, cos) of the observer's pitch and elevation estimates, which its model is
    evaluated at in the next update."""
    return (math.sin(S[OX + 1]), math.cos(S[OX + 1]), math.sin(S[OX + 2]),
            math.cos(S[OX + 2]))


@jit
def observe(S, qm, vb, vf, ep):
    """``ModelObserver.update``: predict with the voltages (vb, vf) applied over the
    previous sample, correct with the angles ``qm``; returns (angles, rates)."""
    return observe_with(S, qm, vb, vf, ep, observer_trig(S))


@jit
def observe_with(S, qm, vb, vf, ep, trig):
    """:func:`observe` with the sines and cosines of :func:`observer_trig` given: they are
    those of the angles the controller's law was last evaluated at (the observer's last
    estimate), which the batch has at hand."""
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
        observer_settle(S, sb, sf, ep, trig)
    xn = observer_step((S[OX], S[OX + 1], S[OX + 2], S[OX + 3], S[OX + 4], S[OX + 5],
                        S[OX + 6], S[OX + 7], S[OX + 8]), qm, vb, vf, ep, trig)
    for i in range(9):
        S[OX + i] = xn[i]
    return (S[OX], S[OX + 1], S[OX + 2]), (S[OX + 3], S[OX + 4], S[OX + 5])


@jit
def observer_step(x, qm, vb, vf, ep, trig):
    """``ModelObserver.update`` once started: the state ``x`` predicted with the voltages
    (vb, vf) and corrected with the angles ``qm``; the new state. Written out without
    loops, so that the batch can run it for a block of runs in vector instructions."""
    vm, kf, T = ep[E_VMAX], ep[E_KF], ep[E_DT]
    vb = vm if vb > vm else (-vm if vb < -vm else vb)
    vf = vm if vf > vm else (-vm if vf < -vm else vf)
    c = (ep[E_C], ep[E_C + 1], ep[E_C + 2], ep[E_C + 3], ep[E_C + 4], ep[E_C + 5],
         ep[E_C + 6], ep[E_C + 7])
    x0, x1, x2, x3, x4, x5, x6, x7, x8 = x
    a1, a2, a3 = simplified_rhs_trig(trig, (x0, x1, x2), (kf * (vb + vf), kf * (vb - vf)),
                                     c)
    c1, c2, c3 = a1 + x6, a2 + x7, a3 + x8
    h2 = 0.5 * T * T
    p1 = x0 + T * x3 + h2 * c1
    p2 = x1 + T * x4 + h2 * c2
    p3 = x2 + T * x5 + h2 * c3
    e1, e2, e3 = qm[0] - p1, qm[1] - p2, qm[2] - p3
    L = E_L
    return (p1 + ep[L] * e1 + ep[L + 1] * e2 + ep[L + 2] * e3,
            p2 + ep[L + 3] * e1 + ep[L + 4] * e2 + ep[L + 5] * e3,
            p3 + ep[L + 6] * e1 + ep[L + 7] * e2 + ep[L + 8] * e3,
            x3 + T * c1 + ep[L + 9] * e1 + ep[L + 10] * e2 + ep[L + 11] * e3,
            x4 + T * c2 + ep[L + 12] * e1 + ep[L + 13] * e2 + ep[L + 14] * e3,
            x5 + T * c3 + ep[L + 15] * e1 + ep[L + 16] * e2 + ep[L + 17] * e3,
            x6 + ep[L + 18] * e1 + ep[L + 19] * e2 + ep[L + 20] * e3,
            x7 + ep[L + 21] * e1 + ep[L + 22] * e2 + ep[L + 23] * e3,
            x8 + ep[L + 24] * e1 + ep[L + 25] * e2 + ep[L + 26] * e3)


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
        nz = (noise[k - k0, 0], noise[k - k0, 1], noise[k - k0, 2]) if use_noise else \
            (0.0, 0.0, 0.0)
        qm = measure(q, nz, use_noise, en)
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


@jit(inline="always")
def w_terms(W, i):
    """Run i's model terms from the rows W_T.. of a block's work array."""
    B = BLOCK
    return (W[W_T * B + i], W[(W_T + 1) * B + i], W[(W_T + 2) * B + i], W[(W_T + 3) * B + i],
            W[(W_T + 4) * B + i], W[(W_T + 5) * B + i], W[(W_T + 6) * B + i],
            W[(W_T + 7) * B + i], W[(W_T + 8) * B + i], W[(W_T + 9) * B + i],
            W[(W_T + 10) * B + i], W[(W_T + 11) * B + i], W[(W_T + 12) * B + i],
            W[(W_T + 13) * B + i], W[(W_T + 14) * B + i])


@jit(inline="always")
def w_put(W, i, q, v):
    """Where run i's model terms are to be evaluated next: (q, v) into W's rows."""
    B = BLOCK
    for j in range(3):
        W[(W_Q + j) * B + i] = q[j]
        W[(W_V + j) * B + i] = v[j]


@jit(inline="always")
def w_get3(W, row, i):
    """Run i's three values in the rows row.. of a block's work array."""
    B = BLOCK
    return (W[row * B + i], W[(row + 1) * B + i], W[(row + 2) * B + i])


@jit(inline="always")
def w_put3(W, row, i, x):
    """Run i's three values ``x`` into the rows row.. of a block's work array."""
    B = BLOCK
    W[row * B + i] = x[0]
    W[(row + 1) * B + i] = x[1]
    W[(row + 2) * B + i] = x[2]


@jit(inline="always")
def w_trig(W, i):
    """Run i's sin q2, cos q2, sin q3, cos q3 from the rows W_TRIG.."""
    B = BLOCK
    return (W[W_TRIG * B + i], W[(W_TRIG + 1) * B + i], W[(W_TRIG + 2) * B + i],
            W[(W_TRIG + 3) * B + i])


@jit(inline="always")
def w_acc(W, i, t, v):
    """:func:`acc_lockstep` of run i with the terms ``t`` at the rates ``v``, its modes,
    thrusts and plant parameters from the block's rows."""
    B = BLOCK
    return acc_lockstep(t, v[0], v[1], v[2], W[W_F * B + i], W[(W_F + 1) * B + i],
                        W[W_S * B + i] != 0.0, W[(W_S + 1) * B + i] != 0.0,
                        W[(W_S + 2) * B + i] != 0.0, W[W_D * B + i], W[(W_D + 1) * B + i],
                        W[(W_D + 2) * B + i], load_fpw(W, i))


@jit
def block_stage3(W, nb, h):
    """Bogacki-Shampine for the first ``nb`` runs of a block, from the second stage's
    (q, v) in W's rows W_Q, W_V to the third's: the model terms there, the second stage's
    accelerations (rows W_E) and the third stage's (q, v) into W_Q, W_V; in vector
    instructions, bit for bit :func:`bs3` run by run (:func:`acc_lockstep`)."""
    block_trig(W, nb)
    for i in range(nb):
        x = w_get3(W, W_V, i)
        t = plant_terms_trig(w_trig(W, i), w_get3(W, W_Q, i), x, load_k(W, i))
        e = w_acc(W, i, t, x)
        qs, y = bs3_stage3(w_get3(W, W_Q0, i), w_get3(W, W_V0, i), x, h, e)
        w_put3(W, W_E, i, e)
        w_put3(W, W_Q, i, qs)
        w_put3(W, W_V, i, y)


@jit
def block_last(W, nb, h):
    """Bogacki-Shampine for the first ``nb`` runs of a block, from the third stage's
    (q, v) in W's rows W_Q, W_V to the step's end (q, v) into the same rows (see
    :func:`block_stage3`)."""
    block_trig(W, nb)
    for i in range(nb):
        y = w_get3(W, W_V, i)
        t = plant_terms_trig(w_trig(W, i), w_get3(W, W_Q, i), y, load_k(W, i))
        f = w_acc(W, i, t, y)
        qn, vn = bs3_last(w_get3(W, W_Q0, i), w_get3(W, W_V0, i), w_get3(W, W_X, i), y, h,
                          w_get3(W, W_A0, i), w_get3(W, W_E, i), f)
        w_put3(W, W_Q, i, qn)
        w_put3(W, W_V, i, vn)


@jit
def block_end(W, nb):
    """At the step's end (q, v) of the first ``nb`` runs of a block in W's rows W_Q, W_V:
    the model terms into the rows W_T..W_T+14 (the next step's first stage) and the
    :func:`event_torques` of the step's modes into the rows W_G; in vector instructions
    (:func:`acc_lockstep`; a run with no joint stuck gets holding torques 0 here, as there)."""
    B = BLOCK
    block_trig(W, nb)
    for i in range(nb):
        v = w_get3(W, W_V, i)
        t = plant_terms_trig(w_trig(W, i), w_get3(W, W_Q, i), v, load_k(W, i))
        # one statement per row: a loop over the tuple would index it at run time, which
        # keeps the compiler from vectorizing
        W[W_T * B + i] = t[0]
        W[(W_T + 1) * B + i] = t[1]
        W[(W_T + 2) * B + i] = t[2]
        W[(W_T + 3) * B + i] = t[3]
        W[(W_T + 4) * B + i] = t[4]
        W[(W_T + 5) * B + i] = t[5]
        W[(W_T + 6) * B + i] = t[6]
        W[(W_T + 7) * B + i] = t[7]
        W[(W_T + 8) * B + i] = t[8]
        W[(W_T + 9) * B + i] = t[9]
        W[(W_T + 10) * B + i] = t[10]
        W[(W_T + 11) * B + i] = t[11]
        W[(W_T + 12) * B + i] = t[12]
        W[(W_T + 13) * B + i] = t[13]
        W[(W_T + 14) * B + i] = t[14]
        s1, s2, s3 = W[W_S * B + i] != 0.0, W[(W_S + 1) * B + i] != 0.0, \
            W[(W_S + 2) * B + i] != 0.0
        Fb, Ff = W[W_F * B + i], W[(W_F + 1) * B + i]
        fp = load_fpw(W, i)
        g = holding(t, w_acc(W, i, t, v), Fb, Ff, s1, s2, s3, fp)
        w_put3(W, W_G, i, g)


# a run's step data that only the scalar code reads (scratch R, per run): the terms at the
# step's start, the first stage's holding torques and whether they are known
R_T0, R_F0, R_HF0 = 0, 15, 18
R_OBS = 19                    # 1: the observer's update of this sample done for the block
NR = 20


@jit(inline="always")
def r_get3(R, i, o):
    """Run i's three values at column o of the scratch R."""
    return (R[i, o], R[i, o + 1], R[i, o + 2])


@jit(inline="always")
def r_put3(R, i, o, x):
    """Run i's three values ``x`` into column o of the scratch R."""
    R[i, o] = x[0]
    R[i, o + 1] = x[1]
    R[i, o + 2] = x[2]


@jit
def batch_estimate(S, qm, ep, observer):
    """One run of ``simulate_batch``: the estimator's update with the measured angles
    ``qm`` (the observer's start, or the differentiator); the law's (angles, rates)."""
    if observer:
        qc, dqc = observe_with(S, qm, S[PVB], S[PVF], ep, law_trig(S))
    else:
        dqc = estimate(S, qm, ep)
        qc = qm
    return qc, dqc


@jit(inline="always")
def law_trig(S):
    """The sines and cosines of the law's last angles if those are still the observer's
    estimate (always, but for the first sample of a run), else of the estimate."""
    if S[LVALID] != 0.0 and S[LANG] == S[OX + 1] and S[LANG + 1] == S[OX + 2]:
        return (S[LTRIG], S[LTRIG + 1], S[LTRIG + 2], S[LTRIG + 3])
    return observer_trig(S)


@jit
def block_observe(W, nb, ep):
    """:func:`observer_step` for the first ``nb`` runs of a block, from W's rows W_OX (the
    state), W_QM (the measured angles), W_VV (the voltages applied over the last sample)
    and W_OT (the sines and cosines) into the rows W_ON (the new state), in vector
    instructions; bit for bit the scalar update."""
    B = BLOCK
    for i in range(nb):
        xn = observer_step(
            (W[W_OX * B + i], W[(W_OX + 1) * B + i], W[(W_OX + 2) * B + i],
             W[(W_OX + 3) * B + i], W[(W_OX + 4) * B + i], W[(W_OX + 5) * B + i],
             W[(W_OX + 6) * B + i], W[(W_OX + 7) * B + i], W[(W_OX + 8) * B + i]),
            (W[W_QM * B + i], W[(W_QM + 1) * B + i], W[(W_QM + 2) * B + i]),
            W[W_VV * B + i], W[(W_VV + 1) * B + i], ep,
            (W[W_OT * B + i], W[(W_OT + 1) * B + i], W[(W_OT + 2) * B + i],
             W[(W_OT + 3) * B + i]))
        W[W_ON * B + i] = xn[0]
        W[(W_ON + 1) * B + i] = xn[1]
        W[(W_ON + 2) * B + i] = xn[2]
        W[(W_ON + 3) * B + i] = xn[3]
        W[(W_ON + 4) * B + i] = xn[4]
        W[(W_ON + 5) * B + i] = xn[5]
        W[(W_ON + 6) * B + i] = xn[6]
        W[(W_ON + 7) * B + i] = xn[7]
        W[(W_ON + 8) * B + i] = xn[8]


@jit
def batch_command(S, kk, Ts, qc, dqc, r1, r2, cp, u1, u2, w, c2, c3):
    """One run of ``simulate_batch`` at sample kk from the law's output to the command (a
    refused law: 0 V from then on); returns the commanded voltages."""
    t = kk * Ts
    Fb, Ff, status = controller_command(S, t, qc, dqc, r1, r2, cp, u1, u2, w, c2, c3)
    if status != OK:
        S[FAILED] = 1.0
    if S[FAILED] != 0.0:
        # a failed run gets 0 V from then on; its controller memory goes on as in the
        # batched controller (integrators grow with the error, nothing saturates)
        S[TPREV] = t
        S[HASPREV] = 1.0
        S[EPREV] = qc[0] - r1[0]
        S[EPREV + 1] = qc[1] - r2[0]
        S[HOLD] = 0.0
        S[SAT] = 0.0
        S[VB] = 0.0
        S[VF] = 0.0
    return S[VB], S[VF]


@jit
def block_law(W, nb, r1, r2, kc):
    """``control_law_fast`` of the first ``nb`` runs of a block at their (angles, rates,
    integrators) in W's rows W_Q, W_V, W_XI, into the rows W_U.. (u1, u2, w, cos q2,
    cos q3): the sines and cosines in one loop, the arithmetic in a vectorized second one
    (bit for bit the scalar law). All runs share the reference jets r1, r2 and the
    nominal controller's constants kc."""
    B = BLOCK
    block_trig(W, nb)
    for i in range(nb):
        o = control_law_trig(
            (W[W_TRIG * B + i], W[(W_TRIG + 1) * B + i], W[(W_TRIG + 2) * B + i],
             W[(W_TRIG + 3) * B + i]),
            (W[W_Q * B + i], W[(W_Q + 1) * B + i], W[(W_Q + 2) * B + i]),
            (W[W_V * B + i], W[(W_V + 1) * B + i], W[(W_V + 2) * B + i]),
            (W[W_XI * B + i], W[(W_XI + 1) * B + i]), r1, r2, kc)
        W[W_U * B + i] = o[0]
        W[(W_U + 1) * B + i] = o[1]
        W[(W_U + 2) * B + i] = o[2]
        W[(W_U + 3) * B + i] = o[5]
        W[(W_U + 4) * B + i] = o[6]


def _load_row(name, n):
    """``name(A, i)``: the row i of a 2-D array A as a tuple of n elements, written out (no
    view of A, whose reference count the threads would share)."""
    items = ", ".join(f"A[i, {j}]" for j in range(n))
    namespace = {}
    exec(compile(f"def {name}(A, i):\n    return ({items},)\n", __file__, "exec"), namespace)
    return jit(namespace[name], inline="always")


load_fp = _load_row("load_fp", NF)


@intrinsic
def borrowed(typingctx, A):
    """The array ``A`` without its reference: the same data, shape and strides, but nothing
    to count (it must not outlive ``A``, which the caller keeps).

    Numba counts references to an array at every assignment and call that hands it on,
    with an atomic operation, and atomic operations on a count that two threads share
    make them wait for each other. In the lockstep loop, where every run and every sample
    hands the block's arrays to the inlined helpers, that cost more than the model terms.
    Views of a borrowed array hold no reference either.
    """
    if not isinstance(A, types.Array):
        return None

    def codegen(context, builder, sig, args):
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        out = context.make_array(sig.return_type)(context, builder)
        context.populate_array(out, data=ary.data, shape=ary.shape, strides=ary.strides,
                               itemsize=ary.itemsize, meminfo=None)
        return out._getvalue()

    return A(A), codegen


@jit
def batch_block(SB, FB, MX, R, W, g0, nb, k0, k1, Ts, yd, noise, use_noise, en, ep, cp, kc,
                K, L, dg, rec_every, q_rec):
    """Runs g0 <= g < g0 + nb of ``simulate_batch`` (state SB[g - g0], plant parameters
    FB[g - g0], largest errors and voltage MX[:, g - g0]) over samples k0 <= k < k1 (noise
    rows from k0), in lockstep.

    Each run does what a single run does (:func:`run_single`): the controller split at
    its law, which :func:`block_law` evaluates for the whole block at once, and
    :func:`plant_step` split at its three model-terms evaluations (the Bogacki-Shampine
    stages 2 and 3 and the step's end): :func:`block_stage3`, :func:`block_last` and
    :func:`block_end` do those for the block, with the stages' accelerations and the
    holding torques that the event search tests; the rest (sensors, estimator, command,
    modes, events, end stops) run by run. The reference
    is read once per sample for all runs. The plants are full models stepped by
    Bogacki-Shampine over the sample. All arrays are used here :func:`borrowed`: nothing
    in the loop updates a reference count.
    """
    L, dg = to_fixed_tuple(L, NL), to_fixed_tuple(dg, 3)
    en, ep, cp, kc = (to_fixed_tuple(en, 6), to_fixed_tuple(ep, NE), to_fixed_tuple(cp, 5),
                      to_fixed_tuple(kc, NKC))
    observer = ep[E_KIND] == EST_OBSERVER
    none = np.int64(-1)       # no event pending, typed as the plant step passes it
    SB, FB, MX, R, W = borrowed(SB), borrowed(FB), borrowed(MX), borrowed(R), borrowed(W)
    yd, noise, K, q_rec = borrowed(yd), borrowed(noise), borrowed(K), borrowed(q_rec)
    B = BLOCK
    for i in range(nb):
        for j in range(NK):
            W[(W_K + j) * B + i] = K[g0 + i, j]
        for j in range(NF):
            W[(W_FP + j) * B + i] = FB[i, j]
    for kk in range(k0, k1):
        r1, r2 = jets(yd, kk)
        for i in range(nb):          # the sample: encoders, the estimator unless it is
            S = SB[i]                # the observer running steady (done for the block)
            c = 3 * (g0 + i)
            nz = (noise[kk - k0, c], noise[kk - k0, c + 1], noise[kk - k0, c + 2]) \
                if use_noise else (0.0, 0.0, 0.0)
            qm = measure((S[Q], S[Q + 1], S[Q + 2]), nz, use_noise, en)
            if observer and S[OSTART] == 2.0:
                R[i, R_OBS] = 1.0
                for j in range(9):
                    W[(W_OX + j) * B + i] = S[OX + j]
                for j in range(3):
                    W[(W_QM + j) * B + i] = qm[j]
                W[W_VV * B + i] = S[PVB]
                W[(W_VV + 1) * B + i] = S[PVF]
                trig = law_trig(S)
                for j in range(4):
                    W[(W_OT + j) * B + i] = trig[j]
            else:
                R[i, R_OBS] = 0.0
                qc, dqc = batch_estimate(S, qm, ep, observer)
                controller_integrate(S, kk * Ts, cp)
                w_put(W, i, qc, dqc)
                W[W_XI * B + i] = S[XI]
                W[(W_XI + 1) * B + i] = S[XI + 1]
        if observer:
            block_observe(W, nb, ep)
            for i in range(nb):      # the observer's estimate, up to the controller's law
                if R[i, R_OBS] != 0.0:
                    S = SB[i]
                    for j in range(9):
                        S[OX + j] = W[(W_ON + j) * B + i]
                    controller_integrate(S, kk * Ts, cp)
                    w_put(W, i, (S[OX], S[OX + 1], S[OX + 2]), (S[OX + 3], S[OX + 4], S[OX + 5]))
                    W[W_XI * B + i] = S[XI]
                    W[(W_XI + 1) * B + i] = S[XI + 1]
        block_law(W, nb, r1, r2, kc)
        record = kk % rec_every == 0          # once per sample, not per run: a division
        jr = kk // rec_every
        for i in range(nb):          # the command, up to the plant's second stage
            S = SB[i]
            for j in range(4):        # for the observer's next update
                S[LTRIG + j] = W[(W_TRIG + j) * B + i]
            S[LANG] = W[(W_Q + 1) * B + i]
            S[LANG + 1] = W[(W_Q + 2) * B + i]
            S[LVALID] = 1.0
            g = g0 + i
            fp = load_fp(FB, i)
            qc = (W[W_Q * B + i], W[(W_Q + 1) * B + i], W[(W_Q + 2) * B + i])
            dqc = (W[W_V * B + i], W[(W_V + 1) * B + i], W[(W_V + 2) * B + i])
            Vb, Vf = batch_command(S, kk, Ts, qc, dqc, r1, r2, cp, W[W_U * B + i],
                                   W[(W_U + 1) * B + i], W[(W_U + 2) * B + i],
                                   W[(W_U + 3) * B + i], W[(W_U + 4) * B + i])
            q = (S[Q], S[Q + 1], S[Q + 2])
            e1 = abs(q[0] - r1[0])
            e2 = abs(q[1] - r2[0])
            if e1 > MX[0, i]:
                MX[0, i] = e1
            if e2 > MX[1, i]:
                MX[1, i] = e2
            m = max(abs(Vb), abs(Vf))
            if m > MX[2, i]:
                MX[2, i] = m
            if record:
                for j in range(3):
                    q_rec[j, g, jr] = q[j]
            vm, kf = fp[F_VMAX], fp[F_KF]
            Vb, Vf = plant_volts(Vb, Vf, vm)
            S[PVB] = Vb           # what the estimator hears at the next sample
            S[PVF] = Vf
            Fb, Ff = kf * Vb, kf * Vf
            q0, v0, t0, s, d, a0, f0, have_f0 = step_begin(S, Fb, Ff, none, none, fp,
                                                           load_k(W, i), L, dg, KIND_FULL)
            for j in range(15):
                R[i, R_T0 + j] = t0[j]
            r_put3(R, i, R_F0, f0)
            R[i, R_HF0] = 1.0 if have_f0 else 0.0
            w_put3(W, W_Q0, i, q0)
            w_put3(W, W_V0, i, v0)
            w_put3(W, W_S, i, (1.0 if s[0] else 0.0, 1.0 if s[1] else 0.0,
                               1.0 if s[2] else 0.0))
            w_put3(W, W_D, i, d)
            w_put3(W, W_A0, i, a0)
            W[W_F * B + i] = Fb
            W[(W_F + 1) * B + i] = Ff
            qs, x = bs3_stage2(q0, v0, Ts, a0)
            w_put3(W, W_X, i, x)
            w_put(W, i, qs, x)
        block_stage3(W, nb, Ts)      # the second and third stages, the step's end
        block_last(W, nb, Ts)
        block_end(W, nb)             # the terms there (the next step's first stage)
        for i in range(nb):          # events within the step, end stops
            S = SB[i]
            fp = load_fp(FB, i)
            t0 = (R[i, R_T0], R[i, R_T0 + 1], R[i, R_T0 + 2], R[i, R_T0 + 3], R[i, R_T0 + 4],
                  R[i, R_T0 + 5], R[i, R_T0 + 6], R[i, R_T0 + 7], R[i, R_T0 + 8],
                  R[i, R_T0 + 9], R[i, R_T0 + 10], R[i, R_T0 + 11], R[i, R_T0 + 12],
                  R[i, R_T0 + 13], R[i, R_T0 + 14])
            s = (W[W_S * B + i] != 0.0, W[(W_S + 1) * B + i] != 0.0,
                 W[(W_S + 2) * B + i] != 0.0)
            step_finish_g(S, w_get3(W, W_Q0, i), w_get3(W, W_V0, i), t0, s,
                          w_get3(W, W_D, i), w_get3(W, W_A0, i), r_get3(R, i, R_F0),
                          R[i, R_HF0] != 0.0, w_get3(W, W_Q, i), w_get3(W, W_V, i),
                          w_terms(W, i), w_get3(W, W_G, i), Ts, W[W_F * B + i],
                          W[(W_F + 1) * B + i], fp, load_k(W, i), L, dg, KIND_FULL)
            apply_stops(S, fp)


@jit(parallel=True)
def run_batch(S, k0, k1, Ts, yd, noise, use_noise, en, ep, cp, kc, FP, K, L, dg, rec_every,
              q_rec, max_err, max_v):
    """All runs of a batch over samples k0 <= k < k1, in blocks of BLOCK runs spread over
    the cores; ``noise`` (rows, 3 N): run g's three joints in columns 3 g .. 3 g + 2."""
    n = S.shape[0]
    nblocks = (n + BLOCK - 1) // BLOCK
    for b in numba.prange(nblocks):
        g0 = b * BLOCK
        nb = min(BLOCK, n - g0)
        # private copies of what a block writes or reads at every sample: the threads
        # would otherwise update one reference count, and share cache lines, at each access
        SB = S[g0:g0 + nb].copy()
        FB = FP[g0:g0 + nb].copy()
        MX = np.empty((3, nb))
        MX[:2] = max_err[:, g0:g0 + nb]
        MX[2] = max_v[g0:g0 + nb]
        W = np.zeros(NW * BLOCK)
        R = np.zeros((BLOCK, NR))
        batch_block(SB, FB, MX, R, W, g0, nb, k0, k1, Ts, yd, noise, use_noise, en, ep, cp,
                    kc, K, L, dg, rec_every, q_rec)
        S[g0:g0 + nb] = SB
        max_err[:, g0:g0 + nb] = MX[:2]
        max_v[g0:g0 + nb] = MX[2]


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


# the small helpers are plain functions for the single run (each inlined call site costs
# compile time at the first `heli sim`); the batch inlines them, and its block loops
# (drivers here) must: the vectorizer only sees through what is inlined
block_observe, block_stage3, block_last, block_end, batch_block, run_batch = _inlined(
    ("terms", "acc", "holding", "bs3", "bs3_stage2", "bs3_stage3", "bs3_last", "rk_step",
     "find_event", "find_event_g", "event_torques", "step_begin", "step_finish",
     "step_finish_g", "observe_with", "observer_trig",
     "observer_step", "controller_integrate", "controller_command", "law_trig",
     "batch_estimate", "batch_command"),
    ("block_observe", "block_stage3", "block_last", "block_end", "batch_block", "run_batch"),
    parallel=("run_batch",))
