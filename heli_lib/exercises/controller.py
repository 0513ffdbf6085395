"""Exercises of chapter 10, the tracking controller: gains, the elevation law, the u2 coefficient."""
from __future__ import annotations

import sympy as sp

from heli_lib.symbolic import controller as sc
from heli_lib.symbolic.jets import gain_symbols, integrator_symbols, reference_jets
from heli_lib.symbolic.simplified import coefficient_symbols, input_symbols

from ._common import model_symbols, q
from .compare import Mistake, Spec
from .registry import exercise

CH = "10_controller"

ELEVATION_POLES = (-2.5, -2.5, -2.5)
TRAVEL_POLES = (-1.0, -1.5, -2.0, -2.5, -3.0)


def symbols() -> list[sp.Symbol]:
    r1, r2 = reference_jets()
    k1, k2 = gain_symbols()
    return [*model_symbols(), *coefficient_symbols().values(), *input_symbols(), *r1, *r2,
            *k1, *k2, *integrator_symbols(), *sp.symbols("v2 u1d u1dd", real=True)]


def _gains():
    from heli_lib.control.controller import Gains

    return Gains.from_poles(travel=TRAVEL_POLES, elevation=ELEVATION_POLES)


@exercise("controller.elevation_gains", CH, "Gains of the elevation error system (28)", kind="numeric")
def _k2() -> Spec:
    import numpy as np

    k2 = np.array(_gains().k2)
    return Spec(k2, kind="numeric", rtol=1e-9, what="gain vector", mistakes=[
        Mistake("reversed", k2[::-1], "order (k20, k21, k22): k20 multiplies ∫e2, k22 multiplies e2'."),
        Mistake("poles sign", k2 * np.array([-1, 1, -1]),
                "the poles are at -2.5: expand (s + 2.5)³, not (s - 2.5)³."),
    ])


@exercise("controller.travel_gains", CH, "Gains of the travel error system (31)", kind="numeric")
def _k1() -> Spec:
    import numpy as np

    k1 = np.array(_gains().k1)
    return Spec(k1, kind="numeric", rtol=1e-9, what="gain vector", mistakes=[
        Mistake("reversed", k1[::-1], "order (k10, ..., k14): k10 multiplies ∫e1, k14 multiplies e1⁽³⁾."),
        Mistake("poles sign", k1 * np.array([-1, 1, -1, 1, -1]),
                "the poles are in the left half-plane: the polynomial is Π (s - p_i) with p_i < 0."),
    ])


@exercise("controller.thrust_law", CH, "The elevation law (29)")
def _u1() -> Spec:
    _, U1 = sc.elevation_law()
    c = coefficient_symbols()
    return Spec(U1, symbols=symbols(), what="thrust", mistakes=[
        Mistake("no a3", U1.subs(c["a3"], 0),
                "the potential keeps the term -a3 cos q2 cos q3: its derivative a3 sin q2 cos q3 belongs in u1."),
        Mistake("no cos q3", U1 * sp.cos(q()[2]),
                "the thrust acts on the elevation through a_x cos q3: divide by it."),
    ])


@exercise("controller.u2_coefficient", CH, "Where u2 enters the fourth travel derivative")
def _alpha() -> Spec:
    """The coefficient of u2 in the fourth travel derivative along the closed loop (ch. 10).

    u1 is the law (29), so its second derivative contains q3'' and with it u2; v2 is
    eliminated through (29) in favour of u1.
    """
    from heli_lib.symbolic import model as M

    u1, u2 = input_symbols()
    _, alpha = sc.travel_law()
    v2s = sc.elevation_symbols()[0]
    _, U1 = sc.elevation_law()
    v2_of_u1 = sp.solve(sp.Eq(U1, u1), v2s)[0]
    alpha = sp.factor(M.reduce(sp.expand(alpha.subs(v2s, v2_of_u1))))
    free_u1 = sp.factor(sc.travel_derivatives()[2].diff(u2))      # u1'' taken as a free signal
    c = coefficient_symbols()
    return Spec(alpha, symbols=symbols(), what="coefficient", mistakes=[
        Mistake("u1 free", free_u1,
                "u1 is not a free signal: it is the law (29), which depends on q3, so u1'' "
                "contains q3'' and with it u2. Substitute u1'' by the second total derivative "
                "of (29) before you take the coefficient."),
        Mistake("no d33", alpha * c["d33"],
                "u2 enters through q3'' = (... + a_y u2)/d33: keep the 1/d33."),
    ])
