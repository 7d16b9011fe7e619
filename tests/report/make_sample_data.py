#!/usr/bin/python3
"""Writes a realistic sample data.json for the poise HTML report (schema in docs/report.md).

The numbers come from a small modal model of a free 0.6 m x 0.6 m plate (three rigid-body modes
and five flexible modes), four actuators, four sensors and one point of interest, so that the
report's figures have the shapes the real demo produces; the sections of the measured-data
pipeline (`poise auto`: sensor noise, model-order search, r chosen on the records) are added
with made-up but plausible numbers, so that the sample has every section. Fixed seed; numpy only.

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


def inferential():
    loops = {"conventional": (0.61, 42.3, 1.0), "P1": (0.59, 42.6, 0.99), "P2": (0.60, 41.1, 0.98),
             "P2_dob": (0.29, 37.4, 0.4), "P2_design": (0.45, 39.4, 0.46)}
    f = np.logspace(-1, np.log10(4990), 400)
    t = np.linspace(0, 2.0, 2000)
    sens, series, metrics = {"freq_hz": f.tolist()}, {}, {}
    for k, (mm, fm, gain) in loops.items():
        sens[k] = (1 / np.hypot(1 - np.exp(-(f / fm) ** 2), mm * np.exp(-np.log(f / fm) ** 2))).clip(0, 1 / mm).tolist()
    for c, (amp, f0) in {"constant": (3.3e-7, 0), "sine_10hz": (8.4e-6, 10), "sine_140hz": (1e-7, 140),
                         "setpoint": (2.4e-8, 0)}.items():
        setpoint = 2e-6 * np.clip((t - 1.0) / 0.1, 0, 1) if c == "setpoint" else 0 * t
        series[c] = {"t": t.tolist(), "setpoint": setpoint.tolist(), "z_error": {}}
        metrics[c] = {}
        for k, (_, _, gain) in loops.items():
            g = gain if c != "constant" else (1.0 if k == "conventional" else 4e-4)
            e = amp * g * (np.sin(2 * np.pi * f0 * t) if f0 else np.exp(-t / 0.3) * 0 + 1) + 1e-10 * rng.normal(size=t.size)
            series[c]["z_error"][k] = e.tolist()
            metrics[c][k] = {"rms_z": float(np.sqrt(np.mean(e[t > 1] ** 2))), "max_abs_ma": float(np.max(np.abs(e[t > 1])))}
    # Both sides (the output side's figures of the demo: the d̂ loop's is small, with its direction).
    out_side = {"conventional": (0.61, 42.0), "P1": (0.59, 43.0), "P2": (0.59, 41.0), "P2_dob": (0.03, 6.2),
                "P2_design": (0.45, 38.9)}
    sens_out = {"freq_hz": f.tolist()}
    for k, (mm, fm) in out_side.items():
        sens_out[k] = (1 / np.hypot(1 - np.exp(-(f / fm) ** 2), mm * np.exp(-np.log(f / fm) ** 2))).clip(0, 1 / mm).tolist()
    L = {}
    for k, (mm, fm, _) in loops.items():
        mo, fo = out_side[k]
        L[k] = {"stable": True, "modulus_margin": mm, "modulus_margin_hz": fm, "max_abs_pole": 0.9993, "states": 30,
                "modulus_margin_input": mm, "modulus_margin_input_hz": fm,
                "modulus_margin_output": mo, "modulus_margin_output_hz": fo,
                "frf_check": {"stable": True, "resolved": True, "winding": 0, "closed_loop_unstable": 0,
                              "modulus_margin_input": 0.99 * mm, "modulus_margin_input_hz": fm,
                              "modulus_margin_output": 0.99 * mo, "modulus_margin_output_hz": fo,
                              "worst_case": {"input": 0.95 * mm, "input_hz": fm, "output": 0.95 * mo, "output_hz": fo}}}
        if mo < 0.5 and k != "P2_design":
            L[k]["output_direction"] = {"re": [0.5, -0.5, 0.5, -0.5], "im": [0, 0, 0, 0]}
    # The designed loop (docs/method.md §8): its specification, shapes and figures on the model.
    shapes = [{"dof": d, "bandwidth_hz": 37.6, "integrator_ratio": 0.041, "lead_ratio": 4.92, "lowpass_ratio": 50.0,
               "notch_hz": n} for d, n in (("heave", 209.9), ("roll", 299.6), ("pitch", 299.6))]
    L["P2_design"]["design"] = {
        "status": "met", "spec": {"target_hz": 10.0, "target_ratio": 0.45, "above_hz": 140.0, "modulus_margin": 0.45},
        "shapes": shapes, "evaluations": 399,
        "model": {"target_ratio": 0.446, "above_ratio": 1.0, "stable": True, "modulus_margin_input": 0.453,
                  "modulus_margin_input_hz": 40.0, "modulus_margin_output": 0.450, "modulus_margin_output_hz": 38.9},
        "baseline_model": {"target_ratio": 0.97, "above_ratio": 1.0, "stable": True, "modulus_margin_input": 0.596,
                           "modulus_margin_input_hz": 41.1, "modulus_margin_output": 0.594, "modulus_margin_output_hz": 38.9}}
    return {"transient_s": 1.0, "window_s": 0.01, "sensitivity": sens, "sensitivity_output": sens_out, "runs": series,
            "metrics": metrics, "loops": L}


period = 10000
t_sig = np.arange(2000) / fs * (period / 2000)
amp = np.full(lines.size, 0.1)
sig = sum(a * np.cos(2 * np.pi * f * t_sig + rng.uniform(0, 2 * np.pi)) for a, f in zip(amp, lines))
sig = sig / np.max(np.abs(sig))


# The measured-data pipeline (`poise auto`): sensor noise, the model-order search and r chosen
# on the records. Sensor noise as the FRF estimate pools it on the free bins of [fs/4, fs/2).
sigma = np.array([2.1e-9, 1.8e-9, 2.4e-9, 2.0e-9])
sensor_noise = {"channels": out_names[:4], "sigma_m": sigma.tolist(), "source": "records",
                "band_hz": [fs / 4, fs / 2 - 1.0]}


def order(k, f, z, stable, physical, cost, ratio, frac, accepted, verdict):
    return {"modes": k, "cost": cost, "cost_ratio": ratio,
            "fraction_within_bound": frac, "accepted": accepted, "verdict": verdict,
            "freq_hz": f, "damping": z, "stable": stable, "physical": physical}


# The stabilization diagram of a 5-reference pLSCF over orders 5 … 150: three modes whose chains
# start at orders 15, 25 and 40 and settle; poles that fit noise scatter over the band (physical
# but not linked, or linked for a few orders only), and some lie outside the physical band.
rng_d = np.random.default_rng(12)  # its own stream: the rest of the sample stays as it was
true_modes = [(121.3, 0.0100), (183.7, 0.0102), (248.1, 0.0111)]
starts = [15, 25, 40]
diagram_poles, clusters = [], []
for i, ((f0, z0), o0) in enumerate(zip(true_modes, starts)):
    n = 0
    for o in range(o0, 151, 5):
        e = 0.02 * np.exp(-(o - o0) / 30.0)
        diagram_poles.append([o, f0 * (1 + e * rng_d.normal()), z0 * (1 + 10 * e * rng_d.normal()), True, o > o0, i])
        n += 1
    clusters.append({"id": i, "freq_hz": f0, "damping": z0, "size": n, "first_order": o0, "last_order": 150})
for o in range(5, 151, 5):
    for _ in range(o // 25):
        f = float(rng_d.uniform(5.0, 400.0))
        diagram_poles.append([o, f, float(rng_d.uniform(0.002, 0.3)), bool(rng_d.uniform() < 0.7),
                              bool(rng_d.uniform() < 0.2), -1])
p1_row = order(0, [], [], [], [], 4817320.6, 0.0, 0.04, False, "P1: rigid body + compliance")
p2_row = order(3, [121.3, 183.7, 248.1], [0.0100, 0.0102, 0.0111], [True] * 3, [True] * 3,
               64233.9, 64233.9 / 4817320.6, 0.52, True, "the diagram's 3 modes refined together")
orders = [p1_row, p2_row]
stabilization = {
    "band_hz": [float(lines[0]), float(lines[-1])], "chosen": 3, "rigid_rank": 3,
    "rank_decision": "rank 3: χ² of the linear fits at the 3 candidate poles: r = 0 9.1e+09 r = 1 "
                     "2.2e+09 r = 2 6.3e+08 r = 3 7.4e+04 r = 4 7.1e+04",
    "rank_scores": [{"rank": r, "cost": c, "accepted": r == 3}
                    for r, c in enumerate([9.1e9, 2.2e9, 6.3e8, 7.4e4, 7.1e4])],
    "rule": "pLSCF on 150 lines, 5 input references, orders 5…150; a mode is a chain of ≥ 8 poles "
            "in 2.04–450 Hz with 0.0001 ≤ ζ ≤ 0.2, linked across orders within 1 % (frequency), "
            "30 % (damping) and MAC ≥ 0.9",
    "decision": "3 modes (121.3 Hz, 183.7 Hz, 248.1 Hz) from the stabilization diagram, 3 mode "
                "clusters of ≥ 8 poles; rank 3",
    "diagram": {"method": "pLSCF", "references": 5, "orders": [5, 150], "allowed_hz": [2.04, 450.0],
                "min_cluster_size": 8,
                "pole_columns": ["order", "freq_hz", "damping", "physical", "stable", "cluster"],
                "poles": diagram_poles, "clusters": clusters, "rule": "pLSCF"},
    "modes": [{"freq_hz": 121.3021, "freq_std_hz": 0.0041, "damping": 0.01003, "damping_std": 3.1e-5},
              {"freq_hz": 183.6978, "freq_std_hz": 0.0062, "damping": 0.01018, "damping_std": 3.9e-5},
              {"freq_hz": 248.1033, "freq_std_hz": 0.0093, "damping": 0.01107, "damping_std": 4.4e-5}],
    "warnings": ["P1: the model lies outside the 95 % bounds on 96 % of the (line, element) pairs "
                 "(more than 50 %); median relative error 0.41"],
    "orders": orders}

# J(r) on the records, r = r0·10^(−4 … +4), two points per decade; r0 = σ̄²·Ts. Each record's
# RMS is a noise part falling with r, a disturbance part rising with it and a model-error floor;
# P1 (no modes) keeps improving towards low gain, so its choice lies on the grid's edge.
scored = ["u1_multisine", "u2_multisine", "u3_multisine", "u4_multisine", "d1_multisine"]
r0 = float(np.mean(sigma**2) / fs)
r_grid = r0 * 10.0 ** np.arange(-4.0, 4.01, 0.5)
w_noise = np.array([1.0, 0.9, 1.1, 1.0, 0.6])
w_dist = np.array([0.15, 0.2, 0.15, 0.2, 1.0])


def measured(floor, noise_scale, dist_scale, dist_slope):
    x = r_grid / r0
    per = np.sqrt((w_noise[:, None] * noise_scale * x[None, :] ** -0.25) ** 2
                  + (w_dist[:, None] * dist_scale * x[None, :] ** dist_slope) ** 2
                  + (floor * (1 + 0.1 * np.arange(len(scored)))[:, None]) ** 2)
    J = np.sqrt(np.mean(per**2, axis=0))
    i = int(np.argmin(J))
    return per, J, i


per1, J1, i1 = measured(6e-9, 8e-9, 3e-9, -0.05)
per2, J2, i2 = measured(1.2e-9, 4e-9, 1.5e-9, 0.3)
per2[:, 0] = np.nan  # the design at the smallest r failed
J2[0] = np.nan


def side(per, J, dist_scale, noise_scale):
    """The error budget J(r) = √(disturbance² + noise²) (the criterion), and the RMS per record."""
    nan = lambda a: [None if not np.isfinite(v) else float(v) for v in a]
    x = r_grid / r0
    dist = dist_scale * x ** 0.25
    noise = noise_scale * x ** -0.3
    crit = np.hypot(dist, noise)
    crit[~np.isfinite(J)] = np.nan
    i = int(np.nanargmin(crit))
    return {"r": r_grid.tolist(), "criterion_kind": "budget", "criterion": nan(crit),
            "disturbance_rms": nan(np.where(np.isfinite(crit), dist, np.nan)),
            "noise_rms": nan(np.where(np.isfinite(crit), noise, np.nan)),
            "rms_ez": nan(J), "record_rms_ez": [nan(p) for p in per], "budget_record": "d1",
            "band_hz": [1.0, 150.0], "chosen_r": float(r_grid[i]), "noise_matched_r": r0,
            "at_edge": i in (0, r_grid.size - 1)}


tradeoff_measured = {"records": scored, "q": 1.0,
                     "rb": {"rms_ez": 3.5e-8, "disturbance_rms": 3.0e-8, "noise_rms": 1.4e-9,
                            "total_rms": 3.0e-8},
                     "P1": side(per1, J1, 4e-9, 1e-13), "P2": side(per2, J2, 1.5e-9, 1.2e-9)}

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
    "error_response_gain": {"freq_hz": dense.tolist(), "model": "P2", "rb": {"abs": e_rb.tolist()},
                            "low": {"r": 1e-19, "abs": (e_p2 * 4).tolist()},
                            "chosen": {"r": 1e-22, "abs": e_p2.tolist()},
                            "high": {"r": 1e-25, "abs": (e_p2 / 4).tolist()}},
    "error_response_measured": {"freq_hz": lines.tolist(), "rb": meas(gl - p1l),
                                "P1": meas((gl - p1l) * lines / (lines + 20)),
                                "P2": meas((gl - p2l) * lines / (lines + 20))},
    "tradeoff": {"P1": trade(1.0), "P2": trade(0.4), "rb": {"noise_rms": 1.1e-9, "disturbance_rms": 4.0e-8}},
    "stabilization": stabilization,
    "noise": sensor_noise,
    "tradeoff_measured": tradeoff_measured,
    "time_domain": {k: run(k) for k in ["constant", "sine_10hz", "sine_140hz"]},
    "metrics": {"constant": metr(2e-7), "sine_10hz": metr(1.4e-7), "sine_140hz": metr(3e-7)},
    "inferential_control": inferential(),
    "settings": {"stage": {"fs_hz": fs, "plate": {"length_x_m": L, "thickness_m": 0.06}, "modes": 5},
                 "excitation": {"periods": P, "f_min_hz": 2, "f_max_hz": 1000, "crest_factor_target": 1.7},
                 "observer": {"r": 1e-22, "disturbance_model": "constant", "q_d": 1.0},
                 "seed": 6},
}

with open(sys.argv[1], "w") as fh:
    json.dump(data, fh)
