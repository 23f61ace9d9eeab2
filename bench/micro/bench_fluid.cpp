// Google Benchmark of the fluid (issue 12, docs/BENCHMARKS.md): the time of one fluid step and of one exchange.
// - BM_FluidStepErgun: one FluidSolver::step on the Ergun grid (8 x 8 x 30 cells, cases/ergun.toml) with the
//   bed's void fraction and K_sl of the Ergun test at 5 mm/s;
// - BM_FluidStepSlope: the same on the slope cases' grid (30 x 1 x 26 cells of 40 x 44.25 mm, seed Table 5) with
//   a porous block in its lower half and an inflow of 0.75 m/s;
// - BM_ExchangeErgun: one FluidCoupling::advance_fixed of the Ergun bed (16,582 balls since 2026-12-20, 15,802
//   before: weights, void fraction, one fluid step, loads and K_sl).
// - BM_WeightsCoupled, BM_FluidStepCoupled, BM_LoadsCoupled: the three phases of cases/bench_coupled.toml (the
//   settled bed of 25,555 balls in 18 x 4 x 24 cells, upward flow): the exact overlap weights and void fraction
//   (coupling_map), one fluid step (fluid), the loads and exchange fields (coupling_loads, refresh_loads less
//   its mapping).
// At the thread count OMP_NUM_THREADS gives.   build/bin/bench_fluid [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include "topple/cfd/fluid_solver.h"
#include "topple/config/load_case.h"
#include "topple/scenario/build_system.h"
#include "topple/scenario/fluid_setup.h"

#ifndef TOPPLE_SOURCE_DIR
#define TOPPLE_SOURCE_DIR "."
#endif

