#!/usr/bin/python3
"""Real measured data, not made for poise (tests/data/*/PROVENANCE.md): the automatic model order
on lab measurements of flexible structures, against an independent reference computed here with
numpy and scipy (a local single-mode rational fit around each resonance peak, by
scipy.optimize.least_squares on the complex FRF; no poise code).

1. DaISy 96-009, a flexible robot arm: one period (1024 samples) of an odd multisine, the
   measured reaction torque in, the arm's acceleration out, no sample rate given (taken as
   1024 Hz, so frequencies are in bins). `poise frf` on the one period (noise from the free even
   lines), then `poise fit --modes auto`: both resonances within 0.5 % of the reference, at most
   two extra modes in the band.
2. pyuff's measurement.uff: three accelerance FRFs (UFF dataset 58) of an undocumented structure,
   0–1000 Hz at 1 Hz. `poise fit --frf --modes auto` (no covariance: relative misfit, no
   low-frequency emphasis for measured forces): every resonance the reference finds within
   0.5 % in the fitted model, at most two extra.
3. DaISy 96-013, a steel subframe: two simultaneous white-noise shaker forces (measured) and 28
   accelerometers, one record of 8523 samples at 1024 Hz. `poise frf --lpm` with both forces as
   the references of one record (the multi-reference LPM), then `poise fit --modes auto`: every
   mode of an independent input-output subspace identification (PO-MOESP in numpy, poles
   stable over orders 30–70) in 10–500 Hz (DaISy's stated range; 15 modes) within 0.5 %, at
   most two extra.

usage: realdata_test.py --poise BUILD/bin/poise --source SRC --out OUT_DIR
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np
from scipy.optimize import least_squares

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


def sdof_fit(f, H, f_peak, half_width=0.12):
    """The natural frequency of the resonance near f_peak: H(ω)/(jω)² (displacement per force) on
    the lines within ±half_width of f_peak fitted by (a0 + a1 s)/(s² + 2ζω0 s + ω0²) + b0 + b1 s,
    s = jω, complex a and b, by nonlinear least squares on the relative residual."""
    sel = np.abs(f - f_peak) <= half_width * f_peak
    w = 2 * np.pi * f[sel]
    s = 1j * w
    R = H[sel] / s**2
    scale = np.abs(R)

    def model(x):
        w0, z = x[0], x[1]
        a0, a1, b0, b1 = x[2] + 1j * x[3], x[4] + 1j * x[5], x[6] + 1j * x[7], x[8] + 1j * x[9]
        return (a0 + a1 * s / w0) / (s**2 + 2 * z * w0 * s + w0**2) * w0**2 + b0 + b1 * s / w0

    def res(x):
        e = (model(x) - R) / scale
        return np.concatenate([e.real, e.imag])

    k = np.argmax(np.abs(R))
    x0 = np.zeros(10)
    x0[0], x0[1] = w[k], 0.02
    x0[2] = np.abs(R[k]) * 0.04
    sol = least_squares(res, x0, x_scale="jac", max_nfev=4000)
    return sol.x[0] / (2 * np.pi)


def peaks(f, mag, fmin, fmax, prominence=4.0):
    """Local maxima of mag (dB) within [fmin, fmax] that stand prominence dB above the lower of
    their two neighbouring minima."""
    db = 20 * np.log10(mag)
    out = []
    for i in range(1, len(f) - 1):
        if not (fmin <= f[i] <= fmax) or not (db[i] > db[i - 1] and db[i] >= db[i + 1]):
            continue
        lo = i
        while lo > 0 and db[lo - 1] <= db[lo]:
            lo -= 1
        hi = i
        while hi < len(f) - 1 and db[hi + 1] <= db[hi]:
            hi += 1
        if db[i] - max(db[lo], db[hi]) >= prominence:
            out.append(f[i])
    return out


def subspace_modes(u, y, fs, band, block_rows=24, orders=(30, 40, 50, 60, 70)):
    """The modes of an input-output subspace identification (PO-MOESP: Verhaegen 1994; the LQ
    factor of the block Hankel matrices [U_f; U_p; Y_p; Y_f], the SVD of the part of Y_f that the
    past explains beyond U_f, A from the shift invariance of the observability matrix), at
    several orders: the poles in @p band with 0 < ζ < 5 % that recur within 0.2 % at every order
    from the second on. numpy only."""
    u = u / u.std(0)
    y = y / y.std(0)
    N, m = u.shape
    p = y.shape[1]
    i = block_rows
    j = N - 2 * i + 1

    def hank(x, start):
        return np.vstack([x[start + q:start + q + j].T for q in range(i)])

    H = np.vstack([hank(u, i), hank(u, 0), hank(y, 0), hank(y, i)])
    L = np.linalg.qr(H.T, mode="r").T
    a0, b0 = m * i, m * i + (m + p) * i
    U, S, _ = np.linalg.svd(L[b0:, a0:b0], full_matrices=False)
    per_order = []
    for n in orders:
        G = U[:, :n] * np.sqrt(S[:n])
        A = np.linalg.lstsq(G[:-p], G[p:], rcond=None)[0]
        lam = np.log(np.linalg.eigvals(A).astype(complex)) * fs
        lam = lam[lam.imag > 0]
        f, z = np.abs(lam) / (2 * np.pi), -lam.real / np.abs(lam)
        per_order.append(sorted(f[(f >= band[0]) & (f <= band[1]) & (z > 0) & (z < 0.05)]))
    stable = []
    for f0 in per_order[-1]:
        if all(any(abs(f - f0) <= 2e-3 * f0 for f in fo) for fo in per_order[1:]):
            stable.append(f0)
    return stable


def compare(label, found, reference, tol=0.005, max_extra=2, band=None):
    used = [False] * len(found)
    for fr in reference:
        errs = [abs(f - fr) / fr if not used[j] else np.inf for j, f in enumerate(found)]
        j = int(np.argmin(errs)) if errs else -1
        ok = j >= 0 and errs[j] <= tol
        check(ok, f"{label}: reference mode {fr:.4g} Hz not found within {100 * tol} % (poise: {found})")
        if ok:
            used[j] = True
        print(f"{label}: reference {fr:.5g} Hz, poise {found[j] if j >= 0 else float('nan'):.5g} Hz")
    extra = [f for j, f in enumerate(found) if not used[j] and (band is None or band[0] <= f <= band[1])]
    check(len(extra) <= max_extra, f"{label}: {len(extra)} extra modes in the band: {extra}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--poise", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)

    def poise(*argv):
        r = subprocess.run([a.poise] + list(argv), capture_output=True, text=True, cwd=a.out)
        check(r.returncode == 0, f"poise {' '.join(argv)}: exit {r.returncode}: {r.stderr[-1500:]}")
        return r

    def fitted_modes(frf, model):
        """`poise fit --frf FRF --modes auto`: the fitted model's mode frequencies (Hz)."""
        r = poise("fit", "--frf", frf, "--modes", "auto", "--out", model)
        print(r.stderr[-3000:])
        path = os.path.join(a.out, model)
        if not os.path.exists(path):
            return []
        with open(path) as fh:
            return [m["freq_hz"] for m in json.load(fh)["fit"]["modes"]]

    # 1. The robot arm: one period of an odd multisine.
    d = np.loadtxt(os.path.join(a.source, "tests/data/daisy_robot_arm/robot_arm.dat"))
    u, y = d[:, 0], d[:, 1]
    fs, N = 1024.0, len(u)
    # The excitation r: the odd multisine the torque follows (99.8 % of its energy lies on the
    # odd bins), i.e. the torque's odd bins down to 1 % of the largest; its even bins are free.
    U, Y = np.fft.rfft(u), np.fft.rfft(y)
    fb = np.arange(len(U)) * fs / N
    exc = (np.arange(len(U)) % 2 == 1) & (np.abs(U) >= 1e-2 * np.abs(U).max())
    r_exc = np.fft.irfft(np.where(exc, U, 0.0), n=N)
    rec = os.path.join(a.out, "robot_arm.csv")
    with open(rec, "w") as fh:
        fh.write("# poise time record\n# fs_hz = %g\n# period = %d\n# excited = u1\n" % (fs, N))
        fh.write("# input_kind = measured\n# y_kind = acceleration\nr,u:u1,y:y1\n")
        for k in range(N):
            fh.write("%.17g,%.17g,%.17g\n" % (r_exc[k], u[k], y[k]))
    poise("frf", rec, "--transient", "0", "--out", "arm_frf.json")
    found = fitted_modes("arm_frf.json", "arm_model.json")
    # The reference: the one period's DFT on the excited (odd) lines, H = Y/U (accelerance).
    f_e, H_e = fb[exc], (Y / U)[exc]
    ref = [sdof_fit(f_e, H_e, fp) for fp in peaks(f_e, np.abs(H_e), f_e[2], f_e[-3], prominence=10.0)]
    print("robot arm reference:", ref)
    check(len(ref) == 2, f"robot arm: the reference finds {len(ref)} resonances, expected 2")
    compare("robot arm", found, ref, band=(f_e[0], f_e[-1]))

    # 2. pyuff's measurement.uff: three accelerance FRFs, no covariance.
    uff = os.path.join(a.source, "tests/data/pyuff_measurement/measurement.uff")
    found = fitted_modes(uff, "uff_model.json")
    # The reference from the file's numbers, read here as text (dataset 58: 11 header lines,
    # then real/imaginary pairs, four numbers a line).
    lines = open(uff).read().splitlines()
    Hs, i = [], 0
    while i < len(lines):
        if lines[i].strip() == "58":
            npts = int(lines[i + 7].split()[1])
            vals = []
            j = i + 12
            while len(vals) < 2 * npts:
                vals += [float(v) for v in lines[j].split()]
                j += 1
            Hs.append(np.array(vals[0::2]) + 1j * np.array(vals[1::2]))
            i = j
        else:
            i += 1
    check(len(Hs) == 3, f"pyuff: expected 3 datasets 58, read {len(Hs)}")
    f_u = np.arange(len(Hs[0])) * 1.0
    keep = f_u >= 10.0
    Hm = np.array(Hs)[:, keep]
    fk = f_u[keep]
    mag = np.sqrt(np.mean(np.abs(Hm / (1j * 2 * np.pi * fk) ** 2) ** 2, axis=0))
    ref = []
    for fp in peaks(fk, mag, 20.0, 980.0, prominence=6.0):
        k = int(np.argmax([np.abs(h[np.argmin(np.abs(fk - fp))]) for h in Hm]))
        ref.append(sdof_fit(fk, Hm[k], fp, half_width=0.06))
    print("pyuff reference:", ref)
    check(len(ref) >= 5, f"pyuff: the reference finds {len(ref)} resonances, expected at least 5")
    compare("pyuff", found, ref, band=(fk[0], fk[-1]))

    # 3. The steel subframe: two shakers at once, 28 accelerometers, one non-periodic record.
    from scipy.io import loadmat, savemat
    sf = loadmat(os.path.join(a.source, "tests/data/daisy_steel_subframe/flexibleStructure.mat"))
    sf = sf["flexibleStructure"]
    u, y = sf[:, :2] - sf[:, :2].mean(0), sf[:, 2:] - sf[:, 2:].mean(0)
    rec = os.path.join(a.out, "subframe.mat")
    savemat(rec, {"fs": 1024.0, "period": 0.0, "r": u, "u": u, "y": y,
                  "u_names": np.array(["f1", "f2"], dtype=object),
                  "y_kind": "acceleration", "input_kind": "measured"})
    band = (10.0, 500.0)  # DaISy: "Frequency Range: 10-512 Hz"
    poise("frf", "--lpm", rec, "--fmin", str(band[0]), "--fmax", str(band[1]),
          "--out", "subframe_frf.mat")
    found = fitted_modes("subframe_frf.mat", "subframe_model.json")
    ref = subspace_modes(u, y, 1024.0, band)
    print("subframe reference (PO-MOESP):", ref)
    check(len(ref) >= 14, f"subframe: the subspace reference finds {len(ref)} modes, expected ≥ 14")
    compare("subframe", found, ref, band=band)

    if failures:
        print(f"realdata: {len(failures)} failure(s)")
        return 1
    print("realdata: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
