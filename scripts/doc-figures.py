#!/usr/bin/python3
"""The demo's figures quoted in docs/method.md §6, generated from the demo's summary.json.

usage: scripts/doc-figures.py [--summary out/demo/summary.json] [--doc docs/method.md] --write
       scripts/doc-figures.py [--summary ...] [--doc ...] --check

The document marks each generated region with
    <!-- doc-figures:NAME begin ... -->  ...  <!-- doc-figures:NAME end -->
--write fills every region from the summary of `make demo` (`poise demo --out out/demo`, the
full run, seed 1). --check (the test doc_figures runs it on a fresh full demo) exits 1 naming
the region and the figure when the text of a region differs from what the summary gives
anywhere but in its numbers, or when a quoted number disagrees with the summary by more than
its rounding: half a unit of its last quoted digit, widened by 2 % of the value (a figure near
a rounding boundary may round the other way on another machine's floating-point path).
"""
import argparse
import json
import math
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
REL_SLACK = 0.02


class Num:
    """A figure: its exact value (in the unit the text quotes) and its text."""

    def __init__(self, value, text):
        self.value = value
        self.text = text


def sci(x):
    """2 significant digits in scientific notation: 3.3e-7."""
    m, e = f"{x:.1e}".split("e")
    return Num(x, f"{m}e{int(e)}")


def sig(x, digits=2):
    """digits significant digits, plain notation (never fewer digits than the integer part)."""
    if x == 0:
        return Num(0.0, "0")
    decimals = max(0, digits - 1 - int(math.floor(math.log10(abs(x)))))
    return Num(x, f"{x:.{decimals}f}")


def fixed(x, decimals):
    return Num(x, f"{x:.{decimals}f}")


def nm(x_m):
    return sig(x_m * 1e9, 2)


def pct(x):
    return sig(x * 100.0, 2)


def ratio(x):
    return Num(x, f"{x:.0f}")


def at(s, name, f_hz):
    fr = s["frequency_response"]
    return fr["d_to_ez_abs"][name][fr["freq_hz"].index(f_hz)]


def demo_findings(s):
    """The table of the paper's findings on the built-in stage (§6)."""
    td = s["time_domain"]
    rb1, p11, p21 = at(s, "rb", 1), at(s, "P1", 1), at(s, "P2", 1)
    hi = {f: {m: at(s, m, f) for m in ("rb", "P1", "P2")} for f in (100, 120, 140)}
    c, s10, s140 = td["constant"], td["sine_10hz"], td["sine_140hz"]
    de = {k: td[k]["d_estimate_rel_error"]["P2"] for k in td}
    ident = s["identification"]["P2"]
    f_true = s["stage"]["first_flexible_mode_hz"]
    p2_vs_rb_140 = "beats" if s140["P2"]["rms_ez"] < s140["rb"]["rms_ez"] else "does not beat"
    p1_vs_rb_140 = "beats it" if s140["P1"]["rms_ez"] < s140["rb"]["rms_ez"] else "does not"
    level_140 = ("P2 is below ẑ_RB" if hi[140]["P2"] < hi[140]["rb"] else "P2 is above ẑ_RB")

    def triple(m):
        return [sci(hi[100][m]), "/", sci(hi[120][m]), "/", sci(hi[140][m])]

    return [
        "| finding of the paper | on the built-in stage (`make demo`, seed 1) |\n",
        "| --- | --- |\n",
        "| The observers reject low-frequency disturbances far better than ẑ_RB (Fig. 5) | at 1 Hz "
        "|d → e_ẑ| is ", sci(rb1), " m/N for ẑ_RB, ", sci(p11), " (P1) and ", sci(p21), " (P2): ",
        ratio(rb1 / p11), "× and ", ratio(rb1 / p21), "× better |\n",
        "| Both models fit at low frequency; only P2 captures the first resonance (Fig. 6) | P2's "
        "resonance ", fixed(ident["resonance_hz"], 2), " Hz vs the simulator's ", fixed(f_true, 2),
        " Hz (ζ ", fixed(ident["damping"], 4), " vs 0.01) |\n",
        "| With P1 the observer is worse than ẑ_RB above about 40 Hz; P2 improves there (Fig. 7) | "
        "at 100/120/140 Hz: P1 ", *triple("P1"), ", ẑ_RB ", *triple("rb"), ", P2 ",
        *triple("P2"), " m/N (at 140 Hz ", level_140, ") |\n",
        "| Constant / 10 Hz: e_ẑ much smaller than with ẑ_RB; d̂ accurate (Fig. 8) | RMS e_ẑ "
        "constant: ẑ_RB ", nm(c["rb"]["rms_ez"]), " nm, P1 ", nm(c["P1"]["rms_ez"]), " nm, P2 ",
        nm(c["P2"]["rms_ez"]), " nm; 10 Hz: ", nm(s10["rb"]["rms_ez"]), " / ",
        nm(s10["P1"]["rms_ez"]), " / ", nm(s10["P2"]["rms_ez"]), " nm; d̂ error (P2) ",
        pct(de["constant"]), " % and ", pct(de["sine_10hz"]), " % |\n",
        "| 140 Hz: d̂ less accurate (Fig. 8) | d̂ error (P2) ", pct(de["sine_140hz"]),
        " %; P2's e_ẑ (", nm(s140["P2"]["rms_ez"]), " nm) ", p2_vs_rb_140, " ẑ_RB's (",
        nm(s140["rb"]["rms_ez"]), " nm), P1's (", nm(s140["P1"]["rms_ez"]), " nm) ",
        p1_vs_rb_140, " |\n",
    ]


