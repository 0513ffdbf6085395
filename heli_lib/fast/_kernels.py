"""The compiled closed loop: the readable simulator's arithmetic, statement for statement.

Each function mirrors a method of the readable path, named in its docstring; the
operations run in the same order on the same numbers, so both paths agree to rounding
(tests compare them). The model and the controller law are the generated functions of
``heli_lib/generated`` compiled as they are: no formula is written here.

A run's state lives in one float array ``S`` (layout below); a batch is ``S`` of shape
(N, NS) and the runs are spread over the cores (``numba.prange``).
"""
from __future__ import annotations

import ast
import inspect
import math
import textwrap

import numba
import numpy as np
from numba.np.unsafe.ndarray import to_fixed_tuple

from ..generated import controller_math as _cm
from ..generated import model_math as _mm
from ..generated import plant_math as _pm
from ._jit import jit

# -- the generated code, compiled ---------------------------------------------------------
def _tuple_returning(fn):
    """The generated function ``fn`` with its returned lists made tuples, compiled.

    The generated modules return lists (the readable path indexes or unpacks them); in
    compiled code a list is a heap allocation per call, a tuple lives in registers. The
    expressions are the generated ones, parsed from the generated file and compiled with
    that file's name, so Numba's cache tracks that file.
    """
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))

    class Tuples(ast.NodeTransformer):
        def visit_List(self, node):
            self.generic_visit(node)
            return ast.copy_location(ast.Tuple(node.elts, ast.Load()), node)

    for node in ast.walk(tree):
        if isinstance(node, ast.Return) and node.value is not None:
            node.value = Tuples().visit(node.value)
    ast.increment_lineno(tree, fn.__code__.co_firstlineno - 1)
    namespace = dict(vars(inspect.getmodule(fn)))
    exec(compile(tree, inspect.getfile(fn), "exec"), namespace)
    return jit(namespace[fn.__name__])


plant_terms = _tuple_returning(_pm.plant_terms)
gravity_vector = _tuple_returning(_mm.gravity_vector)
input_matrix_modified = _tuple_returning(_mm.input_matrix_modified)
control_law_fast = _tuple_returning(_cm.control_law_fast)
simplified_rhs = _tuple_returning(_cm.simplified_rhs)

# lengths of the constant vectors (compile-time constants: the kernels take them as tuples,
# which live in registers, where arrays would be reference-counted at every call)
def _lengths():
    from ..params import Parameters

    p = tuple(float(x) for x in Parameters.default().vector())
    return (len(_pm.plant_constants(p)), len(_mm.lumped_parameters(p)),
            len(_cm.control_constants((1.0,) * 8, (1.0,) * 8)))


NK, NL, NKC = _lengths()

# -- layout of a run's state S ----------------------------------------------------------------
Q, V, STUCK, DIRS = 0, 3, 6, 9          # plant: angles, velocities, modes (0/1), directions
XI, EPREV, HOLD, HASPREV, TPREV = 12, 14, 16, 17, 18    # controller integrators and memory
EX1, EX2 = 19, 22                        # velocity filter states per joint
FAILED, VB, VF, SAT, EVENTS = 25, 26, 27, 28, 29
TERMS, TVALID = 30, 45                   # model terms at the current state (first same as last)
QC, DQC = 46, 49                         # controller inputs of the last sample (for errors)
OX, OSTART = 52, 61                      # model observer: state (q, q', d), start counter
PVB, PVF = 62, 63                        # voltages applied over the previous sample
NS = 64

# -- layout of the plant parameters fp ------------------------------------------------------
F_ACTIVE, F_VISC, F_COUL, F_STATIC, F_VSTICK, F_TAU, F_KF, F_VMAX, F_KIND, F_METHOD = (
    0, 1, 4, 7, 10, 11, 14, 15, 16, 17)
F_STOPS, F_STOP = 18, 19        # stops on (0/1); (lower, upper) of elevation, then of pitch
NF = 23
KIND_FULL, KIND_SIMPLIFIED = 0, 1
METHOD_BS3, METHOD_RK4 = 0, 1

