"""The rig loop's own cost per sample on the simulated rig, and its timing jitter.

Runs side by side on the sim rig without waiting (``speedup = inf``), each a take-off,
10 s of the elevation preset and the landing (23 500 samples at 1 kHz):

- **baseline**: a bare loop that reads the rig, runs estimator and controller and writes
  the voltages, nothing else (no safety, plan look-up, log); its cost is the ``write`` alone;
- **loop overhead**: :class:`heli_lib.rig.loop.Loop` with everything (safety checks,
  velocity estimator, plan look-up, slew limit, anti-windup feedback, log row) *minus* the
  time spent inside the controller's ``sample``, measured around each call; once without the
  flight supervisor (``supervisor=None``, the loop as it was before the supervisor) and
  once with it (:mod:`heli_lib.rig.supervisor`, the default), alternating, so that both see
  the same machine load;
- **compute**: what the loop measures itself, from the sample's arrival to the voltage
  written (controller included), and its deadline misses against 1 ms.

Time spent in ``rig.read`` (the simulated plant, or waiting for the board) is excluded
everywhere. Goal: loop overhead p99 below 100 µs.

Each is timed twice: by the wall clock, and by the CPU time of the loop's thread, which
leaves out the time the process waits for a core on a shared, loaded machine.

Then 3 s in real time (``speedup = 1``): the period between successive samples as the loop
sees them (jitter against 1 ms) and each sample's lateness against the ideal schedule.

Run: ``python bench/bench_rig_loop.py``.
"""
from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from heli_lib import Parameters
from heli_lib.control.controller import FlatnessController
from heli_lib.control.reference import elevation_preset
from heli_lib.rig import connect
from heli_lib.rig.loop import LOG_COLUMNS, Loop
from heli_lib.rig.plan import FlightPlan
from heli_lib.runlog import RunLog

GOAL_P99_US = 100.0


class Timed:
    """A controller wrapper that adds up the time spent inside ``sample`` per sample."""

    def __init__(self, inner, clock=time.perf_counter):
        self.inner = inner
        self.clock = clock
        self.times: list[float] = []

    def reset(self):
        self.inner.reset()

    def applied(self, V_b, V_f):
        self.inner.applied(V_b, V_f)

    def sample(self, t, q, dq, yd=None):
        t0 = self.clock()
        cmd = self.inner.sample(t, q, dq, yd)
        self.times.append(self.clock() - t0)
        return cmd


class StampedRig:
    """Records the wall-clock time at which each sample arrives from ``read``."""

    def __init__(self, rig):
        self.rig = rig
        self.stamps: list[float] = []

    def __getattr__(self, name):
        return getattr(self.rig, name)

    def read(self):
        out = self.rig.read()
        self.stamps.append(time.perf_counter())
        return out


def pct(x) -> dict:
    a = np.asarray(x, float) * 1e6
    return {"p50": np.percentile(a, 50), "p99": np.percentile(a, 99), "max": a.max(),
            "mean": a.mean()}


def fmt(d: dict) -> str:
    return "  ".join(f"{k} {v:8.1f}" for k, v in d.items())


def make(duration=10.0, speedup=math.inf):
    p = Parameters.default()
    rig = connect("sim", speedup=speedup, params=p)
    plan = FlightPlan(elevation_preset(), float(rig.config.rest_angles[1]),
                      duration_preset=duration)
    return p, rig, plan


def baseline(clock=time.perf_counter) -> list[float]:
    p, rig, plan = make()
    ctl = FlatnessController(p, plan)
    from heli_lib.control.estimator import VelocityEstimator

    est = VelocityEstimator(rig.sample_time)
    est.reset(rig.config.rest_angles)
    times = []
    rig.start()
    n = int(round(plan.duration / rig.sample_time))
    for _ in range(n):
        t, q = rig.read()
        dq = est.update(q)[1]         # the controller needs rates: not counted as overhead
        cmd = ctl.sample(t, q, dq)
        c2 = clock()
        rig.write(cmd.V_b, cmd.V_f)
        c3 = clock()
        times.append(c3 - c2)
    rig.close()
    return times


