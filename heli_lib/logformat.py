"""The run log's number format, ``%.10g``, for a whole block of rows at once.

A run log writes every number as Python's ``"%.10g" % x`` does: ten significant digits,
correctly rounded, fixed notation for exponents -4 to 9 and ``1.5e-05`` style otherwise,
trailing zeros dropped. Formatting the 24 columns of a 70 s run at 1 kHz number by number
takes a third of a second; :func:`format_rows` writes the same characters in compiled
loops (Numba, the compiled engine's compiler):

1. each number's ten-digit decimal mantissa ``M`` and exponent ``X`` from scaling by exact
   powers of ten, a few roundings of at most half a unit each, so that ``rint`` gives the
   correctly rounded mantissa unless the scaled value lies within 1e-3 of a half;
2. those few near-halves, and infinities and NaN, are formatted by Python's ``%`` itself;
3. the characters, number by number, into one byte buffer.

:func:`as_logged` gives the numbers a reader of the log gets back (``float`` of their
text) from the same mantissas: ``M / 10**(9 - X)`` is one correctly rounded operation on
exact operands, as the reader's decimal conversion is (Python's ``float`` for the rest).

The compiled loops are used once Numba is loaded (by the compiled engine: a simulation that
runs compiled formats its log compiled too); loading Numba only to format a log would cost
more than it saves, so until then, and without Numba, both functions go number by number.
The text is the same either way.

Examples
--------
>>> import numpy as np
>>> a = np.array([[0.001, -1.5e-05, 4.072486226123], [1e10, 0.0, -0.0]])
>>> print(format_rows(a), end="")
0.001,-1.5e-05,4.072486226
1e+10,0,-0
>>> format_rows(a) == "".join("%.10g,%.10g,%.10g\\n" % tuple(r) for r in a.tolist())
True
>>> as_logged(np.array([4.072486226123, 1 / 3])).tolist()
[4.072486226, 0.3333333333]
"""
from __future__ import annotations

import sys

import numpy as np

__all__ = ["format_rows", "as_logged", "compiled", "FORMAT"]

#: The format of one number in a run log.
FORMAT = "%.10g"

# what classify (below) finds of a number: its text reads back by one rounding; it needs
# Python to read back (a magnitude beyond 1e-13 .. 1e31); zero; Python formats it
_EXACT, _SCALED, _ZERO, _PYTHON = 0, 1, 2, 3
_MAX_CHARS = 24                     # "-1.234567891e-308," is 18
_POW10 = np.array([float(10 ** k) for k in range(23)])     # exact doubles, 1 .. 1e22


def _python_rows(a: np.ndarray) -> str:
    """The row-wise writer: ``%`` on every row (the reference, and the way without Numba)."""
    fmt = ",".join([FORMAT] * a.shape[1]) + "\n"
    return "".join(fmt % tuple(row) for row in a.tolist())


