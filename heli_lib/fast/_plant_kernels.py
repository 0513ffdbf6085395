"""The compiled plant: the generated model functions, the layout of a run's state and
the plant's step with located stick/slip events and end stops, each mirroring the readable
plant (:mod:`heli_lib.sim.plant`, :mod:`heli_lib.sim.friction`) statement for statement.

:mod:`._kernels` builds the sampled loop (encoders, estimators, controller) on these.
"""
from __future__ import annotations

import ast
import inspect
import math
import textwrap

import numpy as np

from ..generated import controller_math, model_math, plant_math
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


plant_terms = _tuple_returning(plant_math.plant_terms)


def _trig_given(fn, angles):
    """The generated function ``fn`` with its sines and cosines of ``angles`` taken as a
    first argument ``trig`` = (sin a, cos a for a in angles), its lists made tuples, compiled.

    The same expressions as ``fn``, for a loop over many runs that evaluates the sines and
    cosines in a loop of their own: what is left is plain arithmetic, which the compiler
    then turns into vector instructions (several runs per instruction). A generated ``fn``
    with any other call fails here, at import.
    """
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    names = {(f, a): f"_trig_{f}_{a}" for a in angles for f in ("sin", "cos")}

    class Given(ast.NodeTransformer):
        def visit_Call(self, node):
            key = (getattr(node.func, "id", None),
                   getattr(node.args[0], "id", None) if len(node.args) == 1 else None)
            if key not in names:
                raise ValueError(f"{fn.__name__}: unexpected call {ast.unparse(node)}")
            return ast.copy_location(ast.Name(names[key], ast.Load()), node)

        def visit_List(self, node):
            self.generic_visit(node)
            return ast.copy_location(ast.Tuple(node.elts, ast.Load()), node)

        def visit_BinOp(self, node):
            # x**(-n) as 1.0 / x**n: what Numba computes for a constant negative power, in a
            # form the vectorizer takes (its own inversion is a call it does not look into)
            self.generic_visit(node)
            e = node.right
            n = (-e.operand.value if isinstance(e, ast.UnaryOp) and isinstance(e.op, ast.USub)
                 and isinstance(e.operand, ast.Constant) else
                 e.value if isinstance(e, ast.Constant) else None)
            if isinstance(node.op, ast.Pow) and isinstance(n, int) and n < 0:
                power = ast.BinOp(node.left, ast.Pow(), ast.Constant(-n))
                return ast.copy_location(ast.BinOp(ast.Constant(1.0), ast.Div(), power), node)
            return node

    fdef = tree.body[0]
    Given().visit(fdef)
    fdef.name = f"{fn.__name__}_trig"          # its own name in the compile cache
    fdef.args.args.insert(0, ast.arg("trig"))
    unpack = ast.parse(", ".join(names[(f, a)] for a in angles for f in ("sin", "cos"))
                       + " = trig").body[0]
    has_doc = isinstance(fdef.body[0], ast.Expr) and isinstance(fdef.body[0].value,
                                                                ast.Constant)
    fdef.body.insert(1 if has_doc else 0, unpack)      # after the docstring
    ast.fix_missing_locations(tree)
    ast.increment_lineno(tree, fn.__code__.co_firstlineno - 1)
    namespace = dict(vars(inspect.getmodule(fn)))
    exec(compile(tree, inspect.getfile(fn), "exec"), namespace)
    return jit(namespace[fdef.name], inline="always")


plant_terms_trig = _trig_given(plant_math.plant_terms, ("q2", "q3"))
control_law_trig = _trig_given(controller_math.control_law_fast, ("q2", "q3"))
simplified_rhs_trig = _trig_given(controller_math.simplified_rhs, ("q2", "q3"))
gravity_vector = _tuple_returning(model_math.gravity_vector)
input_matrix_modified = _tuple_returning(model_math.input_matrix_modified)
control_law_fast = _tuple_returning(controller_math.control_law_fast)

# lengths of the constant vectors (compile-time constants: the kernels take them as tuples,
# which live in registers, where arrays would be reference-counted at every call)
def _lengths():
    from ..params import Parameters

    p = tuple(float(x) for x in Parameters.default().vector())
    return (len(plant_math.plant_constants(p)), len(model_math.lumped_parameters(p)),
            len(controller_math.control_constants((1.0,) * 8, (1.0,) * 8)))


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
LTRIG, LANG, LVALID = 64, 68, 70          # batch: sin, cos of the law's last (q2, q3)
NS = 71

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

