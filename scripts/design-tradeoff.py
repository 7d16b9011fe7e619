#!/usr/bin/python3
"""The trade between the 10 Hz and the 140 Hz figures of the designed inferential loop
(docs/method.md §8, "What limits the 10 Hz figure"): the design on a reduced model of the default
stage (rigid body, the first flexible mode and the static compliance of the others, the unit
test's observer) for several asked ratios ρ(10 Hz) and margins, each checked on the true plant.

usage: scripts/design-tradeoff.py [BUILD_DIR]     (default: build; needs its Python module)
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(sys.argv[1] if len(sys.argv) > 1 else "build", "python"))
import poise  # noqa: E402

stage = poise.Stage()
fb = poise.DofFeedback.from_stage(stage)
ts = fb.ts
P = stage.standard_plant()["system"]
Pd = poise.c2d(P, ts)
A, B, C = np.array(P.A), np.array(P.B), np.array(P.C)
keep = 2 * (3 + 1)  # states [q, q̇] per mode: three rigid modes and the first flexible one
D = -C[:, keep:] @ np.linalg.solve(A[keep:, keep:], B[keep:, :])
reduced = poise.StateSpace(A[:keep, :keep], B[:keep, :], C[:, :keep], D, 0.0,
                           [c.name for c in P.inputs], [c.name for c in P.outputs],
                           [c.group for c in P.inputs], [c.group for c in P.outputs])
tuning = poise.ObserverTuning()
tuning.r = 3e-22
observer = poise.design_observer(reduced, poise.DisturbanceModel.integrator(1), tuning, ts)
grid = poise.margin_grid(ts, stage.modes_hz(), stage.damping[3:])
loop = poise.InferentialOptions(blend_hz=20.0)


def response(k):
    """|z/d| of the hood force on the true plant at 10 and 140 Hz."""
    cl = poise.close_inferential_loop(Pd, k).select("d", "z")
    g = poise.frequency_response(cl, freq_hz=np.array([10.0, 140.0])).response
    return np.abs(np.array(g)).reshape(-1)


conventional = response(poise.inferential_controller(fb, None))
print("| asked ρ(10) | margin asked | status | f_c | true 10 Hz ratio | true 140 Hz ratio | true margins (input, output) |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for margin in (0.45, 0.40):
    for target in (0.45, 0.40, 0.35, 0.25):
        spec = poise.InferentialDesignSpec()
        spec.modulus_margin, spec.target_ratio = margin, target
        d = poise.design_inferential_loop(stage, observer, loop, spec)
        k = poise.inferential_controller(d.feedback, observer, loop)
        s = poise.loop_stability(Pd, k, grid)
        q = response(k) / conventional
        print(f"| {target:.2f} | {margin:.2f} | {d.status} | {d.shapes[0].bandwidth_hz:.1f} Hz | {q[0]:.3f} | {q[1]:.3f} | "
              f"{s.modulus_margin:.3f}, {s.modulus_margin_output:.3f} |", flush=True)
