#!/usr/bin/python3
"""The demo's figures quoted in docs/method.md §6 agree with a fresh full demo (`poise demo`,
what `make demo` runs, seed 1) within their rounding (scripts/doc-figures.py --check), and the
check does fail when a quoted figure or the text around it is changed.

usage: doc_figures_test.py --poise BUILD/bin/poise --source SOURCE_DIR --out OUT_DIR"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--poise", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    out = os.path.abspath(a.out)
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    demo = os.path.join(out, "demo")
    t0 = time.monotonic()
    r = subprocess.run([a.poise, "-q", "demo", "--out", demo], capture_output=True, text=True)
    print(f"poise demo: exit {r.returncode}, {time.monotonic() - t0:.1f} s")
    if r.returncode != 0:
        print("FAIL: poise demo:", r.stderr)
        return 1
    script = os.path.join(a.source, "scripts", "doc-figures.py")
    summary = os.path.join(demo, "summary.json")
    doc = os.path.join(a.source, "docs", "method.md")

    def check(path):
        c = subprocess.run([sys.executable, script, "--check", "--summary", summary, "--doc", path],
                           capture_output=True, text=True)
        print(c.stdout.strip(), c.stderr.strip())
        return c.returncode

    failures = []
    if check(doc) != 0:
        failures.append("docs/method.md and the demo's summary part (make demo; scripts/doc-figures.py --write)")
    # The check can fail: a figure off by a factor of 2, and a changed word, in a copy.
    text = open(doc, encoding="utf-8").read()
    region = re.search(r"doc-figures:demo-findings begin.*?-->\n(.*?)<!-- doc-figures", text, re.S)
    body = region.group(1)
    m = re.search(r"m/N for ẑ_RB, (\d\.\de-\d+) \(P1\)", body)
    if not m:
        failures.append("the 1 Hz figure of P1 is not where the test expects it")
    else:
        value = float(m.group(1))
        for name, new_body in (("number", body.replace(m.group(1), f"{2 * value:.1e}".replace("e-0", "e-"), 1)),
                               ("text", body.replace("better |", "worse |", 1))):
            copy = os.path.join(out, f"method-{name}.md")
            with open(copy, "w", encoding="utf-8") as f:
                f.write(text.replace(body, new_body, 1))
            if check(copy) != 1:
                failures.append(f"a changed {name} in the table is not caught")
    for f in failures:
        print("FAIL:", f)
    print("ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
