"""Compare a student's answer with heli_lib's result, and say precisely what differs.

Two answers are equal when they agree at random points (numeric equivalence, so that any
equivalent form passes) and, where the difference is small enough to simplify, when the
difference reduces to zero symbolically (modulo sin² + cos² - 1). When they differ, the
diagnosis looks for the usual suspects in this order: a declared typical mistake of the
exercise, the whole answer negated, single entries negated, a transposed matrix, a constant
factor, and finally which variables the difference depends on.

The first points use the rig's default parameters so that a reported value can be checked
by hand; later points use random *generic* parameter values, because several defaults are
zero (motor heights, products of inertia) and would hide a missing term.
"""
from __future__ import annotations

import math
import textwrap
import zlib
from dataclasses import dataclass, field
from functools import cache
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
import sympy as sp

from .feedback import NOT_ANSWERED, Feedback

__all__ = ["Spec", "Mistake", "compare", "placeholder_entries", "to_matrix"]

N_DEFAULT_POINTS = 3   # points at the default parameters (readable feedback)
N_GENERIC_POINTS = 5   # points at random generic parameters (catch terms hidden by zeros)
SYMBOLIC_BUDGET = 4000  # count_ops above which the symbolic confirmation is skipped


@dataclass(frozen=True)
class Mistake:
    """A typical wrong answer, built from heli_lib's pieces, and the hint it earns."""

    name: str
    value: Any
    hint: str


@dataclass
class Spec:
    """How to compare: the expected value and the symbols an answer may use.

    ``kind`` is ``"symbolic"`` (SymPy expression or matrix, compared at random points),
    ``"numeric"`` (numbers, compared with ``rtol``/``atol``), ``"integer"`` or ``"boolean"``.
    ``domains`` maps a symbol name to the interval its random values come from.
    """

    expected: Any
    kind: str = "symbolic"
    symbols: Sequence[sp.Symbol] = ()
    mistakes: Sequence[Mistake] = ()
    domains: dict[str, tuple[float, float]] = field(default_factory=dict)
    rtol: float = 1e-7
    atol: float = 1e-10
    what: str = "answer"


# -- placeholders and shapes -------------------------------------------------------------

def _is_hole(x: Any) -> bool:
    return x is None or x is Ellipsis


def placeholder_entries(answer: Any) -> list[tuple[int, ...]] | None:
    """Indices of the entries that still hold ``None`` or ``...``; None when there are none.

    >>> placeholder_entries(...)
    [()]
    >>> placeholder_entries([1, ..., [2, None]])
    [(1,), (2, 1)]
    >>> placeholder_entries([1, 2]) is None
    True
    """
    if _is_hole(answer):
        return [()]
    holes: list[tuple[int, ...]] = []

    def walk(x, idx):
        if _is_hole(x):
            holes.append(idx)
        elif isinstance(x, (list, tuple)):
            for i, v in enumerate(x):
                walk(v, idx + (i,))
        elif isinstance(x, np.ndarray) and x.dtype == object:
            for i, v in np.ndenumerate(x):
                walk(v, idx + i)
    walk(answer, ())
    return holes or None


def to_matrix(x: Any, names: dict[str, sp.Symbol] | None = None) -> sp.Matrix:
    """Any scalar, sequence, numpy array or SymPy object as a SymPy Matrix (vectors as columns).

    >>> to_matrix([1, 2, 3]).shape
    (3, 1)
    >>> to_matrix(np.eye(2)).shape
    (2, 2)
    >>> to_matrix(sp.Symbol("a")).shape
    (1, 1)
    """
    if isinstance(x, (Mapping, set, frozenset)):
        raise TypeError(f"a {type(x).__name__} is not an answer here: give a number, a SymPy "
                        "expression, or a list (of lists) of them")
    if isinstance(x, str):
        x = sp.sympify(x, locals=dict(names or {}))
    if isinstance(x, sp.MatrixBase):
        return sp.Matrix(x)
    if isinstance(x, sp.NDimArray):
        x = x.tolist()
    if isinstance(x, np.ndarray):
        x = x.tolist()
    if isinstance(x, (list, tuple)):
        m = sp.Matrix(x)
        return m
    return sp.Matrix([[sp.sympify(x)]])


def _shape_words(shape: tuple[int, int]) -> str:
    r, c = shape
    if (r, c) == (1, 1):
        return "a scalar"
    if c == 1:
        return f"a {r}-vector"
    return f"a {r}x{c} matrix"