# -- controller cp, estimator ep, encoders en -----------------------------------------------
C_KF, C_VMAX, C_TOL, C_WMIN, C_AW = 0, 1, 2, 3, 4
# ep: the filter's constants, then which estimator, then the model observer's constants
# (K_f, v_max, dt, the 8 coefficients of (27), the gain L (9, 3) row by row)
E_A11, E_A12, E_A21, E_A22, E_B1, E_B2, E_C21, E_C22, E_D2 = range(9)
E_KIND, E_KF, E_VMAX, E_DT, E_C, E_L = 9, 10, 11, 12, 13, 21
NE = 48
EST_FILTER, EST_OBSERVER = 0, 1

# status of a run
OK, SINGULAR = 0, 1

NCOL = 24        # columns of a single run's log (heli_lib.sim.closed_loop.COLUMNS)

TINY = 2.2250738585072014e-308     # the smallest normal float64 (np.finfo(float).tiny)


@jit
def terms(q, v, K, L, dg, kind):
    """``Plant.terms``: (D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, ..., B32)."""
    if kind == KIND_FULL:
        return plant_terms(q, v, K)
    g = gravity_vector(q, L)
    B = input_matrix_modified(q, L)
    return (dg[0], 0.0, 0.0, dg[1], 0.0, dg[2], float(g[0]), float(g[1]), float(g[2]),
            float(B[0][0]), float(B[0][1]), float(B[1][0]), float(B[1][1]),
            float(B[2][0]), float(B[2][1]))


@jit
def solve3(a11, a12, a13, a21, a22, a23, a31, a32, a33, b1, b2, b3):
    """:func:`heli_lib.sim.friction.solve3`."""
    c11 = a22 * a33 - a23 * a32
    c12 = a23 * a31 - a21 * a33
    c13 = a21 * a32 - a22 * a31
    inv = 1.0 / (a11 * c11 + a12 * c12 + a13 * c13)
    x1 = (b1 * c11 + b2 * (a13 * a32 - a12 * a33) + b3 * (a12 * a23 - a13 * a22)) * inv
    x2 = (b1 * c12 + b2 * (a11 * a33 - a13 * a31) + b3 * (a13 * a21 - a11 * a23)) * inv
    x3 = (b1 * c13 + b2 * (a12 * a31 - a11 * a32) + b3 * (a11 * a22 - a12 * a21)) * inv
    return x1, x2, x3


@jit
def acc(t, v1, v2, v3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp):
    """``Plant._accel_from_terms``: accelerations for fixed thrusts and modes."""
    b1, b2, b3 = fp[F_VISC], fp[F_VISC + 1], fp[F_VISC + 2]
    cc1, cc2, cc3 = fp[F_COUL], fp[F_COUL + 1], fp[F_COUL + 2]
    t1, t2, t3 = fp[F_TAU], fp[F_TAU + 1], fp[F_TAU + 2]
    D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32 = t
    if not (s1 or s2 or s3):
        r1 = B11 * Fb + B12 * Ff - h1 + t1 - b1 * v1 - cc1 * d1
        r2 = B21 * Fb + B22 * Ff - h2 + t2 - b2 * v2 - cc2 * d2
        r3 = B31 * Fb + B32 * Ff - h3 + t3 - b3 * v3 - cc3 * d3
        m11 = D22 * D33 - D23 * D23
        m12 = D23 * D13 - D12 * D33
        m13 = D12 * D23 - D22 * D13
        m22 = D11 * D33 - D13 * D13
        m23 = D13 * D12 - D11 * D23
        m33 = D11 * D22 - D12 * D12
        inv = 1.0 / (D11 * m11 + D12 * m12 + D13 * m13)
        return ((m11 * r1 + m12 * r2 + m13 * r3) * inv,
                (m12 * r1 + m22 * r2 + m23 * r3) * inv,
                (m13 * r1 + m23 * r2 + m33 * r3) * inv)
    if s1:
        a11, a12, a13 = 1.0, 0.0, 0.0
        e1 = 0.0
    else:
        a11, a12, a13 = D11, D12, D13
        e1 = B11 * Fb + B12 * Ff - h1 + t1 - b1 * v1 - cc1 * d1
    if s2:
        a21, a22, a23 = 0.0, 1.0, 0.0
        e2 = 0.0
    else:
        a21, a22, a23 = D12, D22, D23
        e2 = B21 * Fb + B22 * Ff - h2 + t2 - b2 * v2 - cc2 * d2
    if s3:
        a31, a32, a33 = 0.0, 0.0, 1.0
        e3 = 0.0
    else:
        a31, a32, a33 = D13, D23, D33
        e3 = B31 * Fb + B32 * Ff - h3 + t3 - b3 * v3 - cc3 * d3
    return solve3(a11, a12, a13, a21, a22, a23, a31, a32, a33, e1, e2, e3)


