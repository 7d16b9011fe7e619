#!/usr/bin/python3
"""Input paths that are not readable files: every reader (records MAT and CSV, FRF, model,
observer, controller, excitation, configuration, report data) refuses a directory, a missing
file and an unreadable one as bad input: exit 2, one line on stderr naming the path and what is
wrong with it, nothing written (io's require_readable_file, docs/cli.md "Exit codes").

usage: paths_test.py --poise BUILD/bin/poise --out OUT_DIR [--source SOURCE_DIR]"""
import argparse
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

    inputs = os.path.join(out, "inputs")
    os.makedirs(inputs)
    # Directories named like every kind of input, and one without an extension.
    for d in ("exp", "rec.mat", "rec.csv", "frf.json", "frf.mat", "p1.json", "p1.mat", "obs.json",
              "obs.mat", "excitation.json", "poise.toml", "data.json", "table.csv"):
        os.makedirs(os.path.join(inputs, d))
    work = os.path.join(out, "work")

    def refused(argv, path, what):
        """Exit 2, one stderr line naming path and what, nothing written into the work dir."""
        shutil.rmtree(work, ignore_errors=True)
        os.makedirs(work)
        r = subprocess.run([P, "-q"] + argv, capture_output=True, text=True, cwd=work)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        shown = " ".join(argv)
        check(r.returncode == 2, f"poise {shown}: exit {r.returncode}, expected 2; stderr {r.stderr.strip()!r}")
        if check(len(lines) == 1, f"poise {shown}: expected one stderr line, got {lines}"):
            check(path in lines[0] and what in lines[0],
                  f"poise {shown}: expected {path!r} and {what!r} in {lines[0]!r}")
            print(f"ok: poise {shown} -> {lines[0]}")
        check(os.listdir(work) == [], f"poise {shown}: wrote {os.listdir(work)}")

    def i(name):
        return os.path.join(inputs, name)

    isdir = "is a directory"
    # Records (MAT, CSV, a directory given instead of its files).
    refused(["frf", i("rec.mat"), "--out", "frf.json"], i("rec.mat"), isdir)
    refused(["frf", i("rec.csv"), "--out", "frf.json"], i("rec.csv"), isdir)
    refused(["frf", i("exp"), "--out", "frf.json"], i("exp"), isdir)
    refused(["auto", i("exp"), "--out", "auto"], i("exp"), isdir)
    refused(["auto", i("rec.mat"), "--out", "auto"], i("rec.mat"), isdir)
    refused(["validate", i("rec.csv"), "--observer", "P1=" + i("obs.json"), "--out", "v.json"], inputs, isdir)
    # FRF, model, observer (JSON and MAT).
    refused(["fit", "--frf", i("frf.json"), "--modes", "0", "--out", "p1.json"], i("frf.json"), isdir)
    refused(["fit", "--frf", i("frf.mat"), "--modes", "0", "--out", "p1.json"], i("frf.mat"), isdir)
    refused(["export", "--frf", i("frf.mat"), "--out", "frf.json"], i("frf.mat"), isdir)
    refused(["design", "--model", i("p1.json"), "--fs", "10000", "--out", "o.json"], i("p1.json"), isdir)
    refused(["design", "--model", i("p1.mat"), "--fs", "10000", "--out", "o.json"], i("p1.mat"), isdir)
    refused(["export", "--observer", i("obs.json"), "--c", "o.h"], i("obs.json"), isdir)
    refused(["export", "--observer", i("obs.mat"), "--out", "o.json"], i("obs.mat"), isdir)
    # Excitation, configuration, report data, the excitation's amplitude table.
    refused(["experiment", "--excitation", i("excitation.json"), "--out", "exp"], i("excitation.json"), isdir)
    refused(["config", "--check", i("poise.toml")], i("poise.toml"), isdir)
    refused(["demo", "--quick", "--config", i("poise.toml"), "--out", "demo"], i("poise.toml"), isdir)
    refused(["scan", "--quick", "--config", i("poise.toml"), "--out", "scan"], i("poise.toml"), isdir)
    refused(["report", "--data", i("data.json"), "--out", "r.html"], i("data.json"), isdir)
    refused(["excite", "--table", i("table.csv"), "--out", "e.json"], i("table.csv"), isdir)

    # A missing file and a path through a file (ENOTDIR) are "no such file".
    refused(["frf", i("missing.mat"), "--out", "frf.json"], i("missing.mat"), "no such file")
    with open(i("plain"), "w") as f:
        f.write("x\n")
    refused(["design", "--model", i("plain/p1.json"), "--fs", "10000", "--out", "o.json"],
            i("plain/p1.json"), "no such file")

    # An unreadable file: refused with the system's reason (root reads any file, so only
    # without root privileges).
    secret = i("secret.mat")
    with open(secret, "wb") as f:
        f.write(b"MATLAB 5.0 MAT-file" + b" " * 109)
    os.chmod(secret, 0)
    if os.geteuid() != 0:
        refused(["frf", secret, "--out", "frf.json"], secret, "Permission denied")
        refused(["fit", "--frf", secret, "--modes", "0", "--out", "p1.json"], secret, "Permission denied")
    else:
        print("note: running as root, the unreadable-file case is not checked (root reads any file)")
    os.chmod(secret, 0o600)

    print("ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
