# Thin wrapper around CMake presets: the README's two commands.
#   make run    install what is missing, build, run the main job (the quick dry slope to collapse), write its
#               plots and its report (runs/<case>/report.html, report.md)
#   make test   install what is missing, build, run the default test tiers (unit + validation + determinism)
JOBS ?= $(shell nproc)
PRESET ?= release
CASE ?= cases/slope_dry_quick.toml
OUT ?= runs/$(basename $(notdir $(CASE)))

.PHONY: deps build run test test-long test-asan bench clean
deps:
	@bash scripts/install_deps.sh

build: deps
	@cmake --preset $(PRESET) >/dev/null
	@cmake --build --preset $(PRESET) -j $(JOBS)

run: build
	build/bin/topple run $(CASE) --out $(OUT) --force
	build/bin/topple report $(OUT)

test: build
	ctest --preset $(PRESET) -j $(JOBS) -LE long

test-long: build
	ctest --preset $(PRESET) -j $(JOBS) -L long

test-asan: deps
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j $(JOBS)
	ctest --preset asan -j $(JOBS) -L unit

bench: build
	bash scripts/install_deps.sh --bench
	bash bench/run_granular.sh

clean:
	rm -rf build build-debug build-asan