def _entry_words(idx: tuple[int, int], shape: tuple[int, int]) -> str:
    i, j = idx
    if shape == (1, 1):
        return "the value"
    if shape[1] == 1:
        return f"component {i + 1} (Python index [{i}])"
    return f"entry ({i + 1}, {j + 1}) (Python index [{i}, {j}])"


def _entry_short(idx: tuple[int, int], shape: tuple[int, int]) -> str:
    return _entry_words(idx, shape).split(" (Python")[0]


def _normalize_shape(A: sp.Matrix, E: sp.Matrix) -> sp.Matrix | None:
    """A reshaped to E's shape when the difference is only vector orientation, else None."""
    if A.shape == E.shape:
        return A
    if 1 in E.shape and 1 in A.shape and len(A) == len(E):
        return A.reshape(*E.shape)
    return None


# -- symbols and points --------------------------------------------------------------------

@cache
def _parameter_defaults() -> dict[str, float]:
    from heli_lib import Parameters

    p = Parameters.default()
    vals = dict(p.values())
    vals["K_f"] = float(p.actuator.K_f)
    return vals


def _is_angle(name: str) -> bool:
    return name.startswith("q") and name[1:].isdigit()


def _is_rate(name: str) -> bool:
    return name.startswith(("dq", "ddq")) and name.lstrip("d")[1:].isdigit()


def _domain(name: str, spec: Spec, positive: frozenset = frozenset()) -> tuple[float, float]:
    if name in spec.domains:
        return spec.domains[name]
    if name in positive:
        return (0.2, 1.2)
    if _is_angle(name):
        return (-1.2, 1.2)          # away from cos = 0, where several formulas are singular
    if _is_rate(name):
        return (-2.0, 2.0)
    if name in _parameter_defaults():
        return (0.2, 1.2)           # generic positive values: lengths, masses, inertias
    return (-1.5, 1.5)


def _points(names: list[str], spec: Spec, seed_text: str,
            positive: frozenset = frozenset()) -> list[tuple[dict[str, float], bool]]:
    """Deterministic random points; the flag says whether parameters are the defaults."""
    rng = np.random.default_rng(zlib.crc32(seed_text.encode()))
    defaults = _parameter_defaults()
    pts = []
    for k in range(N_DEFAULT_POINTS + N_GENERIC_POINTS):
        at_default = k < N_DEFAULT_POINTS
        pt = {}
        for n in names:
            lo, hi = _domain(n, spec, positive)
            v = float(rng.uniform(lo, hi))
            if at_default and n in defaults and n not in spec.domains:
                v = defaults[n]
            pt[n] = v
        pts.append((pt, at_default))
    return pts


def _rename(A: sp.Matrix, universe: dict[str, sp.Symbol]) -> tuple[sp.Matrix, list[str]]:
    """Map the answer's symbols onto the exercise's by *name* (assumptions may differ)."""
    rep, unknown = {}, []
    for s in A.free_symbols:
        if s.name in universe:
            rep[s] = universe[s.name]
        else:
            unknown.append(s.name)
    return (A.xreplace(rep) if rep else A), sorted(unknown)


def _evaluate(M: sp.Matrix, names: list[str], syms: list[sp.Symbol], pts) -> np.ndarray:
    """M at every point: a complex array of shape (npoints, rows, cols)."""
    f = sp.lambdify(syms, M, modules="numpy", cse=True)
    out = []
    with np.errstate(all="ignore"):
        for pt, _ in pts:
            val = f(*[pt[n] for n in names])
            out.append(np.broadcast_to(np.asarray(val, dtype=complex), M.shape))
    return np.array(out)


# -- the verdict ---------------------------------------------------------------------------

def _close(a: np.ndarray, b: np.ndarray, rtol: float, atol: float) -> np.ndarray:
    """Elementwise closeness, relative to the size of the expected matrix at each point."""
    scale = np.max(np.abs(b).reshape(b.shape[0], -1), axis=1).reshape(-1, *([1] * (b.ndim - 1)))
    return np.abs(a - b) <= atol + rtol * np.maximum(scale, 1e-300)


def _fmt(z: complex) -> str:
    if abs(z.imag) > 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:.6g}{z.imag:+.6g}j"
    return f"{z.real:.6g}"


