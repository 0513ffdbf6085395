"""Controller step: generated code (math, cse) against plain sympy.lambdify (numpy, no cse).

Both evaluate the same laws (29), (32) on the same inputs, side by side in one run; the
script prints the medians per call and their ratio, and checks that both agree. It also
times the whole ``FlatnessController.step`` (reference evaluation, saturation, integrators)
during a transition and in a hold. Goal: median of the generated law at most 2 µs (CPU).
Last, the extended law (asymmetric rig, friction compensation) against the paper's, as a
ratio measured in the same run.

Run: ``python bench/bench_controller.py``.
"""
from __future__ import annotations

import statistics
import time

import numpy as np
import sympy as sp

from heli_lib import Parameters
from heli_lib.symbolic.controller_codegen import _args, function_exprs
from heli_lib.control.controller import FlatnessController
from heli_lib.control.reference import travel_preset
from heli_lib.generated import controller_math

GOAL_US = 2.0


def median_us(fn, calls: int = 2000, repeats: int = 31) -> tuple[float, float]:
    """Medians over ``repeats`` batches of the wall and the CPU time per call, µs.

    The CPU time (``process_time``) is what one core spends; on a shared, loaded machine
    the wall time also holds the time the process waited for a core.
    """
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(calls):
            fn()
        wall.append((time.perf_counter() - t0) / calls * 1e6)
        cpu.append((time.process_time() - c0) / calls * 1e6)
    return statistics.median(wall), statistics.median(cpu)


def main() -> int:
    p = Parameters.default()
    ref = travel_preset()
    ctl = FlatnessController(p, ref)
    t = 20.0                                    # inside the travel transition
    q, dq, xi = [0.6, 0.01, 0.02], [0.2, -0.01, 0.03], [0.001, -0.002]
    r1, r2 = ref.jets(t, 4)
    c, k = ctl.coefficients.as_tuple(), ctl.gains.as_tuple()

    # baseline: the same expressions, plain lambdify to numpy without cse
    args = _args()
    names, exprs, _ = function_exprs()["control_law"]
    flat_syms = [s for a in names for s in args[a][1]]
    base = sp.lambdify(flat_syms, exprs, modules="numpy", cse=False)
    flat_vals = [*q, *dq, *xi, *r1, *r2, *c, *k]

    kc = controller_math.control_constants(c, k)
    got = controller_math.control_law_fast(q, dq, xi, r1, r2, kc)
    want = base(*flat_vals)
    np.testing.assert_allclose(got, [float(v) for v in want], rtol=1e-10)

    t_gen = median_us(lambda: controller_math.control_law_fast(q, dq, xi, r1, r2, kc))
    t_base = median_us(lambda: base(*flat_vals), calls=500)
    ctl.reset()
    t_step = median_us(lambda: ctl.step(t, q, dq))
    yd = ref.evaluate(t)
    ctl.reset()
    t_pre = median_us(lambda: ctl.step(t, q, dq, yd))
    ctl.reset()
    t_hold = median_us(lambda: ctl.step(60.0, q, dq))

    from heli_lib.control.batch import BatchFlatnessController
    N = 100
    batch = BatchFlatnessController(p, ref, N)
    Q = np.tile(np.array(q)[:, None], (1, N))
    DQ = np.tile(np.array(dq)[:, None], (1, N))
    t_batch = median_us(lambda: batch.step(t, Q, DQ, yd), calls=200)

    # the extended (27): a rig with its body 5 mm off the pitch axis, friction compensated
    import dataclasses
    b1, b2, b3 = p.bodies
    p_asym = p.replace(bodies=(b1, b2, dataclasses.replace(b3, com=b3.com + np.array([0.0, 0.005, 0.0]))))
    ctl_ext = FlatnessController(p_asym, ref, friction_compensation=True)
    kce = controller_math.control_constants_ext(ctl_ext.coefficients.as_extended_tuple(), k)
    tau = ctl_ext.torques(r1, r2, dq)
    t_ext = median_us(lambda: controller_math.control_law_fast_ext(q, dq, xi, r1, r2, tau, kce))
    ctl_ext.reset()
    t_ext_step = median_us(lambda: ctl_ext.step(t, q, dq, yd))

    def row(label, v):
        print(f"  {label:<36s} {v[0]:8.2f} µs wall   {v[1]:8.2f} µs CPU")

    print("controller law (29), (32), one evaluation, median per call:")
    row("generated (math, cse, hoisted consts)", t_gen)
    row("sympy.lambdify (numpy, no cse)", t_base)
    print(f"  ratio baseline / generated           {t_base[0] / t_gen[0]:8.1f} x wall"
          f"   {t_base[1] / t_gen[1]:8.1f} x CPU")
    print(f"  goal <= {GOAL_US:.0f} µs (CPU), {t_gen[1]:.2f} µs: {'met' if t_gen[1] <= GOAL_US else 'NOT met'}")
    print("FlatnessController.step (reference, law, saturation, integrators):")
    row("transition, reference evaluated", t_step)
    row("transition, reference precomputed", t_pre)
    row("hold, reference evaluated", t_hold)
    print(f"BatchFlatnessController.step, {N} runs at once (numpy):")
    row(f"per call ({N} runs)", t_batch)
    row("per run", (t_batch[0] / N, t_batch[1] / N))
    print("extended law (asymmetric rig, friction compensated) against the paper's:")
    row("generated extended law", t_ext)
    row("step, reference precomputed", t_ext_step)
    print(f"  ratio extended / paper's law         {t_ext[0] / t_gen[0]:8.2f} x wall"
          f"   {t_ext[1] / t_gen[1]:8.2f} x CPU")
    print(f"  ratio extended / paper's step        {t_ext_step[0] / t_pre[0]:8.2f} x wall"
          f"   {t_ext_step[1] / t_pre[1]:8.2f} x CPU")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
