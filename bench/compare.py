#!/usr/bin/python3
"""Runs every bench/compare_*.py: the same cases timed with scipy/numpy (and Octave where
installed) in the same run as poise_bench, for docs/benchmarks.md."""
import argparse
import glob
import os
import subprocess
import sys

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--build", default="build")
args = parser.parse_args()
here = os.path.dirname(os.path.abspath(__file__))
env = dict(os.environ, PYTHONPATH=os.path.join(os.path.abspath(args.build), "python"))
status = 0
for script in sorted(glob.glob(os.path.join(here, "compare_*.py"))):
    print(f"== {os.path.basename(script)}", flush=True)
    status |= subprocess.call([sys.executable, script, "--build", args.build], env=env)
sys.exit(status)
