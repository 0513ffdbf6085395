"""The compiled engine against the readable Python loop, side by side in one run.

1. One 70 s run of each preset, full plant with stick-slip friction, quantized encoders,
   model observer (the default estimator), flatness controller at 1 kHz with zero-order
   hold, in process, after a warm-up, on one core: wall and CPU seconds (the compiled run
   the best of five, with the median), times real time, and the largest difference of the
   tracking errors between the engines. Goal: >= 100x real time, errors equal to 1e-9 rad.
2. The batched Monte Carlo: 1000 perturbed rigs x 70 s on the compiled engine (runs spread
   over the cores) against the numpy batch on 1000 rigs x 5 s. Goal: >= 10,000 simulated
   seconds per wall second on 2 cores. "cores busy" is CPU / wall (2.0: both cores all
   along). What was tried for the compiled batch and left out, measured on this bench's
   1000 x 70 s against the kept kernel: Numba's vectorized sin and cos (SVML) need an
   llvmlite built with Intel's patch, which the pinned llvmlite wheel is not
   (``llvmlite.binding.targets.has_svml()`` is False; with Intel's runtime library
   installed Numba loads it and still does not use it), and their last bits differ from
   libm's; ``fastmath={"contract"}`` (fused multiply-adds) moves the final states by up to
   5e-11 and the largest errors by 2e-10 deg at no measurable gain; blocks of 8 or 32 rigs
   instead of 16, and the first stage's accelerations for the block at once, no gain
   beyond the noise of a shared machine. The sines and cosines (libm's ``sincos``, eight
   per rig and sample) are about a quarter of the CPU time.
3. ``heli sim --scenario travel --out run.csv`` end to end in a fresh process: the first
   run with an empty compile cache (what the first run after an installation pays), then
   with the cache (``--quiet``, and once with the progress bar a user sees), and
   ``--engine python``. Goal: <= 2 s wall from the second run on.
4. The generated C (heli3dof.c, compiled with the system compiler) against the Python
   controller on random states: largest relative difference (goal <= 1e-12) and the cost
   of one call.

Wall and CPU (``process_time``) seconds are printed with the load average: on a shared,
loaded machine the wall time includes waiting for a core, the CPU time is what the process
spent (summed over its threads).

Run: ``python bench/bench_compiled.py`` (``--quick`` for shorter batches, ``--batch`` for
part 2 only).
"""
from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import heli_lib
from heli_lib.control.reference import travel_preset
from heli_lib.sim.batched import ParameterBatch, simulate_batch
from heli_lib.sim.scenarios import make_scenario

GOAL_SINGLE, GOAL_BATCH, GOAL_CLI, GOAL_C = 100.0, 10_000.0, 2.0, 1e-12
REPEATS = 5          # compiled single runs timed per preset


def timed(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.1f} (1 min), {five:.1f} (5 min) on {os.cpu_count()} cores"


def single_runs() -> None:
    print(f"1. One 70 s run, full plant with friction, 1 kHz, one core  [{load()}]")
    make_scenario("travel").run(duration=1.0)              # warm-up: load the compiled code
    print(f"   {'preset':10s} {'engine':9s} {'wall s':>7s} {'cpu s':>7s} "
          f"{'x real time (wall / cpu)':>25s} {'max error deg (travel, elev.)':>31s}")
    for name in ("travel", "elevation"):
        res = {}
        for engine in ("python", "compiled"):
            # the compiled run is short enough to repeat: the best of REPEATS (and their
            # median), so that one run slowed by the other users of a shared machine does
            # not stand for the engine
            runs = [timed(lambda: make_scenario(name).run(engine=engine))
                    for _ in range(1 if engine == "python" else REPEATS)]
            r = runs[0][0]
            wall, cpu = min(w for _, w, _ in runs), min(c for _, _, c in runs)
            res[engine] = (r, wall, cpu)
            T = r.t.size * r.meta["Ts"]
            e1, e2 = r.max_errors_deg()
            spread = "" if len(runs) == 1 else (
                f"  (best of {len(runs)}; median {statistics.median(w for _, w, _ in runs):.3f} "
                f"s wall, {statistics.median(c for _, _, c in runs):.3f} s cpu)")
            print(f"   {name:10s} {engine:9s} {wall:7.3f} {cpu:7.3f} {T / wall:13.1f} / "
                  f"{T / cpu:<9.1f} {e1:14.6f}, {e2:.6f}{spread}")
        (a, wa, ca), (b, wb, cb) = res["python"], res["compiled"]
        diff = float(np.abs(a.errors - b.errors).max())
        T = a.t.size * a.meta["Ts"]
        print(f"   {name}: compiled / python speed-up wall {wa / wb:.1f}x, cpu {ca / cb:.1f}x; "
              f"largest error difference {diff:.2e} rad "
              f"({'met' if diff <= 1e-9 else 'NOT met'}: <= 1e-9); "
              f"{T / cb:.0f}x real time on one core (cpu) -> "
              f"{'met' if T / cb >= GOAL_SINGLE else 'NOT met'} (>= {GOAL_SINGLE:.0f}x)")


