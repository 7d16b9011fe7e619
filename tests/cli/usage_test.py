#!/usr/bin/python3
"""Mistyped command lines end to end with the `poise` binary: an unknown subcommand or option is
refused by name with exit code 2 and one line on stderr, suggesting the nearest valid word when
one is close ('fitt' → 'fit', '--mode' → '--modes') and listing the commands otherwise; nothing
runs and no output is written.

usage: usage_test.py --poise BUILD/bin/poise --out OUT_DIR [--source SOURCE_DIR]
"""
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
    ap.add_argument("--source", help="source tree (unused; the same arguments as readme_test.py)")
    args = ap.parse_args()
    out = os.path.abspath(args.out)
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    P = os.path.abspath(args.poise)

    def run(argv):
        return subprocess.run([P] + argv, capture_output=True, text=True, cwd=out)

    def refused(argv, needles, absent=()):
        """Exit 2, one stderr line holding every needle and none of `absent`, nothing written."""
        r = run(argv)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        shown = " ".join(argv)
        check(r.returncode == 2,
              f"poise {shown}: exit {r.returncode}, expected 2; stderr {r.stderr.strip()!r}")
        if not check(len(lines) == 1, f"poise {shown}: expected one stderr line, got {lines}"):
            return
        for n in needles:
            check(n in lines[0], f"poise {shown}: expected {n!r} in {lines[0]!r}")
        for n in absent:
            check(n not in lines[0], f"poise {shown}: did not expect {n!r} in {lines[0]!r}")
        check(r.stdout == "", f"poise {shown}: printed {r.stdout!r} on stdout")
        check(os.listdir(out) == [], f"poise {shown}: wrote {os.listdir(out)}")
        print(f"ok: poise {shown} -> {lines[0]}")

    # Unknown subcommands: the nearest one when close, else the list.
    refused(["fitt"], ["poise: unknown command 'fitt'; did you mean 'fit'?"])
    refused(["dmeo", "--quick"], ["unknown command 'dmeo'; did you mean 'demo'?"])
    refused(["-q", "valdiate", "a.csv"], ["unknown command 'valdiate'; did you mean 'validate'?"])
    refused(["frobnicate"],
            ["poise: unknown command 'frobnicate'", "fit", "validate", "see 'poise --help'"],
            absent=["did you mean"])
    refused(["stage", "modez"], ["poise stage: unknown command 'modez'; did you mean 'modes'?"])

    # Unknown options: named with the subcommand they were given to.
    refused(["fit", "--mode", "1"], ["poise fit: unknown option '--mode'; did you mean '--modes'?"])
    refused(["fit", "--frf", "frf.json", "--mode=1", "--out", "p1.json"],
            ["poise fit: unknown option '--mode'; did you mean '--modes'?"])
    refused(["stage", "modes", "--jsno"],
            ["poise stage modes: unknown option '--jsno'; did you mean '--json'?"])
    refused(["--quite", "config"], ["unknown option '--quite'; did you mean '--quiet'?"])
    refused(["fit", "--frobnicate-everything"],
            ["poise fit: unknown option '--frobnicate-everything'", "see 'poise fit --help'"],
            absent=["did you mean"])
    refused(["fit", "stray"], ["poise fit: unexpected argument 'stray'"])

    # Other usage errors keep their message and code; help and version still work.
    refused([], ["subcommand is required"])
    refused(["fit", "--modes"], ["--modes"])
    for argv in (["--help"], ["fit", "--help"], ["--version"]):
        r = run(argv)
        check(r.returncode == 0 and r.stdout, f"poise {' '.join(argv)}: exit {r.returncode}")
    r = run(["-q", "config"])
    check(r.returncode == 0 and "[observer]" in r.stdout, f"poise -q config: exit {r.returncode}")

    print("ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
