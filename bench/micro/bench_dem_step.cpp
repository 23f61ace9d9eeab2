// Google Benchmark of the DEM step on the anchors' settled bed (cases/bench_granular.toml): the time of
// one DemSystem::step(), at the thread count OMP_NUM_THREADS gives (phase times: summary.json).
// The whole-case comparison with LIGGGHTS is bench/run_granular.sh; this one is for kernel work.
//   build/bin/bench_dem_step [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include "topple/config/load_case.h"
#include "topple/scenario/build_system.h"

#ifndef TOPPLE_SOURCE_DIR
#define TOPPLE_SOURCE_DIR "."
#endif

namespace {

topple::dem::DemSystem settled_bed() {
    const topple::Case c = topple::load_case(std::string(TOPPLE_SOURCE_DIR) + "/cases/bench_granular.toml");
    topple::scenario::PackingReport packing;
    return topple::scenario::build_system(c, packing);
}

void BM_DemStep(benchmark::State& state) {
    topple::dem::DemSystem sys = settled_bed();
    for (int k = 0; k < 50; ++k) sys.step();  // warm: first rebuilds, caches
    for (auto _ : state) sys.step();
    state.counters["particle_steps_per_second"] =
        benchmark::Counter(static_cast<double>(sys.balls.size()), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["contacts_per_particle"] =
        2.0 * static_cast<double>(sys.active_contacts()) / static_cast<double>(sys.balls.size());
}
BENCHMARK(BM_DemStep)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
