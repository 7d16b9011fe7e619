#!/usr/bin/python3
"""CARE/DARE timing: poise (C++ via poise_bench, and through the Python module) against
scipy.linalg.solve_continuous_are / solve_discrete_are and Octave's care / dare (control package,
SLICOT SB02OD) on the same matrices (the LCG generator of bench/bench_linalg.cc, bit-identical).

    /usr/bin/python3 bench/compare_linalg.py --build build

Times are CPU time per call (process CPU time in Python and Octave, thread CPU time in
Google Benchmark) with single-threaded OpenBLAS (OPENBLAS_NUM_THREADS=1 is set for every
solver), so that a loaded machine does not distort the comparison.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import timeit

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
import scipy.io
import scipy.linalg as sl

SIZES = (10, 20, 50, 100)
MASK = (1 << 64) - 1


def lcg_matrix(state, rows, cols):
    out = np.empty(rows * cols)
    x = state[0]
    for k in range(rows * cols):
        x = (6364136223846793005 * x + 1442695040888963407) & MASK
        out[k] = 2.0 * (x >> 11) / 9007199254740992.0 - 1.0
    state[0] = x
    return out.reshape(rows, cols)


def make_problem(n, discrete):
    m = n // 5
    st = [1000 + n]
    A = lcg_matrix(st, n, n)
    if discrete:
        A = A * (1.2 * math.sqrt(3.0 / n))
    B = lcg_matrix(st, n, m)
    C = lcg_matrix(st, n, n)
    Q = C.T @ C + np.eye(n)
    R = np.eye(m)
    return A, B, Q, R


def best_time(fn, min_total=0.3):
    """Median per-call time over repeats, each repeat long enough to be timed well."""
    t = timeit.Timer(fn, timer=time.process_time)
    number, _ = t.autorange()
    number = max(1, int(number * min_total / 0.2))
    runs = [x / number for x in t.repeat(repeat=5, number=number)]
    return float(np.median(runs))


def poise_cpp_times(build):
    exe = os.path.join(build, "bin", "poise_bench")
    if not os.path.exists(exe):
        return {}
    out = subprocess.run([exe, "--benchmark_filter=BM_(Care|Dare)/", "--benchmark_format=json",
                          "--benchmark_min_time=0.3"], capture_output=True, text=True)
    if out.returncode != 0:
        out = subprocess.run([exe, "--benchmark_filter=BM_(Care|Dare)/", "--benchmark_format=json"],
                             capture_output=True, text=True)
    try:
        data = json.loads(out.stdout)
    except json.JSONDecodeError:
        return {}
    res = {}
    for b in data.get("benchmarks", []):
        name, n = b["name"].split("/")[:2]
        scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b.get("time_unit", "ns")]
        res[("CARE" if name == "BM_Care" else "DARE", int(n))] = b["cpu_time"] * scale
    return res


def octave_times(problems):
    """Seconds per call of Octave's care/dare, or None when the control package is missing."""
    try:
        ok = subprocess.run(["octave-cli", "--no-gui", "--eval", "pkg load control; disp(7)"],
                            capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if "7" not in ok.stdout:
        return None
    with tempfile.TemporaryDirectory() as d:
        mats = {}
        for (kind, n), (A, B, Q, R) in problems.items():
            tag = f"{kind}{n}"
            mats.update({f"A{tag}": A, f"B{tag}": B, f"Q{tag}": Q, f"R{tag}": R})
        path = os.path.join(d, "p.mat")
        scipy.io.savemat(path, mats)
        lines = ["pkg load control;", f"load('{path}');"]
        for (kind, n) in problems:
            tag = f"{kind}{n}"
            fn = "care" if kind == "CARE" else "dare"
            lines.append(
                f"f = @() {fn}(A{tag}, B{tag}, Q{tag}, R{tag}); f(); k = 0; t0 = cputime;"
                f" while cputime - t0 < 0.5, f(); k = k + 1; end;"
                f" printf('%s %d %.9g\\n', '{kind}', {n}, (cputime - t0) / k);")
        out = subprocess.run(["octave-cli", "--no-gui", "--eval", " ".join(lines)],
                             capture_output=True, text=True, timeout=600)
    res = {}
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] in ("CARE", "DARE"):
            res[(parts[0], int(parts[1]))] = float(parts[2])
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--build", default="build")
    args = ap.parse_args()
    sys.path.insert(0, os.path.join(os.path.abspath(args.build), "python"))
    try:
        import poise
    except ImportError:
        poise = None

    problems = {(k, n): make_problem(n, k == "DARE") for k in ("CARE", "DARE") for n in SIZES}
    cpp = poise_cpp_times(args.build)
    octave = octave_times(problems)
    load = os.getloadavg()
    print("Riccati solvers, median CPU time per call (µs), single-threaded OpenBLAS; "
          "speed-up = other / poise C++; load average at start "
          f"{load[0]:.1f} {load[1]:.1f} {load[2]:.1f}")
    print("| eq | n | m | poise C++ | poise from Python | scipy | Octave care/dare | "
          "scipy / poise | Octave / poise |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for (kind, n), (A, B, Q, R) in problems.items():
        fs = sl.solve_continuous_are if kind == "CARE" else sl.solve_discrete_are
        t_s = best_time(lambda: fs(A, B, Q, R))
        t_py = math.nan
        if poise is not None:
            fp = poise.solve_continuous_are if kind == "CARE" else poise.solve_discrete_are
            t_py = best_time(lambda: fp(A, B, Q, R))
        t_c = cpp.get((kind, n), math.nan)
        t_o = octave.get((kind, n), math.nan) if octave else math.nan
        ref = t_c if math.isfinite(t_c) else t_py

        def us(t):
            return "n/a" if not math.isfinite(t) else f"{t * 1e6:.0f}"

        def ratio(t):
            return "n/a" if not (math.isfinite(t) and math.isfinite(ref)) else f"{t / ref:.1f}×"

        print(f"| {kind} | {n} | {n // 5} | {us(t_c)} | {us(t_py)} | {us(t_s)} | {us(t_o)} | "
              f"{ratio(t_s)} | {ratio(t_o)} |")
    if octave is None:
        print("Octave: the control package is not installed (Debian: octave-control); "
              "column left n/a.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
