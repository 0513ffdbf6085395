"""The rest-angle offset: how far a rig's table lies from its rig file's rest elevation.

The encoders are zeroed on the table, so a rig file whose rest angle is off by δ reads every
elevation δ off. The elevation's gravity absorbs δ as a phase of a1 and a2; the pitch's
does not, and :func:`rest_offset_fit` finds δ from the bootstrap's pitch dither at several
elevations (:mod:`heli_lib.identify.bootstrap`). :func:`corrected_config` moves the rig
file's rest angle by it.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["RestOffset", "PITCH_COUPLINGS", "rest_offset_fit", "corrected_config"]


@dataclass(frozen=True)
class RestOffset:
    """The rest-angle offset δ (rad) fitted to a bootstrap log, with its standard error:
    the rig's true rest elevation minus its rig file's (the measured elevation is q2 - δ)."""

    value: float
    std: float
    samples: int

    def to_dict(self) -> dict:
        return {"rest_offset": self.value, "rest_offset_std": self.std, "samples": self.samples,
                "rest_offset_deg": math.degrees(self.value)}


#: The pitch row's inertial couplings: the pitch inertia and the products of inertia
#: through which the elevation's and the travel's accelerations reach the pitch equation
#: (coordinates of :mod:`heli_lib.identify.model`). :func:`rest_offset_fit` holds them at
#: the values its ``couplings`` give (a linear fit of all the logs, which excite them).
PITCH_COUPLINGS = ("d33", "I3xy - m3*x3*y3", "I3xz - m3*x3*z3")


def rest_offset_fit(log, start=None, max_offset_deg: float = 10.0, couplings=None) -> RestOffset:
    """δ from the pitch equation of (27) over a bootstrap log's dithered set points.

    The pitch's gravity is ``-cos q2 (a3 sin q3 - a4 cos q3)`` with q2 the true elevation,
    the angle of the pitch axis to the horizontal. Every other part of the pitch equation is
    free of q2 but for the inertial couplings (the inertia d33 and the thrust lever K_f a_y
    are the body's own), and a shift of the zero of q2 cannot be absorbed by anything in
    it: dithering the pitch at two elevations or more shows the stiffness
    a3 cos(q2_measured + δ) change with the elevation as the cosine of the true angle.
    For each δ the rest of the equation is linear (by least squares; the lever the start
    file's); δ minimizes the residual
    (:func:`scipy.optimize.minimize_scalar`). Its standard error is that of the
    linearized problem at the minimum.

    The signal is small: 0.1° of δ changes the stiffness at -20° by 0.06 % of itself.
    What else the pitch row holds must therefore be right, and the bootstrap's dither
    cannot tell it apart from δ: the products of inertia couple the elevation's dither
    (D32 q2'') and the travel's stick-slip (D31 q1'', which grows with sin q2) into the
    pitch row, and the pitch inertia d33 is all but the stiffness's partner at one
    frequency. Without ``couplings`` every term of the pitch row the log excites is
    fitted to the bootstrap log alone (samples with the pitch faster than 0.05 rad/s, the
    sign of the filtered rate for the Coulomb term): on 20 hidden rigs δ came out 0.18° off
    in the median, 0.66° at worst. ``couplings`` (an
    :class:`~heli_lib.identify.fit.Estimate`, or the coordinates φ as an array, in the start
    file's scale) gives :data:`PITCH_COUPLINGS` from a linear fit of all the logs, whose
    excitation determines them well; they hardly depend on δ, so a fit with a first δ
    serves (:func:`heli_lib.identify.pipeline.rest_offset_of`). Then a3, a4, b3, c3 are
    fitted with them held, the other inertial terms of the pitch row at the start file's,
    the Coulomb column the filtered direction of motion as in the linear step, on samples
    with the pitch faster than the linear step's :data:`~heli_lib.identify.fit.V_STICK`:
    δ came within 0.04° in the median, 0.48° at worst.

    ``log``: a path or a :class:`heli_lib.identify.data.Log` of a bootstrap run.
    """
    from scipy.optimize import minimize_scalar

    from ..params import Parameters
    from .data import Log, load_logs, prepare
    from .fit import V_STICK
    from .model import Coordinates

    lg = log if isinstance(log, Log) else load_logs([log])[0]
    windows = lg.meta.get("bootstrap_windows")
    if not windows:
        raise ValueError(f"{lg.path}: not a bootstrap log (its sidecar has no bootstrap_windows)")
    start = Parameters.default() if start is None else start
    d = prepare([lg])
    m = np.zeros(d.t.size, bool)
    for _, t0, t1 in windows:
        m |= (d.t >= t0) & (d.t < t1)
    # the pitch moving: its friction is Coulomb's
    m &= np.abs(d.dq[2]) > (V_STICK[2] if couplings is not None else 0.05)
    if m.sum() < 100:
        raise ValueError(f"{lg.path}: too few samples of a moving pitch in the set points")
    coords = Coordinates()
    phi0 = coords.phi_vector(start)
    if couplings is not None:
        src = np.asarray(getattr(couplings, "phi", couplings), float)
        for name in PITCH_COUPLINGS:
            i = coords.names.index(name)
            phi0[i] = src[i]
    q, dq, ddq, V = d.q[:, m], d.dq[:, m], d.ddq[:, m], d.V[:, m]
    if couplings is not None:
        free = [coords.names.index(k) for k in ("a3", "a4", "b3", "c3")]
        sgn = d.directions()[:, m]
    else:   # all the row's terms but the thrust levers that the log excites
        known = [coords.names.index(k) for k in ("Kf_ay", "Kf_dy")]
        sgn = np.sign(dq)
        Y0 = coords.regressor(q, dq, ddq, V, sgn)[2]
        free = [j for j in range(phi0.size) if j not in known and np.any(Y0[j])]
    held = [j for j in range(phi0.size) if j not in free]

    def design(delta):
        # the full model's pitch row: the couplings D13 q1'', D23 q2'' and the Coriolis
        # terms are there too, with their own q2-dependence
        qs = q + np.array([[0.0], [delta], [0.0]])
        Y = coords.regressor(qs, dq, ddq, V, sgn)[2]                # (n_phi, N)
        return Y[free].T, -(Y[held].T @ phi0[held])

    def rss(delta):
        A, rhs = design(delta)
        x, *_ = np.linalg.lstsq(A, rhs, rcond=None)
        r = A @ x - rhs
        return float(r @ r)

    lim = math.radians(max_offset_deg)
    res = minimize_scalar(rss, bounds=(-lim, lim), method="bounded",
                          options={"xatol": 1e-7})
    delta = float(res.x)
    A, rhs = design(delta)
    x, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    h = 1e-6
    Ap, bp = design(delta + h)
    Am, bm = design(delta - h)
    col = ((Ap - Am) @ x - (bp - bm)) / (2 * h)
    J = np.column_stack([A, col])
    r = A @ x - rhs
    s2 = float(r @ r) / max(1, r.size - J.shape[1])
    cov = s2 * np.linalg.pinv(J.T @ J)
    return RestOffset(delta, float(math.sqrt(cov[-1, -1])), int(m.sum()))


def corrected_config(config, rest_offset: float):
    """The rig file ``config`` with its elevation rest angle moved by ``rest_offset`` (rad,
    :func:`rest_offset_fit`): with it the encoders' angles are the true ones.

    >>> from heli_lib.rig.config import RigConfig
    >>> cfg = corrected_config(RigConfig.example(), math.radians(1.5))
    >>> round(math.degrees(cfg.rest_angles[1]), 3)
    29.0
    """
    enc = list(config.encoders)
    enc[1] = dataclasses.replace(enc[1], offset=enc[1].offset + float(rest_offset))
    return dataclasses.replace(config, encoders=tuple(enc) if isinstance(config.encoders, tuple)
                               else enc)