def batches(quick: bool) -> None:
    import numba

    n, dur, dur_py = 1000, (10.0 if quick else 70.0), (2.0 if quick else 5.0)
    print(f"\n2. Batched Monte Carlo, travel preset, {n} perturbed rigs, "
          f"{numba.get_num_threads()} threads  [{load()}]")
    p = heli_lib.Parameters.default()
    batch = ParameterBatch.perturbed(p, n, seed=0)
    simulate_batch(batch, travel_preset(), duration=0.01)      # warm-up
    rows = []
    for engine, d in (("python", dur_py), ("compiled", dur)):
        r, wall, cpu = timed(lambda: simulate_batch(batch, travel_preset(), duration=d,
                                                    engine=engine))
        rows.append((engine, d, wall, cpu, r))
    print(f"   {'engine':9s} {'rigs x s':>10s} {'wall s':>8s} {'cpu s':>8s} "
          f"{'sim s / wall s':>15s} {'sim s / cpu s':>14s} {'cpu us / rig-sample':>20s} "
          f"{'cores busy':>11s} {'failed':>7s} {'events':>8s}")
    for engine, d, wall, cpu, r in rows:
        samples = n * round(d / 1e-3)          # rig-samples at the 1 ms hold
        # cores busy: cpu / wall, the cores the run kept busy on average (2: both, all along)
        print(f"   {engine:9s} {n:5d} x {d:<3.0f} {wall:8.2f} {cpu:8.2f} {n * d / wall:15.0f} "
              f"{n * d / cpu:14.0f} {cpu / samples * 1e6:20.3f} {cpu / wall:11.2f} "
              f"{int(r.failed.sum()):7d} {r.events:8d}")
    (_, dp, wp, cp, _), (_, dc, wc, cc, rc) = rows
    thr = n * dc / wc
    print(f"   compiled / python throughput: wall {thr / (n * dp / wp):.1f}x, "
          f"cpu {(n * dc / cc) / (n * dp / cp):.1f}x; goal >= {GOAL_BATCH:,.0f} sim s per wall s: "
          f"{thr:,.0f} -> {'met' if thr >= GOAL_BATCH else 'NOT met'}  [{load()}]")


def _children_cpu() -> float:
    """CPU seconds of finished child processes (Unix; NaN elsewhere)."""
    try:
        import resource
    except ImportError:        # Windows
        return float("nan")
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def cli_runs() -> None:
    print(f"\n3. heli sim --scenario travel --out run.csv, end to end  [{load()}]")
    heli = Path(sys.executable).with_name("heli")
    cmd = [str(heli)] if heli.exists() else [sys.executable, "-m", "heli_lib.cli"]
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(d) / "cache"))
        for label, extra, e in (("first run, empty compile cache", ["--quiet"], env),
                                ("second run", ["--quiet"], env),
                                ("third run", ["--quiet"], env),
                                ("fourth, with its progress bar", [], env),
                                ("--engine python", ["--quiet", "--engine", "python"], env)):
            t0 = time.perf_counter()
            c0 = _children_cpu()
            out = subprocess.run(cmd + ["sim", "--scenario", "travel", "--out",
                                        str(Path(d) / "run.csv")] + extra,
                                 env=e, capture_output=True, text=True)
            wall = time.perf_counter() - t0
            cpu = _children_cpu() - c0
            ok = "ok" if out.returncode == 0 else f"FAILED: {out.stderr.strip()[-200:]}"
            goal = ""
            if label == "second run":
                goal = f"  goal <= {GOAL_CLI:.0f} s: {'met' if wall <= GOAL_CLI else 'NOT met'}"
            print(f"   {label:32s} {wall:6.2f} s wall {cpu:6.2f} s cpu  {ok}{goal}")


def c_code() -> None:
    print("\n4. Generated C controller law against the Python controller")
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        print("   no C compiler: skipped")
        return
    import ctypes

    import heli_lib.generated as gen
    from heli_lib.control.controller import FlatnessController

    with tempfile.TemporaryDirectory() as d:
        so = Path(d) / "libheli3dof.so"
        subprocess.run([cc, "-std=c99", "-O2", "-shared", "-fPIC",
                        str(Path(gen.__file__).parent / "heli3dof.c"), "-o", str(so), "-lm"],
                       check=True)
        lib = ctypes.CDLL(str(so))
        ctl = FlatnessController(heli_lib.Parameters.default(), travel_preset())
        kc = np.array(ctl._kc)
        rng = np.random.default_rng(0)
        ptr = ctypes.POINTER(ctypes.c_double)
        worst = 0.0
        for _ in range(2000):
            q = rng.uniform([-7, -0.8, -1.2], [7, 0.8, 1.2])
            dq, xi = rng.normal(size=3), rng.normal(scale=0.2, size=2)
            yd = rng.normal(scale=0.3, size=(2, 5))
            out = np.zeros(7)
            args = [np.ascontiguousarray(a) for a in (q, dq, xi, yd[0], yd[1], kc)]
            lib.heli_control_law(*[a.ctypes.data_as(ptr) for a in args], out.ctypes.data_as(ptr))
            law = ctl.law(0.0, q.tolist(), dq.tolist(), xi.tolist(), yd)
            want = np.array([law.u1, law.u2, law.w, law.e1dd, law.e1ddd])
            worst = max(worst, float(np.max(np.abs(out[:5] - want) / np.maximum(1, np.abs(want)))))
        print(f"   2000 random states: largest relative difference {worst:.2e} "
              f"({'met' if worst <= GOAL_C else 'NOT met'}: <= {GOAL_C:g})")


def main() -> int:
    quick = "--quick" in sys.argv
    if "--batch" in sys.argv:          # the batched Monte Carlo only
        batches(quick)
        return 0
    single_runs()
    batches(quick)
    cli_runs()
    c_code()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