# -- a block of runs in lockstep (the batch) ----------------------------------------------
# The batch steps BLOCK runs side by side; the model terms of their Runge-Kutta stages, the
# stages' accelerations and the holding torques at the step's end are evaluated for all of
# them in loops that the compiler vectorizes (heli_lib.fast._kernels: block_stage3, ...). The
# block's work array W holds one row of BLOCK values per quantity (row r, run i at
# W[r * BLOCK + i]); BLOCK is a compile-time constant, so the compiler knows the rows
# apart and needs no run-time overlap checks to vectorize.
BLOCK = 16
# rows: the runs' model constants K; (q, v) where the terms are wanted (the law's angles
# and rates before); sines and cosines; the terms; the law's integrators and its output
W_K, W_Q, W_V, W_TRIG, W_T, W_XI, W_U = 0, NK, NK + 3, NK + 6, NK + 10, NK + 25, NK + 27
# and the model observer's update: its state, the measured angles, the applied voltages,
# the sines and cosines of its angles, its new state
W_OX, W_QM, W_VV, W_OT, W_ON = NK + 32, NK + 41, NK + 44, NK + 46, NK + 50
# and a Bogacki-Shampine step in lockstep: its start (q0, v0), the second stage's rates x,
# the accelerations a0, e of the first two stages, the modes (stuck 0/1, directions), the
# thrusts (Fb, Ff), the holding torques g at its end; the runs' plant parameters fp
W_Q0, W_V0, W_X, W_A0, W_E = NK + 59, NK + 62, NK + 65, NK + 68, NK + 71
W_S, W_D, W_F, W_G, W_FP = NK + 74, NK + 77, NK + 80, NK + 82, NK + 85
NW = NK + 85 + NF


def _row_loader(name, row, n):
    """``name(W, i)``: run i's n values from the rows row.. of a block's work array, as a
    tuple written out (n is only known once the generated code is loaded)."""
    items = ", ".join(f"W[{row + j} * BLOCK + i]" for j in range(n))
    src = f"def {name}(W, i):\n    return ({items},)\n"
    namespace = {"BLOCK": BLOCK}
    exec(compile(src, __file__, "exec"), namespace)
    return jit(namespace[name], inline="always")


load_k = _row_loader("load_k", W_K, NK)          # the model constants K
load_fpw = _row_loader("load_fpw", W_FP, NF)     # the plant parameters fp


@jit(inline="always")
def block_trig(W, nb):
    """sin q2, cos q2, sin q3, cos q3 of the first ``nb`` runs of a block (rows W_Q) into
    the rows W_TRIG..W_TRIG+3: one scalar loop, so that the arithmetic after it, which
    reads them, vectorizes."""
    B = BLOCK
    for i in range(nb):
        x2, x3 = W[(W_Q + 1) * B + i], W[(W_Q + 2) * B + i]
        W[W_TRIG * B + i] = math.sin(x2)
        W[(W_TRIG + 1) * B + i] = math.cos(x2)
        W[(W_TRIG + 2) * B + i] = math.sin(x3)
        W[(W_TRIG + 3) * B + i] = math.cos(x3)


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


@jit(inline="always")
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


@jit(inline="always")
def acc_free(t, v1, v2, v3, Fb, Ff, d1, d2, d3, fp):
    """:func:`acc` with no joint stuck: the symmetric D inverted by its cofactors."""
    b1, b2, b3 = fp[F_VISC], fp[F_VISC + 1], fp[F_VISC + 2]
    cc1, cc2, cc3 = fp[F_COUL], fp[F_COUL + 1], fp[F_COUL + 2]
    t1, t2, t3 = fp[F_TAU], fp[F_TAU + 1], fp[F_TAU + 2]
    D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32 = t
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


@jit(inline="always")
def acc_stuck(t, v1, v2, v3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp):
    """:func:`acc` with some joint stuck: its row of D a = rhs replaced by a = 0."""
    b1, b2, b3 = fp[F_VISC], fp[F_VISC + 1], fp[F_VISC + 2]
    cc1, cc2, cc3 = fp[F_COUL], fp[F_COUL + 1], fp[F_COUL + 2]
    t1, t2, t3 = fp[F_TAU], fp[F_TAU + 1], fp[F_TAU + 2]
    D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32 = t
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
def acc(t, v1, v2, v3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp):
    """``Plant._accel_from_terms``: accelerations for fixed thrusts and modes."""
    if not (s1 or s2 or s3):
        return acc_free(t, v1, v2, v3, Fb, Ff, d1, d2, d3, fp)
    return acc_stuck(t, v1, v2, v3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp)