def _fmt_point(pt: dict[str, float], used: Iterable[str], at_default: bool) -> str:
    defaults = _parameter_defaults()
    shown = [n for n in sorted(used, key=_sort_key) if n not in defaults]
    where = ", ".join(f"{n} = {pt[n]:.4g}" for n in shown)
    if not any(n in defaults for n in used):
        return "At " + where if where else "Here"
    params = [f"{n} = {pt[n]:.3g}" for n in sorted(used, key=_sort_key) if n in defaults]
    tail = "the default parameters" if at_default else "random parameter values (" + \
        ", ".join(params[:8]) + (", ..." if len(params) > 8 else "") + ")"
    return ("At " + where + " with " if where else "With ") + tail


def _sort_key(name: str):
    """Coordinates first (q, then dq, then ddq), then everything else by name and index."""
    head = name.rstrip("0123456789")
    num = name[len(head):]
    rank = {"q": 0, "dq": 1, "ddq": 2}.get(head, 3) if (_is_angle(name) or _is_rate(name)) else 3
    return (rank, head, int(num) if num else 0)


def _symbolic_zero(d: sp.Expr, angles: Sequence[sp.Symbol]) -> bool | None:
    """True when d is zero symbolically, None when it could not be decided within budget."""
    d = sp.sympify(d)
    if d == 0:
        return True
    if sp.count_ops(d) > SYMBOLIC_BUDGET:
        return None
    if sp.expand(d) == 0:
        return True
    try:
        from heli_lib.symbolic.trig import trig_reduce

        if trig_reduce(sp.expand_trig(d), list(angles)) == 0:
            return True
    except Exception:  # pragma: no cover - tan/atan/sqrt forms fall through to simplify
        pass
    if sp.count_ops(d) < 300 and sp.simplify(d) == 0:
        return True
    return None


def _trig_angles(*ms: sp.Matrix) -> list[sp.Symbol]:
    angles = set()
    for m in ms:
        for f in m.atoms(sp.sin, sp.cos, sp.tan):
            angles |= f.args[0].free_symbols
    return sorted(angles, key=lambda s: _sort_key(s.name))


def _wrap(message: str, width: int = 92) -> str:
    """Wrap each line of a message, indenting continuation lines under their first word."""
    out = []
    for line in message.splitlines():
        stripped = line.lstrip()
        lead = line[:len(line) - len(stripped)]
        hang = lead + " " * (len("Hint: ") if stripped.startswith("Hint: ") else 2)
        out.append(textwrap.fill(line, width, subsequent_indent=hang, break_long_words=False,
                                 break_on_hyphens=False) if len(line) > width else line)
    return "\n".join(out)


def compare(exercise: str, answer: Any, spec: Spec, hints: Sequence[str] = ()) -> Feedback:
    """The feedback for ``answer`` against ``spec`` (see :func:`_compare`), wrapped to 92 columns.

    >>> x = sp.Symbol("x", real=True)
    >>> spec = Spec(expected=sp.Matrix([sp.sin(x)**2, 2 * x]), symbols=[x])
    >>> compare("demo", [1 - sp.cos(sp.Symbol("x"))**2, x + x], spec).ok
    True
    >>> print(compare("demo", [sp.sin(x)**2, -2 * x], spec).message.splitlines()[0])
    demo: not equal to heli_lib's result. Component 2 differs.
    """
    fb = _compare(exercise, answer, spec, hints)
    return Feedback(fb.exercise, fb.ok, _wrap(fb.message), fb.status)


def _compare(exercise: str, answer: Any, spec: Spec, hints: Sequence[str] = ()) -> Feedback:
    """The unwrapped feedback for ``answer`` against ``spec`` (see the module docstring)."""
    holes = placeholder_entries(answer)
    if holes is not None:
        where = "" if holes == [()] else f" (entries at {', '.join(map(str, holes[:4]))} still hold a placeholder)"
        return Feedback(exercise, False, f"{exercise}: {NOT_ANSWERED}{where}.\n  Replace the "
                        "placeholder with your answer and run the cell again.", "not answered")
    if spec.kind in ("integer", "boolean"):
        return _compare_exact(exercise, answer, spec, hints)
    if isinstance(answer, sp.Equality) or (isinstance(answer, (list, tuple)) and any(
            isinstance(a, sp.Equality) for a in answer)):
        return Feedback(exercise, False, f"{exercise}: that is an equation; give the {spec.what} "
                        "itself (e.g. sp.solve(equation, unknown)[0], or lhs - rhs).")
    try:
        return _compare_values(exercise, answer, spec, hints)
    except Exception as exc:  # a malformed answer must give feedback, never a traceback
        return Feedback(exercise, False, f"{exercise}: could not evaluate your {spec.what}: "
                        f"{type(exc).__name__}: {exc}")


