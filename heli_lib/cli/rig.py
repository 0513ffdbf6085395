"""``heli run``, ``heli plot``, ``heli replay``, ``heli rig check``: experiments on the rig.

Usage::

    heli run --rig sim|quanser --scenario travel|elevation [--config rig.toml]
             [--duration S] [--out run.csv] [--overwrite] [--speedup X]
             [--overrun log|stop] [--params P.toml] [--plant-params TRUE.toml] [--yes]
             [--controller flatness|lqr] [--estimator observer|differentiator] [--noise COUNTS]
    heli plot run.csv [--out run.png]
    heli replay run.csv [--out run-replay.png]
    heli rig check --config rig.toml [--seconds S] [--expect AXIS:MOTION ...]

``heli run`` takes off from rest, flies the preset and lands, with a live status line (time,
phase, tracking errors, voltages, deadline misses) on stderr. Before the motors of the real
rig spin it asks for confirmation, unless ``--yes`` is given. Exit status: 0 when the run
completed, 1 when it ended by a fault or an error (the reason is printed and in the log;
a fault of the supervisor may have landed softly first), 2 for bad arguments or
configuration (a plan the supervisor's plan check refuses included), 130 when interrupted.

``heli rig check`` is the pre-flight check of the lab rig with the amplifier disabled
(:mod:`heli_lib.rig.preflight`): it prints PASS, FAIL or SKIP per item, shows the live
angles for the sign check by hand, and exits 0 when the rig may fly, 1 when an item
failed, 2 for bad arguments or configuration.

A rig log records an experiment that cannot be repeated: ``heli run`` refuses to replace an
existing log unless ``--overwrite`` is given (figures drawn of the old log are then removed
too). Figures are written under a temporary name and renamed when complete.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

from .options import add_controller_options


def register(sub) -> None:
    p = sub.add_parser("run", help="fly a manoeuvre on the simulated or the lab rig",
                       description="Take off from rest, fly the preset, land; log every sample.")
    p.add_argument("--rig", default="sim", choices=("sim", "quanser"),
                   help="sim: the simulated rig (default); quanser: the lab rig on a HIL board")
    p.add_argument("--scenario", required=True, choices=("travel", "elevation"),
                   help="travel: Fig. 3 (0 to 360 deg), elevation: Fig. 4 (15 deg up and back)")
    p.add_argument("--config", default=None, metavar="rig.toml",
                   help="rig file (board, wiring, signs, limits); required for --rig quanser")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="fly only the first S seconds of the preset (default: all of it)")
    p.add_argument("--out", default="run.csv", metavar="run.csv",
                   help="run log (CSV; default run.csv); an existing log is kept unless "
                        "--overwrite")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing run log of the same name")
    p.add_argument("--speedup", type=float, default=1.0, metavar="X",
                   help="sim rig only: X times real time, 'inf' for no waiting (default 1)")
    p.add_argument("--overrun", default="log", choices=("log", "stop"),
                   help="deadline-miss policy: log (fault after many in a row) or stop")
    p.add_argument("--params", default=None, metavar="params.toml",
                   help="model parameter file (default: heli_lib's default parameters)")
    p.add_argument("--plant-params", default=None, metavar="TRUE.toml",
                   help="sim rig only: the simulated plant's own parameter file; --params "
                        "stays what the controller believes")
    p.add_argument("--yes", action="store_true",
                   help="do not ask before the real motors spin")
    p.add_argument("--noise", type=float, default=None, metavar="COUNTS",
                   help="sim rig only: encoder noise, standard deviation in counts (default 0.2)")
    add_controller_options(p)
    p.add_argument("--quiet", action="store_true", help="no live status line")
    p.set_defaults(func=_run)

    p = sub.add_parser("plot", help="draw a run log like the paper's figures")
    p.add_argument("log", metavar="run.csv")
    p.add_argument("--out", default=None, metavar="run.png", help="default: beside the log")
    p.set_defaults(func=_plot)

    p = sub.add_parser("rig", help="lab-rig tools: the pre-flight check",
                       description="Tools for the helicopter on its Quanser HIL board.")
    rig_sub = p.add_subparsers(dest="rig_command", metavar="COMMAND")
    p.set_defaults(func=lambda args, p=p: (p.print_help(), 2)[1])
    c = rig_sub.add_parser(
        "check", help="pre-flight check with the amplifier disabled",
        description="Open the board, confirm its channel counts, show the live angles for "
                    "the sign check by hand, prove the watchdog (armed, left to expire, "
                    "reported expired, cleared). The amplifier stays disabled. Exit status "
                    "0 when the rig may fly, 1 when an item failed.")
    c.add_argument("--config", required=True, metavar="rig.toml", help="rig file")
    c.add_argument("--seconds", type=float, default=10.0, metavar="S",
                   help="show the live angles for S seconds while you move each axis by "
                        "hand (default 10; 0 skips)")
    c.add_argument("--expect", action="append", default=[], metavar="AXIS:MOTION",
                   help="check a hand motion made during the live angles, e.g. "
                        "'pitch:front up' (repeatable; motions: "
                        + ", ".join(f"{a}:{m}" for a, m in _motions()) + ")")
    c.set_defaults(func=_rig_check)

    p = sub.add_parser("replay", help="run the simulator on a log's voltages and overlay it")
    p.add_argument("log", metavar="run.csv")
    p.add_argument("--out", default=None, metavar="replay.png",
                   help="default: <log>-replay.png beside the log")
    p.set_defaults(func=_replay)


def _err(msg: str) -> None:
    print(f"heli: {msg}", file=sys.stderr)


class StatusLine:
    """The live status line: rewritten in place on a terminal, every second otherwise.

    >>> import io
    >>> line = StatusLine(io.StringIO())
    >>> line({"t": 1.0, "phase": "takeoff", "e1": 0.0, "e2": math.radians(-0.5), "V_b": 3.2,
    ...       "V_f": 3.1, "deadline_misses": 0})
    >>> print(line.stream.getvalue(), end="")
    t    1.00 s  takeoff   e_travel  +0.000°  e_elev  -0.500°  V_b  3.20 V  V_f  3.10 V  misses 0
    """

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.last_t = -math.inf
        self.width = 0

    def __call__(self, s: dict) -> None:
        if not self.tty and s["t"] - self.last_t < 1.0:
            return
        self.last_t = s["t"]
        line = (f"t {s['t']:7.2f} s  {s['phase']:<8}  e_travel {math.degrees(s['e1']):+7.3f}°  "
                f"e_elev {math.degrees(s['e2']):+7.3f}°  V_b {s['V_b']:5.2f} V  "
                f"V_f {s['V_f']:5.2f} V  misses {s['deadline_misses']}")
        if self.tty:
            self.stream.write("\r" + line.ljust(self.width))
            self.width = len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def end(self) -> None:
        if self.tty and self.width:
            self.stream.write("\n")
            self.stream.flush()


def _confirm(rig, args) -> bool:
    if args.yes or not rig.real_motors:
        return True
    info = rig.info()
    prompt = (f"The motors of the helicopter on {info.get('board')} {info.get('identifier')!r} "
              f"will spin (scenario {args.scenario}). Keep clear of the propellers. "
              "Type 'yes' to start: ")
    if not sys.stdin or not sys.stdin.isatty():
        _err("refusing to start the real motors without confirmation: run in a terminal "
             "or pass --yes")
        return False
    try:
        return input(prompt).strip().lower() == "yes"
    except EOFError:
        return False


def _run(args) -> int:
    from ..outfiles import OutputError, check_output_path, derived_figures
    from ..params import ParameterError, Parameters
    from ..rig import RigConfigError, RigError, connect
    from ..rig.experiment import run_experiment
    from ..rig.supervisor import PlanError
    from ..runlog import RunLogError, sidecar_path

    out = Path(args.out)
    try:
        check_output_path(out, "--out", ".csv")
    except OutputError as exc:
        _err(f"run: {exc}")
        return 2
    there = [p for p in (out, sidecar_path(out)) if p.exists()]
    if there and not args.overwrite:
        _err(f"run: --out {out}: {' and '.join(map(str, there))} already exist"
             f"{'s' if len(there) == 1 else ''} (a rig log cannot be repeated); choose another "
             "--out or pass --overwrite to replace it")
        return 2
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        _err(f"run: --duration {args.duration}: must be a positive number of seconds")
        return 2
    if args.noise is not None and (args.rig != "sim" or not (args.noise >= 0 and math.isfinite(args.noise))):
        _err(f"run: --noise {args.noise}: a number of counts >= 0, for the sim rig only")
        return 2
    if not args.speedup > 0:
        _err(f"run: --speedup {args.speedup}: must be positive")
        return 2
    if args.plant_params and args.rig != "sim":
        _err("run: --plant-params is for --rig sim only: a real rig is its own plant")
        return 2
    try:
        params = Parameters.from_toml(args.params) if args.params else Parameters.default()
        plant_params = Parameters.from_toml(args.plant_params) if args.plant_params else None
        kw = {"speedup": args.speedup, "params": plant_params or params} \
            if args.rig == "sim" else {}
        if args.noise is not None and args.rig == "sim":
            kw["noise_counts"] = args.noise
        rig = connect(args.rig, args.config, **kw)
    except (ParameterError, RigConfigError) as exc:
        _err(f"run: {exc}")
        return 2
    except RigError as exc:
        _err(f"run: {exc}")
        return 1
    if not _confirm(rig, args):
        rig.close()
        _err("run: not confirmed; the motors stayed off")
        return 1
    status = None if args.quiet else StatusLine()
    if args.overwrite:
        for fig in derived_figures(out):  # drawn of the log being replaced
            fig.unlink(missing_ok=True)
    try:
        result, path = run_experiment(rig, args.scenario, duration=args.duration, out=out,
                                      params=params, overrun=args.overrun, status=status,
                                      overwrite=args.overwrite, controller=args.controller,
                                      estimator=args.estimator)
    except PlanError as exc:   # the plan cannot be flown: refused before the rig started
        _err(f"run: {exc}")
        return 2
    except OutputError as exc:  # the log appeared meanwhile (the rig is closed)
        _err(f"run: --out {out}: already exists; choose another --out or pass --overwrite")
        return 2
    except RunLogError as exc:  # the log could not be written (the loop stopped the motors)
        rig.close()
        _err(f"run: {exc}")
        return 1
    except ValueError as exc:  # e.g. a --duration longer than the preset
        rig.close()
        _err(f"run: {exc}")
        return 2
    except OSError as exc:  # e.g. the disk filled up under the log
        rig.close()
        _err(f"run: --out {out}: writing the run log failed: {exc.strerror or exc}")
        return 1
    finally:
        if status is not None:
            status.end()
    c = result.compute_us
    timing = (f"compute p50 {c['p50']:.0f} us, p99 {c['p99']:.0f} us" if c else "no samples")
    print(f"{args.scenario} on the {args.rig} rig: {result.status} after {result.t_end:.2f} s "
          f"({result.samples} samples): {result.reason}; {timing}; "
          f"deadline misses {result.deadline_misses}")
    print(f"wrote {path} and {path.with_suffix('.json')}")
    if result.status == "interrupted":
        return 130
    return 0 if result.status == "complete" else 1


def _motions():
    from ..rig.calibrate import EXPECTED

    return list(EXPECTED)


class _LiveAngles:
    """The live angles of ``heli rig check``, about ten times a second."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.next_t = 0.0
        self.shown = False

    def __call__(self, t: float, q) -> None:
        if t + 1e-9 < self.next_t:
            return
        self.next_t = t + (0.1 if self.tty else 1.0)
        line = (f"t {t:6.1f} s  travel {math.degrees(q[0]):+8.2f}°  elevation "
                f"{math.degrees(q[1]):+7.2f}°  pitch {math.degrees(q[2]):+7.2f}°")
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        self.stream.flush()
        self.shown = True

    def end(self) -> None:
        if self.tty and self.shown:
            self.stream.write("\n")
            self.stream.flush()


