"""Validation on a held-out log and the identification report (table, fit %, residual PNGs).

:func:`validate` simulates the identified model (the output-error simulator of
:mod:`heli_lib.identify.output_error`) on the held-out log's voltages in windows started
from its measured state, and gives the normalized fit per angle,

    fit = 100 (1 - ‖y - ŷ‖ / ‖y - ȳ‖) %,

with y the measured, ŷ the simulated angle over the window (ȳ its start value): 100 % is
perfect, 0 % no better than standing still.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .output_error import make_windows, simulate_windows

__all__ = ["Validation", "validate", "write_report", "estimate_table"]

ANGLES = ("travel q1", "elevation q2", "pitch q3")


@dataclass
class Validation:
    """Measured and simulated angles of the held-out windows; fit % per angle."""

    name: str
    measured: np.ndarray     # (checks, 3, S)
    simulated: np.ndarray
    start: np.ndarray        # (3, S)
    dt: float

    @property
    def fit_percent(self) -> np.ndarray:
        y, yh = self.measured, self.simulated
        y0 = self.start[None]
        num = np.sqrt(((y - yh) ** 2).sum(axis=(0, 2)))
        den = np.sqrt(((y - y0) ** 2).sum(axis=(0, 2)))
        return 100.0 * (1.0 - num / np.maximum(den, 1e-12))

    def plot(self, out_png):
        from matplotlib.figure import Figure

        from ..plots import finish_figure

        fig = Figure(figsize=(8, 7))
        axes = fig.subplots(3, 1, sharex=True)
        S = self.measured.shape[2]
        n = self.measured.shape[0]
        t = (np.arange(1, n + 1) * self.dt)
        for i, ax in enumerate(axes):
            for s in range(S):
                tt = t + s * (t[-1] + self.dt)
                ax.plot(tt, np.degrees(self.measured[:, i, s] - self.simulated[:, i, s]),
                        "C3", lw=0.8)
            ax.axhline(0.0, color="0.5", lw=0.5)
            ax.set_ylabel(f"{ANGLES[i]}\nmeasured - model (deg)", fontsize=8)
            ax.grid(alpha=0.3)
            ax.set_title(f"fit {self.fit_percent[i]:.1f} %", fontsize=8, loc="right")
        axes[-1].set_xlabel(f"time in the windows of {self.name!r}, laid end to end (s)")
        fig.suptitle(f"validation on the held-out log {self.name!r}: residuals")
        return finish_figure(fig, out_png)


def validate(log, estimate, static_ratio: float | None = None, **window_kw) -> Validation:
    """Simulate ``estimate`` on ``log`` (held out of the fit); ``static_ratio``: with the
    stick-slip friction of this breakaway ratio, else the smooth one
    (:func:`~heli_lib.identify.output_error.simulate_windows`)."""
    w = make_windows([log], **window_kw)
    th = estimate.coords.theta(estimate.phi)
    S = w.q0.shape[1]
    sim = simulate_windows(w, np.repeat(th[:, None], S, axis=1), static_ratio=static_ratio)
    return Validation(log.name, w.q_meas, sim, w.q0, w.h * w.every)


def estimate_table(estimate, start_phi: dict, true_phi: dict | None = None) -> list[dict]:
    """Rows: name, estimate, standard error, start value (and true value if known)."""
    rows = []
    for name, se in estimate.std.items():
        r = {"name": name, "estimate": estimate.value(name), "std_error": se,
             "start": start_phi[name]}
        if true_phi is not None:
            r["true"] = true_phi[name]
        rows.append(r)
    return rows


# the Markdown page that write_report writes (an output of ours, named once)
REPORT_NAME = "report.md"


def write_report(out_dir, estimates: dict, start_phi: dict, validations: dict,
                 notes: list[str] = ()) -> list[Path]:
    """Write the report into ``out_dir``: a Markdown page (:data:`REPORT_NAME`: tables and
    fit %) and one validation figure per method (``validation-<method>.png``)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    lines = ["# Identification report", ""]
    for method, est in estimates.items():
        lines += [f"## {method} estimate", "",
                  "| coordinate | estimate | std. error | start file | change |",
                  "|---|---:|---:|---:|---:|"]
        for r in estimate_table(est, start_phi):
            ch = (f"{100 * (r['estimate'] - r['start']) / abs(r['start']):+.1f} %"
                  if r["start"] else "")
            lines.append(f"| {r['name']} | {r['estimate']:.6g} | {r['std_error']:.2g} | "
                         f"{r['start']:.6g} | {ch} |")
        lines.append("")
    lines += ["## Validation on the held-out log", "",
              "| estimate | " + " | ".join(ANGLES) + " |", "|---|" + "---:|" * 3]
    for method, v in validations.items():
        lines.append(f"| {method} | " + " | ".join(f"{x:.1f} %" for x in v.fit_percent) + " |")
        png = out_dir / f"validation-{method}.png"
        v.plot(png)
        files.append(png)
    lines += [""] + [f"- {n}" for n in notes] + [""]
    md = out_dir / REPORT_NAME
    md.write_text("\n".join(lines))
    return [md] + files
