#!/usr/bin/python3
"""FRF estimation from 10 periods x 10 000 samples of 5 inputs and 8 outputs (5 SIMO
experiments): poise (poise_bench, BM_IdentEstimateFrf_10x10000_5in_8out) against the same
computation in numpy, timed in the same run: np.fft.rfft per period, mean and covariance over
periods on the excited lines, P = Y U^-1 per line and the first-order covariance propagation
cov(vec P) = sum_e (a_e a_e^H) kron (T C_e T^H)."""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--build", default="build")
parser.add_argument("--repeat", type=int, default=5)
args = parser.parse_args()

N, P, NU, NY = 10000, 10, 5, 8
rng = np.random.default_rng(3)
bins = np.arange(1, 151)
k = np.arange(N)
r = np.zeros(N)
for b, a, ph in zip(bins, np.linspace(1, 0.1, 150), rng.uniform(0, 2 * np.pi, 150)):
    r += a * np.cos(2 * np.pi * b * k / N + ph)
r = np.tile(r, P)
mix = rng.standard_normal((NY, NU))
records = []
for e in range(NU):
    w = 1e-3 * rng.standard_normal((N * P, NU))
    w[:, e] += r
    v = w @ mix.T + 1e-3 * rng.standard_normal((N * P, NY))
    records.append(np.hstack([v, w]))  # samples x (8 outputs + 5 inputs)


def estimate(records):
    nw = NY + NU
    means = np.empty((NU, len(bins), nw), complex)
    covs = np.empty((NU, len(bins), nw, nw), complex)
    for e, x in enumerate(records):
        X = np.fft.rfft(x.reshape(P, N, nw), axis=1)[:, bins, :] * (2.0 / N)  # P x L x nw
        m = X.mean(axis=0)
        d = X - m
        means[e] = m
        covs[e] = np.einsum("pla,plb->lab", d, d.conj()) / (P * (P - 1))
    G = np.empty((len(bins), NY, NU), complex)
    C = np.zeros((len(bins), NY * NU, NY * NU), complex)
    for l in range(len(bins)):
        Y = means[:, l, :NY].T
        U = means[:, l, NY:].T
        Uinv = np.linalg.inv(U)
        Pl = Y @ Uinv
        G[l] = Pl
        T = np.hstack([np.eye(NY), -Pl])
        for e in range(NU):
            S = T @ covs[e, l] @ T.conj().T
            a = Uinv[e, :]
            C[l] += np.kron(np.outer(a, a.conj()), S)
    return G, C


estimate(records)  # warm-up
times = []
for _ in range(args.repeat):
    t0 = time.process_time()
    estimate(records)
    times.append(time.process_time() - t0)
numpy_ms = 1e3 * min(times)

bench = os.path.join(args.build, "bin", "poise_bench")
poise_ms = float("nan")
fit_ms = float("nan")
if os.path.exists(bench):
    # The periodic estimator's benchmark by its exact name (BM_IdentEstimateFrfLpm_* share the
    # prefix).
    out = subprocess.run([bench, "--benchmark_filter=BM_Ident(EstimateFrf_10x10000_5in_8out|FitP2)",
                          "--benchmark_format=json"], capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    for b in data["benchmarks"]:
        unit = {"ms": 1.0, "us": 1e-3, "ns": 1e-6, "s": 1e3}[b["time_unit"]]
        if b["name"].startswith("BM_IdentEstimateFrf_10x10000_5in_8out"):
            poise_ms = b["cpu_time"] * unit
        if b["name"].startswith("BM_IdentFitP2"):
            fit_ms = b["cpu_time"] * unit
else:
    print(f"(no {bench}; build the poise_bench target)", file=sys.stderr)

print("| case | poise (CPU ms) | numpy (CPU ms) | numpy/poise |")
print("| --- | ---: | ---: | ---: |")
print(f"| FRF, 10 periods x 10000 samples, 5 in x 8 out | {poise_ms:.1f} | {numpy_ms:.1f} | "
      f"{numpy_ms / poise_ms:.2f} |")
print(f"| P2 fit of the default stage's FRF (5x5, 150 lines) | {fit_ms:.1f} | - | - |")
