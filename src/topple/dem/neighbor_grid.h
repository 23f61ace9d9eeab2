#pragma once
// Broad phase: a uniform cell grid over the domain, cell edge >= 2 R_max + skin, so every pair closer
// than R1 + R2 + skin lies in the same or adjacent cells. It produces the Verlet pair list sorted by
// (i, j); the contact table merges it with its history (contact_table.h).
#include <cstdint>
#include <vector>

#include "topple/core/vec3.h"
#include "topple/dem/particles.h"

namespace topple::dem {

class NeighborGrid {
public:
    /// Sets the grid over [lo, hi] for balls up to r_max with this skin.
    void configure(Vec3 lo, Vec3 hi, double r_max, double skin, std::size_t balls);
    /// All pairs i < j with |x_i - x_j| < R_i + R_j + skin, sorted by (i, j).
    void find_pairs(const Particles& p, double skin, SoaVector<uint32_t>& pi, SoaVector<uint32_t>& pj);

    /// Bytes held by the grid's arrays.
    std::size_t memory_bytes() const {
        return 4 * (cell_start_.capacity() + cell_balls_.capacity() + ball_cell_.capacity() + count_.capacity());
    }

private:
    int cell_of(double x, double y, double z) const;
    Vec3 lo_;
    double inv_cell_ = 1;
    int nx_ = 1, ny_ = 1, nz_ = 1;
    std::vector<uint32_t> cell_start_, cell_balls_, ball_cell_, count_;
};

}  // namespace topple::dem
