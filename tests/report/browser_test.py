#!/usr/bin/python3
"""Browser test of the HTML report: headless chromium opens a report of the sample data (no
network), and the test checks that every plot rendered (a plotly .main-svg in each plot div, as
counted by the page into #poise-status), that no script error occurred and that the sections are
there. Twice more without the keys of the measured-data pipeline: as a report of other data (the
three sections are left out, silently) and as one of `poise auto` (they say their data are
missing). The pages and the full sample's screenshot stay in OUT (report.html, report.png) as
test artifacts.

Exit code 77 (CTest: skipped) only when no chromium is installed.

usage: browser_test.py --poise BUILD/bin/poise --out OUT_DIR
"""
import argparse
import json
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


# The keys of the measured-data pipeline (`poise auto`) and the ids of their sections.
AUTO_SECTIONS = {"stabilization": "stabilization", "noise": "noise", "tradeoff_measured": "tradeoff-measured"}


def render(browser, poise, data, html, width=1280):
    """Writes html from data with `poise report` and renders it: (status attributes, status
    text, DOM), or a failure message."""
    if os.path.exists(html):
        os.remove(html)
    r = subprocess.run([poise, "report", "--data", data, "--out", html], capture_output=True, text=True)
    if r.returncode != 0:
        return "poise report failed: %d %s" % (r.returncode, r.stderr)
    page = open(html, encoding="utf-8").read()
    # Offline: no external scripts, styles or fetches.
    for pattern in (r"<script[^>]+src=", r"<link[^>]+href=", r"@import"):
        if re.search(pattern, page):
            return "the report references an external resource: " + pattern
    dom = run_browser(browser, ["--dump-dom", "--window-size=%d,2000" % width], "file://" + os.path.abspath(html))
    m = re.search(r'<div id="poise-status"[^>]*>', dom.stdout)
    if not m:
        return "no #poise-status in the rendered page (the renderer did not finish)\n" + dom.stderr[-2000:]
    attrs = {k: int(v) for k, v in re.findall(r'data-([a-z]+)="([^"]*)"', m.group(0))}
    detail = re.search(r'<div id="poise-status"[^>]*>([^<]*)</div>', dom.stdout)
    return attrs, detail.group(1) if detail else "?", dom.stdout


def section_html(dom, sid):
    """The HTML of <section id=sid> in the dumped DOM, or None."""
    m = re.search(r'<section id="%s">(.*?)</section>' % re.escape(sid), dom, re.S)
    return m.group(1) if m else None


