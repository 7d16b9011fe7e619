#!/usr/bin/python3
"""poise.solve_continuous_are against scipy.linalg.solve_continuous_are from Python, wall clock.

The issue's target: at n = 20, m = 4 (A and B standard normal from a seeded numpy generator,
Q = I, R = I) poise is at least 5× faster than scipy, both measured as the best of 200 calls
with time.perf_counter in one run, single-threaded OpenBLAS for both.

    PYTHONPATH=build/python /usr/bin/python3 bench/compare_care_python.py
    PYTHONPATH=build/python /usr/bin/python3 bench/compare_care_python.py -n 10 -m 2 --calls 500
    /usr/bin/python3 bench/compare_care_python.py --build build   # as bench/compare.py runs it

Both solvers get the same arrays; the script also prints the relative residual of both
solutions (poise's definition, docs/riccati.md) so that a faster solve cannot hide a worse one.
"""
import argparse
import os
import sys
import time

os.environ["OPENBLAS_NUM_THREADS"] = "1"  # before numpy loads OpenBLAS

import numpy as np
import scipy.linalg as sl


def make_problem(n, m, seed):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    return A, B, np.eye(n), np.eye(m)


def best_wall_time(fn, calls):
    """Best of `calls` single calls, seconds (one warm-up call first)."""
    fn()
    best = float("inf")
    for _ in range(calls):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def relative_residual(A, B, Q, R, X):
    """‖Res‖_F / (‖Q‖_F + 2‖AᵀX‖_F + ‖XBR⁻¹BᵀX‖_F), as in docs/riccati.md."""
    AtX = A.T @ X
    G = X @ B @ np.linalg.solve(R, B.T @ X)
    res = AtX + AtX.T - G + Q
    return np.linalg.norm(res) / (np.linalg.norm(Q) + 2 * np.linalg.norm(AtX) + np.linalg.norm(G))


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-n", type=int, default=20)
    ap.add_argument("-m", type=int, default=4)
    ap.add_argument("--calls", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--target", type=float, default=5.0, help="required speed-up")
    ap.add_argument("--build", help="build directory whose python/ holds poise (else PYTHONPATH)")
    args = ap.parse_args()
    if args.build:
        sys.path.insert(0, os.path.join(os.path.abspath(args.build), "python"))
    import poise

    A, B, Q, R = make_problem(args.n, args.m, args.seed)
    t_p = best_wall_time(lambda: poise.solve_continuous_are(A, B, Q, R), args.calls)
    t_s = best_wall_time(lambda: sl.solve_continuous_are(A, B, Q, R), args.calls)
    r_p = relative_residual(A, B, Q, R, poise.solve_continuous_are(A, B, Q, R))
    r_s = relative_residual(A, B, Q, R, sl.solve_continuous_are(A, B, Q, R))
    ratio = t_s / t_p
    load = os.getloadavg()
    print(f"CARE n = {args.n}, m = {args.m}, seed {args.seed}, best of {args.calls} calls "
          f"(time.perf_counter), OPENBLAS_NUM_THREADS=1, load average {load[0]:.1f}")
    print(f"  poise.solve_continuous_are        {t_p * 1e3:8.3f} ms   residual {r_p:.1e}")
    print(f"  scipy.linalg.solve_continuous_are {t_s * 1e3:8.3f} ms   residual {r_s:.1e}")
    print(f"  scipy / poise = {ratio:.2f}×  (target ≥ {args.target:g}×: "
          f"{'met' if ratio >= args.target else 'NOT met'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