def _define_kernels():
    """Compile (or load from the cache) the three loops; None without Numba."""
    try:
        from .fast._jit import jit
    except ImportError:             # pragma: no cover - numba is a pinned dependency
        return None
    import math

    pow10 = _POW10

    @jit
    def classify(x, M, X, kind):
        """Mantissa, exponent and kind of every number (module docstring, step 1)."""
        for i in range(x.size):
            v = x[i]
            if v != v or v == np.inf or v == -np.inf:
                kind[i] = _PYTHON
                continue
            a = abs(v)
            if a == 0.0:
                kind[i] = _ZERO
                continue
            e = int(np.floor(np.log10(a)))
            for _ in range(3):          # log10 may be one off next to a power of ten
                y = a
                k = 9 - e
                while k > 22:
                    y *= 1e22
                    k -= 22
                while k < -22:
                    y /= 1e22
                    k += 22
                y = y * pow10[k] if k >= 0 else y / pow10[-k]
                if y >= 1e10:
                    e += 1
                elif y < 1e9:
                    e -= 1
                else:
                    break
            m = np.rint(y)
            if abs(y - np.floor(y) - 0.5) <= 1e-3 or not 1e9 <= y < 1e10:
                kind[i] = _PYTHON       # a near-half: only exact arithmetic can round it
                continue
            if m >= 1e10:               # 9.9999999996 -> 10.00000000
                m = 1e9
                e += 1
            M[i] = np.int64(m)
            X[i] = e
            kind[i] = _EXACT if -13 <= e <= 31 else _SCALED

    @jit
    def write(x, M, X, kind, cols, texts, starts, out):
        """The CSV characters into ``out``; returns how many (step 3)."""
        d = np.empty(10, np.uint8)
        pos = 0
        t = 0
        for i in range(x.size):
            c = kind[i]
            if c == _PYTHON:
                for j in range(starts[t], starts[t + 1]):
                    out[pos] = texts[j]
                    pos += 1
                t += 1
            elif c == _ZERO:
                if math.copysign(1.0, x[i]) < 0:
                    out[pos] = 45       # -
                    pos += 1
                out[pos] = 48           # 0
                pos += 1
            else:
                if x[i] < 0:
                    out[pos] = 45
                    pos += 1
                m = M[i]
                for j in range(9, -1, -1):
                    d[j] = 48 + m % 10
                    m //= 10
                nd = 10
                while nd > 1 and d[nd - 1] == 48:
                    nd -= 1
                e = X[i]
                if 0 <= e < 10:         # 12.5: e + 1 digits before the point
                    for j in range(e + 1):
                        out[pos] = d[j]
                        pos += 1
                    if nd > e + 1:
                        out[pos] = 46   # .
                        pos += 1
                        for j in range(e + 1, nd):
                            out[pos] = d[j]
                            pos += 1
                elif -4 <= e < 0:       # 0.00125
                    out[pos] = 48
                    out[pos + 1] = 46
                    pos += 2
                    for j in range(-e - 1):
                        out[pos] = 48
                        pos += 1
                    for j in range(nd):
                        out[pos] = d[j]
                        pos += 1
                else:                   # 1.25e-05, 1e+10
                    out[pos] = d[0]
                    pos += 1
                    if nd > 1:
                        out[pos] = 46
                        pos += 1
                        for j in range(1, nd):
                            out[pos] = d[j]
                            pos += 1
                    out[pos] = 101      # e
                    out[pos + 1] = 45 if e < 0 else 43
                    pos += 2
                    ae = -e if e < 0 else e
                    if ae >= 100:
                        out[pos] = 48 + ae // 100
                        pos += 1
                    out[pos] = 48 + (ae // 10) % 10
                    out[pos + 1] = 48 + ae % 10
                    pos += 2
            out[pos] = 10 if (i + 1) % cols == 0 else 44    # newline or comma
            pos += 1
        return pos

    @jit
    def read_back(x, M, X, kind, out):
        """``float`` of each number's text where one rounding gives it exactly."""
        for i in range(x.size):
            c = kind[i]
            if c == _EXACT:
                k = 9 - X[i]
                v = M[i] / pow10[k] if k >= 0 else M[i] * pow10[-k]
                out[i] = -v if x[i] < 0 else v
            elif c == _ZERO:
                out[i] = x[i]

    return classify, write, read_back


_KERNELS: list = []


def _kernels():
    """The compiled loops, or None while Numba is not loaded (or not installed)."""
    if not _KERNELS:
        if "numba" not in sys.modules:
            return None
        _KERNELS.append(_define_kernels())
    return _KERNELS[0]


def compiled() -> bool:
    """True when :func:`format_rows` and :func:`as_logged` run compiled (Numba is loaded)."""
    return _kernels() is not None


def _classified(x: np.ndarray, kernels):
    M = np.zeros(x.size, np.int64)
    X = np.zeros(x.size, np.int64)
    kind = np.empty(x.size, np.int8)
    kernels[0](x, M, X, kind)
    return M, X, kind


def format_rows(block) -> str:
    """The CSV text of ``block`` (rows x columns) as a run log writes it.

    Equal, character for character, to ``"".join(",".join(["%.10g"] * m) % tuple(row) +
    "\\n" for row in block)``: every row ends in a newline.
    """
    a = np.ascontiguousarray(block, dtype=float)
    if a.ndim != 2:
        raise ValueError(f"format_rows: expected rows x columns, got shape {a.shape}")
    kernels = _kernels()
    if kernels is None or a.shape[1] == 0:
        return _python_rows(a)
    x = a.ravel()
    M, X, kind = _classified(x, kernels)
    rest = x[kind == _PYTHON].tolist()
    texts = [(FORMAT % v).encode("ascii") for v in rest]
    starts = np.zeros(len(texts) + 1, np.int64)
    np.cumsum([len(s) for s in texts], out=starts[1:])
    out = np.empty(x.size * _MAX_CHARS, np.uint8)
    n = kernels[1](x, M, X, kind, a.shape[1], np.frombuffer(b"".join(texts) or b" ", np.uint8),
                   starts, out)
    return out[:n].tobytes().decode("ascii")


def as_logged(values) -> np.ndarray:
    """``values`` as a reader of their log gets them back: ``float("%.10g" % v)`` each.

    >>> as_logged([0.1 + 0.2, 2 / 3, -1e-20]).tolist()
    [0.3, 0.6666666667, -1e-20]
    """
    x = np.array(values, dtype=float)
    shape, x = x.shape, x.ravel()
    kernels = _kernels()
    out = np.empty_like(x)
    if kernels is None:
        left = np.arange(x.size)
    else:
        M, X, kind = _classified(x, kernels)
        kernels[2](x, M, X, kind, out)
        left = np.flatnonzero((kind == _SCALED) | (kind == _PYTHON))
    for i in left.tolist():
        out[i] = float(FORMAT % x[i])
    return out.reshape(shape)
