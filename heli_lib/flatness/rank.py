"""Proven generic rank of a matrix of trigonometric-rational functions.

The generic rank r is bracketed by two separate proofs:

* lower bound: an r x r minor is nonzero at a random rational point, computed in exact
  rational arithmetic (angles on the rational circle, see :mod:`.trigpoly`);
* upper bound: either r is the smaller matrix dimension, or every (r+1) x (r+1) minor that
  borders the nonzero r x r minor vanishes identically, decided by reducing its numerator
  modulo sin² + cos² - 1. (If an r x r minor is generically nonzero and all its bordering
  minors vanish, the rank is r wherever that minor is nonzero: the bordering-minor theorem.)
"""
from __future__ import annotations

import itertools
import random
from dataclasses import dataclass, field
from typing import Sequence

import sympy as sp
from sympy.polys.matrices import DomainMatrix

from .errors import FlatnessError
from .trigpoly import RationalPoint, TrigAlgebra

__all__ = ["RankResult", "generic_rank", "exact_rank_at", "nonzero_minor_at"]


@dataclass
class RankResult:
    """Generic rank with the proof of each bound.

    Attributes
    ----------
    rank : int
        The generic rank.
    rows, cols : tuple of int
        Rows and columns of a minor of size ``rank`` that is not identically zero.
    minor_value : Rational
        Its exact value at ``point``.
    point : RationalPoint
        The random rational point of the lower-bound proof.
    lower_proof, upper_proof : str
        How each bound was proven, in words.
    vanishing_minors : int
        Number of (rank+1)-minors shown to vanish identically (0 if none were needed).
    """

    rank: int
    rows: tuple
    cols: tuple
    minor_value: sp.Rational
    point: RationalPoint
    lower_proof: str
    upper_proof: str
    vanishing_minors: int = 0
    notes: list = field(default_factory=list)

    def __str__(self) -> str:
        return (f"generic rank {self.rank}\n  lower bound: {self.lower_proof}\n"
                f"  upper bound: {self.upper_proof}")


def exact_rank_at(M_values: sp.Matrix) -> int:
    """Exact rank of a rational matrix (DomainMatrix over QQ).

    >>> exact_rank_at(sp.Matrix([[1, 2], [sp.Rational(1, 2), 1]]))
    1
    """
    if 0 in M_values.shape:
        return 0
    return DomainMatrix.from_Matrix(M_values).convert_to(sp.QQ).rank()


def nonzero_minor_at(M_values: sp.Matrix) -> tuple[tuple, tuple]:
    """Rows and columns of a nonzero maximal minor, preferring the first columns.

    >>> nonzero_minor_at(sp.Matrix([[0, 1, 1], [0, 2, 3]]))
    ((0, 1), (1, 2))
    """
    dm = DomainMatrix.from_Matrix(M_values).convert_to(sp.QQ)
    _, cols = dm.rref()
    sub = DomainMatrix.from_Matrix(M_values[:, list(cols)].T).convert_to(sp.QQ)
    _, rows = sub.rref()
    return tuple(rows), tuple(cols)


def _evaluate_matrix(A: TrigAlgebra, Mp: sp.Matrix, point: RationalPoint) -> sp.Matrix:
    return Mp.applyfunc(lambda e: A.evaluate(e, point))


def _sample(A, Mp, rng, tries=20, extra=()):
    """A random rational point away from poles, with the matrix values there."""
    syms = set().union(*[sp.sympify(e).free_symbols for e in Mp]) if len(Mp) else set()
    syms |= set(extra)
    for _ in range(tries):
        pt = A.random_point(syms, rng)
        try:
            return pt, _evaluate_matrix(A, Mp, pt)
        except ZeroDivisionError:
            continue
    raise FlatnessError("could not find a rational point where all entries are finite")


