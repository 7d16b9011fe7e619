# poise front door: every target installs what is missing, configures and builds first.
BUILD ?= build
PRESET ?= default
JOBS ?= $(shell nproc 2>/dev/null || echo 2)

.PHONY: all deps configure build test demo bench clean

all: build

deps:
	@scripts/install-deps

configure: deps
	@if [ ! -f $(BUILD)/build.ninja ]; then cmake --preset $(PRESET) -B $(BUILD); fi

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

demo: build
	$(BUILD)/bin/poise demo --out out/demo

bench:
	@POISE_DEPS=bench scripts/install-deps
	@$(MAKE) --no-print-directory build
	$(BUILD)/bin/poise_bench --benchmark_counters_tabular=true
	/usr/bin/python3 bench/compare.py --build $(BUILD)

clean:
	rm -rf $(BUILD)
