"""The four configuration-flatness cases of the helicopter (Section 4 of the paper).

Only the metric D and the codistribution P come from the helicopter model; the analysis is
the generic :func:`heli_lib.flatness.analyze`. The cases combine

* the original thrust forces (20)-(22) or the modified forces (25), with
* the full inertia matrix D(q) (all inertia parameters symbols) or the simplified constant
  diagonal D = diag(d11, d22, d33) of the controller model (27).

Expected (and shown in the tests): rank V = 3 except for modified forces with diagonal D,
where rank V = 2, η = ∂3 and y = (q1, q2): flatness needs both the modification and the
simplified kinetic energy.

>>> rep = analyze_helicopter(modified=True, full_metric=False)
>>> rep.rank, list(rep.eta), list(rep.flat_outputs)
(2, [0, 0, 1], [q1, q2])
"""
from __future__ import annotations

import sympy as sp

from .analysis import analyze
from .report import FlatnessReport

__all__ = ["diagonal_metric", "analyze_helicopter", "CASES"]

#: (label, modified forces, full metric) of the four cases, in the order of the book.
CASES = (("original forces, diagonal D", False, False),
         ("original forces, full D(q)", False, True),
         ("modified forces (25), diagonal D", True, False),
         ("modified forces (25), full D(q)", True, True))


def diagonal_metric() -> sp.Matrix:
    """The simplified constant metric diag(d11, d22, d33) of the model (27).

    >>> diagonal_metric()
    Matrix([
    [d11,   0,   0],
    [  0, d22,   0],
    [  0,   0, d33]])
    """
    return sp.diag(*sp.symbols("d11 d22 d33", positive=True))


def analyze_helicopter(modified: bool, full_metric: bool, *, seed: int = 0) -> FlatnessReport:
    """Analyse one case; the potential energy of the full model is kept in every case."""
    from ..symbolic import model

    q, _ = model.coordinates()
    D = model.mass_matrix() if full_metric else diagonal_metric()
    return analyze(D, model.input_codistribution(modified), q, model.potential_energy(),
                   seed=seed)

