#!/usr/bin/python3
"""Browser test of the HTML report: headless chromium opens a report of the sample data (no
network), and the test checks that every plot rendered (a plotly .main-svg in each plot div, as
counted by the page into #poise-status) and that no script error occurred. The page and its
screenshot stay in OUT (report.html, report.png) as test artifacts.

Exit code 77 (CTest: skipped) only when no chromium is installed.

usage: browser_test.py --poise BUILD/bin/poise --out OUT_DIR
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--virtual-time-budget=10000"]


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def run_browser(browser, extra, url):
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run([browser] + FLAGS + ["--user-data-dir=" + profile] + extra + [url],
                              capture_output=True, text=True, timeout=180)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--poise", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    browser = chromium()
    if browser is None:
        print("SKIP: chromium is not installed (scripts/install-deps installs it)")
        return 77
    os.makedirs(args.out, exist_ok=True)
    data = os.path.join(args.out, "data.json")
    html = os.path.join(args.out, "report.html")
    png = os.path.join(args.out, "report.png")
    subprocess.run([sys.executable, os.path.join(HERE, "make_sample_data.py"), data], check=True)
    for f in (html, png):
        if os.path.exists(f):
            os.remove(f)
    r = subprocess.run([args.poise, "report", "--data", data, "--out", html], capture_output=True, text=True)
    if r.returncode != 0:
        print("poise report failed:", r.returncode, r.stderr)
        return 1
    page = open(html, encoding="utf-8").read()
    # Offline: no external scripts, styles or fetches.
    for pattern in (r"<script[^>]+src=", r"<link[^>]+href=", r"@import"):
        if re.search(pattern, page):
            print("FAIL: the report references an external resource:", pattern)
            return 1
    url = "file://" + os.path.abspath(html)

    dom = run_browser(browser, ["--dump-dom"], url)
    m = re.search(r'<div id="poise-status"[^>]*>', dom.stdout)
    if not m:
        print("FAIL: no #poise-status in the rendered page (the renderer did not finish)")
        print(dom.stderr[-2000:])
        return 1
    attrs = dict(re.findall(r'data-([a-z]+)="([^"]*)"', m.group(0)))
    plots, expected, errors = int(attrs["plots"]), int(attrs["expected"]), int(attrs["errors"])
    detail = re.search(r'<div id="poise-status"[^>]*>([^<]*)</div>', dom.stdout)
    print(f"plots rendered: {plots} of {expected}; script errors: {errors}")
    ok = True
    # The sample data have every section: stage sketch, spectrum, one period, Bode, grid,
    # Figs. 5 and 7, trade-off, three time-domain runs.
    if expected != 11 or plots != expected:
        print("FAIL: expected 11 rendered plots")
        ok = False
    if errors != 0:
        print("FAIL: script errors:", detail.group(1) if detail else "?")
        ok = False
    for heading in ("The stage", "The excitation", "Frequency response and model fits (Fig. 6)",
                    "Estimation error |d → e_ẑ| (Figs. 5 and 7)", "Choosing r", "Time-domain runs (Fig. 8)",
                    "Metrics", "Settings used"):
        if heading not in dom.stdout:
            print("FAIL: section missing:", heading)
            ok = False
    if "observer.r" not in dom.stdout or "flexible 5" not in dom.stdout:
        print("FAIL: settings or modes table missing")
        ok = False

    shot = run_browser(browser, ["--screenshot=" + png, "--window-size=1280,4000"], url)
    if not os.path.exists(png) or os.path.getsize(png) < 20000:
        print("FAIL: no screenshot", shot.stderr[-2000:])
        ok = False
    else:
        print("screenshot:", png)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