def _compare_values(exercise: str, answer: Any, spec: Spec, hints: Sequence[str]) -> Feedback:
    E = to_matrix(spec.expected)
    universe = {s.name: s for s in (*spec.symbols, *E.free_symbols)}
    try:
        A = to_matrix(answer, universe)
    except sp.SympifyError:
        text = answer if isinstance(answer, str) else "a text entry"
        return Feedback(exercise, False, f"{exercise}: could not read {text!r} as a number or "
                        "SymPy expression; give e.g. 4.0, or an expression in the exercise's "
                        "symbols.")
    except (TypeError, ValueError) as exc:
        return Feedback(exercise, False, f"{exercise}: could not read the answer as a "
                        f"{'matrix' if len(E) > 1 else 'number or expression'}: {exc}")
    Ar = _normalize_shape(A, E)
    if Ar is None:
        msg = (f"{exercise}: wrong shape: expected {_shape_words(E.shape)} "
               f"(shape {E.shape}), got {_shape_words(A.shape)} (shape {A.shape}).")
        if A.shape == E.shape[::-1]:
            msg += (" Hint: that is the transposed shape. Did you transpose the matrix "
                    "(e.g. Jᵀ instead of J, rows and columns swapped)?")
        elif len(A) < len(E) and E.shape[1] > 1:
            msg += (" Hint: something is missing (a column for a joint that does not move "
                    "the body is zero, not absent).")
        elif len(A) < len(E):
            msg += " Hint: some components are missing."
        return Feedback(exercise, False, msg)
    A, unknown = _rename(Ar, universe)
    if unknown:
        return Feedback(exercise, False, f"{exercise}: your {spec.what} uses the symbol(s) "
                        f"{', '.join(unknown)} that this exercise does not know. Use the symbols "
                        "given in the notebook (coordinates q1..q3, dq1..dq3 and the parameter "
                        "symbols of heli_lib.symbolic.model.parameter_symbols()).")
    if spec.kind == "numeric":
        return _compare_numeric(exercise, A, E, spec, hints)
    return _compare_symbolic(exercise, A, E, spec, hints)


def _mismatch_message(exercise, bad, A_pts, E_pts, pts, shape, used, extra) -> str:
    entries = [tuple(int(v) for v in ij) for ij in np.argwhere(bad.any(axis=0))]
    k = int(np.argmax(bad.reshape(bad.shape[0], -1).any(axis=1)))
    i, j = entries[0]
    listed = ", ".join(_entry_short(e, shape) for e in entries[:4])
    more = f" and {len(entries) - 4} more" if len(entries) > 4 else ""
    s = "s" if len(entries) > 1 else ""
    head = (f"{exercise}: not equal to heli_lib's result. {listed[0].upper() + listed[1:]}{more} "
            f"differ{'' if s else 's'}.")
    if pts is not None:
        pt, at_default = pts[k]
        detail = (f"\n  {_fmt_point(pt, used, at_default)}: {_entry_words((i, j), shape)} "
                  f"should be {_fmt(E_pts[k][i, j])}, yours is {_fmt(A_pts[k][i, j])}.")
    else:
        detail = (f"\n  {_entry_words((i, j), shape)[0].upper()}{_entry_words((i, j), shape)[1:]}: "
                  f"expected {_fmt(E_pts[0][i, j])}, yours is {_fmt(A_pts[0][i, j])}.")
    return head + detail + "".join("\n  Hint: " + h for h in extra)