@jit(inline="always")
def acc_lockstep(t, v1, v2, v3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp):
    """:func:`acc` without a branch: both halves evaluated, the one of the modes kept, so
    that a loop over a block of runs in different modes runs in vector instructions; bit
    for bit :func:`acc` (the same operations on the same numbers, then a select)."""
    a = acc_free(t, v1, v2, v3, Fb, Ff, d1, d2, d3, fp)
    b = acc_stuck(t, v1, v2, v3, Fb, Ff, s1, s2, s3, d1, d2, d3, fp)
    free = not (s1 or s2 or s3)
    return (a[0] if free else b[0], a[1] if free else b[1], a[2] if free else b[2])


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
def bs3_stage2(q, v, h, a):
    """Bogacki-Shampine, where the second stage's model terms are evaluated: (q, v) there."""
    h2 = 0.5 * h
    return ((q[0] + h2 * v[0], q[1] + h2 * v[1], q[2] + h2 * v[2]),
            (v[0] + h2 * a[0], v[1] + h2 * a[1], v[2] + h2 * a[2]))


@jit
def bs3_stage3(q, v, x, h, e):
    """Bogacki-Shampine, where the third stage's model terms are evaluated: (q, v) there."""
    h34 = 0.75 * h
    return ((q[0] + h34 * x[0], q[1] + h34 * x[1], q[2] + h34 * x[2]),
            (v[0] + h34 * e[0], v[1] + h34 * e[1], v[2] + h34 * e[2]))


@jit
def bs3_last(q, v, x, y, h, a, e, f):
    """Bogacki-Shampine, the step's end from the stages' rates."""
    w1, w2, w3 = 2.0 / 9.0 * h, 1.0 / 3.0 * h, 4.0 / 9.0 * h
    return ((q[0] + w1 * v[0] + w2 * x[0] + w3 * y[0], q[1] + w1 * v[1] + w2 * x[1] + w3 * y[1],
             q[2] + w1 * v[2] + w2 * x[2] + w3 * y[2]),
            (v[0] + w1 * a[0] + w2 * e[0] + w3 * f[0], v[1] + w1 * a[1] + w2 * e[1] + w3 * f[1],
             v[2] + w1 * a[2] + w2 * e[2] + w3 * f[2]))


@jit
def bs3(q, v, t, h, a, Fb, Ff, s1, s2, s3, d1, d2, d3, fp, K, L, dg, kind):
    """``Plant._bs3``: one Bogacki-Shampine step from terms ``t``, first stage ``a``.

    The stages are the helpers above, which the batch's lockstep step
    (:func:`heli_lib.fast._kernels.batch_block`) calls with the model terms of many runs
    evaluated at once: one formula for both.
    """
    qs, x = bs3_stage2(q, v, h, a)
    e = acc(terms(qs, x, K, L, dg, kind), x[0], x[1], x[2], Fb, Ff, s1, s2, s3, d1, d2, d3,
            fp)
    qs, y = bs3_stage3(q, v, x, h, e)
    f = acc(terms(qs, y, K, L, dg, kind), y[0], y[1], y[2], Fb, Ff, s1, s2, s3, d1, d2, d3,
            fp)
    qn, vn = bs3_last(q, v, x, y, h, a, e, f)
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


@jit(inline="always")
def event_torques(t1, v1, Fb, Ff, s1, s2, s3, d1, d2, d3, fp):
    """The holding torques that :func:`find_event` tests at a step's end (terms ``t1``,
    rates ``v1``): those of the stuck joints, 0 for free ones (all 0 if none is stuck)."""
    if s1 or s2 or s3:
        return holding(t1, acc(t1, v1[0], v1[1], v1[2], Fb, Ff, s1, s2, s3, d1, d2, d3, fp),
                       Fb, Ff, s1, s2, s3, fp)
    return 0.0, 0.0, 0.0


