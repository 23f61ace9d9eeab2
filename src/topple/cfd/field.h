#pragma once
// A 3-D array of doubles with one ghost layer on every side, for the fluid solver's staggered fields
// (PHYSICS.md 6.3: MAC grid). Index (i, j, k) runs from -1 to n-1+1 in each direction; -1 and n are the
// ghosts. The solver fills the ghosts from the boundary conditions (cfd/boundary.h) before it reads
// them, so the stencils need no special case at the box's sides.
#include <array>
#include <cassert>
#include <cstddef>
#include <vector>

namespace topple::cfd {

using Index3 = std::array<int, 3>;

/// n shifted by s cells along axis d.
constexpr Index3 shifted(Index3 n, int d, int s) {
    n[d] += s;
    return n;
}

class PaddedField {
public:
    PaddedField() = default;
    /// A field of n[0] x n[1] x n[2] values (ghosts not counted), all zero.
    explicit PaddedField(Index3 n)
        : n_(n), sj_(static_cast<std::size_t>(n[0]) + 2), sk_(sj_ * (static_cast<std::size_t>(n[1]) + 2)),
          data_(sk_ * (static_cast<std::size_t>(n[2]) + 2), 0.0) {}

    [[nodiscard]] const Index3& extent() const { return n_; }
    [[nodiscard]] std::size_t index(int i, int j, int k) const {
        // a stencil reaching past the ghost layer would wrap into the next row: caught in debug builds
        assert(i >= -1 && i <= n_[0] && j >= -1 && j <= n_[1] && k >= -1 && k <= n_[2]);
        return static_cast<std::size_t>(i + 1) + sj_ * static_cast<std::size_t>(j + 1) +
               sk_ * static_cast<std::size_t>(k + 1);
    }
    double& operator()(int i, int j, int k) { return data_[index(i, j, k)]; }
    double operator()(int i, int j, int k) const { return data_[index(i, j, k)]; }
    double& operator()(const Index3& n) { return data_[index(n[0], n[1], n[2])]; }
    double operator()(const Index3& n) const { return data_[index(n[0], n[1], n[2])]; }
    /// Number of values without the ghosts.
    [[nodiscard]] std::size_t interior_count() const {
        return static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
    }

private:
    Index3 n_{0, 0, 0};
    std::size_t sj_ = 0, sk_ = 0;
    std::vector<double> data_;
};

}  // namespace topple::cfd
