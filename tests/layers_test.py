"""The layer rule, from the code itself: each library layer includes and links only the layers
before it (README "Layout"):

    core → linalg → {stage, ident} → lab → observer → validate → control → pipeline → io → cli, python, octave

A layer's sources (src/<layer>/*.cc without the *_test.cc files) and public headers
(include/poise/<layer>/) may include poise/<other>/ only for the layers it may use, and its
CMake DEPS may name only those layers' libraries. Tests may use any layer. Public headers show
no SIMD machinery: instruction sets and kernels live in src/<layer>/internal/.

The front ends sit on top of every layer: cli (src/cli), python (python/) and octave (octave/,
the Octave package and the MEX file). They may include any layer; no layer includes or links
them, and no front end includes another's files."""
import os
import re
import sys

ALLOWED = {
    "core": set(),
    "linalg": {"core"},
    "stage": {"core", "linalg"},
    "ident": {"core", "linalg"},
    "lab": {"core", "linalg", "stage", "ident"},
    "observer": {"core", "linalg"},
    "validate": {"core", "linalg", "stage", "ident", "lab", "observer"},
    "control": {"core", "linalg", "stage", "ident", "lab", "observer", "validate"},
    "pipeline": {"core", "linalg", "stage", "ident", "lab", "observer", "validate", "control"},
    "io": {"core", "linalg", "stage", "ident", "lab", "observer", "validate", "control",
           "pipeline"},
}

INCLUDE = re.compile(r'#\s*include\s*[<"]poise/([a-z_]+)/')
# What stays in src/<layer>/internal/: instruction sets, Eigen's packet layer, kernel pointers.
SIMD = re.compile(r"Eigen::internal|immintrin|arm_neon|__m(128|256|512)|EIGEN_VECTORIZE|"
                  r"\b[Pp]acket|kernel_")
DEPS = re.compile(r"poise_layer\(\s*(\w+)(.*?)\)", re.S)
# The front ends and the targets that are theirs.
FRONT_ENDS = {"cli": os.path.join("src", "cli"), "python": "python", "octave": "octave"}
FRONT_END_TARGETS = re.compile(r"\b(poise_cli|_poise|poise_octave\w*|poise_gateway\w*)\b")
QUOTED_INCLUDE = re.compile(r'#\s*include\s*"([^"]+)"')


def sources(d):
    out = []
    for root, _, names in os.walk(d):
        out += [os.path.join(root, f) for f in names if f.endswith((".cc", ".h"))]
    return out


def front_end_violations(src):
    """No layer reaches up to a front end; a front end includes only poise/ headers, its own
    files and system headers, never another front end's."""
    bad = []
    layer_files = []
    for layer in ALLOWED:
        layer_files += [f for f in sources(os.path.join(src, "src", layer))
                        if not f.endswith("_test.cc")]
        layer_files += sources(os.path.join(src, "include", "poise", layer))
        cm = os.path.join(src, "src", layer, "CMakeLists.txt")
        with open(cm, encoding="utf-8") as fh:
            m = FRONT_END_TARGETS.search(fh.read())
        if m:
            bad.append(f"src/{layer}/CMakeLists.txt: layer {layer} links the front end {m.group(1)}")
    for f in layer_files:
        with open(f, encoding="utf-8") as fh:
            for n, line in enumerate(fh, 1):
                m = QUOTED_INCLUDE.search(line)
                if m and any(m.group(1).startswith(p + "/") or p + "/src/" in m.group(1)
                             for p in ("cli", "python", "octave")):
                    bad.append(f"{os.path.relpath(f, src)}:{n}: a layer includes the front end "
                               f"file {m.group(1)}")
    for name, d in FRONT_ENDS.items():
        root = os.path.join(src, d)
        if not os.path.isdir(root):
            continue
        own = {os.path.basename(f) for f in sources(root)}
        for f in sources(root):
            with open(f, encoding="utf-8") as fh:
                for n, line in enumerate(fh, 1):
                    m = QUOTED_INCLUDE.search(line)
                    if not m:
                        continue
                    inc = m.group(1)
                    if inc.startswith("poise/"):
                        if inc.split("/")[1] not in ALLOWED:
                            bad.append(f"{os.path.relpath(f, src)}:{n}: {name} includes {inc}, "
                                       f"which is no layer")
                    elif os.path.basename(inc) not in own or "/" in inc:
                        bad.append(f"{os.path.relpath(f, src)}:{n}: {name} includes {inc}, "
                                   f"which is not its own")
    return bad


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
    bad = []
    for layer, allowed in ALLOWED.items():
        files = []
        d = os.path.join(src, "src", layer)
        for root, _, names in os.walk(d):  # with src/<layer>/internal/
            files += [os.path.join(root, f) for f in names
                      if f.endswith((".cc", ".h")) and not f.endswith("_test.cc")]
        h = os.path.join(src, "include", "poise", layer)
        if os.path.isdir(h):
            headers = [os.path.join(h, f) for f in os.listdir(h) if f.endswith(".h")]
            files += headers
            for f in headers:
                with open(f, encoding="utf-8") as fh:
                    for n, line in enumerate(fh, 1):
                        m = SIMD.search(line)
                        if m:
                            bad.append(f"{os.path.relpath(f, src)}:{n}: a public header shows "
                                       f"SIMD machinery ({m.group(0)})")
        for f in files:
            with open(f, encoding="utf-8") as fh:
                for n, line in enumerate(fh, 1):
                    m = INCLUDE.search(line)
                    if m and m.group(1) != layer and m.group(1) not in allowed:
                        bad.append(f"{os.path.relpath(f, src)}:{n}: layer {layer} includes poise/{m.group(1)}/")
        with open(os.path.join(d, "CMakeLists.txt"), encoding="utf-8") as fh:
            cm = fh.read()
        for name, rest in DEPS.findall(cm):
            deps = rest.split("TEST_DEPS")[0]
            for dep in re.findall(r"poise_(\w+)", deps):
                if dep not in allowed:
                    bad.append(f"src/{layer}/CMakeLists.txt: layer {layer} links poise_{dep}")
    bad += front_end_violations(src)
    for b in bad:
        print("FAIL:", b)
    print("ok" if not bad else f"{len(bad)} layer violation(s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