@jit
def find_event(t0, t1, a0, f0, have_f0, v0, v1, Fb, Ff, s1, s2, s3, d1, d2, d3, fp):
    """``Plant._event``: (fraction, stop, free) of the earliest event, fraction < 0: none."""
    return find_event_g(t0, event_torques(t1, v1, Fb, Ff, s1, s2, s3, d1, d2, d3, fp), a0,
                        f0, have_f0, v0, v1, Fb, Ff, s1, s2, s3, d1, d2, d3, fp)


@jit(inline="always")
def find_event_g(t0, g, a0, f0, have_f0, v0, v1, Fb, Ff, s1, s2, s3, d1, d2, d3, fp):
    """:func:`find_event` with the holding torques at the step's end :func:`event_torques`
    given (the batch evaluates them for a block of runs at once)."""
    st0, st1, st2 = fp[F_STATIC], fp[F_STATIC + 1], fp[F_STATIC + 2]
    anystuck = s1 or s2 or s3
    g1, g2, g3 = g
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
def step_begin(S, Fb, Ff, stop, free, fp, K, L, dg, kind):
    """The start of one pass of ``Plant._step_with_events``: the terms and the modes at the
    state in ``S`` (settled when a joint may change mode), the first stage's accelerations.

    Returns (q0, v0, t0, (s1, s2, s3), (d1, d2, d3), a0, f0, have_f0).
    """
    active = fp[F_ACTIVE] != 0.0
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
    return q0, v0, t0, (s1, s2, s3), (d1, d2, d3), a0, f0, have_f0


@jit
def step_finish(S, q0, v0, t0, s, d, a0, f0, have_f0, q1, v1, t1, h, Fb, Ff, fp, K, L, dg,
                kind):
    """The rest of ``Plant._step_with_events`` once the first pass's Runge-Kutta step (q1,
    v1, t1) is known: locate an event in it, step to the event and go on from there."""
    g = (0.0, 0.0, 0.0)
    if fp[F_ACTIVE] != 0.0:
        g = event_torques(t1, v1, Fb, Ff, s[0], s[1], s[2], d[0], d[1], d[2], fp)
    step_finish_g(S, q0, v0, t0, s, d, a0, f0, have_f0, q1, v1, t1, g, h, Fb, Ff, fp, K, L,
                  dg, kind)


@jit(inline="always")
def step_finish_g(S, q0, v0, t0, s, d, a0, f0, have_f0, q1, v1, t1, g, h, Fb, Ff, fp, K, L,
                  dg, kind):
    """:func:`step_finish` with the first pass's :func:`event_torques` ``g`` given."""
    active = fp[F_ACTIVE] != 0.0
    # the event indices typed int64 from the start: a literal -1 here would have the
    # compiler type (and compile) step_begin and settle_modes once more for it
    stop, free = np.int64(-1), np.int64(-1)
    left = h
    for it in range(8):
        if it > 0:
            q0, v0, t0, s, d, a0, f0, have_f0 = step_begin(S, Fb, Ff, stop, free, fp, K, L,
                                                           dg, kind)
            q1, v1, t1 = rk_step(q0, v0, t0, left, a0, Fb, Ff, s[0], s[1], s[2], d[0], d[1],
                                 d[2], fp, K, L, dg, kind)
            if active:
                g = event_torques(t1, v1, Fb, Ff, s[0], s[1], s[2], d[0], d[1], d[2], fp)
        s1, s2, s3 = s
        d1, d2, d3 = d
        theta, stop, free = -1.0, np.int64(-1), np.int64(-1)
        if active:
            theta, stop, free = find_event_g(t0, g, a0, f0, have_f0, v0, v1, Fb, Ff, s1, s2,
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


@jit
def plant_step(S, Fb, Ff, h, fp, K, L, dg):
    """``Plant._step_with_events``: one step of length ``h``, events located within it."""
    kind = int(fp[F_KIND])
    # no event pending: -1 typed as step_finish passes its event indices (int64); a literal
    # -1 would compile step_begin and settle_modes a second time for it
    none = np.int64(-1)
    q0, v0, t0, s, d, a0, f0, have_f0 = step_begin(S, Fb, Ff, none, none, fp, K, L, dg, kind)
    q1, v1, t1 = rk_step(q0, v0, t0, h, a0, Fb, Ff, s[0], s[1], s[2], d[0], d[1], d[2], fp,
                         K, L, dg, kind)
    step_finish(S, q0, v0, t0, s, d, a0, f0, have_f0, q1, v1, t1, h, Fb, Ff, fp, K, L, dg,
                kind)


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
