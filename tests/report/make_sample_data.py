#!/usr/bin/python3
"""Writes a realistic sample data.json for the poise HTML report (schema in docs/report.md).

The numbers come from a small modal model of a free 0.6 m x 0.6 m plate (three rigid-body modes
and five flexible modes), four actuators, four sensors and one point of interest, so that the
report's figures have the shapes the real demo produces. Fixed seed; numpy only.

usage: make_sample_data.py OUT.json
"""
import json
import sys

import numpy as np

rng = np.random.default_rng(6)
fs = 10000.0
mass = 12.3
L = 0.6
modes_hz = [121.3, 183.7, 247.9, 331.2, 402.6]
zeta = 0.01

act = [[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]]
sen = [[-0.22, 0.0], [0.22, 0.0], [0.0, -0.22], [0.0, 0.22]]
poi = [0.05, 0.12]
dist = [0.18, -0.1]


def shapes(p):
    """Rigid (z, rx, ry) and flexible mode shapes at plate point p (a made-up smooth basis)."""
    x, y = p[0] / L, p[1] / L
    rigid = [1.0, y * 2.0, -x * 2.0]
    flex = [np.cos(np.pi * (k + 1) * x) * np.cos(np.pi * (k % 3) * y) for k in range(5)]
    return np.array(rigid + flex)


def frf(outs, ins, f, n_flex=5):
    """Displacement FRF [out][in][freq] of the modal model (m/N)."""
    w = 2 * np.pi * np.asarray(f)
    s = 1j * w
    H = np.zeros((len(outs), len(ins), len(f)), complex)
    for i, po in enumerate(outs):
        for j, pi in enumerate(ins):
            so, si = shapes(po), shapes(pi)
            for k in range(3):
                H[i, j] += so[k] * si[k] / (mass * s**2)
            for k in range(n_flex):
                wk = 2 * np.pi * modes_hz[k]
                H[i, j] += so[3 + k] * si[3 + k] / (mass * 0.25 * (s**2 + 2 * zeta * wk * s + wk**2))
    return H


outs = sen + [poi]
ins = act + [dist]
in_names = ["u1", "u2", "u3", "u4", "d1"]
out_names = ["y1", "y2", "y3", "y4", "z1"]

lines = np.unique(np.round(np.logspace(np.log10(2), np.log10(1000), 120), 0))
P = 8
G = frf(outs, ins, lines)
noise = (rng.normal(size=G.shape) + 1j * rng.normal(size=G.shape)) * 0.02 * np.abs(G) / np.sqrt(P)
Gm = G + noise
bound = 2.45 * 0.02 * np.abs(G) / np.sqrt(P)

dense = np.logspace(0, np.log10(2000), 400)
P1 = frf(outs, ins, dense, n_flex=0)
P2 = frf(outs, ins, dense, n_flex=1)


def cplx(a):
    return {"re": np.real(a).tolist(), "im": np.imag(a).tolist()}


# |d -> e_z| of the three estimators (true loop): rigid-body estimate misses every mode.
Gt = frf(outs, ins, dense)[4, 4]
e_rb = np.abs(Gt - P1[4, 4])
e_p1 = np.abs(Gt - P1[4, 4]) * (dense / (dense + 20.0))
e_p2 = np.abs(Gt - P2[4, 4]) * (dense / (dense + 20.0))
gl = frf(outs, ins, lines)[4, 4]
p1l = frf(outs, ins, lines, 0)[4, 4]
p2l = frf(outs, ins, lines, 1)[4, 4]


def meas(a):
    a = np.abs(a) * (1 + 0.05 * rng.normal(size=a.shape))
    return {"abs": a.tolist(), "lower": (a * 0.8).tolist(), "upper": (a * 1.25).tolist()}


r = np.logspace(-26, -18, 25)


def trade(scale):
    n = scale * 3e-9 * (1e-22 / r) ** 0.25
    d = scale * 2e-9 * (r / 1e-22) ** 0.25
    return {"r": r.tolist(), "noise_rms": n.tolist(), "disturbance_rms": d.tolist(),
            "total_rms": np.hypot(n, d).tolist(), "recommended_r": 1e-22}


