"""``heli identify run`` and ``heli identify fit``: the rig's parameters from its own logs.

    heli identify run --rig sim|quanser [--config rig.toml] [--params P.toml]
                      [--plant-params TRUE.toml] [--plant-rest-offset DEG] [--speedup X]
                      [--seed N] --out-dir DIR [--only NAME,...] [--no-bootstrap]
                      [--no-handover] [--overwrite] [--yes] [--controller flatness|lqr]
    heli identify fit DIR_OR_LOGS... --out identified.toml [--params P.toml]
                      [--report DIR] [--holdout NAME] [--no-refine] [--overwrite]

``run`` flies the bootstrap (model-free take-off and hover at three elevations, which fits
the gravity and, later, the rest-angle offset) and then the identification experiments
(excite, travel, validate; balance on request; under three minutes of rig time in all),
each taken off and landed by the bootstrap's PID and handed over to the flatness controller
in the air (``--no-handover``: from the table), and writes one log per experiment. ``fit`` estimates the coefficients
the controller needs, the friction and their standard errors from the logs (linear least
squares, then output-error refinement), validates on the held-out log, and writes a
parameter file whose ``[lumped]`` section the controller uses as given. Exit status: 0 done,
1 an experiment or the fit failed (nothing written by ``fit``), 2 bad arguments.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("identify", help="identify the rig: fly experiments, fit its parameters",
                       description="Identify the rig's parameters from its own logs.")
    isub = p.add_subparsers(dest="identify_command", metavar="STEP")

    r = isub.add_parser("run", help="fly the identification experiments, one log each")
    r.add_argument("--rig", default="sim", choices=("sim", "quanser"),
                   help="sim: the simulated rig (default); quanser: the lab rig")
    r.add_argument("--config", default=None, metavar="rig.toml",
                   help="rig file (board, wiring, limits); required for --rig quanser")
    r.add_argument("--params", default=None, metavar="P.toml",
                   help="what the controller starts from (default: heli_lib's defaults)")
    r.add_argument("--plant-params", default=None, metavar="TRUE.toml",
                   help="sim rig only: the simulated plant's own parameter file")
    r.add_argument("--plant-rest-offset", type=float, default=0.0, metavar="DEG",
                   help="sim rig only: the simulated table lies DEG below the rig file's "
                        "rest angle (the encoders read the elevation off by it)")
    r.add_argument("--no-bootstrap", action="store_true",
                   help="fly the experiments on the start file without the bootstrap")
    r.add_argument("--no-handover", action="store_true",
                   help="the flatness controller takes off from the table itself (default: "
                        "the bootstrap's PID takes off and lands, and hands over in the air)")
    r.add_argument("--speedup", type=float, default=math.inf, metavar="X",
                   help="sim rig only: X times real time (default inf: no waiting)")
    r.add_argument("--seed", type=int, default=0, help="sim rig only: encoder noise seed")
    r.add_argument("--out-dir", required=True, metavar="DIR", help="folder of the logs")
    r.add_argument("--only", default=None, metavar="NAME,...",
                   help="fly only these experiments (default: excite, travel, validate after "
                        "the bootstrap; all four without it)")
    r.add_argument("--overwrite", action="store_true", help="replace existing logs")
    r.add_argument("--yes", action="store_true", help="do not ask before the real motors spin")
    r.add_argument("--controller", default="flatness", choices=("flatness", "lqr"),
                   help="the controller that flies the experiments: flatness (default) or the "
                        "LQR with integral action")
    r.set_defaults(func=_run)

    f = isub.add_parser("fit", help="fit the parameters to the logs, validate, write a file")
    f.add_argument("logs", nargs="+", metavar="DIR_OR_LOGS", help="run logs or their folders")
    f.add_argument("--out", required=True, metavar="identified.toml",
                   help="parameter file to write")
    f.add_argument("--params", default=None, metavar="P.toml",
                   help="the start file: scale, lengths and held values (default: defaults)")
    f.add_argument("--report", default=None, metavar="DIR",
                   help="write the Markdown report and the residual plots into DIR")
    f.add_argument("--holdout", default=None, metavar="NAME",
                   help="log held out for validation (default: 'validate' if given, "
                        "else the last log)")
    f.add_argument("--no-refine", action="store_true",
                   help="linear least squares only (no output-error refinement)")
    f.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    f.set_defaults(func=_fit)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _err(msg: str) -> None:
    print(f"heli identify: {msg}", file=sys.stderr)


def _confirm(rig) -> bool:
    info = rig.info()
    if not sys.stdin or not sys.stdin.isatty():
        _err("refusing to start the real motors without confirmation: run in a terminal "
             "or pass --yes")
        return False
    try:
        return input(f"The motors of the helicopter on {info.get('board')} "
                     f"{info.get('identifier')!r} will spin for the identification "
                     "experiments (under 3 minutes). Keep clear of the propellers. "
                     "Type 'yes' to start: ").strip().lower() == "yes"
    except EOFError:
        return False


def _run(args) -> int:
    from ..identify.experiments import ExperimentError
    from ..identify.run import run_experiments
    from ..params import ParameterError, Parameters
    from ..rig import RigConfigError, RigError

    for given, opt in ((args.plant_params, "--plant-params"),
                       (args.plant_rest_offset, "--plant-rest-offset")):
        if given and args.rig != "sim":
            _err(f"run: {opt} is for --rig sim only: a real rig is its own plant")
            return 2
    if not (math.isfinite(args.plant_rest_offset) and abs(args.plant_rest_offset) <= 10.0):
        _err(f"run: --plant-rest-offset {args.plant_rest_offset}: must be within ±10 deg")
        return 2
    if not args.speedup > 0:
        _err(f"run: --speedup {args.speedup}: must be positive")
        return 2
    names = args.only.split(",") if args.only else None
    try:
        params = Parameters.from_toml(args.params) if args.params else Parameters.default()
        plant = Parameters.from_toml(args.plant_params) if args.plant_params else None
    except ParameterError as exc:
        _err(f"run: {exc}")
        return 2
    confirm = None if (args.yes or args.rig == "sim") else _confirm
    try:
        runs = run_experiments(args.out_dir, rig=args.rig, config=args.config, params=params,
                               plant_params=plant, speedup=args.speedup, names=names,
                               seed=args.seed, overwrite=args.overwrite, confirm=confirm,
                               controller=args.controller, bootstrap=not args.no_bootstrap,
                               handover=False if args.no_handover else None,
                               plant_rest_offset=math.radians(args.plant_rest_offset))
    except RigConfigError as exc:
        _err(f"run: {exc}")
        return 2
    except (ExperimentError, RigError, ValueError) as exc:
        _err(f"run: {exc}")
        return 1
    for r in runs:
        print(f"{r.name}: {r.result.status} after {r.result.t_end:.1f} s; wrote {r.path}")
    return 0


def _fit(args) -> int:
    from ..identify.data import IdentificationError
    from ..identify.pipeline import fit_logs
    from ..params import ParameterError, Parameters

    out = Path(args.out)
    if out.suffix.lower() != ".toml":
        _err(f"fit: --out {out}: expected a .toml file name")
        return 2
    if out.exists() and not args.overwrite:
        _err(f"fit: --out {out}: already exists; choose another --out or pass --overwrite")
        return 2
    try:
        start = Parameters.from_toml(args.params) if args.params else Parameters.default()
    except ParameterError as exc:
        _err(f"fit: {exc}")
        return 2
    try:
        result = fit_logs(args.logs, start, holdout=args.holdout, refine=not args.no_refine,
                          progress=True)
    except IdentificationError as exc:
        _err(f"fit: {exc}")
        return 1
    files = result.write(out, args.report)
    for line in result.summary():
        print(line)
    for f in files:
        print(f"wrote {f}")
    return 0
