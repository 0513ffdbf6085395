"""Benchmark: the four-case configuration-flatness analysis of the helicopter.

Prints the time of the symbolic model (D, P, U; built once per process and cached), of each
case of :func:`heli_lib.flatness.analyze` and of the whole analysis, against the goal of
30 s. Side by side, as a baseline, SymPy's own ``Matrix.rank(simplify=True)`` on the same
distribution V (vector form for diagonal D, lowered form D V for the full D(q)); it gives
no proof of either bound and is cut off after ``--baseline-timeout`` seconds.

Run: ``python bench/bench_flatness.py [--baseline-timeout 20]``
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import time

GOAL_S = 30.0


def _model_time() -> float:
    from heli_lib.symbolic import model

    t = time.perf_counter()
    model.mass_matrix()
    model.input_codistribution(False)
    model.input_codistribution(True)
    model.potential_energy()
    return time.perf_counter() - t


def _baseline(modified: bool, full: bool, out) -> None:
    from heli_lib.flatness.helicopter import analyze_helicopter

    rep = analyze_helicopter(modified, full)
    M = rep.V_lowered if full else rep.V
    t = time.perf_counter()
    r = M.rank(simplify=True)
    out.put((r, time.perf_counter() - t))


def baseline(modified: bool, full: bool, timeout: float):
    """(rank, seconds) of SymPy's rank, or (None, timeout) if it did not finish."""
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    proc = ctx.Process(target=_baseline, args=(modified, full, out))
    proc.start()
    proc.join(timeout + 30)  # the process first rebuilds the model and the analysis
    if proc.is_alive():
        proc.terminate()
        proc.join()
        return None, timeout
    return out.get() if not out.empty() else (None, timeout)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--baseline-timeout", type=float, default=20.0,
                    help="seconds allowed for each SymPy rank baseline (0: skip)")
    args = ap.parse_args(argv)

    from heli_lib.flatness.helicopter import CASES, analyze_helicopter

    t_model = _model_time()
    print(f"symbolic model (D, P, U), built once: {t_model:7.2f} s")
    total = 0.0
    rows = []
    for label, mod, full in CASES:
        t = time.perf_counter()
        rep = analyze_helicopter(mod, full, seed=args.seed)
        dt = time.perf_counter() - t
        total += dt
        rows.append((label, mod, full, rep.rank, dt))
        print(f"{label:34s} rank V = {rep.rank}  {rep.verdict():24s} {dt:7.2f} s")
    print(f"four-case analysis: {total:.2f} s (with model: {total + t_model:.2f} s); "
          f"goal {GOAL_S:.0f} s, ratio to goal {(total + t_model) / GOAL_S:.3f}")
    if args.baseline_timeout > 0:
        print(f"baseline SymPy Matrix.rank(simplify=True), cut off at "
              f"{args.baseline_timeout:.0f} s:")
        for label, mod, full, rank, dt in rows:
            r, tb = baseline(mod, full, args.baseline_timeout)
            if r is None:
                print(f"  {label:34s} did not finish in {tb:.0f} s "
                      f"(ratio > {tb / dt:.0f}x slower)")
            else:
                agree = "agrees" if r == rank else f"DISAGREES (sympy says {r})"
                print(f"  {label:34s} rank {r} {agree}, {tb:7.2f} s, ratio {tb / dt:6.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