def generic_rank(M, symbols: Sequence[sp.Symbol], *, seed: int = 0, points: int = 3,
                 algebra: TrigAlgebra | None = None, poly_form: bool = False,
                 extra_symbols=(), bordering: bool = True, _retry: int = 0) -> RankResult:
    """Generic rank of ``M`` over the functions of ``symbols`` and all other parameters.

    Parameters
    ----------
    M : sympy Matrix
        Entries rational in the parameters, in ``symbols`` and in sin/cos of ``symbols``.
    symbols : sequence of Symbol
        Coordinates (angles may appear in sin, cos, tan).
    seed : int
        Seed of the private random generator that picks the rational points.
    extra_symbols : iterable of Symbol
        Symbols (poly form) that get values at the points although ``M`` may not contain
        them (so that related quantities can be evaluated at the same point).
    bordering : bool
        Upper bound from the minors bordering the nonzero one (default, enough by the
        bordering-minor theorem) or, if False, from all (r+1)-minors.
    points : int
        Number of random points tried for the lower bound (the maximal rank is kept).
    algebra, poly_form
        For internal reuse: a shared :class:`TrigAlgebra`, and whether ``M`` is already
        in its polynomial form.

    Returns
    -------
    RankResult
        The rank with both proofs.

    Examples
    --------
    >>> import sympy as sp
    >>> x, a = sp.symbols("x a")
    >>> M = sp.Matrix([[sp.sin(x), sp.cos(x)], [a*sp.sin(x)**3, a*sp.sin(x)**2*sp.cos(x)]])
    >>> r = generic_rank(M, [x])
    >>> r.rank
    1
    >>> print(r.upper_proof)
    all 1 bordering 2x2 minors vanish identically (numerators reduced modulo sin^2+cos^2-1)
    >>> generic_rank(sp.Matrix([[sp.sin(x), 1], [1, sp.sin(x)]]), [x]).rank
    2
    """
    A = algebra or TrigAlgebra(symbols)
    M = sp.Matrix(M)
    Mp = M if poly_form else M.applyfunc(A.to_poly)
    m, k = Mp.shape
    rng = random.Random(seed)
    best = None
    for _ in range(max(1, points)):
        pt, vals = _sample(A, Mp, rng, extra=extra_symbols)
        r = exact_rank_at(vals)
        if best is None or r > best[0]:
            best = (r, pt, vals)
        if r == min(m, k):
            break
    r, pt, vals = best
    if r == 0:
        rows, cols, value = (), (), sp.Integer(1)
        lower = "trivial (rank >= 0)"
    else:
        rows, cols = nonzero_minor_at(vals)
        value = vals.extract(list(rows), list(cols)).det()
        lower = (f"the {r}x{r} minor (rows {list(rows)}, columns {list(cols)}) equals {value} "
                 f"at the rational point {pt} (exact arithmetic)")
    if r == min(m, k):
        upper = f"rank cannot exceed min({m}, {k}) = {r}"
        return RankResult(r, rows, cols, value, pt, lower, upper)
    # Upper bound: every minor bordering (rows, cols) by one more row and column vanishes
    # (or, with bordering=False, literally every (r+1)-minor).
    if bordering:
        pairs = [(sorted(rows + (i,)), sorted(cols + (j,)))
                 for i in range(m) if i not in rows for j in range(k) if j not in cols]
    else:
        pairs = [(list(rr), list(cc)) for rr in itertools.combinations(range(m), r + 1)
                 for cc in itertools.combinations(range(k), r + 1)]
    count = 0
    for rr, cc in pairs:
        det = Mp.extract(rr, cc).det(method="berkowitz")
        if not A.is_zero_poly(det):
            # Unlucky points (probability ~0): this minor is a nonzero function, so the
            # rank is larger than seen; try fresh points rather than guess.
            if _retry >= 3:
                raise FlatnessError(
                    f"minor rows {rr}, columns {cc} is nonzero symbolically but vanished "
                    "at every random point tried")
            return generic_rank(Mp, symbols, seed=seed + 1000, points=points + 3,
                                algebra=A, poly_form=True, extra_symbols=extra_symbols,
                                bordering=bordering, _retry=_retry + 1)
        count += 1
    kind = "bordering " if bordering else ""
    upper = (f"all {count} {kind}{r+1}x{r+1} minors vanish identically "
             "(numerators reduced modulo sin^2+cos^2-1)")
    return RankResult(r, rows, cols, value, pt, lower, upper, count)
