#pragma once
// Broad phase: a uniform cell grid over the balls' bounding box (taken afresh at each search), cell edge
// >= 2 R_max + skin, so every pair closer than R1 + R2 + skin lies in the same or adjacent cells. It
// produces the Verlet pair list sorted by (i, j); the contact table merges it with its history
// (contact_table.h). The list does not depend on the cells (all pairs within reach, in (i, j) order).
// Over the balls, not the domain: a slope's domain leaves room for the debris (the paper-scale one is
// 1.38 x 0.077 x 0.58 m around a block of 0.68 x 0.011 x 0.38 m), and a grid over it within the cell
// budget had cells 1.56 times the edge needed (9.7 mm for 6.2), each search testing about 2.4 times the
// balls. Measured on the quick slope: 3.1-3.4 ms a rebuild against 4.1-4.3 (docs/BENCHMARKS.md).
#include <cstdint>
#include <vector>

#include "topple/core/vec3.h"
#include "topple/dem/particles.h"

namespace topple::dem {

class NeighborGrid {
public:
    /// Sets the cell edge for balls up to r_max with this skin, and the cell budget for `balls` balls.
    void configure(double r_max, double skin, std::size_t balls);
    /// All pairs i < j with |x_i - x_j| < R_i + R_j + skin, sorted by (i, j).
    void find_pairs(const Particles& p, double skin, SoaVector<uint32_t>& pi, SoaVector<uint32_t>& pj);

    /// Bytes held by the grid's arrays.
    std::size_t memory_bytes() const {
        return 4 * (cell_start_.capacity() + cell_balls_.capacity() + ball_cell_.capacity() + count_.capacity());
    }

private:
    int cell_of(double x, double y, double z) const;
    /// Lays the grid over the balls' bounding box: lo_, inv_cell_ and the cell counts.
    void cover(const Particles& p);
    double min_cell_ = 1;        ///< 2 R_max + skin
    double max_cells_ = 64;      ///< the cell budget (a sparse set gets larger cells)
    Vec3 lo_;
    double inv_cell_ = 1;
    int nx_ = 1, ny_ = 1, nz_ = 1;
    std::vector<uint32_t> cell_start_, cell_balls_, ball_cell_, count_;
};

}  // namespace topple::dem