def full(tmp: Path, clock=time.perf_counter, supervisor=True):
    p, rig, plan = make()
    act = p.actuator.on_rig(rig.config.motors)
    ctl = Timed(FlatnessController(p, plan, actuator=act), clock)
    log = RunLog(tmp / "bench.csv", extra_columns=LOG_COLUMNS, overwrite=True)
    extra = {} if supervisor else {"supervisor": None}
    loop = Loop(rig, ctl, plan, act, log=log, startup_samples=500, clock=clock, **extra)
    result = loop.run()
    assert result.status == "complete", result.reason
    # the start-up check's samples call no controller; align on the flight samples
    n = len(ctl.times)
    cycle = np.asarray(loop.cycle[-n:])
    compute = np.asarray(loop.compute[-n:])
    overhead = cycle - np.asarray(ctl.times)
    return overhead, compute, np.asarray(ctl.times), result


def jitter(tmp: Path, seconds: float = 3.0):
    p, rig, _ = make(speedup=1.0)
    stamped = StampedRig(rig)
    # about `seconds` of real time: a take-off of that length, 1 s hover, a short landing
    plan = FlightPlan(elevation_preset(), float(rig.config.rest_angles[1]), duration_preset=1.0,
                      takeoff_time=seconds, landing_time=1.0, rampdown_time=0.5)
    act = p.actuator.on_rig(rig.config.motors)
    ctl = FlatnessController(p, plan, actuator=act)
    loop = Loop(stamped, ctl, plan, act, startup_samples=100)
    loop.run()
    s = np.asarray(stamped.stamps)
    period = np.diff(s)
    late = s - (s[0] + np.arange(s.size) * rig.sample_time)
    return period, late, loop


def main() -> int:
    import os

    tmp = Path(tempfile.mkdtemp())
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"on {os.cpu_count()} cores")
    for name, clock in (("wall clock (perf_counter)", time.perf_counter),
                        ("CPU time of the loop's thread (thread_time)", time.thread_time)):
        base = baseline(clock)
        # alternate the two loop variants, twice each, and pool the samples of each
        runs: dict[bool, list] = {False: [], True: []}
        for _ in range(2):
            for sup in (False, True):
                runs[sup].append(full(tmp, clock, supervisor=sup))
        b = pct(base)
        print(f"\n-- {name}; sim rig without waiting, elevation preset 10 s, "
              f"{len(runs[True][0][0])} samples per run, 2 runs per loop variant")
        print(f"baseline: write only (us)            {fmt(b)}")
        o = {}
        for sup, label in ((False, "loop overhead, no supervisor (us)"),
                           (True, "loop overhead, with supervisor (us)")):
            overhead = np.concatenate([r[0] for r in runs[sup]])
            o[sup] = pct(overhead)
            print(f"{label:<37}{fmt(o[sup])}")
        ctl_t = np.concatenate([r[2] for r in runs[True]])
        compute = np.concatenate([r[1] for r in runs[True]])
        print(f"controller sample (us)               {fmt(pct(ctl_t))}")
        print(f"compute read->write, supervised (us) {fmt(pct(compute))}")
        print(f"ratio with / without supervisor      p50 {o[True]['p50'] / o[False]['p50']:.2f}  "
              f"p99 {o[True]['p99'] / o[False]['p99']:.2f}")
        print(f"ratio overhead / baseline (supervised) p50 {o[True]['p50'] / b['p50']:.1f}  "
              f"p99 {o[True]['p99'] / b['p99']:.1f}")
        misses = sum(r[3].deadline_misses for r in runs[True])
        samples = sum(r[3].samples for r in runs[True])
        print(f"deadline misses (> 1 ms), supervised: {misses} of {samples}")
        p99 = o[True]["p99"]
        print(f"goal: loop overhead p99 < {GOAL_P99_US:.0f} us with the supervisor: "
              f"{'met' if p99 < GOAL_P99_US else 'NOT met'} ({p99:.1f} us)")
    print()
    period, late, loop = jitter(tmp)
    dp = (period - 1e-3)
    print(f"real time, {len(period)} periods: period - 1 ms (us)  "
          f"p50 {np.percentile(dp, 50) * 1e6:.1f}  p99 {np.percentile(dp, 99) * 1e6:.1f}  "
          f"max {dp.max() * 1e6:.1f}  std {dp.std() * 1e6:.1f}")
    print(f"real time, lateness against the schedule (us)  p50 {np.percentile(late, 50) * 1e6:.1f}"
          f"  p99 {np.percentile(late, 99) * 1e6:.1f}  max {late.max() * 1e6:.1f}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