@jit
def holding(t, a, Fb, Ff, s1, s2, s3, fp):
    """``Plant._holding``: holding torques of stuck joints (D a - rhs), else 0."""
    a1, a2, a3 = a
    D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32 = t
    t1, t2, t3 = fp[F_TAU], fp[F_TAU + 1], fp[F_TAU + 2]
    f1 = (D11 * a1 + D12 * a2 + D13 * a3 - (B11 * Fb + B12 * Ff - h1 + t1)) if s1 else 0.0
    f2 = (D12 * a1 + D22 * a2 + D23 * a3 - (B21 * Fb + B22 * Ff - h2 + t2)) if s2 else 0.0
    f3 = (D13 * a1 + D23 * a2 + D33 * a3 - (B31 * Fb + B32 * Ff - h3 + t3)) if s3 else 0.0
    return f1, f2, f3


@jit
def rhs_of(t, Fb, Ff, fp):
    """``Plant._rhs``: B F - h + tau_ext."""
    t1, t2, t3 = fp[F_TAU], fp[F_TAU + 1], fp[F_TAU + 2]
    return (t[9] * Fb + t[10] * Ff - t[6] + t1, t[11] * Fb + t[12] * Ff - t[7] + t2,
            t[13] * Fb + t[14] * Ff - t[8] + t3)


@jit
def friction_accel(t, rhs, v, s, d, fp):
    """``StickSlip.accel`` with D from the terms ``t``: (a, f) for given modes."""
    D11, D12, D13, D22, D23, D33 = t[0], t[1], t[2], t[3], t[4], t[5]
    d11, d12, d13, d21, d22, d23, d31, d32, d33 = D11, D12, D13, D12, D22, D23, D13, D23, D33
    r1, r2, r3 = rhs
    b0, b1, b2 = fp[F_VISC], fp[F_VISC + 1], fp[F_VISC + 2]
    c0, c1, c2 = fp[F_COUL], fp[F_COUL + 1], fp[F_COUL + 2]
    f1 = 0.0 if s[0] else -b0 * v[0] - c0 * d[0]
    f2 = 0.0 if s[1] else -b1 * v[1] - c1 * d[1]
    f3 = 0.0 if s[2] else -b2 * v[2] - c2 * d[2]
    if s[0]:
        d11, d12, d13, r1 = 1.0, 0.0, 0.0, 0.0
    if s[1]:
        d21, d22, d23, r2 = 0.0, 1.0, 0.0, 0.0
    if s[2]:
        d31, d32, d33, r3 = 0.0, 0.0, 1.0, 0.0
    a = solve3(d11, d12, d13, d21, d22, d23, d31, d32, d33, r1 + f1, r2 + f2, r3 + f3)
    if s[0]:
        f1 = D11 * a[0] + D12 * a[1] + D13 * a[2] - rhs[0]
    if s[1]:
        f2 = D12 * a[0] + D22 * a[1] + D23 * a[2] - rhs[1]
    if s[2]:
        f3 = D13 * a[0] + D23 * a[1] + D33 * a[2] - rhs[2]
    return a, (f1, f2, f3)