def check_plots(name, result, expected_plots, fail):
    if isinstance(result, str):
        fail(name + ": " + result)
        return None
    attrs, detail, dom = result
    print(f"{name}: plots rendered: {attrs['plots']} of {attrs['expected']}; script errors: {attrs['errors']}")
    if attrs["expected"] != expected_plots or attrs["plots"] != expected_plots:
        fail(f"{name}: expected {expected_plots} rendered plots")
    if attrs["errors"] != 0:
        fail(f"{name}: script errors: {detail}")
    return dom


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
    if os.path.exists(png):
        os.remove(png)
    failures = []

    def fail(msg):
        print("FAIL:", msg)
        failures.append(msg)

    # 1. The full sample: every section. Plots: stage sketch, spectrum, one period, Bode, grid,
    # stabilization diagram and χ²(k), Figs. 5 and 7, trade-off, measured trade-off, three
    # time-domain runs, the inferential loops' sensitivity at the plant input and output and four runs.
    dom = check_plots("full sample", render(browser, args.poise, data, html), 20, fail)
    if dom is not None:
        for heading in ("The stage", "The excitation", "Frequency response and model fits (Fig. 6)",
                        "Model order (stabilization diagram)", "Estimation error |d → e_ẑ| (Figs. 5 and 7)",
                        "Choosing r: noise against disturbance", "Sensor noise",
                        "Choosing r on the records (Fig. 5, measured)", "Time-domain runs (Fig. 8)",
                        "Metrics", "Inferential control: the loop closed on ẑ", "Settings used"):
            if heading not in dom:
                fail("section missing: " + heading)
        if "observer.r" not in dom or "flexible 5" not in dom:
            fail("settings or modes table missing")
        ids = re.findall(r'<section id="([^"]+)"', dom)
        want = ["stage", "excitation", "frf", "stabilization", "error", "tradeoff", "noise", "tradeoff-measured",
                "time", "metrics", "inferential", "settings"]
        if ids != want:
            fail("sections in the order %s, expected %s" % (ids, want))
        st = section_html(dom, "stabilization") or ""
        # The modes table (3 diagram modes with the refined f ± σ) and the fits table (P1 and the
        # chosen model, marked); the warning, the rank decision, the rule and the decision.
        if (st.count("<tr") != (1 + 3) + (1 + 2) or "3 (chosen)" not in st or "Decision: " not in st
                or "Rule: " not in st or "Rigid-body rank: " not in st):
            fail("stabilization: the tables, the chosen row, the rank, the rule or the decision is missing")
        if "121.3 (0.01)" not in st or "121.3021 ± 0.0041" not in st or "0.010030 ± 0.000031" not in st:
            fail("stabilization: the modes column does not list f (ζ), or the refined modes lack ± σ")
        if "outside the 95 % bounds on 96 %" not in st:
            fail("stabilization: the fit's warning is missing")
        nz = section_html(dom, "noise") or ""
        if nz.count("<tr") != 1 + 4 or "period-to-period scatter" not in nz or "2500–4999 Hz" not in nz:
            fail("noise: the table of four sensors or the text with the band is missing")
        tm = section_html(dom, "tradeoff-measured") or ""
        # The sample's P1 choice lies on the grid's upper edge, P2's inside it.
        if tm.count("lies at the edge of the r grid") != 1 or "The chosen r of observer P1 (" not in tm:
            fail("measured trade-off: no (or a wrong) warning for a chosen r at the grid's edge")
        if "error budget measured on the disturbance-excited record" not in tm or "noise part (m)" not in tm:
            fail("measured trade-off: the error budget's text or its parts' columns are missing")
        if tm.count("<tr") != 1 + 3:
            fail("measured trade-off: expected a table row for P1, P2 and ẑ_RB")
        er = section_html(dom, "error") or ""
        if "Low and high observer gain (Fig. 5)" not in er:
            fail("error: the low- and high-gain figure (Fig. 5) is missing")
        ic = section_html(dom, "inferential") or ""
        if ic.count("<tr") != 1 + 5 or "modulus margin" not in ic or "on ẑ of P2" not in ic:
            fail("inferential: the table of five loops or its columns are missing")
        if "designed controllers" not in ic or "crossover 37.6 Hz" not in ic or "specification met" not in ic:
            fail("inferential: the designed loop, its shape or its specification is not shown")
        if "plant input σ_min(I + KP)" not in ic or "plant output σ_min(I + PK)" not in ic:
            fail("inferential: the margins at the plant input and output are not both shown")
        if "on the measured FRF" not in ic or "Sensitivity at the plant output" not in ic:
            fail("inferential: the FRF check's column or the output sensitivity is missing")
        if "0.03 at 6.2 Hz" not in ic or "[0.50, -0.50, 0.50, -0.50]" not in ic:
            fail("inferential: the small output margin of the d̂ loop or its direction is not shown")
        if "order k = 3 chosen from the data" not in dom:
            fail("subtitle: the chosen order is missing")

    # 2. Without the keys of the measured-data pipeline: the report as before, no new sections
    # and no complaint about them.
    with open(data, encoding="utf-8") as fh:
        D = json.load(fh)
    for k in AUTO_SECTIONS:
        del D[k]
    plain = os.path.join(args.out, "data_without_auto.json")
    with open(plain, "w", encoding="utf-8") as fh:
        json.dump(D, fh)
    dom = check_plots("without auto keys", render(browser, args.poise, plain, os.path.join(args.out, "report_without_auto.html")), 18, fail)
    if dom is not None:
        for sid in AUTO_SECTIONS.values():
            if '<section id="%s">' % sid in dom:
                fail("without auto keys: section %s shown" % sid)
        if 'class="missing"' in dom:
            fail("without auto keys: a section says its data are missing")

    # 3. A report of `poise auto` without them: each of the three sections says so.
    D["source"] = "auto"
    auto = os.path.join(args.out, "data_auto_missing.json")
    with open(auto, "w", encoding="utf-8") as fh:
        json.dump(D, fh)
    dom = check_plots("auto, keys missing", render(browser, args.poise, auto, os.path.join(args.out, "report_auto_missing.html")), 18, fail)
    if dom is not None:
        for sid in AUTO_SECTIONS.values():
            if '<p class="missing">' not in (section_html(dom, sid) or ""):
                fail("auto, keys missing: section %s does not say its data are missing" % sid)

    # 4. No sideways scrolling from 1024 px up: the navigation wraps, wide tables scroll inside.
    for width in (1024, 1400):
        res = render(browser, args.poise, data, os.path.join(args.out, "report_%d.html" % width), width)
        if isinstance(res, str):
            fail("%d px: %s" % (width, res))
            continue
        attrs = res[0]
        print("%d px: scrollWidth %d, clientWidth %d" % (width, attrs.get("scrollwidth", -1), attrs.get("clientwidth", -1)))
        if not (0 < attrs.get("scrollwidth", 0) <= attrs.get("clientwidth", 0)):
            fail("%d px: the page scrolls sideways (%s)" % (width, attrs))

    # 5. The hood at the POI: the collocated markers are labelled once.
    with open(data, encoding="utf-8") as fh:
        D = json.load(fh)
    D["stage"]["disturbance"] = D["stage"]["poi"]
    together = os.path.join(args.out, "data_collocated.json")
    with open(together, "w", encoding="utf-8") as fh:
        json.dump(D, fh)
    res = render(browser, args.poise, together, os.path.join(args.out, "report_collocated.html"))
    if isinstance(res, str) or "POI + hood" not in res[2]:
        fail("collocated POI and hood: no single 'POI + hood' label")

    # 6. A report of `poise scan`: the moving-POI section (path, error along it, one heat map
    # per fitted mode) and the settings, nothing of the demo's sections, no sideways scrolling.
    scan_dir = os.path.join(args.out, "scan")
    r = subprocess.run([args.poise, "scan", "--quick", "--quiet", "--out", scan_dir], capture_output=True, text=True)
    if r.returncode != 0:
        fail("poise scan --quick failed: %d %s" % (r.returncode, r.stderr))
    else:
        scan_data = os.path.join(scan_dir, "data.json")
        with open(scan_data, encoding="utf-8") as fh:
            S = json.load(fh)
        maps = len(S["moving"]["heatmap"]["maps"])
        res = render(browser, args.poise, scan_data, os.path.join(args.out, "report_scan.html"), 1024)
        dom = check_plots("scan", res, 2 + maps, fail)
        if dom is not None:
            ids = re.findall(r'<section id="([^"]+)"', dom)
            if ids != ["moving", "settings"]:
                fail("scan: sections %s, expected ['moving', 'settings']" % ids)
            mv = section_html(dom, "moving") or ""
            for text in ("scheduled observer", "fixed observer (centre)", "held-out error (1–50 Hz)",
                         "The scan path over the plate", "Interpolated mode-shape entries over the area"):
                if text not in mv:
                    fail("scan: '%s' missing" % text)
            if mv.count("<tr") != 1 + 3:
                fail("scan: expected a table row for ẑ_RB, the fixed and the scheduled observer")
            attrs = res[0]
            if not (0 < attrs.get("scrollwidth", 0) <= attrs.get("clientwidth", 0)):
                fail("scan: the page scrolls sideways (%s)" % attrs)

    shot = run_browser(browser, ["--screenshot=" + png, "--window-size=1280,4000"], "file://" + os.path.abspath(html))
    if not os.path.exists(png) or os.path.getsize(png) < 20000:
        fail("no screenshot " + shot.stderr[-2000:])
    else:
        print("screenshot:", png)
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
