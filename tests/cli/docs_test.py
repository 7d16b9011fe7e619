#!/usr/bin/python3
"""The command's help like git's, and what is generated from it: `poise --help` gives one line
per subcommand and the details are under `poise CMD --help`; every subcommand (and `stage`'s
subcommands) has a man page that man renders; the bash completion completes subcommands,
nested subcommands and options.

usage: docs_test.py --poise BUILD/bin/poise --out OUT_DIR [--source SOURCE_DIR]
The generated files are read from BUILD/cli-docs (scripts/make-cli-docs)."""
import argparse
import os
import re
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
    P = os.path.abspath(args.poise)
    docs = os.path.join(os.path.dirname(os.path.dirname(P)), "cli-docs")
    top = subprocess.run([P, "--help"], capture_output=True, text=True).stdout
    section = top.split("Subcommands:", 1)[1]
    entries = []
    for l in section.splitlines():
        if not l.strip():
            if entries:
                break
            continue
        entries.append(l)
    names = [l.split()[0] for l in entries]
    check(len(names) >= 13 and "scan" in names and "fit" in names, f"subcommands listed: {names}")
    for l in entries:
        check(re.match(r"^  \S+\s{2,}\S", l) is not None and len(l) <= 110, f"one short line per subcommand: {l!r}")
    fit = subprocess.run([P, "fit", "--help"], capture_output=True, text=True).stdout
    check("variable projection" in fit and "Example:" in fit, "poise fit --help holds the details and the example")
    # man (man-db) is one of the packages scripts/install-deps installs; without it the pages
    # are not rendered and the test says so instead of failing with FileNotFoundError.
    man = shutil.which("man")
    check(man is not None, "man (Debian package man-db, scripts/install-deps) is installed")
    for n in names + ["stage-modes", "stage-config"]:
        page = os.path.join(docs, "man1", f"poise-{n}.1")
        if not check(os.path.exists(page), f"man page {page}"):
            continue
        if man is not None:
            r = subprocess.run([man, "-l", page], capture_output=True, text=True, env=dict(os.environ, MANWIDTH="80"))
            check(r.returncode == 0 and "OPTIONS" in r.stdout and "--help" in r.stdout,
                  f"{page} renders with its options (man exit {r.returncode}: {r.stderr.strip()[:200]})")
        text = open(page, encoding="utf-8").read()
        check(text.startswith(".\\\"") or ".TH" in text, f"{page} is a man page")
    comp = os.path.join(docs, "bash-completion", "poise")
    if check(os.path.exists(comp), "bash completion generated"):
        def complete(*words):
            script = (f'source "{comp}"; COMP_WORDS=({" ".join(words)}); COMP_CWORD={len(words) - 1}; '
                      '_poise; echo "${COMPREPLY[@]}"')
            return subprocess.run(["bash", "-c", script], capture_output=True, text=True).stdout.split()
        check(complete("poise", "sc") == ["scan"], f"poise sc<TAB>: {complete('poise', 'sc')}")
        check("--records" in complete("poise", "fit", "--rec"), "poise fit --rec<TAB>")
        check(complete("poise", "stage", "mo") == ["modes"], "poise stage mo<TAB>")
        check("--json" in complete("poise", "stage", "modes", "--j"), "poise stage modes --j<TAB>")
        check(sorted(complete("poise", "-q", "de")) == ["demo", "design"], f"poise -q de<TAB>: {complete('poise', '-q', 'de')}")
    print("ok" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
