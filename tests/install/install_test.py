"""Installs a build into a scratch prefix (cmake --install), then uses it from outside the
tree: a CMake consumer (find_package(poise CONFIG), poise::poise) solves a CARE, the same
source built with pkg-config's flags does too, the installed poise binary runs, and the Python
package imports with PYTHONPATH set to the prefix's dist-packages alone."""
import argparse
import os
import shutil
import subprocess
import sys


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        print(f"FAIL: {' '.join(cmd)} (exit {r.returncode})\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
        sys.exit(1)
    return r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    out = os.path.abspath(a.out)
    shutil.rmtree(out, ignore_errors=True)
    prefix = os.path.join(out, "prefix")
    run(["cmake", "--install", a.build, "--prefix", prefix])
    for f in ["include/poise/linalg/riccati.h", "lib/libpoise_core.a", "lib/cmake/poise/poiseConfig.cmake",
              "lib/pkgconfig/poise.pc", "bin/poise", "lib/python3/dist-packages/poise/__init__.py",
              "share/man/man1/poise.1", "share/man/man1/poise-scan.1",
              "share/bash-completion/completions/poise"]:
        if not os.path.exists(os.path.join(prefix, f)):
            print(f"FAIL: {f} not installed")
            return 1

    # C++ through CMake.
    src = os.path.join(a.source, "tests", "install", "consumer")
    bld = os.path.join(out, "consumer-cmake")
    run(["cmake", "-S", src, "-B", bld, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
         f"-DCMAKE_PREFIX_PATH={prefix}"])
    run(["cmake", "--build", bld])
    r = run([os.path.join(bld, "consumer")])
    print("cmake consumer:", r.stdout.strip())

    # C++ through pkg-config.
    env = dict(os.environ, PKG_CONFIG_PATH=os.path.join(prefix, "lib", "pkgconfig"))
    flags = run(["pkg-config", "--cflags", "--libs", "poise"], env=env).stdout.split()
    exe = os.path.join(out, "consumer-pkgconfig")
    run(["c++", "-O1", os.path.join(src, "main.cc"), "-o", exe] + flags)
    r = run([exe])
    print("pkg-config consumer:", r.stdout.strip())

    # The binary and the Python package from the prefix alone.
    r = run([os.path.join(prefix, "bin", "poise"), "--version"])
    print("poise --version:", r.stdout.strip())
    py = os.path.join(prefix, "lib", "python3", "dist-packages")
    code = ("import poise, numpy as np; X = poise.solve_continuous_are(np.array([[0., 1.], [0., 0.]]), "
            "np.array([[0.], [1.]]), np.eye(2), np.eye(1)); assert abs(X[0, 0] - 3 ** 0.5) < 1e-9; "
            "print(poise.__file__)")
    r = run(["/usr/bin/python3", "-c", code], env={"PYTHONPATH": py, "PATH": "/usr/bin:/bin"}, cwd=out)
    where = r.stdout.strip()
    if not where.startswith(py):
        print(f"FAIL: poise was imported from {where}, not from {py}")
        return 1
    print("python:", where)
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
