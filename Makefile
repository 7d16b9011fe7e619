# poise front door: every target installs what is missing, configures and builds first.
BUILD ?= build
PRESET ?= default
JOBS ?= $(shell nproc 2>/dev/null || echo 2)

.PHONY: all deps configure build test demo docs bench bench-check sanitize reference-kernels fuzz \
	format format-check package bare-check octave-configure octave-package octave-test clean

all: build

deps:
	@scripts/install-deps

configure: deps
	@if [ ! -f $(BUILD)/build.ninja ]; then cmake --preset $(PRESET) -B $(BUILD); fi

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# Only what the demo needs: the poise binary (and the report's front end it embeds); `make test`
# builds the rest.
demo: configure
	cmake --build $(BUILD) --target poise_cli -j $(JOBS)
	$(BUILD)/bin/poise demo --out out/demo

# The API documentation: Doxygen HTML of the public headers and docs/*.md into
# $(BUILD)/docs/html; a warning (an undocumented public symbol) fails it.
docs: configure
	cmake --build $(BUILD) --target docs

bench:
	@POISE_DEPS=bench scripts/install-deps
	@$(MAKE) --no-print-directory build
	$(BUILD)/bin/poise_bench --benchmark_counters_tabular=true
	/usr/bin/python3 bench/compare.py --build $(BUILD)

# The benchmarks behind every speed target in a short mode (about two minutes), each as a ratio
# to a reference of the same run, against the ratios recorded in bench/targets.json; fails on a
# regression beyond the tolerance (docs/benchmarks.md, "make bench-check"). Not in CI (too
# noisy on shared machines): run it before each stop.
bench-check: configure
	cmake --build $(BUILD) --target poise_bench _poise -j $(JOBS)
	/usr/bin/python3 bench/check.py --build $(BUILD)

# The whole test suite built with AddressSanitizer and UndefinedBehaviorSanitizer, in its own
# build folder (docs/hardening.md), but for the README's examples and the report in Chromium,
# whose C++ the other CLI tests run under the sanitizers too (CI's budget).
sanitize: deps
	@if [ ! -f build-sanitize/build.ninja ]; then cmake --preset sanitize; fi
	cmake --build build-sanitize -j $(JOBS)
	ctest --test-dir build-sanitize --output-on-failure -j $(JOBS) -E '^(cli_readme|report_browser)$$'

# The observer's tests in a portable build stepped by the reference kernels only
# (POISE_NO_CUSTOM_KERNELS; docs/method.md §4), in its own build folder.
reference-kernels: deps
	@if [ ! -f build-reference/build.ninja ]; then cmake --preset reference-kernels; fi
	cmake --build build-reference --target poise_observer_tests -j $(JOBS)
	ctest --test-dir build-reference --output-on-failure -j $(JOBS) -L observer

# Every reader under libFuzzer for FUZZ_SECONDS each (docs/hardening.md).
FUZZ_SECONDS ?= 60
fuzz:
	@POISE_DEPS=fuzz scripts/install-deps
	@if [ ! -f build-fuzz/build.ninja ]; then cmake --preset fuzz; fi
	cmake --build build-fuzz -j $(JOBS)
	scripts/run-fuzz build-fuzz $(FUZZ_SECONDS)

# Every C++ file in git formatted as .clang-format says: format-check names the files that are
# not (CI runs it), format rewrites them.
format-check:
	@POISE_DEPS=format scripts/install-deps
	scripts/check-format

format:
	@POISE_DEPS=format scripts/install-deps
	scripts/check-format --fix

# A Debian package (CPack) of the headers, libraries, CMake and pkg-config files, the poise
# binary and the Python package: $(BUILD)/poise_<version>_<arch>.deb.
package: build
	cmake --build $(BUILD) --target package

# The README's quick start in a bare Debian 12 root (debootstrap minbase + git and make, a clone
# of HEAD, `make $(BARE_TARGETS)` in a chroot): run before a release, not in CI; it needs root
# and takes long (docs/hardening.md, "Before a release").
BARE_TARGETS ?= test
bare-check:
	scripts/bare-debian-check $(BARE_TARGETS)

# The Octave package (octave/, docs/octave.md): installs Octave, octave-control and mkoctfile
# (POISE_DEPS=octave), turns POISE_BUILD_OCTAVE on in the build folder of `make test` and builds
# only what the package needs: $(BUILD)/octave/poise-<version>.tar.gz for `pkg install`.
octave-configure: configure
	@POISE_DEPS=octave scripts/install-deps
	@if ! grep -q '^POISE_BUILD_OCTAVE:BOOL=ON' $(BUILD)/CMakeCache.txt; then \
	  cmake -B $(BUILD) -DPOISE_BUILD_OCTAVE=ON >/dev/null; fi

octave-package: octave-configure
	cmake --build $(BUILD) --target poise_octave_package -j $(JOBS)
	@echo $(BUILD)/octave/poise-*.tar.gz

# The package and the MEX file (built by `mkoctfile --mex`) against the CLI on the same records
# (tests/octave/run_tests.m).
octave-test: octave-configure
	cmake --build $(BUILD) --target poise_cli poise_octave_package poise_gateway_mex -j $(JOBS)
	ctest --test-dir $(BUILD) --output-on-failure -L octave

clean:
	rm -rf $(BUILD)
