// What the machine's memory allows (issue 13: "the estimated limit here", docs/BENCHMARKS.md "What limits a
// step"). A step of the force loops reads every table and ball column at least once, so the bandwidth of a
// plain read of the same number of bytes bounds the step from below; the gathers read ball j's 96-byte record
// at an index the rows give, so the latency of such a read, with and without the prefetch the gathers use,
// says how far a gather-bound loop is from that bound.
//
//   OMP_NUM_THREADS=1 taskset -c 1 build/bin/bench_memory_limits
//
// BM_StreamRead and BM_StreamCopy report bytes per second (Google Benchmark's bytes_per_second counter) at
// three sizes: inside L2, inside the shared L3, and beyond it. BM_GatherRecords reports ns per record for
// records gathered at random indices in an array of 25,690 records (the paper-scale slope's balls: 2.4 MB).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <vector>

#include "topple/dem/dem_system.h"

namespace {

// The size of an array in bytes, from the benchmark's argument in KiB.
std::size_t doubles_of(const benchmark::State& state) { return static_cast<std::size_t>(state.range(0)) * 1024 / 8; }

// A sum over the array in 8 independent lanes, so that the loop is bound by the loads, not by one add chain.
void BM_StreamRead(benchmark::State& state) {
    std::vector<double> a(doubles_of(state), 1.0);
    for (auto _ : state) {
        double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        for (std::size_t k = 0; k + 8 <= a.size(); k += 8)
            for (int l = 0; l < 8; ++l) s[l] += a[k + l];
        benchmark::DoNotOptimize(s);
    }
    state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * a.size() * sizeof(double)));
}

// b <- a: one read and one write per element (the bytes counted are both).
void BM_StreamCopy(benchmark::State& state) {
    std::vector<double> a(doubles_of(state), 1.0), b(a.size(), 0.0);
    for (auto _ : state) {
        for (std::size_t k = 0; k < a.size(); ++k) b[k] = a[k];
        benchmark::DoNotOptimize(b.data());
        benchmark::ClobberMemory();
    }
    state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * 2 * a.size() * sizeof(double)));
}

using topple::dem::BallKinematics;

constexpr std::size_t kRecords = 25690;
constexpr std::size_t kRows = 1 << 16;

// Sums two fields of the gathers' records read at random indices; range(0) = 1 asks for each record
// dem::kPrefetchRows rows ahead, as the gathers do.
void BM_GatherRecords(benchmark::State& state) {
    using topple::dem::kPrefetchRows;
    std::vector<BallKinematics> rec(kRecords);
    for (std::size_t b = 0; b < kRecords; ++b) rec[b] = {1e-3 * static_cast<double>(b), 0, 0, 1e-3, 1, 0, 0, 1, 0, 0, 0, 0};
    std::vector<uint32_t> j(kRows);
    std::mt19937 rng(7);
    std::uniform_int_distribution<uint32_t> pick(0, kRecords - 1);
    for (uint32_t& v : j) v = pick(rng);
    const bool prefetch = state.range(0) != 0;
    for (auto _ : state) {
        double s = 0;
        for (std::size_t k = 0; k < kRows; ++k) {
            if (prefetch && k + kPrefetchRows < kRows) topple::dem::prefetch_kinematics(&rec[j[k + kPrefetchRows]]);
            const BallKinematics& B = rec[j[k]];
            s += B.x * B.r + B.vx * B.m;
        }
        benchmark::DoNotOptimize(s);
    }
    state.counters["ns_per_record"] = benchmark::Counter(
        static_cast<double>(kRows), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

}  // namespace

// 512 KiB (inside one core's 1 MiB L2), 16 MiB (inside the 32 MiB L3 the cores share), 256 MiB (memory).
BENCHMARK(BM_StreamRead)->Arg(512)->Arg(16 * 1024)->Arg(256 * 1024);
BENCHMARK(BM_StreamCopy)->Arg(512)->Arg(16 * 1024)->Arg(256 * 1024);
BENCHMARK(BM_GatherRecords)->Arg(0)->Arg(1);

BENCHMARK_MAIN();