def _rig_check(args) -> int:
    from ..rig import RigConfig, RigConfigError
    from ..rig.preflight import all_passed, preflight

    if not (args.seconds >= 0 and math.isfinite(args.seconds)):
        _err(f"rig check: --seconds {args.seconds}: must be a number of seconds >= 0")
        return 2
    known = set(_motions())
    expect = []
    for text in args.expect:
        axis, _, motion = text.partition(":")
        if (axis.strip(), motion.strip()) not in known:
            _err(f"rig check: --expect {text!r}: expected AXIS:MOTION, one of "
                 + ", ".join(f"{a}:{m}" for a, m in sorted(known)))
            return 2
        expect.append((axis.strip(), motion.strip()))
    if expect and args.seconds == 0:
        _err("rig check: --expect needs the live angles (--seconds > 0)")
        return 2
    try:
        cfg = RigConfig.from_toml(args.config)
    except RigConfigError as exc:
        _err(f"rig check: {exc}")
        return 2
    print(f"pre-flight check of {cfg.board.type} {cfg.board.identifier!r} ({cfg.source}); "
          "the amplifier stays disabled")
    if args.seconds > 0:
        print(f"for {args.seconds:g} s the live angles follow on stderr: move each axis by "
              "hand and watch its sign")
    live = _LiveAngles()

    def report(item):
        live.end()
        live.shown = False
        print(item.line(), flush=True)

    items = preflight(cfg, seconds=args.seconds, expect=expect, report=report, show=live)
    ok = all_passed(items)
    failed = sum(it.passed is False for it in items)
    print("the rig may fly" if ok else f"the rig may NOT fly: {failed} item(s) failed")
    return 0 if ok else 1


