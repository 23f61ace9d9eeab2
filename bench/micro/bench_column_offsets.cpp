// Why the SoA columns are SoaVector (core/soa_vector.h): a copy of step()'s kick-and-drift pass over the
// 22 ball columns it reads (25,690 balls: the paper-scale slope), with every column at the same offset in its
// page (what malloc's mmap path gives when all columns are allocated at once, as after a checkpoint is read)
// against the same columns in SoaVector. Reported in ns per ball (docs/BENCHMARKS.md "Staggered columns").
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "topple/core/soa_vector.h"

namespace {

constexpr std::size_t kBalls = 25690;
constexpr int kColumns = 22;

struct alignas(32) Kinematics {
    double x, y, z, r, vx, vy, vz, m, wx, wy, wz, pad;
};

// The pass: half kick of v and w, drift, the packed kinematics, the largest displacement and the body work.
double kick_drift(double* const* c, Kinematics* kin) {
    double *vx = c[0], *vy = c[1], *vz = c[2], *fx = c[3], *fy = c[4], *fz = c[5], *im = c[6], *wx = c[7],
           *wy = c[8], *wz = c[9], *tx = c[10], *ty = c[11], *tz = c[12], *ii = c[13], *x = c[14], *y = c[15],
           *z = c[16], *r = c[17], *m = c[18], *rx = c[19], *ry = c[20], *rz = c[21];
    const double h = 1e-7, dt = 2e-7, g = -9.81;
    double body = 0, max_d2 = 0;
    for (std::size_t b = 0; b < kBalls; ++b) {
        vx[b] += h * fx[b] * im[b], vy[b] += h * fy[b] * im[b], vz[b] += h * fz[b] * im[b];
        wx[b] += h * tx[b] * ii[b], wy[b] += h * ty[b] * ii[b], wz[b] += h * tz[b] * ii[b];
        const double dx = dt * vx[b], dy = dt * vy[b], dz = dt * vz[b];
        x[b] += dx, y[b] += dy, z[b] += dz;
        kin[b] = {x[b], y[b], z[b], r[b], vx[b], vy[b], vz[b], m[b], wx[b], wy[b], wz[b], 0};
        const double ux = x[b] - rx[b], uy = y[b] - ry[b], uz = z[b] - rz[b];
        max_d2 = std::max(max_d2, ux * ux + uy * uy + uz * uz);
        body += m[b] * g * dz;
    }
    return body + max_d2;
}

void fill(double* column, int k) {
    for (std::size_t b = 0; b < kBalls; ++b) column[b] = 1e-3 * static_cast<double>(b % 97) + k;
}

// Times the pass on these columns; reports seconds per ball (printed in ns).
void time_pass(benchmark::State& state, std::vector<double*>& columns) {
    std::vector<Kinematics> kin(kBalls);
    for (auto _ : state) benchmark::DoNotOptimize(kick_drift(columns.data(), kin.data()));
    state.counters["ns_per_ball"] =
        benchmark::Counter(static_cast<double>(kBalls), benchmark::Counter::kIsIterationInvariantRate |
                                                            benchmark::Counter::kInvert);
}

void BM_KickDriftSamePageOffset(benchmark::State& state) {
    std::vector<void*> pages;
    std::vector<double*> columns;
    for (int k = 0; k < kColumns; ++k) {
        void* page = std::aligned_alloc(4096, (kBalls * sizeof(double) / 4096 + 2) * 4096);
        pages.push_back(page);
        columns.push_back(reinterpret_cast<double*>(static_cast<char*>(page) + 16));  // as malloc's mmap path
        fill(columns.back(), k);
    }
    time_pass(state, columns);
    for (void* page : pages) std::free(page);
}
BENCHMARK(BM_KickDriftSamePageOffset)->Unit(benchmark::kMicrosecond);

void BM_KickDriftSoaVector(benchmark::State& state) {
    std::vector<topple::SoaVector<double>> store(kColumns);
    std::vector<double*> columns;
    for (int k = 0; k < kColumns; ++k) {
        store[k].resize(kBalls);
        columns.push_back(store[k].data());
        fill(columns.back(), k);
    }
    time_pass(state, columns);
}
BENCHMARK(BM_KickDriftSoaVector)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