def run(kind):
    t = np.linspace(0, 0.5, 3000)
    if kind == "constant":
        d = np.where(t > 0.05, 1.0, 0.0)
    else:
        f = 10.0 if kind == "sine_10hz" else 140.0
        d = np.sin(2 * np.pi * f * t) * (t > 0.05)
    ring = np.exp(-(t - 0.05).clip(0) * 2 * np.pi * 121.3 * zeta) * np.sin(2 * np.pi * 121.3 * (t - 0.05).clip(0))
    ez = {"rb": (2e-7 * d + 5e-8 * ring).tolist(),
          "P1": (2e-8 * d + 4e-8 * ring + 1e-9 * rng.normal(size=t.size)).tolist(),
          "P2": (5e-9 * d + 5e-9 * ring + 1e-9 * rng.normal(size=t.size)).tolist()}
    tau1, tau2 = 0.01, 0.004
    dh1 = np.zeros_like(d)
    dh2 = np.zeros_like(d)
    dt = t[1] - t[0]
    for k in range(1, t.size):
        dh1[k] = dh1[k - 1] + dt / tau1 * (d[k] - dh1[k - 1])
        dh2[k] = dh2[k - 1] + dt / tau2 * (d[k] - dh2[k - 1])
    dh1 += 0.01 * rng.normal(size=t.size)
    dh2 += 0.01 * rng.normal(size=t.size)
    return {"t": t.tolist(), "d": d.tolist(), "ez": ez, "d_hat": {"P1": dh1.tolist(), "P2": dh2.tolist()}}


def metr(rms):
    return {"rb": {"rms_ez": rms, "max_abs_ma": 3 * rms, "max_msd": 1.2 * rms},
            "P1": {"rms_ez": rms / 8, "max_abs_ma": rms / 3, "max_msd": rms / 7, "d_rel_error": 0.08},
            "P2": {"rms_ez": rms / 30, "max_abs_ma": rms / 10, "max_msd": rms / 25, "d_rel_error": 0.02}}


period = 10000
t_sig = np.arange(2000) / fs * (period / 2000)
amp = np.full(lines.size, 0.1)
sig = sum(a * np.cos(2 * np.pi * f * t_sig + rng.uniform(0, 2 * np.pi)) for a, f in zip(amp, lines))
sig = sig / np.max(np.abs(sig))

data = {
    "title": "poise demo: built-in prototype stage (sample data)",
    "stage": {"fs_hz": fs, "modes_hz": modes_hz, "rigid_modes": 3, "mass_kg": mass,
              "plate": {"length_x_m": L, "length_y_m": L, "thickness_m": 0.06},
              "actuators": act, "sensors": sen, "poi": poi, "disturbance": dist},
    "excitation": {"fs_hz": fs, "period": period, "freq_hz": lines.tolist(), "amplitude": amp.tolist(),
                   "crest_factor": 1.7, "signal": sig.tolist(), "signal_t": t_sig.tolist()},
    "frf": {"freq_hz": lines.tolist(), "inputs": in_names, "outputs": out_names,
            "re": np.real(Gm).tolist(), "im": np.imag(Gm).tolist(), "bound": bound.tolist(), "periods": P},
    "models": {"freq_hz": dense.tolist(), "P1": dict(cplx(P1), states=6),
               "P2": dict(cplx(P2), states=8, resonance_hz=121.3, damping=0.01)},
    "error_response": {"freq_hz": dense.tolist(), "rb": e_rb.tolist(), "P1": e_p1.tolist(), "P2": e_p2.tolist()},
    "error_response_measured": {"freq_hz": lines.tolist(), "rb": meas(gl - p1l),
                                "P1": meas((gl - p1l) * lines / (lines + 20)),
                                "P2": meas((gl - p2l) * lines / (lines + 20))},
    "tradeoff": {"P1": trade(1.0), "P2": trade(0.4), "rb": {"noise_rms": 1.1e-9, "disturbance_rms": 4.0e-8}},
    "time_domain": {k: run(k) for k in ["constant", "sine_10hz", "sine_140hz"]},
    "metrics": {"constant": metr(2e-7), "sine_10hz": metr(1.4e-7), "sine_140hz": metr(3e-7)},
    "settings": {"stage": {"fs_hz": fs, "plate": {"length_x_m": L, "thickness_m": 0.06}, "modes": 5},
                 "excitation": {"periods": P, "f_min_hz": 2, "f_max_hz": 1000, "crest_factor_target": 1.7},
                 "observer": {"r": 1e-22, "disturbance_model": "constant", "q_d": 1.0},
                 "seed": 6},
}

with open(sys.argv[1], "w") as fh:
    json.dump(data, fh)