def _diagnose(A_pts, E_pts, spec, mistake_pts, rtol, atol) -> list[str]:
    hints = []
    for m, M_pts in mistake_pts:
        if M_pts is not None and _close(A_pts, M_pts, rtol, atol).all():
            return [m.hint]
    nonzero = np.abs(E_pts) > 1e-9 * max(1.0, float(np.abs(E_pts).max()))
    if _close(A_pts, -E_pts, rtol, atol).all():
        return ["your answer is exactly the negative of the expected one: a sign error. "
                "Check the sign conventions of the exercise (e.g. v = -w × a for a twist, "
                "q2 > 0 lowers the helicopter body)."]
    neg = _close(A_pts, -E_pts, rtol, atol).all(axis=0) & nonzero.any(axis=0) & \
        ~_close(A_pts, E_pts, rtol, atol).all(axis=0)
    if neg.any():
        shape = E_pts.shape[1:]
        which = ", ".join(_entry_short(tuple(int(v) for v in ij), shape)
                          for ij in np.argwhere(neg)[:4])
        hints.append(f"{which} ha{'s' if neg.sum() == 1 else 've'} the right size but the wrong "
                     "sign: check the sign convention for that entry.")
    if E_pts.shape[1] == E_pts.shape[2] and E_pts.shape[1] > 1 and \
            _close(A_pts, np.swapaxes(E_pts, 1, 2), rtol, atol).all():
        hints.append("your matrix equals the transpose of the expected one: rows and columns "
                     "are swapped (a transposed Jacobian, or Jᵀ M J written as J M Jᵀ?).")
    e, a = E_pts[nonzero], A_pts[nonzero]
    if e.size and not hints:
        k = np.vdot(e, a) / np.vdot(e, e)
        if abs(k) > 1e-9 and abs(k - 1) > 1e-6 and _close(A_pts, k * E_pts, rtol, atol).all():
            hints.append(f"your answer is the expected one times a constant factor ≈ {_fmt(k)}: "
                         "look for a lost ½ or 2 (kinetic energy ½ q'ᵀDq', the ½ in the "
                         "Christoffel symbols) or a missing/extra factor.")
    return hints


def _dependence_hint(A: sp.Matrix, E: sp.Matrix, bad_entries) -> list[str]:
    i, j = bad_entries[0]
    d = A[i, j] - E[i, j]
    if sp.count_ops(d) > SYMBOLIC_BUDGET:
        return []
    d = sp.expand(d)
    angles = _trig_angles(sp.Matrix([d]))
    if angles:
        try:
            from heli_lib.symbolic.trig import trig_reduce

            d = trig_reduce(d, angles)
        except Exception:  # pragma: no cover
            pass
    names = sorted((s.name for s in d.free_symbols), key=_sort_key)
    if not names:
        return ["the difference in that entry is a constant: a wrong number or coefficient."]
    hint = f"the difference in that entry depends on {', '.join(names)}"
    if any(n.startswith("dq") for n in names):
        hint += (" — a velocity-dependent term is wrong or missing (the Coriolis/centrifugal "
                 "term C(q, q')q'?)")
    return [hint + "."]


def _parameter_hint(A: sp.Matrix, E: sp.Matrix, close: np.ndarray, pts) -> list[str]:
    """Hints from *where* the answer fails: only off the defaults, or for lack of a symbol."""
    if E.free_symbols and not A.free_symbols:
        names = sorted((s.name for s in E.free_symbols), key=_sort_key)
        return [f"your answer is a number, but the result is a function of {', '.join(names)}: "
                "keep the symbols (do not substitute values)."]
    at_default = np.array([d for _, d in pts])
    point_ok = close.reshape(len(pts), -1).all(axis=1)
    if at_default.any() and point_ok[at_default].all() and not point_ok[~at_default].all():
        return ["your answer agrees at the default parameters but not for other values: a "
                "term with a parameter that is zero by default (motor heights z_m4, z_m5, "
                "centre-of-mass offsets y_i, products of inertia) is missing or wrong."]
    missing = sorted({s.name for s in E.free_symbols} - {s.name for s in A.free_symbols},
                     key=_sort_key)
    if missing:
        return [f"the expected result depends on {', '.join(missing)}; your answer does not."]
    return []


def _mistake_points(spec, universe, names, syms, pts, shape):
    out = []
    for m in spec.mistakes:
        M = to_matrix(m.value)
        M = _normalize_shape(M, sp.zeros(*shape))
        if M is None:
            continue
        M, _ = _rename(M, universe)
        if pts is None:
            out.append((m, np.array([np.array(M.evalf(), dtype=complex)])))
        else:
            if not {s.name for s in M.free_symbols} <= set(names):
                continue
            out.append((m, _evaluate(M, names, syms, pts)))
    return out


_MEMO: dict[int, tuple[Spec, dict]] = {}


def _memo(spec: Spec, exercise: str, names: list[str]) -> dict:
    """Per-spec cache of the expected (and mistaken) values at the points: lambdify is the
    expensive step, and every answer to the same exercise uses the same points."""
    held, table = _MEMO.setdefault(id(spec), (spec, {}))
    return table.setdefault((exercise, tuple(names)), {})


