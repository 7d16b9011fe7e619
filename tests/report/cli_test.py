#!/usr/bin/python3
"""End-to-end test of `poise report` on bad input: a missing or invalid data file gives exit
code 2 and one line on stderr naming the file, and never leaves a (half-written) output.

usage: cli_test.py --poise BUILD/bin/poise --out OUT_DIR
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--poise", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    out = os.path.join(args.out, "report.html")
    failures = []

    def case(name, data_path, expect_code, expect_in_stderr):
        if os.path.exists(out):
            os.remove(out)
        r = subprocess.run([args.poise, "report", "--data", data_path, "--out", out], capture_output=True, text=True)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        if r.returncode != expect_code:
            failures.append(f"{name}: exit code {r.returncode}, expected {expect_code}; stderr: {r.stderr}")
        if expect_code != 0:
            if len(lines) != 1 or expect_in_stderr not in lines[0]:
                failures.append(f"{name}: expected one stderr line containing {expect_in_stderr!r}, got {lines}")
            if os.path.exists(out):
                failures.append(f"{name}: an output file was left behind")
            left = [f for f in os.listdir(args.out) if f.startswith("report.html")]
            if left:
                failures.append(f"{name}: temporary files left: {left}")
        elif not os.path.exists(out):
            failures.append(f"{name}: no report written")

    missing = os.path.join(args.out, "no-such-data.json")
    case("missing file", missing, 2, missing)
    broken = os.path.join(args.out, "broken.json")
    with open(broken, "w") as f:
        f.write('{"title": "x", "frf": ')
    case("invalid JSON", broken, 2, broken)
    wrong = os.path.join(args.out, "wrong.json")
    with open(wrong, "w") as f:
        json.dump({"title": "x", "frf": {"freq_hz": [1, 2], "inputs": ["u1"], "outputs": ["y1"],
                                        "re": [[[1, 2]]], "im": [[[1]]]}}, f)
    case("wrong sizes", wrong, 2, "frf.im[0][0]: expected 2 numbers, got 1")
    small = os.path.join(args.out, "small.json")
    with open(small, "w") as f:
        json.dump({"title": "only a title"}, f)
    case("minimal data", small, 0, "")
    r = subprocess.run([args.poise, "report", "--help"], capture_output=True, text=True)
    if r.returncode != 0 or "--data" not in r.stdout:
        failures.append("report --help does not describe --data")
    for f in failures:
        print("FAIL:", f)
    print("ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
