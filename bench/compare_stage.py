#!/usr/bin/python3
"""Closed-loop simulation of the default stage: poise (exact ZOH per modal block, O(n) per step)
against scipy.signal.dlsim on the dense discrete closed loop of the same size (same plant, same
controller, inputs sensor noise and hood force), timed in the same run."""
import argparse
import os
import sys
import time

import numpy as np

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--build", default="build")
parser.add_argument("--samples", type=int, default=100000)
args = parser.parse_args()
sys.path.insert(0, os.path.join(os.path.abspath(args.build), "python"))

import poise  # noqa: E402
from scipy import signal  # noqa: E402


def best_of(fn, repeat=3):
    """Best CPU time (user + system of this process) of repeat runs: parallel load on the
    machine inflates wall time but hardly the CPU time of a single-threaded run."""
    t = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        t.append(time.process_time() - t0)
    return min(t)


t_build = best_of(lambda: poise.Stage(poise.default_stage_config()), 5)
stage = poise.Stage(poise.default_stage_config())
N = args.samples
ts = 1.0 / stage.config.fs_hz

# The dense discrete closed loop of the same size: ZOH plant (scipy), discrete controller,
# inputs [sensor noise (ny); d], outputs [y; z].
p = stage.standard_plant()
nu, ny = p["nu"], p["ny"]
Ad, Bd, Cd, Dd, _ = signal.cont2discrete((p["A"], p["B"], p["C"], p["D"]), ts, method="zoh")
ctl = stage.controller()
Ac, Bc, Cc, Dc = ctl.A, ctl.B, ctl.C, ctl.D
Cy = Cd[:ny]
np_, nc = Ad.shape[0], Ac.shape[0]
# u = Cc xc − Dc (Cy x + n);  xc+ = Ac xc − Bc (Cy x + n)
A = np.block([[Ad - Bd[:, :nu] @ Dc @ Cy, Bd[:, :nu] @ Cc], [-Bc @ Cy, Ac]])
B = np.block([[-Bd[:, :nu] @ Dc, Bd[:, nu:]], [-Bc, np.zeros((nc, 1))]])
C = np.block([[Cd, np.zeros((Cd.shape[0], nc))]])
D = np.zeros((C.shape[0], B.shape[1]))
rng = np.random.default_rng(1)
w = np.hstack([1e-9 * rng.standard_normal((N, ny)), np.ones((N, 1))])
sys_cl = (A, B, C, D, ts)
t_dlsim = best_of(lambda: signal.dlsim(sys_cl, w), 3)
t_poise = best_of(lambda: poise.simulate_closed_loop(stage, N, sensor_noise_m=1e-9,
                                                    constant_n=1.0), 7)
# Same loop, same answer (noise-free, constant hood force): z after N samples.
ref = signal.dlsim(sys_cl, np.hstack([np.zeros((N, ny)), np.ones((N, 1))]))[1][:, ny]
got = poise.simulate_closed_loop(stage, N, sensor_noise_m=0.0, constant_n=1.0)["z"][:, 0]
err = np.max(np.abs(ref - got)) / np.max(np.abs(ref))

print(f"closed loop: {A.shape[0]} states ({np_} plant, {nc} controller), {N} samples")
print(f"{'case (best CPU time)':44s} {'time':>10s} {'samples/s':>12s}")
print(f"{'build default stage (FE + modes)':44s} {t_build*1e3:8.1f} ms {'':>12s}")
print(f"{'poise simulate_closed_loop':44s} {t_poise*1e3:8.1f} ms {N/t_poise:12.3g}")
print(f"{'scipy.signal.dlsim (dense closed loop)':44s} {t_dlsim*1e3:8.1f} ms {N/t_dlsim:12.3g}")
print(f"speed-up poise / dlsim: {t_dlsim/t_poise:.1f}x   (max relative z difference {err:.1e})")
