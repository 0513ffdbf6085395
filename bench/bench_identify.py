"""Identification on hidden simulated rigs: accuracy, tracking with the result, fit times.

For each of ``--rigs`` hidden rigs (:func:`heli_lib.identify.hidden.hidden_rig`: masses off
by 5-10 %, each part its own factor, the motors too; centres of mass by up to 5 mm, K_f by
10 %, friction x0.5 to x2; any hover voltage the pre-flight rule allows; the rest angle off
by up to 3 deg, :func:`~heli_lib.identify.hidden.hidden_rest_offset`; encoder quantization
and noise, 1 ms sampling) the script

1. flies the bootstrap and the experiment set on the simulated rig (``heli identify run``),
2. fits the rest-angle offset to the bootstrap log and the logs, shifted by it: the linear
   step and the output-error refinement, timed side by side (goals: linear at most 10 s,
   refinement at most 2 min),
3. reports the relative errors of what the controller uses (the scale-free ratios of (27)),
   of the friction (goals: 3 % and 25 %) and of the rest-angle offset,
4. flies the travel and elevation presets on the rig with the controller given the true
   parameters, the identified file and the default file, and reports the largest tracking
   errors (goal: identified within 1.5x of true). These runs measure true angles; on the
   rig, a rest angle left uncorrected adds its error to every elevation the controller
   holds (reported beside: |δ - δ̂| with the identified file, |δ| with the default).

The controller carries an off-axis body (a4 = g m3 y3) and unequal motor arms exactly, for
the true, the identified and the default parameters alike. ``--friction-case`` flies the
default rig with 1.8x its friction, identified, with the identified friction compensated
in the feed-forward.

Run: ``python bench/bench_identify.py [--rigs N] [--seed0 S] [--no-tracking]``.
"""
from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np

from heli_lib import Parameters
from heli_lib.identify.data import load_logs, prepare
from heli_lib.identify.experiments import ExperimentError
from heli_lib.identify.fit import identified_parameters, linear_fit
from heli_lib.identify.hidden import hidden_rest_offset, hidden_rig, recovery_errors
from heli_lib.identify.output_error import output_error_fit
from heli_lib.identify.pipeline import rest_offset_of, shift_elevation
from heli_lib.identify.run import run_experiments

GOAL_LINEAR_S, GOAL_OE_S = 10.0, 120.0


def track(ctl_params, true, scenario, compensate=False):
    from heli_lib.control.controller import FlatnessController
    from heli_lib.sim.scenarios import make_scenario

    scn = make_scenario(scenario, params=Parameters.default(), plant_params=true,
                        noise_counts=0.2)
    scn.params = ctl_params
    scn.controller = FlatnessController(ctl_params, scn.reference,
                                        friction_compensation=True if compensate else None)
    try:
        return max(scn.run().max_errors_deg())
    except (ValueError, ArithmeticError):  # a failed flight: singular or infeasible
        return float("inf")


