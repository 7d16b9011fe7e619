#!/usr/bin/python3
"""The measured-data workflow end to end with the `poise` binary: records in MAT and CSV files
(made once by the virtual stage, then used like a user's own measurements) → FRF → P1 and P2
fits → observers → validation and report → exports; and bad input of each kind: exit code 2,
one line on stderr naming the file, variable or key, and no output left behind.

usage: workflow_test.py --poise BUILD/bin/poise --out OUT_DIR
"""
import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "report"))
import browser_test  # noqa: E402  (chromium helpers)

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)
    return cond


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--poise", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--source", help="source tree (unused; the same arguments as readme_test.py)")
    args = ap.parse_args()
    out = os.path.abspath(args.out)
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    P = os.path.abspath(args.poise)

    def poise(*argv, code=0):
        r = subprocess.run([P, "-q"] + list(argv), capture_output=True, text=True, cwd=out)
        check(r.returncode == code, f"poise {' '.join(argv)}: exit {r.returncode}, expected {code}; stderr: {r.stderr.strip()}")
        return r

    def refused(argv, needle, outputs=()):
        for f in outputs:
            if os.path.exists(os.path.join(out, f)):
                os.remove(os.path.join(out, f))
        r = subprocess.run([P] + argv, capture_output=True, text=True, cwd=out)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        check(r.returncode == 2, f"{argv}: exit {r.returncode}, expected 2; stderr {r.stderr.strip()}")
        check(len(lines) == 1 and needle in lines[0], f"{argv}: expected one stderr line with {needle!r}, got {lines}")
        for f in outputs:
            check(not os.path.exists(os.path.join(out, f)), f"{argv}: left {f} behind")
        check(not [f for f in os.listdir(out) if ".tmp" in f], f"{argv}: temporary files left behind")

    # --- Records: the virtual stage writes them once, in both documented formats -------------
    poise("excite", "--out", "excitation.json")
    poise("experiment", "--excitation", "excitation.json", "--periods", "4", "--transient", "1",
          "--format", "mat", "--out", "mat")
    poise("experiment", "--excitation", "excitation.json", "--periods", "4", "--transient", "1",
          "--format", "csv", "--out", "csv")
    mats = sorted(glob.glob(os.path.join(out, "mat", "*.mat")))
    csvs = sorted(glob.glob(os.path.join(out, "csv", "*.csv")))
    check(len(mats) >= 4 and len(mats) == len(csvs), f"one record per input in each format: {len(mats)}, {len(csvs)}")
    before = {f: open(f, "rb").read() for f in mats + csvs}

    # --- From here on only the files: FRF, fits, observers ----------------------------------
    poise("frf", *mats, "--transient", "1", "--out", "frf.json")
    poise("frf", *csvs, "--transient", "1", "--out", "frf_csv.mat")
    frf = json.load(open(os.path.join(out, "frf.json")))
    check(len(frf["freq_hz"]) > 100, "FRF has its lines")
    poise("fit", "--frf", "frf.json", "--modes", "0", "--out", "p1.json")
    poise("fit", "--frf", "frf_csv.mat", "--modes", "1", "--out", "p2.mat")
    r = poise("design", "--model", "p1.json", "--fs", "10000", "--noise", "1e-9", "--out", "observer_p1.json", "--json")
    info = json.loads(r.stdout) if r.returncode == 0 else {}
    check(info.get("states") == 7 and info.get("max_abs_discrete_pole", 2) < 1, f"P1 observer: {info}")
    # The fit carries the FRF's noise estimate; design's default --noise auto shapes R with it.
    p1 = json.load(open(os.path.join(out, "p1.json")))
    sig = p1.get("fit", {}).get("sensor_noise_m", [])
    check(len(sig) == 4 and all(0.5e-9 < v < 2e-9 for v in sig), f"p1.json fit.sensor_noise_m ≈ 1 nm: {sig}")
    r = subprocess.run([P, "design", "--model", "p2.mat", "--fs", "10000", "--out", "observer_p2.mat"],
                       capture_output=True, text=True, cwd=out)
    check(r.returncode == 0 and "sensor noise σ (the model file's estimate from the FRF)" in r.stderr,
          f"design --noise auto from p2.mat: exit {r.returncode}, stderr {r.stderr.strip()}")

    # --- Several positions: records that carry their position, one position-dependent fit ---
    for i, pos in enumerate(("-0.1,-0.1", "0.1,-0.1", "-0.1,0.1", "0.1,0.1")):
        poise("experiment", "--excitation", "excitation.json", "--periods", "3", "--transient", "1",
              "--format", "csv" if i == 3 else "mat", "--position", pos, "--out", f"pos{i}")
    pos_files = sorted(glob.glob(os.path.join(out, "pos*", "*.*")))
    check(len(pos_files) == 20, f"five records at each of four positions: {len(pos_files)}")
    poise("fit", "--records", *pos_files, "--modes", "2", "--out", "position_model.json")
    pm = json.load(open(os.path.join(out, "position_model.json"))) if os.path.exists(os.path.join(out, "position_model.json")) else {}
    check(pm.get("format") == "poise.position_model" and len(pm.get("freq_hz", [])) == 2
          and len(pm.get("positions", [])) == 4 and pm.get("rigid_rank") == 3
          and pm.get("degree") == [1, 1],
          f"position_model.json: {dict((k, pm.get(k)) for k in ('format', 'freq_hz', 'positions', 'rigid_rank', 'degree'))}")
    check(abs(pm.get("freq_hz", [0])[0] - 117.7) < 1.0, f"the first shared mode near 117.7 Hz: {pm.get('freq_hz')}")
    refused(["fit", "--records", *mats, "--modes", "1", "--out", "pm_bad.json"], "position", ["pm_bad.json"])
    refused(["fit", "--records", *sorted(glob.glob(os.path.join(out, "pos0", "*"))), "--modes", "1", "--out", "pm_bad.json"],
            "one position", ["pm_bad.json"])

    # --- Validation on the records and the report -------------------------------------------
    r = poise("validate", *mats, "--frf", "frf.json", "--model", "P1=p1.json", "--model", "P2=p2.mat",
              "--observer", "P1=observer_p1.json", "--observer", "P2=observer_p2.mat",
              "--out", "validation.json", "--report", "report.html", "--json")
    summary = json.loads(r.stdout) if r.returncode == 0 else {}
    d_exp = [k for k in summary.get("d_to_ez", {})]
    check(len(d_exp) == 1 and "_d" in d_exp[0], f"one d-excited record gives |d → e_ẑ|: {d_exp}")
    if d_exp:
        e = summary["d_to_ez"][d_exp[0]]
        f = e["freq_hz"]
        low = [i for i, x in enumerate(f) if x <= 5]
        rb = sum(e["rb"][i] for i in low) / len(low)
        p1 = sum(e["P1"][i] for i in low) / len(low)
        p2 = sum(e["P2"][i] for i in low) / len(low)
        print(f"mean |d → e_ẑ| at 1–5 Hz: rb {rb:.3e}, P1 {p1:.3e}, P2 {p2:.3e} m/N")
        check(p1 < rb / 5 and p2 < rb / 5, "both observers beat ẑ_RB by 5× at low frequency on recorded data")
        m = summary["records"][d_exp[0]]["metrics"]
        # Over the whole 1–150 Hz band P1 (no resonance) is not better than ẑ_RB; P2 is.
        check(m["P2"]["rms_ez"] < m["rb"]["rms_ez"] / 3, f"P2 RMS e_ẑ well below ẑ_RB's on the d experiment: {m}")
        check("d_rel_error" in m["P2"] and m["P2"]["d_rel_error"] < 1.0, f"d̂ of P2 follows d: {m['P2']}")
    data = json.load(open(os.path.join(out, "validation.json")))
    check(data.get("source") == "recorded" and {"frf", "models", "error_response_measured", "time_domain", "metrics"} <= set(data),
          f"report data sections: {sorted(data)}")
    poise("report", "--data", "validation.json", "--out", "report2.html")
    check(open(os.path.join(out, "report.html")).read() == open(os.path.join(out, "report2.html")).read(),
          "validate --report and poise report write the same page")
    browser = browser_test.chromium()
    if browser:
        url = "file://" + os.path.join(out, "report.html")
        dom = browser_test.run_browser(browser, ["--dump-dom"], url)
        m = re.search(r'<div id="poise-status"[^>]*>', dom.stdout)
        if check(m is not None, "the recorded-data report rendered"):
            a = dict(re.findall(r'data-([a-z]+)="([^"]*)"', m.group(0)))
            print(f"recorded-data report: {a['plots']} of {a['expected']} plots, {a['errors']} script errors")
            check(int(a["errors"]) == 0 and int(a["plots"]) == int(a["expected"]) and int(a["expected"]) >= 3 + len(mats),
                  f"recorded-data report plots: {a}")
        browser_test.run_browser(browser, ["--screenshot=" + os.path.join(out, "report.png"), "--window-size=1280,4000"], url)

    # --- Exports ----------------------------------------------------------------------------
    poise("export", "--observer", "observer_p2.mat", "--c", "observer.h")
    poise("export", "--observer", "observer_p1.json", "--out", "observer_p1.mat")
    poise("export", "--model", "p2.mat", "--out", "p2.json")
    poise("export", "--frf", "frf.json", "--out", "frf.mat")
    cc = shutil.which("cc")
    if check(cc is not None, "a C compiler (build-essential) is installed"):
        with open(os.path.join(out, "use.c"), "w") as f:
            f.write('#include "observer.h"\nint main(void) { double x[OBSERVER_N] = {0}, u[OBSERVER_NU] = {0},'
                    ' y[OBSERVER_NY] = {0}, z[OBSERVER_NZ], d[OBSERVER_ND];\n  observer_step(x, u, y, z, d);\n'
                    '  return z[0] == 0.0 && d[0] == 0.0 ? 0 : 1; }\n')
        c = subprocess.run([cc, "-std=c99", "-Wall", "-Werror", "-o", "use", "use.c"], cwd=out, capture_output=True, text=True)
        check(c.returncode == 0, f"observer.h compiles: {c.stderr}")
        if c.returncode == 0:
            check(subprocess.run([os.path.join(out, "use")]).returncode == 0, "zero in, zero out")
    # The inferential controller: one discrete system [y; r_z] → u, checked on the stage first.
    poise("export", "--observer", "observer_p2.mat", "--inferential", "--out", "controller.json")
    poise("export", "--observer", "observer_p2.mat", "--inferential", "--out", "controller.mat")
    poise("export", "--observer", "observer_p2.mat", "--inferential", "--c", "controller.h")
    k = json.load(open(os.path.join(out, "controller.json")))
    check(k["format"] == "poise.controller" and [c["group"] for c in k["inputs"]] == ["y"] * 4 + ["r"]
          and [c["group"] for c in k["outputs"]] == ["u"] * 4, f"controller channels: {k['inputs']}")
    check(k["info"]["stability"]["stable"] and k["info"]["stability"]["modulus_margin"] > 0.4,
          f"the exported loop is stable with margin: {k['info']['stability']}")
    if cc is not None:
        with open(os.path.join(out, "use_k.c"), "w") as f:
            f.write('#include "controller.h"\nint main(void) { double x[CONTROLLER_N] = {0}, in[CONTROLLER_NIN] = {0},'
                    ' u[CONTROLLER_NOUT];\n  controller_step(x, in, u);\n  return u[0] == 0.0 ? 0 : 1; }\n')
        c = subprocess.run([cc, "-std=c99", "-Wall", "-Werror", "-o", "use_k", "use_k.c"], cwd=out, capture_output=True, text=True)
        check(c.returncode == 0 and subprocess.run([os.path.join(out, "use_k")]).returncode == 0,
              f"controller.h compiles, zero in, zero out: {c.stderr}")
    # With setpoint acceleration feedforward from P2's rigid body: a further input a_ref.
    poise("export", "--observer", "observer_p2.mat", "--inferential", "--feedforward", "--out", "controller_ff.json")
    poise("export", "--observer", "observer_p2.mat", "--inferential", "--feedforward", "--c", "controller_ff.h")
    kff = json.load(open(os.path.join(out, "controller_ff.json")))
    check([c["group"] for c in kff["inputs"]] == ["y"] * 4 + ["r", "a"] and kff["inputs"][-1]["name"] == "a_ref",
          f"the feedforward controller's inputs: {kff['inputs']}")
    ff = kff["info"].get("acceleration_feedforward", [])
    check(len(ff) == 4 and sum(v * v for v in ff) ** 0.5 > 1 and kff["info"].get("a_ref_shift_s") == 0.5e-4,
          f"the feedforward gain (N per m/s²) and the a_ref shift: {kff['info']}")
    check(kff["A"] == k["A"], "the feedforward leaves the controller's dynamics as they are")
    check("r_z, a_ref]" in open(os.path.join(out, "controller_ff.h")).read(), "controller_ff.h lists a_ref")
    r = poise("check", "--controller", "controller_ff.json", "--frf", "frf.json", "--model", "p2.json", "--json")
    c = json.loads(r.stdout) if r.returncode == 0 else {}
    check(c.get("stable") is True, f"poise check of the feedforward controller: {c.get('message')}")
    refused(["export", "--observer", "observer_p2.mat", "--feedforward", "--out", "k_ff.json"], "--feedforward", ["k_ff.json"])
    # The controllers designed for the loop on P2's ẑ (docs/method.md §8): the design recorded
    # beside the matrices, the loop checked on the stage, the C header of the same system.
    poise("export", "--observer", "observer_p2.mat", "--inferential", "--design", "--out", "designed.json")
    poise("export", "--observer", "observer_p2.mat", "--inferential", "--design", "--c", "designed.h")
    kd = json.load(open(os.path.join(out, "designed.json")))
    dz = kd["info"].get("design", {})
    check(dz.get("status") == "met" and len(dz.get("shapes", [])) == 3
          and dz["shapes"][0]["bandwidth_hz"] != 30.0, f"the designed controller's design: {dz}")
    st = kd["info"]["stability"]
    check(st["stable"] and st["modulus_margin"] >= 0.4 and st["modulus_margin_output"] >= 0.4,
          f"the designed loop on the stage's true plant: {st}")
    check(kd["A"] != k["A"] and len(kd["inputs"]) == len(k["inputs"]), "designed: other controllers, the same channels")
    r = poise("check", "--controller", "designed.json", "--frf", "frf.json", "--model", "p2.json", "--json")
    c = json.loads(r.stdout) if r.returncode == 0 else {}
    check(c.get("stable") is True and min(c.get("modulus_margin_input", 0), c.get("modulus_margin_output", 0)) >= 0.4,
          f"poise check of the designed controller on the measured FRF: {c.get('message')}, "
          f"{c.get('modulus_margin_input')}, {c.get('modulus_margin_output')}")
    refused(["export", "--observer", "observer_p2.mat", "--design", "--out", "k_d.json"], "--design", ["k_d.json"])
    p2 = json.load(open(os.path.join(out, "p2.json")))
    check(len(p2["A"]) == 8, f"P2 through MAT and back has 8 states: {len(p2['A'])}")

    # A model without z: poise design writes an observer of d alone, and poise validate takes it
    # (d̂ against d, no ẑ and no e_ẑ metrics for it) instead of refusing what design wrote.
    m = json.load(open(os.path.join(out, "p1.json")))
    keep = [i for i, c in enumerate(m["outputs"]) if c["group"] == "y"]
    m["C"] = [m["C"][i] for i in keep]
    m["D"] = [m["D"][i] for i in keep]
    m["outputs"] = [m["outputs"][i] for i in keep]
    json.dump(m, open(os.path.join(out, "p1_noz.json"), "w"))
    for ext in ("json", "mat"):
        poise("design", "--model", "p1_noz.json", "--fs", "10000", "--noise", "1e-9", "--out", f"observer_noz.{ext}")
        r = poise("validate", *mats, "--observer", f"D=observer_noz.{ext}", "--observer", "P1=observer_p1.json",
                  "--out", f"v_noz_{ext}.json", "--json")
        v = json.loads(r.stdout) if r.returncode == 0 else {"records": {}}
        for rec, rr in v["records"].items():
            met = rr.get("metrics", {})
            check(met.get("D", {}).get("rms_ez", 0) is None and met.get("P1", {}).get("rms_ez", 0) > 0,
                  f"validate with an observer of a model without z ({ext}): {rec} {met}")

    # The exported controller checked on the measured FRF (poise check): the Nyquist criterion on
    # the lines, the margins on both sides and over the bounds; the export with --frf does the same.
    r = poise("check", "--controller", "controller.json", "--frf", "frf.json", "--model", "p2.json", "--json")
    c = json.loads(r.stdout) if r.returncode == 0 else {}
    check(c.get("stable") is True and c.get("resolved") is True and c.get("closed_loop_unstable") == 0,
          f"poise check: the P2 loop is stable on the FRF: {c.get('message')}")
    check(c.get("modulus_margin_input", 0) >= 0.4 and c.get("modulus_margin_output", 0) >= 0.4,
          f"poise check: both margins ≥ 0.4: {c.get('modulus_margin_input')}, {c.get('modulus_margin_output')}")
    w = c.get("worst_case", {})
    check(0 < w.get("input", 0) <= c.get("modulus_margin_input", 0) and 0 < w.get("output", 0) <= c.get("modulus_margin_output", 0),
          f"poise check: the worst case over the bounds lies below the nominal margins: {w}")
    check(c.get("outside_band") == "model" and c.get("open_loop_unstable", {}).get("plant") == 0,
          f"poise check: the model outside the band, no unstable plant pole: {c}")
    r = poise("check", "--controller", "controller.mat", "--frf", "frf_csv.mat")
    check("modulus margin at the plant output" in r.stdout and "mass line" in r.stdout,
          f"poise check in words, without a model: {r.stdout}")
    poise("export", "--observer", "observer_p2.mat", "--inferential", "--frf", "frf.json", "--model", "p2.json",
          "--out", "controller_frf.json")
    kf = json.load(open(os.path.join(out, "controller_frf.json"))) if os.path.exists(os.path.join(out, "controller_frf.json")) else {}
    check(kf.get("info", {}).get("frf_check", {}).get("stable") is True and kf["info"].get("frf") == "frf.json",
          f"export --inferential --frf stores the FRF check: {kf.get('info')}")
    # A controller that destabilizes the loop (the feedback's sign flipped): exit 1, the verdict named.
    kb = json.load(open(os.path.join(out, "controller.json")))
    kb["C"] = [[-v for v in row] for row in kb["C"]]
    kb["D"] = [[-v for v in row] for row in kb["D"]]
    json.dump(kb, open(os.path.join(out, "controller_flipped.json"), "w"))
    r = poise("check", "--controller", "controller_flipped.json", "--frf", "frf.json", "--model", "p2.json", code=1)
    check("unstable" in r.stderr and "controller_flipped.json" in r.stderr, f"poise check of a flipped controller: {r.stderr}")
    # Bad input: a controller with three sensors against the FRF's four, a missing file.
    k3 = json.load(open(os.path.join(out, "controller.json")))
    k3["B"] = [row[1:] for row in k3["B"]]
    k3["D"] = [row[1:] for row in k3["D"]]
    k3["inputs"] = k3["inputs"][1:]
    json.dump(k3, open(os.path.join(out, "controller_3y.json"), "w"))
    refused(["check", "--controller", "controller_3y.json", "--frf", "frf.json"], "3 sensor inputs")
    refused(["check", "--controller", "missing.json", "--frf", "frf.json"], "missing.json")
    refused(["check", "--controller", "controller.json", "--frf", "missing_frf.json"], "missing_frf.json")

    # --- Bad input: exit code 2, one line naming the culprit, nothing written ----------------
    refused(["design", "--model", "missing.json", "--fs", "10000", "--out", "o.json"], "missing.json", ["o.json"])
    refused(["design", "--model", "p1.json", "--fs", "10000", "--r", "-1", "--out", "o.json"], "--r", ["o.json"])
    refused(["design", "--model", "p1.json", "--fs", "10000", "--noise", "1e-9", "2e-9", "--out", "o.json"], "--noise", ["o.json"])
    refused(["design", "--model", "p1.json", "--fs", "10000", "--noise", "tiny", "--out", "o.json"], "--noise 'tiny'", ["o.json"])
    refused(["design", "--model", "p1.json", "--fs", "10000", "--disturbance", "spline", "--out", "o.json"], "spline", ["o.json"])
    refused(["design", "--model", "p1.json", "--fs", "10000", "--out", "o.txt"], "o.txt", ["o.txt"])
    bad_obs = os.path.join(out, "bad_observer.json")
    j = json.load(open(os.path.join(out, "observer_p1.json")))
    j["M"] = j["M"][1:]
    json.dump(j, open(bad_obs, "w"))
    refused(["validate", mats[0], "--observer", bad_obs, "--out", "v.json"], "'M'", ["v.json"])
    refused(["export", "--observer", bad_obs, "--c", "bad.h"], "'M'", ["bad.h"])
    refused(["export", "--model", "p1.json", "--c", "p1.h"], "--c", ["p1.h"])
    refused(["export", "--model", "p1.json", "--out", "p1.json"], "overwrite")
    refused(["export", "--model", "p1.json", "--inferential", "--out", "k.json"], "--inferential", ["k.json"])
    refused(["export", "--observer", "observer_p1.json", "--config", "x.toml", "--out", "k.mat"], "--config", ["k.mat"])
    refused(["export", "--observer", "observer_p2.mat", "--inferential", "--blend-hz", "-3", "--out", "k.json"],
            "blend_hz", ["k.json"])
    with open(os.path.join(out, "bad.toml"), "w") as f:
        f.write("[observer]\nq = 1\nr_points = 5\nrr = 3\n")
    refused(["config", "--check", "bad.toml"], "observer.rr")
    refused(["demo", "--config", "bad.toml", "--out", "demo_bad"], "observer.rr")
    check(not os.path.exists(os.path.join(out, "demo_bad")), "a refused demo writes nothing")
    two = os.path.join(out, "two_sensors.csv")
    with open(csvs[0]) as f:
        lines = f.read().splitlines()
    hdr_i = next(i for i, l in enumerate(lines) if not l.startswith("#"))
    cols = lines[hdr_i].split(",")
    drop = cols.index(next(c for c in cols if c.startswith("y:")))
    with open(two, "w") as f:
        for i, l in enumerate(lines):
            if i < hdr_i:
                f.write(l + "\n")
            else:
                parts = l.split(",")
                f.write(",".join(p for k, p in enumerate(parts) if k != drop) + "\n")
    refused(["validate", two, "--observer", os.path.join(out, "observer_p1.json"), "--out", "v.json"], "two_sensors", ["v.json"])

    # A failed run never replaces an existing output, whatever the command and format.
    def kept(argv, needle, existing):
        sentinel = b"an existing file the failed run must not touch\n"
        for f in existing:
            path = os.path.join(out, f)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "wb") as fh:
                fh.write(sentinel)
        r = subprocess.run([P] + argv, capture_output=True, text=True, cwd=out)
        check(r.returncode == 2 and needle in r.stderr, f"{argv}: exit {r.returncode}, expected 2 naming {needle!r}; stderr {r.stderr.strip()}")
        for f in existing:
            with open(os.path.join(out, f), "rb") as fh:
                check(fh.read() == sentinel, f"{argv}: replaced the existing {f}")
        dirs = {os.path.dirname(os.path.join(out, f)) for f in existing} | {out}
        for d in dirs:
            check(not [f for f in os.listdir(d) if ".tmp" in f], f"{argv}: temporary files left in {d}")

    kept(["design", "--model", "p1.json", "--fs", "10000", "--r", "-1", "--out", "keep/o.json"], "--r", ["keep/o.json"])
    kept(["design", "--model", "p1.json", "--fs", "10000", "--r", "-1", "--out", "keep/o.h"], "--r", ["keep/o.h"])
    kept(["fit", "--frf", bad_obs, "--modes", "0", "--out", "keep/p.json"], "bad_observer.json", ["keep/p.json"])
    kept(["validate", mats[0], "--observer", bad_obs, "--out", "keep/v.json", "--report", "keep/r.html"], "'M'",
         ["keep/v.json", "keep/r.html"])
    kept(["export", "--observer", bad_obs, "--c", "keep/bad.h"], "'M'", ["keep/bad.h"])
    kept(["export", "--observer", bad_obs, "--out", "keep/bad.mat"], "'M'", ["keep/bad.mat"])
    kept(["auto", mats[0], "--out", "keep/auto"], "input", ["keep/auto/summary.json", "keep/auto/report.html"])
    kept(["demo", "--config", "bad.toml", "--out", "keep/demo"], "observer.rr", ["keep/demo/summary.json"])

    # Inputs untouched.
    for f, b in before.items():
        check(open(f, "rb").read() == b, f"{f} was modified")
    print("ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
