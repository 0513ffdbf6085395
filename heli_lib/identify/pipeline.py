"""From logs to an identified parameter file: check, fit, refine, validate, write.

Everything that can fail (the logs' checks, the rank of the regressor, the validation) runs
before anything is written; :meth:`FitResult.write` then writes the report and the file.

When the logs include a bootstrap's (:mod:`heli_lib.identify.bootstrap`), the rest-angle
offset δ is fitted to it first (:func:`~heli_lib.identify.rest_offset.rest_offset_fit`):
every log's elevation is shifted by it (q2 + δ, the true angle) before the fit, so the
identified a1, a2 are in true angles, and the result says how to correct the rig file's
rest angle (:func:`~heli_lib.identify.rest_offset.corrected_config`) so that the controller
measures true angles too.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .data import IdentificationError, load_logs, prepare
from .fit import Estimate, identified_parameters, linear_fit

__all__ = ["fit_logs", "FitResult", "rest_offset_of", "shift_elevation"]


@dataclass
class FitResult:
    """The estimates, the chosen one, the validations and the parameters to write."""

    start: object
    linear: Estimate
    refined: Estimate | None
    chosen: Estimate
    params: object
    validations: dict = field(default_factory=dict)
    holdout: str | None = None
    fitted: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    rest_offset: object = None          # RestOffset fitted to the bootstrap log, if any

    def rest_offset_line(self) -> str | None:
        """What to put in the rig file, or None without a bootstrap log."""
        ro = self.rest_offset
        if ro is None:
            return None
        return (f"rest angle: the elevation reads {math.degrees(ro.value):+.2f} ± "
                f"{math.degrees(ro.std):.2f} deg off (true rest minus the rig file's); add it "
                "to the rig file's [encoders.elevation] offset (heli_lib.identify.bootstrap."
                "corrected_config); [lumped] a1, a2 are in the true angles")

    def summary(self) -> list[str]:
        out = [f"fitted {', '.join(self.fitted)}; held out {self.holdout or 'nothing'}; "
               f"using the {self.chosen.method} estimate"]
        for name in ("d11", "d22", "d33", "a1", "a2", "a3", "a4", "b1", "b2", "b3",
                     "c1", "c2", "c3"):
            out.append(f"  {name:4s} = {self.chosen.value(name): .6g} ± "
                       f"{self.chosen.std[name]:.2g}")
        for m, v in self.validations.items():
            out.append(f"validation ({m}): fit " + ", ".join(
                f"{a} {x:.1f} %" for a, x in zip(("travel", "elevation", "pitch"), v.fit_percent)))
        if self.rest_offset is not None:
            out.append(self.rest_offset_line())
        out.append("timings: " + ", ".join(f"{k} {v:.1f} s" for k, v in self.timings.items()))
        return out

    def write(self, out, report_dir=None) -> list[Path]:
        from ..params.writer import write_toml
        from .report import write_report

        files = []
        if report_dir is not None:
            est = {"linear": self.linear}
            if self.refined is not None:
                est["output-error"] = self.refined
            files += write_report(report_dir, est, self.linear.coords.phi(self.start),
                                  self.validations, self.notes)
        header = ["Identified by heli identify fit from " + ", ".join(self.fitted),
                  f"start file: {getattr(self.start, 'source', '')}",
                  f"estimate: {self.chosen.method}; [lumped] and [friction] are in the scale "
                  "of this file's K_f and lengths",
                  "the bodies are the start file's: the controller uses [lumped] as given"]
        for m, v in self.validations.items():
            header.append(f"validation on {self.holdout} ({m}): fit "
                          + ", ".join(f"{x:.1f} %" for x in v.fit_percent)
                          + " (travel, elevation, pitch)")
        if self.rest_offset is not None:
            ro = self.rest_offset
            header.append(f"rest_offset = {ro.value:.6g} rad +- {ro.std:.2g} "
                          f"({math.degrees(ro.value):+.3f} deg): the true rest elevation minus "
                          "the rig file's; add it to the rig file's elevation offset")
        for name, se in self.chosen.std.items():
            if name in self.linear.coords.names:
                header.append(f"  {name} = {self.chosen.value(name):.6g} +- {se:.2g}")
        write_toml(self.params, out, header="\n".join(header))
        return files + [Path(out)]


def rest_offset_of(logs, start):
    """The rest-angle offset fitted to the bootstrap log among ``logs`` (a
    :class:`~heli_lib.identify.rest_offset.RestOffset`), or None if there is none.

    Two passes: δ from the bootstrap log alone, then a linear fit of all ``logs`` shifted by
    it gives the pitch row's inertial couplings (:data:`~heli_lib.identify.rest_offset.
    PITCH_COUPLINGS`, which the other experiments excite and which hardly depend on δ),
    and δ is fitted again with them held (:func:`~heli_lib.identify.rest_offset.
    rest_offset_fit`).
    """
    from .rest_offset import rest_offset_fit

    boot = [lg for lg in logs if lg.meta.get("bootstrap_windows")]
    if not boot:
        return None
    try:
        first = rest_offset_fit(boot[0], start)
        if len(logs) < 2:
            return first
        couplings = linear_fit(prepare(shift_elevation(logs, first.value)), start)
        return rest_offset_fit(boot[0], start, couplings=couplings)
    except ValueError as exc:
        raise IdentificationError(f"rest-angle offset: {exc}") from None


def shift_elevation(logs, delta: float):
    """Copies of ``logs`` whose elevation (and its reference) reads ``delta`` more."""
    from .data import Log

    out = []
    for lg in logs:
        cols = dict(lg.columns)
        for k in ("q2", "q2_ref"):
            if k in cols:
                cols[k] = np.asarray(cols[k], float) + delta
        out.append(Log(lg.path, cols, lg.meta))
    return out


def fit_logs(paths, start, holdout: str | None = None, refine: bool = True,
             progress: bool = False, rest_offset: bool = True) -> FitResult:
    """Fit ``start``'s estimated coordinates to the logs ``paths`` (files or folders).

    ``rest_offset``: fit the rest-angle offset to the bootstrap log (if there is one) and
    shift every log's elevation by it first (module docstring).
    """
    from .report import validate

    times = {}
    t0 = time.perf_counter()
    logs = load_logs(paths)
    if holdout is None and len(logs) > 1:
        names = [lg.name for lg in logs]
        holdout = "validate" if "validate" in names else names[-1]
    held = [lg for lg in logs if lg.name == holdout]
    if holdout is not None and not held:
        raise IdentificationError(f"--holdout {holdout!r}: no such log among "
                                  f"{', '.join(lg.name for lg in logs)}")
    fit = [lg for lg in logs if lg.name != holdout]
    if not fit:
        raise IdentificationError("no log left to fit after holding one out")
    # the offset from the logs fitted (the held-out one is judged, never fitted), unless
    # the bootstrap's is the one held out
    boot_in_fit = any(lg.meta.get("bootstrap_windows") for lg in fit)
    ro = rest_offset_of(fit if boot_in_fit else logs, start) if rest_offset else None
    if ro is not None:
        fit, held = shift_elevation(fit, ro.value), shift_elevation(held, ro.value)
    data = prepare(fit)
    lin = linear_fit(data, start)
    times["linear"] = time.perf_counter() - t0
    # the plant's friction sticks: simulated as it does (the smooth tanh law, on stick-slip
    # data, traded the viscous for the Coulomb coefficients and drove some to zero)
    static_ratio = float(start.friction.static_ratio)
    notes = ["standard errors assume independent samples; the filtered samples are "
             "correlated, so the true uncertainty is larger (about 3x)"]
    refined = None
    if refine:
        from .output_error import output_error_fit

        t1 = time.perf_counter()
        refined = output_error_fit(fit, lin, progress=progress, static_ratio=static_ratio)
        times["output-error"] = time.perf_counter() - t1
    vals = {}
    if held:
        vals["linear"] = validate(held[0], lin, static_ratio)
        if refined is not None:
            vals["output-error"] = validate(held[0], refined, static_ratio)
    chosen = lin
    if refined is not None:
        # the refinement is kept only where a log it has not seen says it is better
        if not held:
            notes.append("no held-out log to judge the output-error refinement by: the "
                         "linear estimate is used")
        elif np.mean(vals["output-error"].fit_percent) > np.mean(vals["linear"].fit_percent):
            chosen = refined
        else:
            notes.append("the output-error refinement fitted the held-out log no better than "
                         "the linear estimate, which is used")
    for name in ("d11", "d22", "d33"):
        if not chosen.value(name) > 0:
            raise IdentificationError(f"the estimate of {name} = {chosen.value(name):.3g} is not "
                                      "positive: the logs do not determine it; nothing written")
    params = identified_parameters(chosen, start,
                                   source="identified from " + ", ".join(lg.name for lg in fit))
    return FitResult(start, lin, refined, chosen, params, vals, holdout,
                     [lg.name for lg in fit], times, notes, ro)
