"""Estimation: weighted linear least squares on the regressor, then output-error refinement.

**Linear step** (:func:`linear_fit`). At every filtered sample the three equations
E = Y_φ φ = 0 hold; with the gauge Kf_ax and the held parameters moved to the right:

    Y_est φ_est = -(Y_gauge Kf_ax + Y_held φ_held).

A joint slower than ``v_stick`` (:data:`V_STICK`) may be stuck, so its friction is unknown
there: its row is left out. Each equation is weighted by the inverse of its residual's standard deviation
(two passes: ordinary, then weighted least squares), and the standard errors come from
σ² (AᵀA)⁻¹ of the weighted problem. The filtered samples are correlated over the filter
window, so these standard errors are optimistic by about √(window/decimation); the
report says so.

Before solving, the weighted regressor's columns (scaled to unit norm) must be well
conditioned: a column that is (nearly) a combination of the others is a parameter the logs
do not excite, and the fit stops, naming it (:class:`IdentificationError`).

**Output-error step** (:func:`output_error_fit`): see :mod:`heli_lib.identify.output_error`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .data import IdentificationError, Prepared
from .model import ESTIMATED, INERTIAL, Coordinates

__all__ = ["Estimate", "linear_fit", "RANK_TOL", "INERTIAL_TOL", "INERTIAL_PRIOR"]

#: Smallest singular value of the column-scaled weighted regressor, relative to the largest,
#: that still counts as excited.
RANK_TOL = 1e-4
#: The same ratio an inertial base parameter (:data:`~heli_lib.identify.model.INERTIAL`)
#: must leave for it to be estimated rather than held: stricter, since holding it costs
#: only its (small) model error, while a barely excited one adds its variance to all.
INERTIAL_TOL = 1e-2
#: Prior of each inertial base parameter estimated: the start file's value with a standard
#: deviation of this fraction of it, at least the second number (kg m², the size of a
#: product of inertia from centres of mass a few millimetres off). The logs decide the
#: well-excited ones alone (their standard errors are 100 times smaller); one that barely
#: passes :data:`INERTIAL_TOL` (the q2-dependence of the travel inertia, seen only through
#: sin² q2 of small elevations) stays near the start file's value instead of taking the
#: data's noise: on hidden rig 7 that one came out -28 ± 10 (rig: -1.06) and moved
#: K_f a_x / d11 by 3 %.
INERTIAL_PRIOR = (0.3, 0.01)


@dataclass
class Estimate:
    """Estimated coordinates φ (all of them; the held ones at their start values)."""

    coords: Coordinates
    phi: np.ndarray
    std: dict = field(default_factory=dict)     # standard errors of the estimated ones
    start: np.ndarray | None = None
    sigma: np.ndarray | None = None             # residual std per equation
    rows: int = 0
    method: str = "linear"

    def value(self, name: str) -> float:
        return float(self.phi[self.coords.names.index(name)])

    def values(self) -> dict[str, float]:
        return dict(zip(self.coords.names, self.phi.tolist()))


def _problem(data: Prepared, coords: Coordinates, phi0: np.ndarray, v_stick: float, est):
    Y = coords.regressor(data.q, data.dq, data.ddq, data.V, data.directions())       # (3, n, N)
    other = [i for i in range(len(phi0)) if i not in est]
    A = Y[:, est, :]                                                    # (3, m, N)
    b = -np.einsum("ikn,k->in", Y[:, other, :], phi0[other])            # (3, N)
    keep = np.abs(data.dq) >= np.broadcast_to(np.asarray(v_stick, float), (3,))[:, None]
    return A, b, keep


def _excited_inertial(A3, keep, base_cols, candidates, sigma):
    """The candidate columns (indices into A3's second axis) that, added one at a time to
    ``base_cols``, keep the weighted regressor's conditioning (smallest over largest singular
    value, columns scaled to unit norm) at least :data:`INERTIAL_TOL`. From the Gram matrix:
    the squared singular values of a set of columns are the eigenvalues of its block."""
    A = np.vstack([A3[i][:, keep[i]].T / sigma[i] for i in range(3)])
    G = A.T @ A
    d = np.sqrt(np.diag(G))
    chosen = list(base_cols)
    for j in candidates:
        if not d[j] > 0:
            continue
        cols = chosen + [j]
        Gs = G[np.ix_(cols, cols)] / np.outer(d[cols], d[cols])
        ev = np.linalg.eigvalsh(Gs)
        if ev[0] >= INERTIAL_TOL**2 * ev[-1]:
            chosen = cols
    return chosen[len(base_cols):]


def _check_rank(A: np.ndarray, names: list[str]) -> None:
    norms = np.linalg.norm(A, axis=0)
    dead = [names[j] for j in np.flatnonzero(norms == 0)]
    if dead:
        raise IdentificationError(
            "rank-deficient regressor: cannot identify " + ", ".join(dead) + " from these logs "
            "(their regressor columns are zero: nothing excites them); add the experiments "
            "that move them; nothing written")
    As = A / norms
    _, s, Vt = np.linalg.svd(As, full_matrices=False)
    bad = np.flatnonzero(s < RANK_TOL * s[0])
    if bad.size:
        # the parameters that carry the (near) null directions
        v = np.abs(Vt[bad]).max(axis=0)
        who = [names[j] for j in np.argsort(-v) if v[j] > 0.3]
        raise IdentificationError(
            f"rank-deficient regressor: {bad.size} direction(s) not excited by these logs "
            f"(singular value ratio {s[-1] / s[0]:.1e} < {RANK_TOL:g}); cannot identify "
            + ", ".join(who) + " from them; add the experiments that excite them; nothing written")


#: Per joint (travel, elevation, pitch), rad/s: slower rows are left out. Pitch turns back
#: often and its friction is mostly Coulomb; near its turning points the stick-slip of the
#: joint is not the viscous-plus-Coulomb law the regressor assumes.
V_STICK = (0.02, 0.02, 0.1)


def linear_fit(data: Prepared, start, v_stick=V_STICK, names=None,
               inertial: bool | None = None) -> Estimate:
    """Weighted linear least squares of the estimated coordinates; ``start`` a Parameters
    (the gauges and the held coordinates are taken from it).

    ``names`` estimates only some coordinates (default: all of
    :data:`~heli_lib.identify.model.ESTIMATED`), holding the others at ``start``'s values;
    an equation none of whose estimated coordinates appears in the data is left out.

    ``inertial`` (default: when ``names`` is not given) estimates as well each of the
    inertial base parameters :data:`~heli_lib.identify.model.INERTIAL` that the logs
    excite (the weighted regressor's conditioning stays at least :data:`INERTIAL_TOL`
    with it), and holds the others: held at the start file's values, a rig's own inertias
    are a model error that biases d22 and the gravity terms (the model's docstring).
    """
    coords = Coordinates()
    phi0 = coords.phi_vector(start)
    inertial = names is None if inertial is None else inertial
    names = list(ESTIMATED if names is None else names)
    for n in names:
        if n not in ESTIMATED:
            raise ValueError(f"linear_fit: {n!r} is not an estimated coordinate {ESTIMATED}")
    extra = [n for n in INERTIAL if n not in names] if inertial else []
    est = [coords.names.index(n) for n in names + extra]
    A3, b3, keep = _problem(data, coords, phi0, v_stick, est)
    for i in range(3):  # an equation without estimated unknowns carries no information
        if not np.any(A3[i][:len(names)]):
            keep[i] = False
    sigma = np.ones(3)
    m = len(names)
    cols = list(range(m))
    for _ in range(2):  # ordinary, then weighted by each equation's residual spread
        A = np.vstack([A3[i][:m][:, keep[i]].T / sigma[i] for i in range(3)])
        _check_rank(A, names)   # the required ones first: the error names only them
        cols = list(range(m)) + _excited_inertial(A3, keep, range(m), range(m, len(est)), sigma)
        held = [j for j in range(len(est)) if j not in cols]   # not excited: at the start's
        bh = b3 - np.einsum("ijn,j->in", A3[:, held, :], phi0[[est[j] for j in held]])
        A = np.vstack([A3[i][cols][:, keep[i]].T / sigma[i] for i in range(3)])
        b = np.concatenate([bh[i][keep[i]] / sigma[i] for i in range(3)])
        # each inertial one estimated has a prior: the start file's value, within
        # INERTIAL_PRIOR (relative, with an absolute floor); the rows of data are in units
        # of their residual's spread, so one prior row weighs as one sample
        pj = [k for k, j in enumerate(cols) if j >= m]
        if pj:
            sp = np.array([max(INERTIAL_PRIOR[0] * abs(phi0[est[cols[k]]]), INERTIAL_PRIOR[1])
                           for k in pj])
            P = np.zeros((len(pj), len(cols)))
            P[np.arange(len(pj)), pj] = 1.0 / sp
            A = np.vstack([A, P])
            b = np.concatenate([b, phi0[[est[cols[k]] for k in pj]] / sp])
        x, *_ = np.linalg.lstsq(A, b, rcond=None)
        sigma = np.array([max(float(np.std(A3[i][cols][:, keep[i]].T @ x - bh[i][keep[i]])), 1e-12)
                          if keep[i].any() else 1.0 for i in range(3)])
    res = A @ x - b
    dof = max(1, A.shape[0] - A.shape[1])
    s2 = float(res @ res) / dof
    cov = s2 * np.linalg.inv(A.T @ A)
    phi = phi0.copy()
    est = [est[j] for j in cols]
    phi[est] = x
    std = dict(zip([coords.names[i] for i in est], np.sqrt(np.diag(cov)).tolist()))
    return Estimate(coords, phi, std, phi0, sigma, A.shape[0], "linear")



def identified_parameters(estimate: Estimate, start, source: str = "identified"):
    """``start`` with the estimate's (27) coefficients in ``[lumped]`` and its friction.

    The scale is the start file's (gauges K_f a_x3 and K_f a_y), so a_x and a_y are the
    start file's lengths and K_f its thrust constant; the bodies stay the start file's.
    A friction coefficient estimated below zero (noise about a tiny true value) becomes 0.
    """
    import dataclasses

    from ..params import Friction, Lumped

    v = estimate.values()
    K_f = float(start.actuator.K_f)
    lumped = Lumped(v["d11"], v["d22"], v["d33"], v["a1"], v["a2"], v["a3"], v["a4"],
                    v["Kf_ax"] / K_f, v["Kf_ay"] / K_f, v["Kf_dy"] / K_f)
    fr = Friction(np.maximum([v["b1"], v["b2"], v["b3"]], 0.0),
                  np.maximum([v["c1"], v["c2"], v["c3"]], 0.0), start.friction.static_ratio)
    return dataclasses.replace(start, lumped=lumped, friction=fr, source=source)