def _write_figure(draw, out: Path) -> None:
    """Draw into a temporary file beside ``out`` and rename it: no half-written figure."""
    from ..outfiles import OutputSet

    figs = OutputSet({"png": out})
    try:
        draw(figs.staged("png"))
    except BaseException:
        figs.discard()
        raise
    figs.commit()


class _WarningsToStderr:
    """Print each warning raised while reading a log as one ``heli CMD: warning:`` line."""

    def __init__(self, cmd: str):
        import warnings

        self.cmd, self._ctx = cmd, warnings.catch_warnings(record=True)

    def __enter__(self):
        import warnings

        self.caught = self._ctx.__enter__()
        warnings.simplefilter("always")
        return self

    def __exit__(self, *exc):
        self._ctx.__exit__(*exc)
        for w in self.caught:
            _err(f"{self.cmd}: warning: {w.message}")


def _with_path(log: Path, exc: BaseException) -> str:
    msg = str(exc)
    return msg if msg.startswith(str(log)) else f"{log}: {msg}"


def _plot(args) -> int:
    from ..outfiles import OutputError, check_output_path
    from ..plots import plot_run
    from ..runlog import RunLogError, read_run

    log = Path(args.log)
    try:
        out = check_output_path(Path(args.out) if args.out else log.with_suffix(".png"),
                                "--out", ".png")
        with _WarningsToStderr("plot"):
            cols, meta = read_run(log)
        if cols["t"].size == 0:
            raise RunLogError(f"{log}: no samples (only the header); nothing to plot")
        meta = {**meta, "file": log.name}          # the title names the log
        _write_figure(lambda png: plot_run(cols, png, meta=meta), out)
    except (OutputError, RunLogError) as exc:
        _err(f"plot: {exc}")
        return 2
    except (ValueError, OSError) as exc:
        _err(f"plot: {_with_path(log, exc)}")
        return 2
    print(_tracking_line(cols, meta))
    print(f"wrote {out}")
    return 0