namespace {

/// The Ergun bed (fixed) and its coupling at 5 mm/s after 20 exchanges.
struct ErgunBed {
    topple::dem::DemSystem balls;
    topple::coupling::FluidCoupling fluid;
};
ErgunBed ergun_bed() {
    topple::Case c = topple::load_case(std::string(TOPPLE_SOURCE_DIR) + "/cases/ergun.toml");
    c.fluid.boundary[4].velocity = 0.005;
    topple::scenario::PackingReport packing;
    ErgunBed bed{topple::scenario::build_system(c, packing), topple::scenario::make_fluid_coupling(c)};
    for (std::size_t b = 0; b < bed.balls.balls.size(); ++b) bed.balls.balls.fix(b);
    bed.fluid.initialize(bed.balls);
    for (int k = 0; k < 20; ++k) bed.fluid.advance_fixed(bed.balls, bed.fluid.fluid().stable_time_step(0.5));
    return bed;
}

void BM_FluidStepErgun(benchmark::State& state) {
    ErgunBed bed = ergun_bed();
    topple::coupling::FluidCoupling& f = bed.fluid;
    // The fluid's own step, with the last exchange's K_sl held.
    topple::cfd::FluidSolver& fluid = f.fluid();
    const double dt = fluid.stable_time_step(0.5);
    const topple::cfd::ExchangeFields ex = f.fluid_exchange_fields();
    for (auto _ : state) benchmark::DoNotOptimize(fluid.step(dt, ex));
    state.counters["cells"] = static_cast<double>(f.grid().cell_count());
    state.counters["pressure_iterations"] = fluid.last_report().pressure_iterations;
}
BENCHMARK(BM_FluidStepErgun)->Unit(benchmark::kMillisecond);

void BM_FluidStepSlope(benchmark::State& state) {
    topple::cfd::GridGeometry g;
    g.origin = {0, 0, 0};
    g.spacing = {0.040, 0.04425, 0.04425};  // Table 5 read as Table 1: 40 x 44.25 mm in x-z; one cell in y
    g.spacing.y = 0.01;                      // the wall gap of the slope (pseudo-3-D)
    g.cells = {30, 1, 26};
    topple::cfd::FluidSettings fs;
    fs.hybrid_advection = true;
    fs.faces[0].kind = topple::cfd::BoundaryKind::velocity_inlet;
    fs.faces[0].velocity = 0.75;
    fs.faces[1].kind = topple::cfd::BoundaryKind::pressure_outlet;
    fs.faces[2].kind = fs.faces[3].kind = topple::cfd::BoundaryKind::slip;
    fs.faces[5].kind = topple::cfd::BoundaryKind::slip;
    topple::cfd::FluidSolver fluid(g, fs);
    std::vector<double> eps(g.cell_count(), 1.0);
    topple::cfd::ExchangeFields ex;
    ex.k_sl.assign(g.cell_count(), 0.0);
    for (int k = 0; k < 10; ++k)
        for (int i = 10; i < 20; ++i) eps[g.cell_index(i, 0, k)] = 0.44, ex.k_sl[g.cell_index(i, 0, k)] = 5e3;
    fluid.set_void_fraction(eps);
    for (int k = 0; k < 50; ++k) fluid.step(fluid.stable_time_step(0.5), ex);
    const double dt = fluid.stable_time_step(0.5);
    for (auto _ : state) benchmark::DoNotOptimize(fluid.step(dt, ex));
    state.counters["cells"] = static_cast<double>(g.cell_count());
    state.counters["pressure_iterations"] = fluid.last_report().pressure_iterations;
}
BENCHMARK(BM_FluidStepSlope)->Unit(benchmark::kMillisecond);

void BM_ExchangeErgun(benchmark::State& state) {
    ErgunBed bed = ergun_bed();
    for (auto _ : state)
        benchmark::DoNotOptimize(bed.fluid.advance_fixed(bed.balls, bed.fluid.fluid().stable_time_step(0.5)));
    state.counters["balls"] = static_cast<double>(bed.balls.balls.size());
}
BENCHMARK(BM_ExchangeErgun)->Unit(benchmark::kMillisecond);

/// The coupled benchmark's bed after 5 exchanges of its upward flow (the balls held still).
ErgunBed coupled_bed() {
    topple::Case c = topple::load_case(std::string(TOPPLE_SOURCE_DIR) + "/cases/bench_coupled.toml");
    topple::scenario::PackingReport packing;
    ErgunBed bed{topple::scenario::build_system(c, packing), topple::scenario::make_fluid_coupling(c)};
    bed.fluid.initialize(bed.balls);
    for (int k = 0; k < 5; ++k) bed.fluid.advance_fixed(bed.balls, 20 * bed.balls.settings.timestep);
    return bed;
}

void BM_WeightsCoupled(benchmark::State& state) {
    ErgunBed bed = coupled_bed();
    const topple::dem::Particles& p = bed.balls.balls;
    topple::coupling::CellWeights w;
    for (auto _ : state) {
        topple::coupling::build_cell_weights(bed.fluid.grid(), p.x, p.y, p.z, p.radius, w);
        benchmark::DoNotOptimize(topple::coupling::void_fraction(bed.fluid.grid(), w,
                                                                 topple::coupling::sphere_volumes(p.radius), 0.1));
    }
    state.counters["entries_per_ball"] = static_cast<double>(w.weight.size()) / static_cast<double>(p.size());
}
BENCHMARK(BM_WeightsCoupled)->Unit(benchmark::kMillisecond);

void BM_FluidStepCoupled(benchmark::State& state) {
    ErgunBed bed = coupled_bed();
    topple::coupling::FluidCoupling& f = bed.fluid;
    topple::cfd::FluidSolver& fluid = f.fluid();
    const double dt = 20 * bed.balls.settings.timestep;
    const topple::cfd::ExchangeFields ex = f.fluid_exchange_fields();
    for (auto _ : state) benchmark::DoNotOptimize(fluid.step(dt, ex));
    state.counters["pressure_iterations"] = fluid.last_report().pressure_iterations;
}
BENCHMARK(BM_FluidStepCoupled)->Unit(benchmark::kMillisecond);

void BM_LoadsCoupled(benchmark::State& state) {
    ErgunBed bed = coupled_bed();
    const double before = bed.fluid.times().loads;
    for (auto _ : state) benchmark::DoNotOptimize(bed.fluid.refresh_loads(bed.balls));
    state.counters["loads_ms"] = 1e3 * (bed.fluid.times().loads - before) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_LoadsCoupled)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
