"""``heli sim``: simulate one of the paper's manoeuvres, write the run log and its figure.

    heli sim --scenario travel|elevation [--plant full|simplified] [--duration S]
             [--noise COUNTS] [--seed N] [--params params.toml] [--plant-params TRUE.toml]
             [--compensate-friction] [--no-plot] [--engine auto|compiled|python]
             [--controller flatness|lqr] [--estimator observer|differentiator] --out run.csv

writes ``run.csv`` (the run-log columns plus ``q1_meas..q3_meas`` and the velocity
estimates), ``run.json`` (parameters, gains, trajectory, software version) and ``run.png``
(desired and simulated travel, elevation, pitch and voltages, like the paper's Figs. 3 and 4).
The three are replaced together when the run succeeded; a failed run leaves them as they
were and keeps its own log as ``run-failed.csv`` (sidecar marked failed, with the reason).
``--engine python`` runs the readable loop the book shows instead of the compiled one (both
give the same numbers to rounding).
Exit status: 0 done, 1 the simulation failed, 2 bad arguments, 130 interrupted.
"""
from __future__ import annotations

import gc
import math
import sys
from pathlib import Path

from .options import add_controller_options


def register(sub) -> None:
    p = sub.add_parser("sim", help="simulate a manoeuvre (full or simplified plant)",
                       description="Simulate the flatness controller on the full plant (stick-slip "
                                   "friction, encoder quantization, 1 ms zero-order hold) or on "
                                   "the simplified model (27); write the log and a figure.")
    p.add_argument("--scenario", required=True, choices=("travel", "elevation"),
                   help="travel: Fig. 3 (0 to 360 deg), elevation: Fig. 4 (15 deg up and back)")
    p.add_argument("--plant", default="full", choices=("full", "simplified"),
                   help="plant model (default: full)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated seconds, from 0.001 up to the manoeuvre's 70 s (default: "
                        "all of it)")
    p.add_argument("--out", required=True, metavar="run.csv", help="run log to write (CSV)")
    p.add_argument("--noise", type=float, default=0.0, metavar="COUNTS",
                   help="encoder noise, standard deviation in counts (default 0)")
    p.add_argument("--seed", type=int, default=0, help="seed of the encoder noise")
    p.add_argument("--params", default=None, metavar="params.toml",
                   help="model parameter file (default: heli_lib's default parameters)")
    p.add_argument("--plant-params", default=None, metavar="TRUE.toml",
                   help="the simulated plant's own parameter file; --params stays what the "
                        "controller believes (default: the plant is --params)")
    p.add_argument("--compensate-friction", action="store_true",
                   help="cancel the parameter file's viscous and Coulomb friction in the "
                        "controller's feed-forward (travel, elevation, pitch)")
    p.add_argument("--no-plot", action="store_true", help="do not draw the PNG")
    add_controller_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--engine", default="auto", choices=("auto", "compiled", "python"),
                   help="auto (default): the compiled loop; python: the readable loop the "
                        "book shows (same results, slower)")
    p.set_defaults(func=_run)


def _run(args) -> int:
    # Python's cycle collector off while the command runs: the run allocates a few hundred
    # thousand short-lived containers (log rows, figure artists), which reference counting
    # frees, and each collection it would trigger walks every object of NumPy, Numba and
    # Matplotlib too (about a tenth of a second in all; the peak memory is the same)
    enabled = gc.isenabled()
    gc.disable()
    try:
        return _simulate(args)
    finally:
        if enabled:
            gc.enable()


def _simulate(args) -> int:
    from .. import ParameterError, Parameters
    from ..outfiles import OutputError, failed_path, run_outputs
    from ..runlog import RunLogError
    from ..sim.scenarios import run_scenario

    out = Path(args.out)
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        print(f"heli sim: --duration {args.duration}: must be a positive number of seconds",
              file=sys.stderr)
        return 2
    if args.duration is not None:
        from ..control.reference import preset
        from ..sim.scenarios import SAMPLE_TIME

        longest, Ts = preset(args.scenario).duration, SAMPLE_TIME
        if not Ts <= args.duration <= longest:
            print(f"heli sim: --duration {args.duration:g}: must lie between one sample "
                  f"({Ts:g} s) and the {args.scenario} manoeuvre's {longest:g} s",
                  file=sys.stderr)
            return 2
    if args.noise < 0 or not math.isfinite(args.noise):
        print(f"heli sim: --noise {args.noise}: must be >= 0", file=sys.stderr)
        return 2
    try:
        run_outputs(out, figure=not args.no_plot).discard()  # can every output be written?
    except OutputError as exc:
        print(f"heli sim: {exc}", file=sys.stderr)
        return 2
    try:
        params = Parameters.from_toml(args.params) if args.params else Parameters.default()
        plant_params = Parameters.from_toml(args.plant_params) if args.plant_params else None
    except ParameterError as exc:
        print(f"heli sim: {exc}", file=sys.stderr)
        return 2
    if args.engine != "python":
        from ..fast._blas import preload_cython_blas

        preload_cython_blas()       # Numba's start-up without all of scipy.linalg
    before = _stamp(failed_path(out))
    try:
        res, files = run_scenario(args.scenario, out=out, plant=args.plant,
                                  duration=args.duration, plot=not args.no_plot,
                                  progress=not args.quiet, params=params,
                                  plant_params=plant_params,
                                  noise_counts=args.noise, seed=args.seed,
                                  friction_compensation=True if args.compensate_friction else None,
                                  engine=args.engine, controller=args.controller,
                                  estimator=args.estimator)
    except (ValueError, ArithmeticError, RunLogError, OSError) as exc:
        # e.g. an infeasible reference, a singular configuration, a full disk
        _failed(out, exc, before)
        return 1
    except KeyboardInterrupt:
        print(f"heli sim: interrupted; {out} left as it was, the partial log is "
              f"{failed_path(out)}", file=sys.stderr)
        return 130
    e_travel, e_elev = res.max_errors_deg()
    print(f"{args.scenario} on the {args.plant} plant ({args.controller} controller, "
          f"{args.estimator}), {res.t[-1] + res.meta['Ts']:.1f} s: "
          f"max tracking error travel {e_travel:.3f} deg, elevation {e_elev:.3f} deg")
    try:
        from ..sim.compare import hold_ripple

        r = hold_ripple(res)
        print(f"voltage ripple during holds (V minus its 51-sample mean): std {r['std']:.3f} V, "
              f"peak to peak {r['p2p']:.2f} V")
    except ValueError:      # no hold long enough (a short run inside a transition)
        pass
    for kind, path in files.items():
        print(f"wrote {path}")
    return 0


def _stamp(path: Path):
    return path.stat().st_mtime_ns if path.exists() else None


def _failed(out: Path, exc: BaseException, before) -> None:
    from ..outfiles import failed_path

    kept = failed_path(out)
    new = kept.exists() and _stamp(kept) != before
    where = (f"; {out} left as it was, the failed run's log is {kept}" if new
             else f"; nothing written to {out}")
    print(f"heli sim: simulation failed: {type(exc).__name__}: {exc}{where}", file=sys.stderr)
