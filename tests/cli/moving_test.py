#!/usr/bin/python3
"""A moving point of interest on measured data (docs/method.md §9), end to end with the `poise`
binary: the virtual stage only writes records — multisine experiments at the [scan] grid and
one moving record along the scan path — and the measured-data commands do the rest:
`fit --records` (the position-dependent model), `design --position-model` (the scheduled
observer), `validate --scheduled` (ẑ_RB(ρ), the fixed and the scheduled observer along the
moving record), `export --c` (the scheduled observer's C header, compiled). The figures asked of
`poise scan` must hold here too: the scheduled observer's RMS e_ẑ at most 0.5 of the fixed
observer's and at most 0.1 of ẑ_RB's. Bad input is refused with exit code 2 and one line
naming the file.

Both paths hold the figures in the native and the portable (sanitizer) build: step by step
0.409 and 0.040 (native) and 0.410 and 0.040 (portable), `poise auto` the same. (`fit
--records` once dropped no transient period by default and gave 0.505 and 0.111 in the portable
build; docs/hardening.md.)

usage: moving_test.py --poise BUILD/bin/poise --out OUT_DIR [--source SOURCE_DIR]
"""
import argparse
import glob
import json
import os
import shutil
import subprocess
import sys

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)
    return cond


def scan_figures(summary, who):
    """The scan record's figures in @p summary, printed, and the issue's two ratios checked."""
    m = summary.get("moving", {}).get("records", {}).get("scan", {})
    rb, fixed, sched = (m.get(k, {}).get("rms_ez", float("nan")) for k in ("rb", "fixed", "scheduled"))
    print(f"{who}: RMS e_z rb {rb:.4g} m, fixed {fixed:.4g} m, scheduled {sched:.4g} m; "
          f"scheduled/fixed {sched / fixed:.3f}, scheduled/rb {sched / rb:.4f}")
    check(sched <= 0.5 * fixed, f"{who}: scheduled ≤ 0.5 × fixed: {sched} vs {fixed}")
    check(sched <= 0.1 * rb, f"{who}: scheduled ≤ 0.1 × ẑ_RB: {sched} vs {rb}")
    return m


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--poise", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--source")
    args = ap.parse_args()
    out = os.path.abspath(args.out)
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    P = os.path.abspath(args.poise)

    def poise(*argv, code=0):
        r = subprocess.run([P, "-q"] + list(argv), capture_output=True, text=True, cwd=out)
        check(r.returncode == code,
              f"poise {' '.join(argv)}: exit {r.returncode}, expected {code}; stderr: {r.stderr.strip()}")
        return r

    def refused(argv, needle):
        r = subprocess.run([P, "-q"] + argv, capture_output=True, text=True, cwd=out)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        check(r.returncode == 2, f"{argv}: exit {r.returncode}, expected 2; stderr {r.stderr.strip()}")
        check(len(lines) == 1 and needle in lines[0], f"{argv}: expected one stderr line with {needle!r}, got {lines}")

    # The simulator writes records, as a user's hardware would: the scan's settings of
    # `poise scan` (8 periods after one transient period at each of the 3 x 3 grid positions).
    poise("excite", "--out", "excitation.json")
    poise("experiment", "--scan-grid", "--excitation", "excitation.json", "--periods", "8",
          "--transient", "1", "--out", "grid")
    poise("experiment", "--scan", "--out", "scan")
    records = sorted(glob.glob(os.path.join(out, "grid", "pos_*", "experiment_*.mat")))
    check(len(records) == 45, f"9 positions x 5 experiments, got {len(records)}")
    check(os.path.exists(os.path.join(out, "scan", "scan.mat")), "the moving record")

    # From here on only the measured-data commands, on the files.
    poise("fit", "--records", *records, "--modes", "auto", "--out", "position_model.json")
    poise("design", "--position-model", "position_model.json", "--fs", "10000",
          "--out", "scheduled.json")
    info = json.loads(poise("design", "--position-model", "position_model.json", "--fs", "10000",
                            "--out", "scheduled.mat", "--json").stdout)
    check(info.get("designs", 0) >= 1000 and info["schedule_grid"][0] * info["schedule_grid"][1] == info["designs"],
          f"a 1 cm grid over the scan's extent: {info}")
    r = poise("validate", "scan/scan.mat", "--position-model", "position_model.json",
              "--scheduled", "scheduled.json", "--transient", "0.2", "--json",
              "--out", "moving.json", "--report", "moving.html")
    s = json.loads(r.stdout) if r.returncode == 0 else {}
    m = scan_figures(s, "validate")
    check(m.get("switches", 0) > 100, f"hand-overs along the scan: {m.get('switches')}")
    check(os.path.getsize(os.path.join(out, "moving.html")) > 10000, "the report")
    # The MAT scheduled observer gives the same figures as the JSON one.
    r2 = poise("validate", "scan/scan.mat", "--position-model", "position_model.json",
               "--scheduled", "scheduled.mat", "--transient", "0.2", "--json", "--out", "moving_mat.json")
    s2 = json.loads(r2.stdout) if r2.returncode == 0 else {}
    check(s2.get("moving", {}).get("records", {}).get("scan") == m, "the MAT file validates as the JSON one")
    # The position model as MAT reads back to the same schedule.
    poise("fit", "--records", *records, "--modes", "auto", "--out", "position_model.mat")
    poise("design", "--position-model", "position_model.mat", "--fs", "10000", "--spacing", "0.05",
          "--out", "coarse.json")
    poise("validate", "scan/scan.mat", "--position-model", "position_model.mat",
          "--scheduled", "coarse.json", "--out", "coarse_validation.json")

    # The C header of the scheduled observer compiles as C89 with warnings as errors.
    poise("export", "--observer", "coarse.json", "--c", "coarse.h")
    with open(os.path.join(out, "use.c"), "w") as f:
        f.write('#include "coarse.h"\nint main(void) {\n  coarse_state s;\n'
                '  double u[COARSE_NU] = {0}, y[COARSE_NY] = {0}, z[COARSE_NZ], d[COARSE_ND];\n'
                '  coarse_reset(&s, 0.0, 0.0);\n  coarse_step(&s, u, y, 0.01, 0.0, z, d);\n'
                '  return (int)(s.switches + (long)(z[0] != 0.0) + (long)(d[0] != 0.0));\n}\n')
    cc = subprocess.run(["cc", "-std=c89", "-pedantic", "-Wall", "-Wextra", "-Werror", "-o", "use", "use.c"],
                        cwd=out, capture_output=True, text=True)
    check(cc.returncode == 0, f"the scheduled header compiles: {cc.stderr}")
    if cc.returncode == 0:
        check(subprocess.run([os.path.join(out, "use")]).returncode == 0, "zero inputs give zero estimates")

    # One command: poise auto on the records of every position and the moving record does the
    # chain above in one call (the chain at the centre position, the position model with the
    # order from the data, the scheduled observer, the moving record's validation). The same
    # figures are asked (measured: 0.409 and 0.040).
    r = poise("auto", *records, "scan/scan.mat", "--out", "auto", "--json")
    s = json.loads(r.stdout[:r.stdout.rfind("}") + 1]) if r.returncode == 0 else {}
    m = scan_figures(s, "auto")
    check(len(s.get("positions", {}).get("identified", [])) == 9, "auto: nine positions identified")
    for f in ("position_model.json", "scheduled_observer.json", "moving_report.html", "report.html",
              "summary.json", "observer_p2.json"):
        check(os.path.exists(os.path.join(out, "auto", f)), f"auto wrote {f}")
    # Its files are the measured-data commands' own: the scheduled observer it wrote validates
    # the moving record to the same figures.
    r3 = poise("validate", "scan/scan.mat", "--position-model", "auto/position_model.json",
               "--scheduled", "auto/scheduled_observer.json", "--transient", "0.2", "--json",
               "--out", "moving_auto.json")
    s3 = json.loads(r3.stdout) if r3.returncode == 0 else {}
    check(s3.get("moving", {}).get("records", {}).get("scan") == m, "auto's files validate as auto did")
    # A record that says neither where it was measured nor where it moved is refused by name.
    poise("experiment", "--operating", "--duration", "0.5", "--out", "op")
    refused(["auto", *records, "op/operating.mat", "--out", "auto_bad"], "operating")

    # Bad input: refused by name, nothing half written.
    with open(os.path.join(out, "broken.json"), "w") as f:
        f.write('{"format": "poise.position_model", "rigid_rank": 3}')
    refused(["design", "--position-model", "broken.json", "--fs", "10000", "--out", "x.json"], "broken.json")
    check(not os.path.exists(os.path.join(out, "x.json")), "no observer from a broken model")
    refused(["validate", records[0], "--position-model", "position_model.json", "--scheduled",
             "scheduled.json"], "not a moving record")
    refused(["validate", "scan/scan.mat", "--scheduled", "scheduled.json"], "--position-model")
    refused(["design", "--model", "position_model.json", "--position-model", "position_model.json",
             "--fs", "10000"], "one of them")

    if failures:
        print(f"{len(failures)} failure(s)")
        return 1
    print("moving point of interest: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
