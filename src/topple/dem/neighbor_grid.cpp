#include "topple/dem/neighbor_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "topple/core/parallel.h"

namespace topple::dem {

void NeighborGrid::configure(double r_max, double skin, std::size_t balls) {
    min_cell_ = 2.0 * r_max + skin;
    // Keep the number of cells near the number of balls at most (a sparse set in a big box).
    max_cells_ = std::max<double>(64.0, 4.0 * static_cast<double>(balls));
}

void NeighborGrid::cover(const Particles& p) {
    // The bounding box of the centres (a non-finite centre is left out: comparisons with NaN are false;
    // cell_of clamps it). It lies within the domain but for one step's motion: a ball that leaves the
    // domain stops the run (DemSystem::check_faults).
    constexpr double inf = std::numeric_limits<double>::infinity();
    Vec3 lo{inf, inf, inf}, hi{-inf, -inf, -inf};
    for (std::size_t b = 0; b < p.size(); ++b) {
        if (p.x[b] < lo.x) lo.x = p.x[b];
        if (p.x[b] > hi.x) hi.x = p.x[b];
        if (p.y[b] < lo.y) lo.y = p.y[b];
        if (p.y[b] > hi.y) hi.y = p.y[b];
        if (p.z[b] < lo.z) lo.z = p.z[b];
        if (p.z[b] > hi.z) hi.z = p.z[b];
    }
    if (!(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z)) lo = hi = Vec3{0, 0, 0};  // no ball, or none finite
    double cell = min_cell_;
    const Vec3 size = hi - lo;
    while ((size.x / cell + 1) * (size.y / cell + 1) * (size.z / cell + 1) > max_cells_) cell *= 1.25;
    lo_ = lo;
    inv_cell_ = 1.0 / cell;
    // The last cell holds the box's far face (cell_of clamps): floor + 1 cells along each axis.
    nx_ = std::max(1, static_cast<int>(size.x * inv_cell_) + 1);
    ny_ = std::max(1, static_cast<int>(size.y * inv_cell_) + 1);
    nz_ = std::max(1, static_cast<int>(size.z * inv_cell_) + 1);
}

int NeighborGrid::cell_of(double x, double y, double z) const {
    // Clamped: a ball a little outside the domain still gets a cell (the integrator reports it).
    const int cx = std::clamp(static_cast<int>((x - lo_.x) * inv_cell_), 0, nx_ - 1);
    const int cy = std::clamp(static_cast<int>((y - lo_.y) * inv_cell_), 0, ny_ - 1);
    const int cz = std::clamp(static_cast<int>((z - lo_.z) * inv_cell_), 0, nz_ - 1);
    return (cz * ny_ + cy) * nx_ + cx;
}

void NeighborGrid::find_pairs(const Particles& p, double skin, SoaVector<uint32_t>& pi,
                              SoaVector<uint32_t>& pj) {
    const std::size_t n = p.size();
    cover(p);
    const std::size_t ncells = static_cast<std::size_t>(nx_) * ny_ * nz_;
    // Counting sort of the balls by cell; within a cell, balls stay in index order.
    ball_cell_.resize(n);
    cell_start_.assign(ncells + 1, 0);
    for (std::size_t b = 0; b < n; ++b) {
        ball_cell_[b] = static_cast<uint32_t>(cell_of(p.x[b], p.y[b], p.z[b]));
        ++cell_start_[ball_cell_[b] + 1];
    }
    for (std::size_t c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
    cell_balls_.resize(n);
    {
        std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
        for (std::size_t b = 0; b < n; ++b) cell_balls_[fill[ball_cell_[b]]++] = static_cast<uint32_t>(b);
    }

    // Two passes over the balls (count, then fill at fixed offsets), so the list comes out in the same
    // order for any thread count.
    auto visit = [&](std::size_t a, auto&& emit) {
        const int c = static_cast<int>(ball_cell_[a]);
        const int cx = c % nx_, cy = (c / nx_) % ny_, cz = c / (nx_ * ny_);
        const double xa = p.x[a], ya = p.y[a], za = p.z[a], ra = p.radius[a] + skin;
        for (int dz = -1; dz <= 1; ++dz) {
            const int z = cz + dz;
            if (z < 0 || z >= nz_) continue;
            for (int dy = -1; dy <= 1; ++dy) {
                const int y = cy + dy;
                if (y < 0 || y >= ny_) continue;
                for (int dx = -1; dx <= 1; ++dx) {
                    const int x = cx + dx;
                    if (x < 0 || x >= nx_) continue;
                    const std::size_t cell = (static_cast<std::size_t>(z) * ny_ + y) * nx_ + x;
                    for (uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
                        const uint32_t b = cell_balls_[k];
                        if (b <= a) continue;
                        const double ex = p.x[b] - xa, ey = p.y[b] - ya, ez = p.z[b] - za;
                        const double reach = ra + p.radius[b];
                        if (ex * ex + ey * ey + ez * ez < reach * reach) emit(b);
                    }
                }
            }
        }
    };
    count_.assign(n + 1, 0);
#pragma omp parallel for schedule(dynamic, 256) if (n > kParallelMin)
    for (std::size_t a = 0; a < n; ++a) {
        uint32_t c = 0;
        visit(a, [&](uint32_t) { ++c; });
        count_[a + 1] = c;
    }
    for (std::size_t a = 0; a < n; ++a) count_[a + 1] += count_[a];
    const std::size_t total = count_[n];
    pi.resize(total);
    pj.resize(total);
#pragma omp parallel for schedule(dynamic, 256) if (n > kParallelMin)
    for (std::size_t a = 0; a < n; ++a) {
        uint32_t at = count_[a];
        visit(a, [&](uint32_t b) {
            pi[at] = static_cast<uint32_t>(a);
            pj[at] = b;
            ++at;
        });
        std::sort(pj.begin() + count_[a], pj.begin() + count_[a + 1]);
    }
}

}  // namespace topple::dem
