#pragma once
// Void fraction and the particle-cell weights of the fluid-particle coupling (PHYSICS.md 8, 9). Plain arrays
// in, plain arrays out; the fluid grid is cfd::GridGeometry, shared with the fluid solver.
//
// The weight w_ic is the fraction of particle i's volume inside cell c, from the exact volume of the sphere
// intersected with the cell (the "analytic sphere-cell overlap" row of PHYSICS.md 8): exact conservation,
// and continuous in time as a particle crosses a face (no jumps in eps or in the exchanged forces, unlike
// the "centre" method). The same weights serve the void fraction, the momentum-exchange fields sent to the
// fluid, the reaction force and the interpolation to the particle, as PHYSICS.md 8 and 9 require, so the
// momentum the particles gain is what the fluid loses.
//
// Domain faces: the part of a sphere outside the fluid box goes to the nearest cell inside (per axis: the
// first or last cell of the row it sticks out of), so every particle's weights sum to 1 to round-off and no
// particle volume is lost at the boundary. A particle wholly outside the box goes to the cells nearest to
// it the same way.
//
// Determinism: the weights are built per particle (each particle writes its own slots after a serial prefix
// sum), and every accumulation into a cell runs over that cell's entries in particle order (a transposed
// CSR), so the results are bitwise independent of the thread count.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "topple/cfd/grid.h"
#include "topple/core/vec3.h"

namespace topple::coupling {

// ---- exact sphere-box overlap ------------------------------------------------------------------------

/// G(a, b, c): the volume of the sphere of radius `radius` centred at the origin inside the octant
/// {x < a, y < b, z < c}; any bound may be +-infinity. Closed form (see void_fraction.cpp): the area of a
/// disc in a quadrant integrated analytically over z. Accurate to a few 1e-16 of the sphere's volume
/// (checked against 30-digit quadrature in tests/unit/test_coupling_void_fraction.cpp).
[[nodiscard]] double sphere_octant_volume(double a, double b, double c, double radius);

/// Volume of the sphere (centre, radius) inside the box [lo, hi] (bounds may be infinite): the
/// inclusion-exclusion sum of sphere_octant_volume over the box's 8 corners, each axis mirrored first so
/// that the box lies on the negative side of the centre (small octants at a small cell near the surface).
/// This is the volume build_cell_weights gives each cell.
[[nodiscard]] double sphere_box_volume(Vec3 centre, double radius, Vec3 lo, Vec3 hi);

/// 4/3 pi r^3 for each radius.
[[nodiscard]] std::vector<double> sphere_volumes(std::span<const double> radius);

// ---- particle-cell weights ---------------------------------------------------------------------------

/// The weights in CSR form, per particle in particle order, and transposed per cell.
/// Particle p's entries are [offset[p], offset[p+1]): cell[e] (linear index, GridGeometry::cell_index)
/// and weight[e] = w_pc >= 0, sum_e weight[e] = 1 to round-off. A particle lists every cell of its
/// bounding box clipped to the grid, x fastest, then y, then z; a weight may be 0 where the sphere only
/// touches a cell or misses a corner cell of its box.
/// Cell c's entries are [cell_offset[c], cell_offset[c+1]) of cell_particle / cell_weight, sorted by
/// particle index: the per-cell accumulations run over them in this fixed order.
struct CellWeights {
    std::vector<std::size_t> offset;        ///< particles + 1
    std::vector<std::uint32_t> cell;        ///< per entry
    std::vector<double> weight;             ///< per entry
    std::vector<std::size_t> cell_offset;   ///< cells + 1
    std::vector<std::uint32_t> cell_particle;  ///< per entry, grouped by cell
    std::vector<double> cell_weight;        ///< per entry, grouped by cell

