"""Closed-loop simulation speed: the simulator against a straightforward RK4 loop, and the
batched Monte-Carlo mode.

Side by side in one run, on the full plant with stick-slip friction, encoder quantization,
the velocity estimator and the flatness controller sampled at 1 kHz with zero-order hold:

1. ``heli_lib.sim`` (Bogacki-Shampine, first same as last: three evaluations of the
   generated plant terms per sample, stick/slip events located within the step), over the
   whole 70 s travel manoeuvre; also its RK4 variant. Goal: at least 20 times faster than
   real time on one core.
2. A straightforward loop: classical RK4 per sample on the public ``HelicopterModel`` API
   (``mass_matrix``, ``coriolis_matrix``, ``gravity_vector``, ``input_matrix``, a numpy
   solve per stage), friction modes switched at sample boundaries only. Run on the first
   15 s (it is slow); the ratio compares the cost per sample on that same window.
3. The batched mode (its numpy code, ``engine="python"``): N perturbed rigs at once,
   throughput in simulated seconds per wall second against the scalar loop's.

The compiled engine (the default of scenarios and batches) is measured against these in
``bench/bench_compiled.py``.

Both wall and CPU (``process_time``) seconds are printed: on a shared, loaded machine the
wall time includes waiting for a core, the CPU time is what one core spent.

Run: ``python bench/bench_simulation.py``.
"""
from __future__ import annotations

import time

import numpy as np

import heli_lib
from heli_lib.control.controller import FlatnessController
from heli_lib.control.estimator import VelocityEstimator
from heli_lib.control.reference import travel_preset
from heli_lib.sim.batched import ParameterBatch, simulate_batch
from heli_lib.sim.closed_loop import simulate
from heli_lib.sim.friction import StickSlip, settle_modes
from heli_lib.sim.plant import FullPlant
from heli_lib.sim.scenarios import make_scenario
from heli_lib.sim.sensors import Encoders

GOAL = 20.0
BASELINE_WINDOW = 15.0


class BaselinePlant:
    """Classical RK4 on the public model API, numpy per stage; the plant interface that
    :func:`heli_lib.sim.closed_loop.simulate` drives (q, v, actuator, advance)."""

    name = "baseline"

    def __init__(self, params):
        self.model = heli_lib.HelicopterModel(params)
        self.fr = StickSlip.from_params(params)
        self.actuator = params.actuator
        self.reset()

    def reset(self, q=(0.0, 0.0, 0.0), v=(0.0, 0.0, 0.0)):
        self.q, self.v = list(q), list(v)
        self.stuck = [x == 0.0 for x in v]
        self.dirs = [1.0] * 3

    def _forces(self, q, v, F):
        m = self.model
        D = m.mass_matrix(q)
        rhs = m.input_matrix(q) @ F - m.coriolis_matrix(q, v) @ v - m.gravity_vector(q)
        return D, rhs

    def _acc(self, q, v, F):
        D, rhs = self._forces(q, v, F)
        a, _ = self.fr.accel(tuple(D.ravel()), tuple(rhs), tuple(v), self.stuck, self.dirs)
        return np.array(a)

    def advance(self, V, h, n_sub=1):
        F = np.array(self.actuator.thrusts(V[0], V[1]))
        q, v = np.array(self.q), np.array(self.v)
        D, rhs = self._forces(q, v, F)
        self.stuck, self.dirs, vv = settle_modes(self.fr, tuple(D.ravel()), tuple(rhs),
                                                 tuple(v), self.stuck, self.dirs)
        v = np.array(vv)
        k1q, k1v = v, self._acc(q, v, F)
        k2q, k2v = v + h / 2 * k1v, self._acc(q + h / 2 * k1q, v + h / 2 * k1v, F)
        k3q, k3v = v + h / 2 * k2v, self._acc(q + h / 2 * k2q, v + h / 2 * k2v, F)
        k4q, k4v = v + h * k3v, self._acc(q + h * k3q, v + h * k3v, F)
        self.q = list(q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q))
        self.v = list(v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v))