@jit
def settle_modes(S, t, rhs, stop, free, fp):
    """``friction.settle_modes`` + ``release_overloaded`` on the modes in ``S``.

    ``stop``, ``free``: a joint known to have stopped or to have reached breakaway (-1:
    none). Zeroes the velocities of joints that stick.
    """
    s = np.empty(3, dtype=np.bool_)
    d = np.empty(3)
    v = np.empty(3)
    for i in range(3):
        s[i] = S[STUCK + i] != 0.0
        d[i] = S[DIRS + i]
        v[i] = S[V + i]
    for i in range(3):
        if not s[i] and (i == stop or v[i] * d[i] <= 0.0 or abs(v[i]) < fp[F_VSTICK]):
            s[i] = True
            v[i] = 0.0
    if free >= 0:
        _, f = friction_accel(t, rhs, v, s, d, fp)
        if s[free]:
            s[free] = False
            d[free] = -1.0 if f[free] > 0 else 1.0
    for _ in range(3):
        if not (s[0] or s[1] or s[2]):
            break
        _, f = friction_accel(t, rhs, v, s, d, fp)
        worst, excess = -1, 1.0
        for i in range(3):
            if s[i]:
                lim = fp[F_STATIC + i]
                fi = f[i]
                ratio = abs(fi) / lim if lim > 0 else (np.inf if fi != 0 else 0.0)
                if ratio > excess:
                    worst, excess = i, ratio
        if worst < 0:
            break
        s[worst] = False
        d[worst] = -1.0 if f[worst] > 0 else 1.0
    for i in range(3):
        S[STUCK + i] = 1.0 if s[i] else 0.0
        S[DIRS + i] = d[i]
        S[V + i] = v[i]


@jit
def bs3(q, v, t, h, a, Fb, Ff, s1, s2, s3, d1, d2, d3, fp, K, L, dg, kind):
    """``Plant._bs3``: one Bogacki-Shampine step from terms ``t``, first stage ``a``."""
    q1, q2, q3 = q
    v1, v2, v3 = v
    h2, h34 = 0.5 * h, 0.75 * h
    w1, w2, w3 = 2.0 / 9.0 * h, 1.0 / 3.0 * h, 4.0 / 9.0 * h
    a1, a2, a3 = a
    x1, x2, x3 = v1 + h2 * a1, v2 + h2 * a2, v3 + h2 * a3
    e1, e2, e3 = acc(terms((q1 + h2 * v1, q2 + h2 * v2, q3 + h2 * v3), (x1, x2, x3), K, L, dg,
                           kind), x1, x2, x3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp)
    y1, y2, y3 = v1 + h34 * e1, v2 + h34 * e2, v3 + h34 * e3
    f1, f2, f3 = acc(terms((q1 + h34 * x1, q2 + h34 * x2, q3 + h34 * x3), (y1, y2, y3), K, L,
                           dg, kind), y1, y2, y3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp)
    qn = (q1 + w1 * v1 + w2 * x1 + w3 * y1, q2 + w1 * v2 + w2 * x2 + w3 * y2,
          q3 + w1 * v3 + w2 * x3 + w3 * y3)
    vn = (v1 + w1 * a1 + w2 * e1 + w3 * f1, v2 + w1 * a2 + w2 * e2 + w3 * f2,
          v3 + w1 * a3 + w2 * e3 + w3 * f3)
    return qn, vn, terms(qn, vn, K, L, dg, kind)


@jit
def rk4(q, v, t, h, a, Fb, Ff, s1, s2, s3, d1, d2, d3, fp, K, L, dg, kind):
    """``Plant._rk4``: one classical Runge-Kutta step from terms ``t``, first stage ``a``."""
    q1, q2, q3 = q
    v1, v2, v3 = v
    hh, h6 = 0.5 * h, h / 6.0
    a1, a2, a3 = a
    x1, x2, x3 = v1 + hh * a1, v2 + hh * a2, v3 + hh * a3
    e1, e2, e3 = acc(terms((q1 + hh * v1, q2 + hh * v2, q3 + hh * v3), (x1, x2, x3), K, L, dg,
                           kind), x1, x2, x3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp)
    y1, y2, y3 = v1 + hh * e1, v2 + hh * e2, v3 + hh * e3
    f1, f2, f3 = acc(terms((q1 + hh * x1, q2 + hh * x2, q3 + hh * x3), (y1, y2, y3), K, L, dg,
                           kind), y1, y2, y3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp)
    z1, z2, z3 = v1 + h * f1, v2 + h * f2, v3 + h * f3
    g1, g2, g3 = acc(terms((q1 + h * y1, q2 + h * y2, q3 + h * y3), (z1, z2, z3), K, L, dg,
                           kind), z1, z2, z3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp)
    qn = (q1 + h6 * (v1 + 2.0 * (x1 + y1) + z1), q2 + h6 * (v2 + 2.0 * (x2 + y2) + z2),
          q3 + h6 * (v3 + 2.0 * (x3 + y3) + z3))
    vn = (v1 + h6 * (a1 + 2.0 * (e1 + f1) + g1), v2 + h6 * (a2 + 2.0 * (e2 + f2) + g2),
          v3 + h6 * (a3 + 2.0 * (e3 + f3) + g3))
    return qn, vn, terms(qn, vn, K, L, dg, kind)


