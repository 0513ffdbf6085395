"""The result of a configuration-flatness analysis: data, summary text and LaTeX."""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import sympy as sp

from .connection import christoffel_first_kind, solve_metric
from .rank import RankResult
from .regularity import RegularityResult
from .trigpoly import RationalPoint, TrigAlgebra

__all__ = ["FlatnessReport", "ProvingMinor"]


@dataclass
class ProvingMinor:
    """An n x n minor of V = [ζ, ∇_{∂1}ζ, ...] that is not identically zero.

    Attributes
    ----------
    columns : tuple of str
        Labels of the columns of V in the minor.
    value : Rational
        Exact value of det[V columns] at ``point``.
    point : RationalPoint
    """

    columns: tuple
    indices: tuple
    value: sp.Rational
    point: RationalPoint
    _report: "FlatnessReport" = field(repr=False, default=None)

    @classmethod
    def from_rank(cls, rep: "FlatnessReport") -> "ProvingMinor":
        r = rep.rank_result
        A = rep.algebra
        detD = sp.Matrix(rep.D).applyfunc(A.to_poly).applyfunc(
            lambda e: A.evaluate(e, r.point)).det()
        # det V[cols] = det (D V)[cols] / det D; D is regular at points where the lowered
        # minor is nonzero and D is finite, so det D = 0 cannot occur here.
        return cls(tuple(rep.labels[j] for j in r.cols), tuple(r.cols), r.minor_value / detD,
                   r.point, rep)

    def expression(self) -> sp.Expr:
        """det of the chosen columns of V as a simplified symbolic expression.

        Computed on demand: cheap for a constant metric, very slow for the full D(q) with
        all inertia parameters symbolic (there ``value`` at the rational point is the proof).
        """
        rep, A = self._report, self._report.algebra
        Vp = rep.V_lowered.applyfunc(A.to_poly)
        num = Vp.extract(list(range(rep.n)), list(self.indices)).det(method="berkowitz")
        den = sp.Matrix(rep.D).applyfunc(A.to_poly).det(method="berkowitz")
        return A.from_poly(A.simplify_poly(num / den))

    def __str__(self) -> str:
        return (f"det[{', '.join(self.columns)}] = {self.value} != 0 at {self.point}")