def _tracking_line(cols, meta) -> str:
    """Largest tracking errors, of the flight apart from take-off and landing when known."""
    from ..plots import tracking_summary

    s = tracking_summary(cols, meta)
    if "travel_flight_max_deg" in s:
        return (f"max |error| in flight: travel {s['travel_flight_max_deg']:.3f} deg, elevation "
                f"{s['elevation_flight_max_deg']:.3f} deg; take-off and landing: travel "
                f"{s['travel_transition_max_deg']:.3f} deg, elevation "
                f"{s['elevation_transition_max_deg']:.3f} deg")
    return (f"max |error|: travel {s['travel_max_deg']:.3f} deg, "
            f"elevation {s['elevation_max_deg']:.3f} deg")


def _replay(args) -> int:
    from ..outfiles import OutputError, check_output_path
    from ..rig.experiment import replay
    from ..runlog import RunLogError

    log = Path(args.log)
    try:
        out = check_output_path(Path(args.out) if args.out else
                                log.with_name(log.stem + "-replay.png"), "--out", ".png")
        with _WarningsToStderr("replay"):
            rep = replay(log)
        _write_figure(rep.plot, out)
    except (OutputError, RunLogError) as exc:
        _err(f"replay: {exc}")
        return 2
    except (ValueError, OSError) as exc:
        _err(f"replay: {_with_path(log, exc)}")
        return 2
    d = rep.max_difference_deg()
    print(f"replayed {len(rep.t)} samples on the model: largest |model - measured| travel "
          f"{d[0]:.3f} deg, elevation {d[1]:.3f} deg, pitch {d[2]:.3f} deg")
    print(f"wrote {out}")
    return 0
