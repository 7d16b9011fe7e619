#!/usr/bin/python3
"""Runs the examples of the documentation as written: every ```sh block of README.md and of
docs/cli.md, in order, from an empty directory per document, with the `poise` binary first on
PATH (bash -e: a failing command fails the test). Blocks of other kinds (plain indented text,
```console) are not run.

usage: readme_test.py --poise BUILD/bin/poise --source SOURCE_DIR --out OUT_DIR
"""
import argparse
import os
import re
import shutil
import subprocess
import sys

DOCS = ["README.md", "docs/cli.md"]


def blocks(text):
    return re.findall(r"^```sh\n(.*?)^```", text, flags=re.S | re.M)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--poise", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(os.path.abspath(args.poise)) + os.pathsep + env.get("PATH", "")
    failures = 0
    for doc in DOCS:
        text = open(os.path.join(args.source, doc), encoding="utf-8").read()
        found = blocks(text)
        if not found:
            print(f"FAIL: {doc} has no ```sh examples")
            failures += 1
            continue
        work = os.path.join(os.path.abspath(args.out), doc.replace("/", "_"))
        shutil.rmtree(work, ignore_errors=True)
        os.makedirs(work)
        for i, block in enumerate(found, 1):
            script = "set -euo pipefail\n" + block
            r = subprocess.run(["bash", "-c", script], cwd=work, env=env, capture_output=True, text=True)
            status = "ok" if r.returncode == 0 else f"FAIL (exit {r.returncode})"
            print(f"{doc} example {i}: {status}")
            if r.returncode != 0:
                failures += 1
                print(block)
                print(r.stderr[-3000:])
    print("ok" if not failures else f"{failures} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
