"""``python -m heli_lib.fast``: compile the kernels now and cache them (after installing or
updating heli_lib), so that no later run waits for the compiler; prints where the cache is.
"""
from __future__ import annotations

import sys
import time


def main() -> int:
    t0 = time.perf_counter()
    import heli_lib
    from heli_lib.control.reference import elevation_preset
    from heli_lib.sim.batched import ParameterBatch, simulate_batch
    from heli_lib.sim.scenarios import make_scenario

    from ._jit import cache_dir

    # the kernels of the default runs (model observer); the same kernels run the filter
    res = make_scenario("elevation").run(duration=0.01, engine="compiled")
    simulate_batch(ParameterBatch.perturbed(heli_lib.Parameters.default(), 2),
                   elevation_preset(), duration=0.01, engine="compiled")
    # the log writer's loops, which the first logged run would otherwise compile
    from ..logformat import as_logged, format_rows
    format_rows([[0.1, 2.0, -3e-7]])
    as_logged([0.1, 2.0])
    where = cache_dir()
    print(f"heli_lib.fast: kernels ready in {time.perf_counter() - t0:.1f} s "
          f"({res.meta['engine']}); cache: {where if where else 'none (not writable)'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