def demo_weights(s):
    """The bullet on the chosen r (§6, "Where the simulator differs")."""
    o = s["observers"]
    return [
        "* The records chose r = ", sci(o["P2"]["r"]), " m²·s for P2 and ", sci(o["P1"]["r"]),
        " for P1 (their measured trade-off, §7); the\n  oracle's sweep on the simulator's true "
        "loop gives ", sci(o["P2"]["oracle_r"]), " and ", sci(o["P1"]["oracle_r"]),
        ".\n  The paper does not say which r it used.\n",
    ]


REGIONS = {"demo-findings": demo_findings, "demo-weights": demo_weights}
MARK = re.compile(r"(<!-- doc-figures:(?P<name>[a-z-]+) begin[^>]*-->\n)(?P<body>.*?)"
                  r"(<!-- doc-figures:(?P=name) end -->)", re.S)


def render(parts):
    return "".join(p.text if isinstance(p, Num) else p for p in parts)


def check_region(name, body, parts):
    """Failure messages for one region: its text, then each figure within its rounding."""
    pattern = "".join(r"(\S+?)" if isinstance(p, Num) else re.escape(p) for p in parts)
    m = re.fullmatch(pattern, body, re.S)
    if not m:
        return [f"{name}: the text differs from what the summary gives (--write to see):\n"
                f"--- document\n{body}--- from the summary\n{render(parts)}"]
    bad = []
    nums = [p for p in parts if isinstance(p, Num)]
    for quoted, num in zip(m.groups(), nums):
        try:
            q = float(quoted)
        except ValueError:
            bad.append(f"{name}: {quoted!r} is not a number (the summary gives {num.text})")
            continue
        mant = quoted.lower().split("e")[0]
        decimals = len(mant.split(".")[1]) if "." in mant else 0
        scale = 10 ** int(quoted.lower().split("e")[1]) if "e" in quoted.lower() else 1.0
        tol = 0.5 * 10 ** (-decimals) * scale + REL_SLACK * abs(num.value)
        if abs(q - num.value) > tol:
            bad.append(f"{name}: quotes {quoted}, the summary gives {num.value:.4g} "
                       f"({num.text} at the quoted rounding; tolerance {tol:.2g})")
    return bad


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--summary", default=os.path.join(SOURCE, "out", "demo", "summary.json"))
    ap.add_argument("--doc", default=os.path.join(SOURCE, "docs", "method.md"))
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="fill the regions from the summary")
    mode.add_argument("--check", action="store_true", help="exit 1 when text and numbers part")
    a = ap.parse_args()
    try:
        with open(a.summary, encoding="utf-8") as f:
            s = json.load(f)
    except (OSError, ValueError) as e:
        print(f"doc-figures: {a.summary}: {e} (make demo writes it)", file=sys.stderr)
        return 2
    text = open(a.doc, encoding="utf-8").read()
    found = {m.group("name") for m in MARK.finditer(text)}
    missing = sorted(set(REGIONS) - found)
    unknown = sorted(found - set(REGIONS))
    if missing or unknown:
        print(f"doc-figures: {a.doc}: regions missing {missing}, unknown {unknown}", file=sys.stderr)
        return 2
    if a.write:
        new = MARK.sub(lambda m: m.group(1) + render(REGIONS[m.group("name")](s)) + m.group(4), text)
        if new != text:
            with open(a.doc, "w", encoding="utf-8") as f:
                f.write(new)
        print(f"doc-figures: {a.doc}: {len(found)} regions " + ("rewritten" if new != text else "unchanged"))
        return 0
    bad = []
    for m in MARK.finditer(text):
        bad += check_region(m.group("name"), m.group("body"), REGIONS[m.group("name")](s))
    for b in bad:
        print("FAIL:", b)
    if not bad:
        print(f"doc-figures: {a.doc} agrees with {a.summary} ({len(found)} regions)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