    [[nodiscard]] std::size_t particle_count() const { return offset.empty() ? 0 : offset.size() - 1; }
    [[nodiscard]] std::size_t cell_count() const { return cell_offset.empty() ? 0 : cell_offset.size() - 1; }
};

/// The weights of spheres (x, y, z, radius) on `grid`, from the exact sphere-cell overlap, the parts outside
/// the box given to the nearest cell inside. Bitwise independent of the thread count.
[[nodiscard]] CellWeights build_cell_weights(const cfd::GridGeometry& grid, std::span<const double> x,
                                             std::span<const double> y, std::span<const double> z,
                                             std::span<const double> radius);
/// The same into `w`, reusing its arrays' memory (an exchange rebuilds the weights of every ball: no
/// allocation once the sizes have settled). The same bits as the form above.
void build_cell_weights(const cfd::GridGeometry& grid, std::span<const double> x, std::span<const double> y,
                        std::span<const double> z, std::span<const double> radius, CellWeights& w);

// ---- fields from the weights -------------------------------------------------------------------------

struct VoidFractionField {
    std::vector<double> eps;   ///< per cell: max(eps_min, 1 - sum_i w_ic V_i / V_c)
    double lost_volume = 0;    ///< particle volume the floor removed, sum_c max(0, sum_i w_ic V_i - (1 - eps_min) V_c) [m^3]
    std::size_t floored_cells = 0;  ///< cells at the floor
};

/// The void fraction eps_c = 1 - (sum_i w_ic V_i)/V_c, floored at eps_min (PHYSICS.md 8; CFDEM `alphaMin`,
/// the volume lost reported as CFDEM's `tooMuch_`).
[[nodiscard]] VoidFractionField void_fraction(const cfd::GridGeometry& grid, const CellWeights& w,
                                              std::span<const double> particle_volume, double eps_min);

/// The momentum-exchange fields sent to the fluid (PHYSICS.md 6.1, 9): K_sl,c = (1/V_c) sum_i w_ic beta_i
/// [kg m^-3 s^-1] and (K_sl U_s)_c = (1/V_c) sum_i w_ic beta_i v_i [kg m^-2 s^-2]. The fluid's drag source
/// per unit volume is -(K_sl,c u_c - (K_sl U_s)_c).
struct MomentumExchange {
    std::vector<double> ksl;
    std::vector<double> ksl_us_x, ksl_us_y, ksl_us_z;
};
[[nodiscard]] MomentumExchange momentum_exchange(const cfd::GridGeometry& grid, const CellWeights& w,
                                                 std::span<const double> beta, std::span<const double> vx,
                                                 std::span<const double> vy, std::span<const double> vz);

/// The reaction force density on the fluid [N/m^3] from per-particle forces f_i exerted BY the fluid ON the
/// particles (drag, or any explicit part): -(1/V_c) sum_i w_ic f_i, per component.
struct CellVector {
    std::vector<double> x, y, z;
};
[[nodiscard]] CellVector reaction_force_density(const cfd::GridGeometry& grid, const CellWeights& w,
                                                std::span<const double> fx, std::span<const double> fy,
                                                std::span<const double> fz);

/// A cell field at the particles with the same weights: q_i = sum_c w_ic q_c (PHYSICS.md 7.4 "cell value",
/// here volume-weighted over the cells the particle overlaps). This is the interpolation that makes the
/// exchanged momentum balance exactly.
[[nodiscard]] std::vector<double> cells_to_particles(const CellWeights& w, std::span<const double> cell_field);
/// Up to kMaxGatherFields cell fields at the particles in one pass over the weights: out[f][i] as
/// cells_to_particles(w, fields[f])[i], the same bits (each sum in the same entry order). out[f] is resized.
inline constexpr std::size_t kMaxGatherFields = 8;
void cells_to_particles(const CellWeights& w, std::span<const std::span<const double>> fields,
                        std::span<std::vector<double>* const> out);

/// The second option of PHYSICS.md 7.4: trilinear interpolation between cell centres at point p, held
/// constant beyond the outermost centres (a direction of one cell is constant). Does not conserve momentum
/// with the weights above; for smoother u at the particle where that matters less.
[[nodiscard]] double interpolate_trilinear(const cfd::GridGeometry& grid, std::span<const double> cell_field, Vec3 p);

}  // namespace topple::coupling
