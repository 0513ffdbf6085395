"""Monte Carlo of identification: 100 rigs at a 5 % mass spread, identified, then flown.

Side by side on the same rigs (:mod:`heli_lib.identify.montecarlo`; chapter 10's spreads
with the masses' raised to 5 %, seed 2004):

1. **default file**: chapter 10's study (the default controller, batched, on chapter 10's
   manoeuvre); how many rigs fail (a singular configuration);
2. **identified file**: every rig flies the bootstrap and the shortened experiment set on
   the simulated rig (take-off, safety layer, landing; encoder noise; true parameters
   hidden), the linear
   step fits it, and the identified file flies chapter 10's manoeuvre and the travel and
   elevation presets on the full plant with friction. Reported: failures (where in the
   chain, and whether the true parameters fly the rig at all), the worst tracking errors,
   the worst lumped and friction errors (goals 3 % and 25 %), the wall time.

``--time-one`` first times one rig with the full experiment set and with the shortened one
(the ratio is the saving per rig).

Run: ``python bench/bench_identify_mc.py [--rigs 100] [--seed 2004] [--workers 2]
[--full-set] [--time-one] [--list]``.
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
    args = ap.parse_args()
    if args.rigs < 1:
        ap.error(f"--rigs must be at least 1, got {args.rigs}")
    if args.time_one:
        time_one(args.seed)
    make = full_experiments if args.full_set else short_experiments
    refs = make(scale=1.0)
    print(f"experiments: the bootstrap, then {', '.join(f'{k} {r.duration:.0f} s' for k, r in refs.items())}; "
          f"{rig_time(make):.0f} s of rig time with take-offs and landings", flush=True)
    st = run_study(args.rigs, args.seed, args.workers, make)
    for line in st.summary():
        print(line)
    flyable = [r for r in st.rigs if r.stage == "identified"]
    lum = [r.lumped_error for r in flyable]
    fri = [r.friction_error for r in flyable]
    if flyable:
        print(f"  lumped error: median {100 * np.median(lum):.2f} %, {sum(x > 0.03 for x in lum)} "
              f"rigs over 3 %; friction: median {100 * np.median(fri):.1f} %, "
              f"{sum(x > 0.25 for x in fri)} rigs over 25 %")
    unflyable = [r.index for r in st.rigs
                 if any(not math.isfinite(v) for v in r.true_tracking.values())]
    if unflyable:
        print(f"  rigs that fail even with their true parameters: {unflyable}")
    walls = [sum(r.wall.values()) for r in st.rigs]
    print(f"  per rig: median {np.median(walls):.1f} s, max {max(walls):.1f} s of worker time "
          f"on {args.workers} workers")
    if args.list:
        for r in st.rigs:
            print(f"rig {r.index:3d} hover x{r.hover_ratio:+.2f} {r.stage:11s} "
                  + (" ".join(f"{k} {v:.3f}°" for k, v in r.tracking.items()) or r.reason[:160])
                  + (f" lumped {100 * r.lumped_error:.2f} % friction {100 * r.friction_error:.1f} %"
                     if r.errors else "")
                  + (f" | true params: {r.true_tracking}" if r.true_tracking else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