@dataclass
class FlatnessReport:
    """Configuration-flatness analysis result (see :func:`heli_lib.flatness.analyze`).

    Attributes
    ----------
    rank : int
        Generic rank of V (17); ``rank_result`` holds the proofs of both bounds.
    configuration_flat : bool or None
        False when rank V = n; True when rank V = n - 1, outputs were found and (19) holds;
        None when undecided (see ``notes``).
    annihilator : Matrix
        ζ, spanning the annihilator of P, normalized so that one component is 1.
    eta : Matrix or None
        η with ⟨η, V⟩ = 0 in the metric D (rank n - 1 only).
    flat_outputs : Matrix or None
        Configuration flat outputs y, with ker Ty = span{η}.
    complement : Symbol or None
        The coordinate z completing y to a chart.
    regularity : RegularityResult or None
        The check of (19).
    minor : ProvingMinor or None
        The nonzero n x n minor when rank V = n.
    V_lowered : Matrix
        The columns D ζ, D ∇_{∂i} ζ (no inverse of D is formed).
    """

    q: tuple
    D: sp.Matrix
    P: sp.Matrix
    U: object
    annihilator: sp.Matrix
    V_lowered: sp.Matrix
    labels: list
    rank_result: RankResult
    algebra: TrigAlgebra
    notes: list = field(default_factory=list)
    configuration_flat: bool | None = None
    eta: sp.Matrix | None = None
    flat_outputs: sp.Matrix | None = None
    complement: sp.Symbol | None = None
    regularity: RegularityResult | None = None
    minor: ProvingMinor | None = None

    @property
    def n(self) -> int:
        return len(self.q)

    @property
    def rank(self) -> int:
        return self.rank_result.rank

    @cached_property
    def V(self) -> sp.Matrix:
        """Columns ζ, ∇_{∂1}ζ, ..., ∇_{∂n}ζ as vector fields (solves with D; on demand).

        Symbolic D⁻¹ is cheap for a constant metric but very large for a full D(q) with all
        inertia parameters as symbols (minutes); use :meth:`V_at` there.
        """
        return solve_metric(self.D, self.V_lowered, self.q)

    def V_at(self, values: dict) -> np.ndarray:
        """V at one point, as floats: ``values`` maps every coordinate and parameter.

        Examples
        --------
        >>> x, th = sp.symbols("x theta")
        >>> from heli_lib.flatness import analyze
        >>> rep = analyze(sp.Matrix([[2, sp.cos(th)], [sp.cos(th), 1]]), sp.Matrix([[1, 0]]),
        ...               [x, th])
        >>> rep.V_at({x: 0.0, th: sp.pi / 2}).round(6)   # ∇_{∂θ}ζ = D⁻¹(-sin θ, 0)
        array([[ 0. ,  0. , -0.5],
               [ 1. ,  0. ,  0. ]])
        """
        D = np.array(sp.Matrix(self.D).xreplace(values).evalf(), dtype=float)
        Vl = np.array(self.V_lowered.xreplace(values).evalf(), dtype=float)
        return np.linalg.solve(D, Vl)

    # -- presentation ---------------------------------------------------------------
    def verdict(self) -> str:
        if self.configuration_flat is True:
            return "configuration flat"
        if self.configuration_flat is False:
            return "not configuration flat"
        return "undecided"

    def __str__(self) -> str:
        r = self.rank_result
        lines = [f"Configuration flatness (Rathinam & Murray 1998), n = {self.n}, "
                 f"coordinates {', '.join(map(str, self.q))}",
                 f"  annihilator zeta = {list(self.annihilator)}",
                 f"  rank V = {self.rank}",
                 f"    lower bound: {r.lower_proof}",
                 f"    upper bound: {r.upper_proof}"]
        if self.minor is not None:
            lines.append(f"  proving minor of V: {self.minor}")
        if self.eta is not None:
            lines.append(f"  eta = {list(self.eta)}  (<eta, V> = 0 in the metric D)")
        if self.flat_outputs is not None:
            lines.append(f"  flat outputs y = {list(self.flat_outputs)}, "
                         f"completed by z = {self.complement}")
        if self.regularity is not None:
            lines.append(f"  regularity (19): {'holds' if self.regularity.holds else 'fails'}"
                         f" - {self.regularity.proof}")
            if self.regularity.derivative is not None:
                lines.append(f"    L_eta({self.regularity.witness}) = "
                             f"{self.regularity.derivative}")
        lines.append(f"  result: {self.verdict()}")
        lines += [f"  note: {nt}" for nt in self.notes]
        return "\n".join(lines)

    @cached_property
    def christoffel(self) -> list:
        """Christoffel symbols of the first kind of D, ``[k][i][j] = Γ_kij``."""
        return christoffel_first_kind(self.D, self.q)

    def latex(self, minor_expression: bool = False) -> str:
        """LaTeX (amsmath ``align*``) summary for the book.

        ``minor_expression=True`` also prints the proving minor of V as a formula (computed
        on demand; cheap for a constant metric, slow for a large symbolic one).
        """
        L = sp.latex
        q = self.q
        out = [r"\begin{align*}", f"\\zeta &= {_field_tex(self.annihilator, q)}, \\\\",
               f"\\operatorname{{rank}} V &= {self.rank} \\quad (n = {self.n})"]
        if self.minor is not None:
            out[-1] += r", \\"
            det = f"\\det[{', '.join(_label_tex(c) for c in self.minor.columns)}]"
            if minor_expression:
                out.append(f"{det} &= {L(self.minor.expression())} \\ne 0")
            else:
                out.append(f"{det} &\\ne 0 \\quad\\text{{(value {L(self.minor.value)} at a "
                           "rational point)}")
        if self.eta is not None:
            out[-1] += r", \\"
            out.append(f"\\eta &= {_field_tex(self.eta, q)}")
        if self.flat_outputs is not None:
            out[-1] += r", \\"
            out.append("y &= \\left(" + ", ".join(L(y) for y in self.flat_outputs)
                       + "\\right)")
        if self.regularity is not None and self.regularity.derivative is not None:
            out[-1] += r", \\"
            out.append(f"L_\\eta\\left({L(self.regularity.ratio)}\\right) &= "
                       f"{L(self.regularity.derivative)} \\ne 0")
        out.append(r"\end{align*}")
        return "\n".join(out)


def _field_tex(components, q) -> str:
    """c1 ∂_{q1} + ... with unit coefficients dropped."""
    terms = []
    for c, qi in zip(components, q):
        d = f"\\partial_{{{sp.latex(qi)}}}"
        if c == 0:
            continue
        if c == 1:
            terms.append(("+", d))
        elif c == -1:
            terms.append(("-", d))
        elif sp.sympify(c).could_extract_minus_sign():
            terms.append(("-", f"\\left({sp.latex(-c)}\\right){d}"))
        else:
            terms.append(("+", f"\\left({sp.latex(c)}\\right){d}"))
    if not terms:
        return "0"
    text = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    return text + "".join(f" {sgn} {t}" for sgn, t in terms[1:])


def _label_tex(label: str) -> str:
    if label == "zeta":
        return r"\zeta"
    qi = label[len("nabla_(d/d"):-len(") zeta")]
    return f"\\nabla_{{\\partial_{{{sp.latex(sp.Symbol(qi))}}}}}\\zeta"
