#pragma once
// The fluid's grid: a uniform Cartesian box of nx x ny x nz cells (PHYSICS.md 6.3; DESIGN.md "Shape").
// Cells may have any aspect ratio, and a direction may hold a single cell (the slope cases are
// 30 x 26 cells in x-z and one in y). The fluid solver (cfd/) stores its fields on this grid; the
// coupling (coupling/) maps particles to its cells with the same geometry, so both agree on what a
// cell is. Cell (i, j, k) spans [origin + (i, j, k) * spacing, origin + (i+1, j+1, k+1) * spacing].
#include <array>
#include <cstddef>

#include "topple/core/vec3.h"

namespace topple::cfd {

struct GridGeometry {
    Vec3 origin{};                  ///< lower corner of the fluid box [m]
    Vec3 spacing{1, 1, 1};          ///< cell edge lengths dx, dy, dz [m]
    std::array<int, 3> cells{1, 1, 1};  ///< nx, ny, nz

    [[nodiscard]] std::size_t cell_count() const {
        return static_cast<std::size_t>(cells[0]) * cells[1] * cells[2];
    }
    /// Linear index of cell (i, j, k): i fastest, then j, then k.
    [[nodiscard]] std::size_t cell_index(int i, int j, int k) const {
        return static_cast<std::size_t>(i) +
               static_cast<std::size_t>(cells[0]) * (static_cast<std::size_t>(j) +
                                                     static_cast<std::size_t>(cells[1]) * k);
    }
    [[nodiscard]] double cell_volume() const { return spacing.x * spacing.y * spacing.z; }
    /// Upper corner of the fluid box.
    [[nodiscard]] Vec3 upper() const {
        return {origin.x + cells[0] * spacing.x, origin.y + cells[1] * spacing.y, origin.z + cells[2] * spacing.z};
    }
    /// Centre of cell (i, j, k).
    [[nodiscard]] Vec3 cell_centre(int i, int j, int k) const {
        return {origin.x + (i + 0.5) * spacing.x, origin.y + (j + 0.5) * spacing.y, origin.z + (k + 0.5) * spacing.z};
    }

    // Faces of the staggered (MAC) grid, used by the fluid solver (cfd/fluid_solver.h). The faces normal to
    // axis a form an array of face_cells(a) = cells + 1 along a: face (i, j, k) normal to x lies between
    // cells (i-1, j, k) and (i, j, k), so faces 0 and nx are on the box's x- and x+ sides.

    /// Extent of the array of faces normal to axis a (0 = x, 1 = y, 2 = z).
    [[nodiscard]] std::array<int, 3> face_cells(int a) const {
        std::array<int, 3> n = cells;
        ++n[a];
        return n;
    }
    [[nodiscard]] std::size_t face_count(int a) const {
        const auto n = face_cells(a);
        return static_cast<std::size_t>(n[0]) * n[1] * n[2];
    }
    /// Linear index of face (i, j, k) normal to axis a: i fastest, then j, then k.
    [[nodiscard]] std::size_t face_index(int a, int i, int j, int k) const {
        const auto n = face_cells(a);
        return static_cast<std::size_t>(i) +
               static_cast<std::size_t>(n[0]) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(n[1]) * k);
    }
    /// Centre of face (i, j, k) normal to axis a.
    [[nodiscard]] Vec3 face_centre(int a, int i, int j, int k) const {
        Vec3 c = cell_centre(i, j, k);
        c[a] -= 0.5 * spacing[a];
        return c;
    }
};

}  // namespace topple::cfd