def friction_case() -> int:
    """The default rig with 1.8x its friction: the travel preset before and after."""
    start = Parameters.default()
    fr = start.friction
    true = dataclasses.replace(start, friction=dataclasses.replace(
        fr, viscous=1.8 * fr.viscous, coulomb=1.8 * fr.coulomb), source="1.8x friction")
    with tempfile.TemporaryDirectory() as tmp:
        run_experiments(Path(tmp), plant_params=true, progress=False)
        logs = [lg for lg in load_logs([tmp]) if lg.name != "validate"]
        ident = identified_parameters(linear_fit(prepare(logs), start), start)
    err = recovery_errors(ident, true)
    print("1.8x friction rig: friction errors " + ", ".join(
        f"{k} {100 * v:+.1f} %" for k, v in err.items() if "/" not in k))
    e_nom = track(start, start, "travel")
    e_def = track(start, true, "travel")
    e_id = track(ident, true, "travel")
    e_comp = track(ident, true, "travel", compensate=True)
    print(f"travel preset: nominal rig {e_nom:.3f}°; 1.8x friction with the default file "
          f"{e_def:.3f}°, with the identified file {e_id:.3f}°, with it and its friction "
          f"compensated {e_comp:.3f}° (goal: at most the nominal {e_nom:.3f}°)")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rigs", type=int, default=3)
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--no-tracking", action="store_true")
    ap.add_argument("--no-refine", action="store_true")
    ap.add_argument("--no-offset", action="store_true",
                    help="rigs whose rest angle is where the rig file says")
    ap.add_argument("--friction-case", action="store_true",
                    help="only the rig with the default masses and 1.8x the default friction")
    args = ap.parse_args()
    if args.friction_case:
        return friction_case()
    start = Parameters.default()
    worst = {"lumped": 0.0, "friction": 0.0, "offset": 0.0}
    t_lin, t_oe, ratios, def_ratios = [], [], [], []
    fails = {"true": 0, "identified": 0, "default": 0, "experiments": 0}
    off_left, off_default, per_rig = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seed0, args.seed0 + args.rigs):
            true = hidden_rig(seed)
            off = 0.0 if args.no_offset else hidden_rest_offset(seed)
            d = Path(tmp) / f"rig{seed}"
            t0 = time.perf_counter()
            try:
                run_experiments(d, plant_params=true, plant_rest_offset=off, progress=False)
            except ExperimentError as exc:
                fails["experiments"] += 1
                print(f"rig {seed}: the experiments failed: {exc}", flush=True)
                continue
            t_fly = time.perf_counter() - t0
            logs = [lg for lg in load_logs([d]) if lg.name != "validate"]
            t0 = time.perf_counter()
            ro = rest_offset_of(logs, start)
            logs = shift_elevation(logs, ro.value)
            lin = linear_fit(prepare(logs), start)
            t_lin.append(time.perf_counter() - t0)
            ident = identified_parameters(lin, start)
            err = recovery_errors(ident, true)
            lum = max(abs(v) for k, v in err.items() if "/" in k)
            fri = max(abs(v) for k, v in err.items() if "/" not in k)
            e_off = abs(ro.value - off)
            off_left.append(np.degrees(e_off))
            off_default.append(np.degrees(abs(off)))
            worst["lumped"], worst["friction"] = max(worst["lumped"], lum), max(worst["friction"], fri)
            per_rig.append((lum, fri))
            worst["offset"] = max(worst["offset"], np.degrees(e_off))
            line = (f"rig {seed}: flown in {t_fly:.1f} s wall; rest offset {np.degrees(off):+.2f}°, "
                    f"fitted {np.degrees(ro.value):+.2f} ± {np.degrees(ro.std):.2f}°; linear fit "
                    f"{t_lin[-1]:.2f} s; max error lumped {100 * lum:.2f} %, friction "
                    f"{100 * fri:.1f} % (worst {max(err, key=lambda k: abs(err[k]))})")
            if not args.no_refine:
                t0 = time.perf_counter()
                oe = output_error_fit(logs, lin)
                t_oe.append(time.perf_counter() - t0)
                e2 = recovery_errors(identified_parameters(oe, start), true)
                line += (f"; output error {t_oe[-1]:.1f} s: lumped "
                         f"{100 * max(abs(v) for k, v in e2.items() if '/' in k):.2f} %, friction "
                         f"{100 * max(abs(v) for k, v in e2.items() if '/' not in k):.1f} %")
            print(line, flush=True)
            if not args.no_tracking:
                dflt = dataclasses.replace(start, lumped=None)
                for scenario in ("travel", "elevation"):
                    e_true = track(true, true, scenario)
                    e_id = track(ident, true, scenario)
                    e_def = track(dflt, true, scenario)
                    ratios.append(e_id / e_true)
                    def_ratios.append(e_def / e_true)
                    for k, e in (("true", e_true), ("identified", e_id), ("default", e_def)):
                        fails[k] += not np.isfinite(e)
                    print(f"  {scenario}: max tracking error true {e_true:.3f}°, identified "
                          f"{e_id:.3f}° ({e_id / e_true:.2f}x), default {e_def:.3f}° "
                          f"({e_def / e_true:.2f}x)", flush=True)
    print(f"\nworst over {args.rigs} rigs: lumped {100 * worst['lumped']:.2f} % (goal 3 %), "
          f"friction {100 * worst['friction']:.1f} % (goal 25 %), rest offset "
          f"{worst['offset']:.2f}° (median {np.median(off_left):.2f}°; uncorrected, the default "
          f"file's: median {np.median(off_default):.2f}°, max {max(off_default):.2f}°)")
    n = len(per_rig)
    print(f"rigs identified: {n} of {args.rigs}; lumped within 3 %: "
          f"{sum(a <= 0.03 for a, _ in per_rig)}, friction within 25 %: "
          f"{sum(b <= 0.25 for _, b in per_rig)}, both: "
          f"{sum(a <= 0.03 and b <= 0.25 for a, b in per_rig)}")
    print(f"linear step: median {np.median(t_lin):.2f} s, max {max(t_lin):.2f} s "
          f"(goal {GOAL_LINEAR_S:g} s)")
    if t_oe:
        print(f"output-error step: median {np.median(t_oe):.1f} s, max {max(t_oe):.1f} s "
              f"(goal {GOAL_OE_S:g} s); ratio to the linear step {np.median(t_oe) / np.median(t_lin):.0f}x")
    if ratios:
        fin = [r for r in def_ratios if np.isfinite(r)]
        print(f"tracking with the identified file: worst {max(ratios):.2f}x the true "
              f"parameters' error, median {np.median(ratios):.2f}x (goal 1.5x); with the "
              f"default file: median {np.median(def_ratios):.2f}x, worst of the flights that "
              f"did not fail {max(fin) if fin else float('nan'):.2f}x")
        print(f"failed flights of {len(ratios)} (travel and elevation presets on the "
              f"{len(ratios) // 2} rigs identified): "
              + ", ".join(f"{k} {v}" for k, v in fails.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