@jit
def rk_step(q, v, t, h, a, Fb, Ff, s1, s2, s3, d1, d2, d3, fp, K, L, dg, kind):
    if fp[F_METHOD] == METHOD_RK4:
        return rk4(q, v, t, h, a, Fb, Ff, s1, s2, s3, d1, d2, d3, fp, K, L, dg, kind)
    return bs3(q, v, t, h, a, Fb, Ff, s1, s2, s3, d1, d2, d3, fp, K, L, dg, kind)


@jit(inline="always")
def load_terms(S):
    o = TERMS
    return (S[o], S[o + 1], S[o + 2], S[o + 3], S[o + 4], S[o + 5], S[o + 6], S[o + 7],
            S[o + 8], S[o + 9], S[o + 10], S[o + 11], S[o + 12], S[o + 13], S[o + 14])


@jit(inline="always")
def store_terms(S, t):
    for j in range(15):
        S[TERMS + j] = t[j]
    S[TVALID] = 1.0


@jit
def find_event(t0, t1, a0, f0, have_f0, v0, v1, Fb, Ff, s1, s2, s3, d1, d2, d3, fp):
    """``Plant._event``: (fraction, stop, free) of the earliest event, fraction < 0: none."""
    st0, st1, st2 = fp[F_STATIC], fp[F_STATIC + 1], fp[F_STATIC + 2]
    anystuck = s1 or s2 or s3
    g1, g2, g3 = 0.0, 0.0, 0.0
    if anystuck:
        g1, g2, g3 = holding(t1, acc(t1, v1[0], v1[1], v1[2], Fb, Ff, s1, s2, s3, d1, d2, d3,
                                     fp), Fb, Ff, s1, s2, s3, fp)
    if not ((not s1 and v0[0] * d1 > 0.0 and v1[0] * d1 < 0.0)
            or (not s2 and v0[1] * d2 > 0.0 and v1[1] * d2 < 0.0)
            or (not s3 and v0[2] * d3 > 0.0 and v1[2] * d3 < 0.0)
            or (anystuck and ((s1 and abs(g1) > st0) or (s2 and abs(g2) > st1)
                              or (s3 and abs(g3) > st2)))):
        return -1.0, -1, -1
    best, stop, free = -1.0, -1, -1
    found = False
    s = (s1, s2, s3)
    d = (d1, d2, d3)
    for i in range(3):
        if not s[i] and v0[i] * d[i] > 0.0 and v1[i] * d[i] < 0.0:
            th = v0[i] / (v0[i] - v1[i])
            if not found or th < best:
                best, stop, free, found = th, i, -1, True
    if anystuck:
        g = (g1, g2, g3)
        st = (st0, st1, st2)
        h0 = f0
        have = have_f0
        for i in range(3):
            if s[i] and abs(g[i]) > st[i]:
                if not have:
                    h0 = holding(t0, a0, Fb, Ff, s1, s2, s3, fp)
                    have = True
                b0, b1 = abs(h0[i]), abs(g[i])
                th = (st[i] - b0) / (b1 - b0) if b1 > b0 else 0.0
                if not found or th < best:
                    best, stop, free, found = th, -1, i, True
    return best, stop, free