def timed(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def run_loop(plant, duration):
    p = heli_lib.Parameters.default()
    ref = travel_preset()
    return simulate(plant, FlatnessController(p, ref), ref, duration=duration,
                    encoders=Encoders(), estimator=VelocityEstimator(1e-3))


def main() -> int:
    p = heli_lib.Parameters.default()
    T = travel_preset().duration
    print(f"Closed loop, travel preset, 1 kHz hold, full plant with friction, quantized "
          f"encoders, velocity estimator, flatness controller")
    rows = []
    full = {}
    for method, repeats in (("bs3", 3), ("rk4", 1)):
        walls, cpus = [], []
        for _ in range(repeats):   # best of a few: the machine is shared
            res, wall, cpu = timed(lambda: run_loop(FullPlant(p, method=method), T))
            walls.append(wall)
            cpus.append(cpu)
        full[method] = res
        rows.append((f"heli_lib.sim {method}, {T:.0f} s" + (f" (best of {repeats})"
                                                           if repeats > 1 else ""),
                     T, min(walls), min(cpus)))
    win = {}
    for name, make in (("heli_lib.sim bs3", lambda: FullPlant(p)),
                       ("straightforward RK4", lambda: BaselinePlant(p))):
        res, wall, cpu = timed(lambda: run_loop(make(), BASELINE_WINDOW))
        win[name] = (res, wall, cpu)
        rows.append((f"{name}, first {BASELINE_WINDOW:.0f} s", BASELINE_WINDOW, wall, cpu))
    print(f"{'loop':46s} {'wall s':>8s} {'cpu s':>8s} {'x real time (wall / cpu)':>26s}")
    for name, sim_s, wall, cpu in rows:
        print(f"{name:46s} {wall:8.2f} {cpu:8.2f} {sim_s / wall:12.1f} / {sim_s / cpu:.1f}")
    fast, base = win["heli_lib.sim bs3"], win["straightforward RK4"]
    print(f"speed-up against the straightforward RK4 loop (same {BASELINE_WINDOW:.0f} s): "
          f"wall {base[1] / fast[1]:.1f}x, cpu {base[2] / fast[2]:.1f}x")
    cpu_factor = T / rows[0][3]
    print(f"goal >= {GOAL:.0f}x real time on one core (cpu, bs3, {T:.0f} s): "
          f"{cpu_factor:.1f}x -> {'met' if cpu_factor >= GOAL else 'NOT met'}")
    d = np.abs(full["bs3"].q - full["rk4"].q).max()
    dw = np.abs(fast[0].q - base[0].q).max()
    print(f"agreement: bs3 vs rk4 over {T:.0f} s {d:.2e} rad; bs3 vs straightforward RK4 "
          f"(events at sample boundaries only) over {BASELINE_WINDOW:.0f} s {dw:.2e} rad")
    for name in ("travel", "elevation"):
        res = make_scenario(name).run()
        e1, e2 = res.max_errors_deg()
        print(f"{name} preset: max tracking error travel {e1:.3f} deg, elevation {e2:.3f} deg")

    print("\nBatched Monte-Carlo mode (perturbed rigs, travel preset)")
    scalar_thr = T / rows[0][2]
    print(f"{'runs':>6s} {'sim s each':>10s} {'wall s':>8s} {'cpu s':>8s} "
          f"{'sim s / wall s':>15s} {'x scalar':>9s} {'failed':>7s}")
    for n, dur in ((100, 5.0), (1000, 2.0), (5000, 1.0)):
        batch = ParameterBatch.perturbed(p, n, seed=0)
        res, wall, cpu = timed(lambda: simulate_batch(batch, travel_preset(), duration=dur,
                                                      engine="python"))
        thr = n * dur / wall
        print(f"{n:6d} {dur:10.1f} {wall:8.2f} {cpu:8.2f} {thr:15.1f} {thr / scalar_thr:9.1f} "
              f"{int(res.failed.sum()):7d}")
    print(f"(scalar loop: {scalar_thr:.1f} simulated s per wall s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