def _compare_symbolic(exercise, A, E, spec, hints) -> Feedback:
    universe = {s.name: s for s in (*spec.symbols, *E.free_symbols, *A.free_symbols)}
    used = sorted({s.name for s in (*E.free_symbols, *A.free_symbols)}, key=_sort_key)
    mistake_syms = set()
    for m in spec.mistakes:
        mistake_syms |= {s.name for s in to_matrix(m.value).free_symbols if s.name in universe}
    names = sorted(set(used) | mistake_syms, key=_sort_key)
    syms = [universe[n] for n in names]
    memo = _memo(spec, exercise, names)
    if "E" not in memo:
        positive = frozenset(n for n in names if universe[n].is_positive)
        pts = _points(names, spec, exercise, positive)
        E_pts = _evaluate(E, names, syms, pts)
        finite = np.isfinite(E_pts).reshape(len(pts), -1).all(axis=1)
        memo["pts"] = [p for p, ok in zip(pts, finite) if ok]
        memo["E"] = E_pts[finite]
    pts, E_pts = memo["pts"], memo["E"]
    A_pts = _evaluate(A, names, syms, pts)
    close = _close(A_pts, E_pts, spec.rtol, spec.atol)
    if close.all():
        zero = [_symbolic_zero(A[k] - E[k], _trig_angles(A, E)) for k in range(len(E))]
        how = ("symbolically (the difference simplifies to 0) and " if all(z for z in zero)
               else "")
        note = "" if how else " (the symbolic difference did not simplify within the budget; the random-point test decides)"
        return Feedback(exercise, True, f"{exercise}: correct, equal to heli_lib's result "
                        f"{how}at {len(pts)} random points{note}.", "correct")
    if "mistakes" not in memo:
        memo["mistakes"] = _mistake_points(spec, universe, names, syms, pts, E.shape)
    extra = _diagnose(A_pts, E_pts, spec, memo["mistakes"], spec.rtol, spec.atol)
    bad = ~close
    bad_entries = [tuple(int(v) for v in ij) for ij in np.argwhere(bad.any(axis=0))]
    if not extra:
        extra = _parameter_hint(A, E, close, pts)
    if not extra:
        extra = _dependence_hint(A, E, bad_entries)
    extra = list(extra) + list(hints)
    return Feedback(exercise, False, _mismatch_message(exercise, bad, A_pts, E_pts, pts,
                                                       E.shape, used, extra))


def _compare_numeric(exercise, A, E, spec, hints) -> Feedback:
    try:
        A_val = np.array([np.array(A.evalf(), dtype=complex)])
        E_val = np.array([np.array(E.evalf(), dtype=complex)])
    except TypeError as exc:
        return Feedback(exercise, False, f"{exercise}: expected numbers, but the answer still "
                        f"contains symbols ({exc}). Substitute the parameter values.")
    close = _close(A_val, E_val, spec.rtol, spec.atol)
    if close.all():
        return Feedback(exercise, True, f"{exercise}: correct (agrees with heli_lib to a "
                        f"relative tolerance of {spec.rtol:g}).", "correct")
    mistake_pts = _mistake_points(spec, {}, [], [], None, E.shape)
    extra = _diagnose(A_val, E_val, spec, mistake_pts, spec.rtol, spec.atol) + list(hints)
    return Feedback(exercise, False, _mismatch_message(exercise, ~close, A_val, E_val, None,
                                                       E.shape, [], extra))


def _compare_exact(exercise, answer, spec, hints) -> Feedback:
    if spec.kind == "boolean":
        if not isinstance(answer, (bool, np.bool_)):
            return Feedback(exercise, False, f"{exercise}: expected True or False, got "
                            f"{type(answer).__name__} {answer!r}.")
        good = bool(answer) == bool(spec.expected)
    else:
        try:
            value = int(answer)
        except (TypeError, ValueError):
            return Feedback(exercise, False, f"{exercise}: expected an integer, got {answer!r}.")
        if value != answer:
            return Feedback(exercise, False, f"{exercise}: expected an integer, got {answer!r}.")
        good = value == int(spec.expected)
    if good:
        return Feedback(exercise, True, f"{exercise}: correct.", "correct")
    extra = [m.hint for m in spec.mistakes if m.value == answer] + list(hints)
    return Feedback(exercise, False, f"{exercise}: {answer!r} is not right."
                    + "".join("\n  Hint: " + h for h in extra))
