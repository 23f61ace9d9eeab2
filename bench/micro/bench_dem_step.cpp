// Google Benchmark of the DEM step on the anchors' settled bed (cases/bench_granular.toml) and on the same bed
// with every touching pair bonded (cases/bench_bonded.toml): the time of one DemSystem::step(), at the thread
// count OMP_NUM_THREADS gives, and each phase apart from the engine's phase clocks (PhaseTimes), per unit of its
// work: the contact pass per touching contact row (granular) or per bond (bonded: the linear rows' pass as in
// the granular bed, plus the bonds), the gather and second kick and the first kick-drift per ball, the
// rebuild per rebuild, the wall rows per wall row.
// The whole-case comparisons with LIGGGHTS and Yade are bench/run_granular.sh and bench/run_bonded.sh; these
// are for kernel work.
// BM_RebuildSlope times the neighbour-list rebuild alone (DemSystem::rebuild_neighbors: the grid search, the
// linear and joint tables' merge, the wall rows, the gather indices) on a state read from a checkpoint, e.g. the
// paper-scale slope that bench/run_slope.sh builds (BASE=DIR keeps it): TOPPLE_BENCH_CHECKPOINT=DIR/checkpoint/
// checkpoint.bin (skipped without it). The same state each time: every pair is carried.
//   build/bin/bench_dem_step [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>

#include "topple/config/load_case.h"
#include "topple/io/atomic_file.h"
#include "topple/io/checkpoint.h"
#include "topple/scenario/build_system.h"
#include "topple/scenario/run.h"

#ifndef TOPPLE_SOURCE_DIR
#define TOPPLE_SOURCE_DIR "."
#endif

namespace {

topple::dem::DemSystem bed(const char* name, bool bonded) {
    const topple::Case c = topple::load_case(std::string(TOPPLE_SOURCE_DIR) + "/cases/" + name);
    topple::scenario::PackingReport packing;
    topple::dem::DemSystem sys = topple::scenario::build_system(c, packing);
    if (bonded) topple::scenario::install_bonds(c, sys);
    return sys;
}

void run_bed(benchmark::State& state, topple::dem::DemSystem sys) {
    using topple::dem::PhaseTimes;
    for (int k = 0; k < 50; ++k) sys.step();  // warm: first rebuilds, caches
    sys.phase_times = {};
    const long long rebuilds0 = sys.rebuilds;
    double touching = 0, wall_rows = 0;
    for (auto _ : state) {
        sys.step();
        touching += static_cast<double>(sys.active_contacts());
        wall_rows += static_cast<double>(sys.wall_contacts.size());
    }
    const double steps = static_cast<double>(state.iterations()), n = static_cast<double>(sys.balls.size());
    const PhaseTimes& t = sys.phase_times;
    state.counters["particle_steps_per_second"] =
        benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
    state.counters["contacts_per_particle"] = 2.0 * touching / steps / n;
    state.counters["contacts_ns_per_touching_row"] = 1e9 * t.ball_contacts / touching;
    if (sys.bonds.size() > 0)
        state.counters["contacts_ns_per_bond"] = 1e9 * t.ball_contacts / (steps * static_cast<double>(sys.bonds.size()));
    state.counters["gather_kick_ns_per_ball"] = 1e9 * t.gather_kick / (steps * n);
    state.counters["kick_drift_pack_ns_per_ball"] = 1e9 * (t.kick_drift + t.pack) / (steps * n);
    state.counters["walls_ns_per_row"] = wall_rows > 0 ? 1e9 * t.wall_contacts / wall_rows : 0.0;
    const double rebuilds = static_cast<double>(sys.rebuilds - rebuilds0);
    state.counters["rebuild_ms_each"] = rebuilds > 0 ? 1e3 * t.rebuild / rebuilds : 0.0;
}

void BM_DemStep(benchmark::State& state) { run_bed(state, bed("bench_granular.toml", false)); }
BENCHMARK(BM_DemStep)->Unit(benchmark::kMillisecond);

void BM_DemStepBonded(benchmark::State& state) { run_bed(state, bed("bench_bonded.toml", true)); }
BENCHMARK(BM_DemStepBonded)->Unit(benchmark::kMillisecond);

void BM_RebuildSlope(benchmark::State& state) {
    const char* path = std::getenv("TOPPLE_BENCH_CHECKPOINT");
    if (path == nullptr) {
        state.SkipWithError("set TOPPLE_BENCH_CHECKPOINT to a slope run's checkpoint/checkpoint.bin");
        return;
    }
    topple::io::Checkpoint ck = topple::io::read_checkpoint(path);
    // As `topple resume` does: the settings and walls from the case stored in the checkpoint.
    const std::string case_path = (std::filesystem::temp_directory_path() / "topple_bench_rebuild.toml").string();
    topple::io::write_file_atomic(case_path, ck.case_toml);
    const topple::Case c = topple::load_case(case_path, {}, topple::CaseUse::resume);
    topple::dem::DemSystem sys = std::move(ck.system);
    topple::scenario::restore_under_case(c, sys);
    for (auto _ : state) sys.rebuild_neighbors();
    state.counters["balls"] = static_cast<double>(sys.balls.size());
    state.counters["linear_rows"] = static_cast<double>(sys.contacts.size());
    state.counters["joint_rows"] = static_cast<double>(sys.joints.size());
    state.counters["wall_rows"] = static_cast<double>(sys.wall_contacts.size());
}
BENCHMARK(BM_RebuildSlope)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
