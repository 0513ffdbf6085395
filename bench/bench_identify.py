"""Identification on hidden simulated rigs: accuracy, tracking with the result, fit times.

For each of ``--rigs`` hidden rigs (:func:`heli_lib.identify.hidden.hidden_rig`: masses off
by 5-10 %, each part its own factor, the motors too; centres of mass by up to 5 mm, K_f by
10 %, friction x0.5 to x2; any hover voltage the pre-flight rule allows; the rest angle off
by up to 3 deg, :func:`~heli_lib.identify.hidden.hidden_rest_offset`; encoder quantization
and noise, 1 ms sampling) the script

1. flies the bootstrap and the experiment set on the simulated rig (``heli identify run``),
2. fits them as ``heli identify fit`` does (:func:`heli_lib.identify.pipeline.fit_logs`):
   the rest-angle offset to the bootstrap log, the logs shifted by it, the linear step and
   the output-error refinement, timed side by side (goals: linear at most 10 s, refinement
   at most 2 min), and the estimate used: the refined one unless it fits the held-out
   ``validate`` log worse than the linear one,
3. reports the relative errors of what the controller uses (the scale-free ratios of (27)),
   of the friction (goals: 3 % and 25 %) and of the rest-angle offset,
4. flies the travel and elevation presets on the rig with the controller given the true
   parameters, the identified file (the estimate used) and the default file, and reports the largest tracking
   errors (goal: identified within 1.5x of true). These runs measure true angles; on the
   rig, a rest angle left uncorrected adds its error to every elevation the controller
   holds (reported beside: |δ - δ̂| with the identified file, |δ| with the default).

The controller carries an off-axis body (a4 = g m3 y3) and unequal motor arms exactly, for
the true, the identified and the default parameters alike. ``--friction-case`` flies the
default rig with 1.8x its friction, identified, with the identified friction compensated
in the feed-forward.

A table per rig closes the output (the worst lumped ratio and friction error of each
estimate, the offset error, the tracking ratios, the times).

Run: ``python bench/bench_identify.py [--rigs N] [--seed0 S | --seeds 3,6,14] [--no-tracking]
[--no-refine] [--logs DIR]``.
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
from heli_lib.identify.pipeline import fit_logs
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


def _worst(err):
    lum = max(abs(v) for k, v in err.items() if "/" in k)
    fri = max(abs(v) for k, v in err.items() if "/" not in k)
    return lum, fri


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rigs", type=int, default=3)
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--seeds", type=lambda s: [int(x) for x in s.split(",")],
                    help="comma-separated rig seeds instead of --rigs from --seed0")
    ap.add_argument("--no-tracking", action="store_true")
    ap.add_argument("--no-refine", action="store_true")
    ap.add_argument("--no-offset", action="store_true",
                    help="rigs whose rest angle is where the rig file says")
    ap.add_argument("--logs", type=Path,
                    help="keep the flown logs in LOGS/rig<seed> and fly only the rigs missing "
                         "there (a rerun then times the fits alone)")
    ap.add_argument("--friction-case", action="store_true",
                    help="only the rig with the default masses and 1.8x the default friction")
    args = ap.parse_args()
    seeds = args.seeds or list(range(args.seed0, args.seed0 + args.rigs))
    args.rigs = len(seeds)
    if args.friction_case:
        return friction_case()
    start = Parameters.default()
    worst = {"lumped": 0.0, "friction": 0.0, "offset": 0.0}
    t_lin, t_oe, ratios, def_ratios = [], [], [], []
    fails = {"true": 0, "identified": 0, "default": 0, "experiments": 0}
    off_left, off_default, per_rig, table = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        root = args.logs or Path(tmp)
        for seed in seeds:
            true = hidden_rig(seed)
            off = 0.0 if args.no_offset else hidden_rest_offset(seed)
            d = root / f"rig{seed}{'-no-offset' if args.no_offset else ''}"
            t0 = time.perf_counter()
            t_fly = None
            if not (d / "validate.csv").exists():
                try:
                    run_experiments(d, plant_params=true, plant_rest_offset=off, progress=False,
                                    overwrite=True)
                except ExperimentError as exc:
                    fails["experiments"] += 1
                    print(f"rig {seed}: the experiments failed: {exc}", flush=True)
                    continue
                t_fly = time.perf_counter() - t0
            # what `heli identify fit` does: the rest offset, the linear step, the
            # refinement, the validation on the held-out log and the choice between them
            res = fit_logs([d], start, refine=not args.no_refine)
            ro = res.rest_offset
            t_lin.append(res.timings["linear"])
            lum, fri = _worst(recovery_errors(identified_parameters(res.linear, start), true))
            err = recovery_errors(res.params, true)
            lum_c, fri_c = _worst(err)
            e_off = abs(ro.value - off)
            off_left.append(np.degrees(e_off))
            off_default.append(np.degrees(abs(off)))
            worst["lumped"] = max(worst["lumped"], lum_c)
            worst["friction"] = max(worst["friction"], fri_c)
            per_rig.append((lum_c, fri_c))
            worst["offset"] = max(worst["offset"], np.degrees(e_off))
            row = {"seed": seed, "lin": (lum, fri), "off": np.degrees(ro.value - off),
                   "t_lin": t_lin[-1], "chosen": res.chosen.method}
            line = (f"rig {seed}: " + (f"flown in {t_fly:.1f} s wall; " if t_fly else "")
                    + f"rest offset {np.degrees(off):+.2f}°, fitted {np.degrees(ro.value):+.2f} "
                    f"± {np.degrees(ro.std):.2f}°; linear step {t_lin[-1]:.2f} s: max error "
                    f"lumped {100 * lum:.2f} %, friction {100 * fri:.1f} %")
            if res.refined is not None:
                t_oe.append(res.timings["output-error"])
                lum_r, fri_r = _worst(recovery_errors(identified_parameters(res.refined, start),
                                                      true))
                v = res.validations
                row |= {"oe": (lum_r, fri_r), "t_oe": t_oe[-1]}
                line += (f"; output error {t_oe[-1]:.1f} s: lumped {100 * lum_r:.2f} %, friction "
                         f"{100 * fri_r:.1f} %; held-out fit linear "
                         f"{np.mean(v['linear'].fit_percent):.1f} %, refined "
                         f"{np.mean(v['output-error'].fit_percent):.1f} %: {res.chosen.method} "
                         f"used (worst {max(err, key=lambda k: abs(err[k]))})")
            print(line, flush=True)
            if not args.no_tracking:
                dflt = dataclasses.replace(start, lumped=None)
                for scenario in ("travel", "elevation"):
                    e_true = track(true, true, scenario)
                    e_id = track(res.params, true, scenario)
                    e_def = track(dflt, true, scenario)
                    ratios.append(e_id / e_true)
                    def_ratios.append(e_def / e_true)
                    row[scenario] = (e_id / e_true, e_def / e_true)
                    for k, e in (("true", e_true), ("identified", e_id), ("default", e_def)):
                        fails[k] += not np.isfinite(e)
                    print(f"  {scenario}: max tracking error true {e_true:.3f}°, identified "
                          f"{e_id:.3f}° ({e_id / e_true:.2f}x), default {e_def:.3f}° "
                          f"({e_def / e_true:.2f}x)", flush=True)
            table.append(row)
    print("\nseed | lumped lin | lumped OE | used | friction lin | friction OE | offset err "
          "| travel id/true | travel def/true | elev id/true | elev def/true | linear s | OE s")

    def pct(r, k, i):
        return f"{100 * r[k][i]:.2f}" if k in r else "-"

    def rat(r, k, i):
        return f"{r[k][i]:.2f}" if k in r else "-"

    for r in table:
        print(f"{r['seed']} | {pct(r, 'lin', 0)} | {pct(r, 'oe', 0)} | {r['chosen']} | "
              f"{pct(r, 'lin', 1)} | {pct(r, 'oe', 1)} | {r['off']:+.2f}° | "
              f"{rat(r, 'travel', 0)} | {rat(r, 'travel', 1)} | {rat(r, 'elevation', 0)} | "
              f"{rat(r, 'elevation', 1)} | {r['t_lin']:.2f} | "
              + (f"{r['t_oe']:.1f}" if "t_oe" in r else "-"))
    print(f"\nworst over {args.rigs} rigs (the estimate used): lumped {100 * worst['lumped']:.2f} % (goal 3 %), "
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
