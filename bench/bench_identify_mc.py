"""Monte Carlo of identification: 100 flyable rigs at a 5 % mass spread, identified, then flown.

Side by side on the same rigs (:mod:`heli_lib.identify.montecarlo`; chapter 10's spreads
with the masses' raised to 5 %, seed 2004):

0. **which rigs count**: every drawn rig is classified first
   (:func:`~heli_lib.identify.montecarlo.classify_rig`): one whose counterweight lifts the
   body off its table, or that fails chapter 10's manoeuvre or a preset even with its true
   parameters (flown from hover as the identified file will be), cannot be flown by any
   identified file with this controller; it is skipped and replaced by the next draw, until
   100 count. Reported: how many were skipped, why, and their hover ratios;
1. **default file**: chapter 10's study (the default controller, batched, on chapter 10's
   manoeuvre); how many rigs fail (a singular configuration), among the 100 counted rigs
   and among the first 100 drawn (chapter 10's batch, "about half");
2. **identified file**: every counted rig flies the bootstrap and the shortened experiment
   set on the simulated rig (the PID's take-off, the hand-over in the air, the flatness
   controller's excitation, the PID's landing; safety layer; encoder noise; true
   parameters hidden), the linear step fits it, and the identified file flies chapter
   10's manoeuvre and the travel and elevation presets on the full plant with friction.
   Reported: failures (where in the chain), the worst and median tracking errors, the
   worst and median lumped and friction errors (goals 3 % and 25 %), the wall time.

``--time-one`` first times one rig with the full experiment set and with the shortened one
(the ratio is the saving per rig).

Run: ``python bench/bench_identify_mc.py [--rigs 100] [--seed 2004] [--workers 2]
[--full-set] [--time-one] [--list] [--only I,J,...]``. With ``--list`` each rig's line
is printed as it is done; Ctrl-C then ends the study with the figures of the rigs so far.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from heli_lib.identify.montecarlo import (SEED, draw_rigs, full_experiments, rig_time,
                                          run_study, short_experiments, study_rig)


def time_one(seed: int) -> None:
    rig = draw_rigs(100, seed)[2]   # a rig that takes off with the start file
    res = {}
    for name, make in (("full", full_experiments), ("short", short_experiments)):
        t0 = time.perf_counter()
        r = study_rig(2, rig, make, seed, compare_true=False)
        res[name] = (time.perf_counter() - t0, r)
        print(f"one rig, {name} set ({rig_time(make):.0f} s of rig time): "
              f"{res[name][0]:.1f} s wall ({', '.join(f'{k} {v:.1f} s' for k, v in r.wall.items())}); "
              f"{r.stage}; lumped {100 * r.lumped_error:.2f} %, friction "
              f"{100 * r.friction_error:.1f} %", flush=True)
    print(f"short / full wall time: {res['short'][0] / res['full'][0]:.2f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rigs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--full-set", action="store_true",
                    help="fly the full experiment set (without validate) instead of the short one")
    ap.add_argument("--time-one", action="store_true")
    ap.add_argument("--list", action="store_true", help="print every rig's outcome")
    ap.add_argument("--only", default="", help="comma-separated indices of the first 100 "
                    "drawn: study only these (no replacements)")
    args = ap.parse_args()
    if args.rigs < 1:
        ap.error(f"--rigs must be at least 1, got {args.rigs}")
    if args.time_one:
        time_one(args.seed)
    make = full_experiments if args.full_set else short_experiments
    refs = make(scale=1.0)
    print(f"experiments: the bootstrap, then {', '.join(f'{k} {r.duration:.0f} s' for k, r in refs.items())}; "
          f"{rig_time(make):.0f} s of rig time with take-offs and landings", flush=True)
    only = [int(x) for x in args.only.split(",")] if args.only else None
    # with --list each rig's line comes as it is done, so a cut-short run keeps them
    st = run_study(args.rigs, args.seed, args.workers, make, rigs=only,
                   on_result=(lambda r: print(_line(r), flush=True)) if args.list else None)
    for line in st.summary():
        print(line)
    ok = [r for r in st.rigs if r.stage == "identified"]
    for name in ("monte carlo", "travel", "elevation"):
        pairs = [(r.tracking[name], r.true_tracking.get(name, math.nan)) for r in ok
                 if math.isfinite(r.tracking.get(name, math.inf))]
        ratio = [a / b for a, b in pairs if math.isfinite(b) and b > 0]
        if ratio:
            print(f"  {name}: identified / true parameters' tracking error: median "
                  f"{np.median(ratio):.2f}, worst {max(ratio):.2f}")
    walls = [sum(r.wall.values()) for r in st.rigs]
    if walls:
        print(f"  per rig: median {np.median(walls):.1f} s, max {max(walls):.1f} s of worker "
              f"time on {args.workers} workers; classifying {sum(d.wall for d in st.draws):.0f} s "
              "of worker time in all")
    if args.list:
        for d in st.skipped:
            print(f"rig {d.index:3d} hover x{d.hover_ratio:+.2f} skipped     {d.reason}")
    return 0


def _line(r) -> str:
    """One rig's outcome on a line (``--list``)."""
    return (f"rig {r.index:3d} hover x{r.hover_ratio:+.2f} {r.stage:11s} "
            + (" ".join(f"{k} {v:.3f}°" for k, v in r.tracking.items()) or r.reason[:200])
            + (f" lumped {100 * r.lumped_error:.2f} % friction {100 * r.friction_error:.1f} %"
               if r.errors else "")
            + (" | true params: " + " ".join(f"{k} {v:.3f}°" for k, v in r.true_tracking.items())
               if r.true_tracking else ""))


if __name__ == "__main__":
    raise SystemExit(main())
