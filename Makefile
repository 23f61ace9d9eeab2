# Thin wrapper around CMake presets: the README's two commands.
#   make run    install what is missing, build, run the main job: the quick study (the quick slope dry, in still
#               water and under a 1.0 m/s flow, each to collapse) with each run's plots and report and the
#               study's page (runs/study_quick/report.html, report.md); CASE=... runs one case instead
#   make test   install what is missing, build, run the default test tiers (unit + validation + determinism)
JOBS ?= $(shell nproc)
PRESET ?= release
STUDY ?= cases/slope_dry_quick.toml cases/slope_still_quick.toml cases/slope_flow_quick.toml
STUDY_OUT ?= runs/study_quick
OUT ?= runs/$(basename $(notdir $(CASE)))

.PHONY: deps build run test test-long test-asan bench clean
deps:
	@bash scripts/install_deps.sh

build: deps
	@cmake --preset $(PRESET) >/dev/null
	@cmake --build --preset $(PRESET) -j $(JOBS)

run: build
ifeq ($(strip $(CASE)),)
	@set -e; for c in $(STUDY); do \
	  build/bin/topple run $$c --out runs/$$(basename $$c .toml) --force; \
	done
	build/bin/topple report $(foreach c,$(STUDY),runs/$(basename $(notdir $(c)))) --study $(STUDY_OUT)
else
	build/bin/topple run $(CASE) --out $(OUT) --force
	build/bin/topple report $(OUT)
endif

test: build
	ctest --preset $(PRESET) -j $(JOBS) -LE long

test-long: build
	ctest --preset $(PRESET) -j $(JOBS) -L long

test-asan: deps
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j $(JOBS)
	ctest --preset asan -j $(JOBS) -L unit

# Both comparisons with the other codes (docs/BENCHMARKS.md): granular against LIGGGHTS, bonded against Yade;
# each prints the median of its pairwise ratios.
bench: build
	bash scripts/install_deps.sh --bench
	bash bench/run_granular.sh
	bash bench/run_bonded.sh

clean:
	rm -rf build build-debug build-asan
