"""Benchmark of the model: cold symbolic derivation, and one evaluation of D, C, g, B with
the generated code against plain ``sympy.lambdify`` (numpy, no cse), side by side."""
from __future__ import annotations

import statistics
import subprocess
import sys
import time
import timeit

COLD = ("import time; t = time.perf_counter(); from heli_lib.symbolic import model as M; "
        "M.mass_matrix(); M.coriolis_matrix(); M.gravity_vector(); M.input_matrix(); "
        "M.input_matrix(modified=True); print(time.perf_counter() - t)")


def cold_derivation(repeats: int = 3) -> list[float]:
    """Seconds for the full derivation in a fresh interpreter (nothing cached)."""
    return [float(subprocess.run([sys.executable, "-c", COLD], capture_output=True, text=True,
                                 check=True).stdout) for _ in range(repeats)]


def per_call(fn, number: int = 2000, repeat: int = 7) -> float:
    """Median seconds per call."""
    return statistics.median(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main() -> None:
    import sympy as sp

    from heli_lib import HelicopterModel, Parameters
    from heli_lib.generated import model_math
    from heli_lib.symbolic import model as M

    cold = cold_derivation()
    print(f"cold symbolic derivation of D, C, g, B (fresh process): median {statistics.median(cold):.2f} s "
          f"(runs {', '.join(f'{c:.2f}' for c in cold)}; goal < 10 s)")

    m = HelicopterModel(Parameters.default())
    q, dq = (0.1, 0.2, 0.3), (0.3, -0.2, 0.1)
    p, k = m.p, m.k
    qs, dqs = M.coordinates()
    ps = list(M.parameter_symbols().values())
    t0 = time.perf_counter()
    plain = {
        "D": sp.lambdify([qs, ps], M.mass_matrix(), "numpy"),
        "C": sp.lambdify([qs, dqs, ps], M.coriolis_matrix(), "numpy"),
        "g": sp.lambdify([qs, ps], M.gravity_vector(), "numpy"),
        "B": sp.lambdify([qs, ps], M.input_matrix(), "numpy"),
    }
    print(f"(plain lambdify set-up {time.perf_counter() - t0:.2f} s)")
    cases = {
        "D": (lambda: model_math.mass_matrix(q, k), lambda: plain["D"](q, p)),
        "C": (lambda: model_math.coriolis_matrix(q, dq, k), lambda: plain["C"](q, dq, p)),
        "g": (lambda: model_math.gravity_vector(q, k), lambda: plain["g"](q, p)),
        "B": (lambda: model_math.input_matrix(q, k), lambda: plain["B"](q, p)),
    }
    print(f"{'term':<6}{'generated (µs)':>16}{'plain lambdify (µs)':>22}{'speed-up':>10}")
    tot_g = tot_p = 0.0
    for name, (fg, fp) in cases.items():
        tg, tp = per_call(fg), per_call(fp)
        tot_g, tot_p = tot_g + tg, tot_p + tp
        print(f"{name:<6}{tg * 1e6:>16.2f}{tp * 1e6:>22.2f}{tp / tg:>10.1f}")
    print(f"{'all':<6}{tot_g * 1e6:>16.2f}{tot_p * 1e6:>22.2f}{tot_p / tot_g:>10.1f}")
    ta = per_call(lambda: m.acceleration(q, dq, (0.5, 0.5)))
    print(f"forward dynamics (D, C q' + g, B, 3x3 Cholesky) on generated code: {ta * 1e6:.2f} µs")


if __name__ == "__main__":
    main()
