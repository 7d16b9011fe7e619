#!/usr/bin/python3
"""Speed regressions against docs/benchmarks.md (make bench-check).

Runs, in a short mode, the benchmarks behind every speed target that bench/targets.json lists:
one poise_bench run (median CPU time of a few repetitions) and the comparisons with scipy and
numpy (bench/compare_*.py). Each figure is divided by a reference measured in the same run: the
FMA loop BM_FmaRate<12> (the core's arithmetic rate), the benchmark a target compares with
(the fixed observer's step, the dense solve), or scipy's or numpy's time. A slower or busier
machine moves both alike, so the ratio stays where a change of the code moves it. A row fails
when its ratio is worse than the recorded one by more than the tolerance; the exit status is 1
if any row fails, 2 if a figure is missing.

Not in CI: a shared machine's noise would make it flaky. Run it before each stop
(docs/benchmarks.md, "make bench-check").

    /usr/bin/python3 bench/check.py --build build            # check
    /usr/bin/python3 bench/check.py --build build --record   # write the ratios as recorded
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def pin_to_one_core(cpu):
    """Pin this process and its children to one core (default: the last): fewer migrations."""
    cpus = sorted(os.sched_getaffinity(0))
    core = cpus[-1] if cpu is None else cpu
    os.sched_setaffinity(0, {core})
    return core


def run_poise_bench(build, names, repetitions, min_time):
    """Median CPU time in seconds of each benchmark in @p names, from one poise_bench run."""
    exe = os.path.join(build, "bin", "poise_bench")
    if not os.path.exists(exe):
        sys.exit(f"bench/check.py: no {exe}; build the poise_bench target")
    # A benchmark with a fixed iteration count is named NAME/iterations:K.
    pattern = "^(" + "|".join(re.escape(n) for n in sorted(names)) + ")(/iterations:[0-9]+)?$"
    with tempfile.NamedTemporaryFile(suffix=".json") as out:
        run = subprocess.run([exe, f"--benchmark_filter={pattern}",
                              f"--benchmark_repetitions={repetitions}",
                              f"--benchmark_min_time={min_time}",
                              "--benchmark_report_aggregates_only=true",
                              f"--benchmark_out={out.name}", "--benchmark_out_format=json"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if run.returncode != 0:
            sys.exit(f"bench/check.py: poise_bench failed:\n{run.stderr}")
        data = json.load(open(out.name))
    unit = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    times, rates = {}, {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") == "median":
            name = re.sub(r"/iterations:[0-9]+$", "", b["run_name"])
            times[name] = b["cpu_time"] * unit[b["time_unit"]]
            if "fma/s" in b:
                rates[name] = b["fma/s"]
    return times, rates


def run_script(build, args, patterns):
    """Runs bench/<args[0]> and returns the times (s) that @p patterns find in its output."""
    cmd = ["/usr/bin/python3", os.path.join(HERE, args[0]), "--build", build] + args[1:]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        print(out.stdout + out.stderr, file=sys.stderr)
        return None
    res = []
    for p, scale in patterns:
        m = re.search(p, out.stdout)
        if not m:
            print(out.stdout, file=sys.stderr)
            return None
        res.append(float(m.group(1)) * scale)
    return res


# The comparisons with scipy/numpy: the script, its arguments, and where its output gives the
# poise time and the reference time (in ms).
SCRIPTS = {
    "compare_stage.py --samples 50000": (
        ["compare_stage.py", "--samples", "50000"],
        [(r"poise simulate_closed_loop\s+([\d.]+) ms", 1e-3),
         (r"scipy\.signal\.dlsim \(dense closed loop\)\s+([\d.]+) ms", 1e-3)]),
    "compare_care_python.py": (
        ["compare_care_python.py"],
        [(r"poise\.solve_continuous_are\s+([\d.]+) ms", 1e-3),
         (r"scipy\.linalg\.solve_continuous_are\s+([\d.]+) ms", 1e-3)]),
    "compare_ident.py": (
        ["compare_ident.py", "--repeat", "3"],
        [(r"\| FRF[^|]*\|\s*([\d.]+)\s*\|", 1e-3),
         (r"\| FRF[^|]*\|\s*[\d.]+\s*\|\s*([\d.]+)\s*\|", 1e-3)]),
}


def measure(build, spec, checks, args):
    """One run: (measured s, reference s, ratio) per check, None where a figure is missing."""
    fma = spec["fma_reference"]
    names = set()
    for c in checks:
        if c["name"] not in SCRIPTS:
            names.add(c["name"])
            names.add(fma if c["reference"] == "fma" else c["reference"])
    times, rates = run_poise_bench(build, names, args.repetitions, args.min_time) \
        if names else ({}, {})
    # The FMA reference as the time of one multiply-add: a benchmark's ratio is then its CPU
    # time in multiply-add times (the observer's step: 2 x 175 at its target).
    if fma in rates:
        times["fma"] = 1.0 / rates[fma]
    res = []
    for c in checks:
        if c["name"] in SCRIPTS:
            script_args, patterns = SCRIPTS[c["name"]]
            got = run_script(build, script_args, patterns)
            measured, reference = got if got else (None, None)
        else:
            measured, reference = times.get(c["name"]), times.get(c["reference"])
        ratio = None
        if measured and reference:
            ratio = measured / reference if c["ratio"] == "measured/reference" \
                else reference / measured
        res.append((measured, reference, ratio))
    return res


def fmt_time(t):
    if t is None:
        return "-"
    for unit, s in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)):
        if t >= s:
            return f"{t / s:.3g} {unit}"
    return f"{t / 1e-9:.3g} ns"


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build")
    ap.add_argument("--targets", default=os.path.join(HERE, "targets.json"))
    ap.add_argument("--repetitions", type=int, default=5, help="of each poise_bench benchmark")
    ap.add_argument("--min-time", type=float, default=0.1, help="s per repetition")
    ap.add_argument("--tolerance", type=float, help="instead of the file's")
    ap.add_argument("--only", help="regular expression: check only the rows it finds")
    ap.add_argument("--cpu", type=int, help="core to pin to (default: the last)")
    ap.add_argument("--runs", type=int, default=1,
                    help="whole runs; each row reports the run with the median ratio")
    ap.add_argument("--record", action="store_true",
                    help="write the ratios into the targets file as the recorded ones")
    args = ap.parse_args()
    build = os.path.abspath(args.build)

    spec = json.load(open(args.targets))
    checks = [c for c in spec["checks"] if not args.only or re.search(args.only, c["name"])]
    tolerance = spec["tolerance"] if args.tolerance is None else args.tolerance
    core = pin_to_one_core(args.cpu)
    load = os.getloadavg()
    t0 = time.time()

    runs = [measure(build, spec, checks, args) for _ in range(args.runs)]

    rows, failed, missing = [], 0, 0
    for i, c in enumerate(checks):
        # The run whose ratio is the median of the runs (the better one of two).
        found = [r[i] for r in runs if r[i][2] is not None]
        found.sort(key=lambda m: m[2], reverse=c["ratio"] == "measured/reference")
        measured, reference, ratio = found[len(found) // 2] if found else (None, None, None)
        ref_name = spec["fma_reference"] if c["reference"] == "fma" else c["reference"]
        recorded = c.get("recorded")
        if ratio is None:
            verdict, missing = "MISSING", missing + 1
        elif args.record or recorded is None:
            verdict = "recorded" if args.record else "no record"
        else:
            # A cost may grow, a speed-up shrink, by the tolerance.
            worse = ratio / recorded if c["ratio"] == "measured/reference" else recorded / ratio
            verdict = "ok" if worse <= 1.0 + tolerance else f"REGRESSED ({worse:.2f}× worse)"
            failed += verdict != "ok"
        if args.record and ratio is not None:
            c["recorded"] = float(f"{ratio:.4g}")
        ref_text = f"{1e-9 / reference:.3g} G FMA/s" if c["reference"] == "fma" and reference \
            else fmt_time(reference)
        rows.append((c["name"], fmt_time(measured), f"{ref_name} {ref_text}",
                     "-" if ratio is None else f"{ratio:.4g}",
                     "-" if recorded is None else f"{recorded:.4g}",
                     ("≤ +" if c["ratio"] == "measured/reference" else "≥ −") +
                     f"{100 * tolerance:.0f} %", verdict))

    head = ("benchmark", "measured", "reference", "ratio", "recorded", "tolerance", "verdict")
    widths = [max(len(r[i]) for r in rows + [head]) for i in range(len(head))]
    print(f"bench-check: core {core}, load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}, "
          f"{args.runs} run(s) of {args.repetitions} repetitions, CPU times (medians; the "
          "scripts' best); ratio to BM_FmaRate: CPU time in multiply-add times")
    for r in [head, tuple("-" * w for w in widths)] + rows:
        print("  ".join(x.ljust(w) for x, w in zip(r, widths)).rstrip())
    print(f"{len(rows)} rows, {failed} regressed, {missing} missing, {time.time() - t0:.0f} s")

    if args.record:
        spec["recorded_at"] = time.strftime("%Y-%m-%d") + f", load average {load[0]:.1f}"
        write_targets(args.targets, spec)
        print(f"recorded into {args.targets}")
    sys.exit(2 if missing else 1 if failed else 0)


def write_targets(path, spec):
    """The targets file with one check a line, so that a change of a ratio is a one-line diff."""
    lines = ["{"]
    for key in ("about", "recorded_at", "tolerance", "fma_reference"):
        lines.append(f"  {json.dumps(key)}: {json.dumps(spec[key], ensure_ascii=False)},")
    lines.append('  "checks": [')
    checks = [json.dumps(c, ensure_ascii=False) for c in spec["checks"]]
    lines.append(",\n".join("    " + c for c in checks))
    lines.append("  ]")
    lines.append("}")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