@jit
def plant_step(S, Fb, Ff, h, fp, K, L, dg):
    """``Plant._step_with_events``: one step of length ``h``, events located within it."""
    kind = int(fp[F_KIND])
    active = fp[F_ACTIVE] != 0.0
    stop, free = -1, -1
    left = h
    for _ in range(8):
        q0 = (S[Q], S[Q + 1], S[Q + 2])
        v0 = (S[V], S[V + 1], S[V + 2])
        if S[TVALID] != 0.0:
            t0 = load_terms(S)
        else:
            t0 = terms(q0, v0, K, L, dg, kind)
        s1, s2, s3 = S[STUCK] != 0.0, S[STUCK + 1] != 0.0, S[STUCK + 2] != 0.0
        d1, d2, d3 = S[DIRS], S[DIRS + 1], S[DIRS + 2]
        have_a0 = False
        a0 = (0.0, 0.0, 0.0)
        f0 = (0.0, 0.0, 0.0)
        have_f0 = False
        if active:
            anystuck = s1 or s2 or s3
            need = (stop >= 0 or free >= 0 or (not s1 and v0[0] * d1 <= 0.0)
                    or (not s2 and v0[1] * d2 <= 0.0) or (not s3 and v0[2] * d3 <= 0.0))
            if not need and anystuck:
                a0 = acc(t0, v0[0], v0[1], v0[2], Fb, Ff, s1, s2, s3, d1, d2, d3, fp)
                have_a0 = True
                f0 = holding(t0, a0, Fb, Ff, s1, s2, s3, fp)
                have_f0 = True
                need = ((s1 and abs(f0[0]) > fp[F_STATIC])
                        or (s2 and abs(f0[1]) > fp[F_STATIC + 1])
                        or (s3 and abs(f0[2]) > fp[F_STATIC + 2]))
            if need:
                have_a0 = False
                have_f0 = False
                settle_modes(S, t0, rhs_of(t0, Fb, Ff, fp), stop, free, fp)
                v0n = (S[V], S[V + 1], S[V + 2])
                if v0n[0] != v0[0] or v0n[1] != v0[1] or v0n[2] != v0[2]:
                    v0 = v0n      # a velocity was zeroed: the Coriolis terms change
                    t0 = terms(q0, v0, K, L, dg, kind)
                s1, s2, s3 = S[STUCK] != 0.0, S[STUCK + 1] != 0.0, S[STUCK + 2] != 0.0
                d1, d2, d3 = S[DIRS], S[DIRS + 1], S[DIRS + 2]
        if not have_a0:
            a0 = acc(t0, v0[0], v0[1], v0[2], Fb, Ff, s1, s2, s3, d1, d2, d3, fp)
        q1, v1, t1 = rk_step(q0, v0, t0, left, a0, Fb, Ff, s1, s2, s3, d1, d2, d3, fp, K, L,
                             dg, kind)
        theta, stop, free = -1.0, -1, -1
        if active:
            theta, stop, free = find_event(t0, t1, a0, f0, have_f0, v0, v1, Fb, Ff, s1, s2,
                                           s3, d1, d2, d3, fp)
        if stop >= 0 or free >= 0:
            S[EVENTS] += 1.0
        if theta * left > 1e-12:      # theta = -1: no event
            hp = theta * left
            q1, v1, t1 = rk_step(q0, v0, t0, hp, a0, Fb, Ff, s1, s2, s3, d1, d2, d3, fp, K,
                                 L, dg, kind)
            left -= hp
        else:
            left = 0.0
        for j in range(3):
            S[Q + j] = q1[j]
            S[V + j] = v1[j]
        store_terms(S, t1)
        if left <= 0.0:
            return


@jit(inline="always")
def apply_stops(S, fp):
    """``EndStops.apply``: a joint at or beyond a stop rests against it (inelastic)."""
    if fp[F_STOPS] == 0.0:
        return
    for j in (1, 2):
        lo, hi = fp[F_STOP + 2 * (j - 1)], fp[F_STOP + 2 * (j - 1) + 1]
        x = S[Q + j]
        if x > hi:
            S[Q + j] = hi
            if S[V + j] >= 0.0:
                S[V + j] = 0.0
            S[TVALID] = 0.0          # the model terms were those of the state before
        elif x < lo:
            S[Q + j] = lo
            if S[V + j] <= 0.0:
                S[V + j] = 0.0
            S[TVALID] = 0.0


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
