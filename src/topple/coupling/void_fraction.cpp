// Exact sphere-cell overlap, the particle-cell weights and the fields built from them (PHYSICS.md 8).
#include "topple/coupling/void_fraction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "topple/core/parallel.h"

namespace topple::coupling {

namespace {

constexpr double kPi = std::numbers::pi;

// ---- the octant volume G(a, b, c) of the unit sphere ----------------------------------------------------
//
// Slice the unit sphere at height t: a disc of radius r, r^2 = 1 - t^2. The area of the disc in the
// quadrant {x < a, y < b} is, for a, b >= 0,
//   Q = pi r^2 - out_a - out_b + C_ab,
// with out_a = r^2 acos(a/r) - a sqrt(r^2 - a^2) the segment beyond x = a (for r > a) and C_ab the corner
// {x > a, y > b} of the disc (for r^2 > a^2 + b^2). With negative bounds the quadrant is a segment minus a
// corner, or a corner: a < 0 <= b gives out_|a| - C_|a|b, b < 0 <= a gives out_|b| - C_a|b|, both negative
// give C_|a||b|. G(a, b, c) = integral of Q over t in [-1, c].
//
// Each piece integrates in closed form. With T(z) = z - z^3/3, k_a = sqrt(1 - a^2), s = sqrt(k_a^2 - z^2)
// (so r^2 - a^2 = s^2) and everything from 0 to z (|z| <= k_a):
//   int sqrt(k_a^2 - t^2)          = (z s + k_a^2 asin(z/k_a)) / 2
//   int r^2 asin(a/r)              = T asin(a/r) - a [(k_a^2 asin(z/k_a) - z s)/6 - (2/3) asin(z/k_a)]
//                                    - (2/3) atan(a z/s)
//     (by parts: d/dt asin(a/r) = a t / (r^2 sqrt(k_a^2 - t^2)), then t^2 (1 - t^2/3)/(1 - t^2) =
//      t^2/3 - 2/3 + (2/3)/(1 - t^2) and int dt/((1 - t^2) sqrt(k_a^2 - t^2)) = atan(a t/s)/a)
//   J_a = int out_a = (pi/2) T - int r^2 asin(a/r) - a int sqrt(k_a^2 - t^2)
//   int C_ab = (J_a + J_b)/2 - (pi/4) T + a b z                      (|z| <= k_ab = sqrt(1 - a^2 - b^2))
// The integrands are even, the primitives odd, so a piece active on [-k, k] contributes F(min(c, k)) + F(k)
// (0 when c <= -k).
//
// Precision: every asin is an atan2 of a consistent pair, asin(z/k) = atan2(z, s), asin(a/r) = atan2(a, s),
// and at each end point the caller passes the exact s (0 at z = k_a; at z = k_ab, s_a = b and s_b = a).
// Near a kink sqrt(k^2 - z^2) amplifies any inconsistency between z and k to its square root (a 1e-16
// mismatch costs 1e-8); the consistent pairs remove that. Measured: a few 1e-16 of the sphere's volume.

inline double cubic_t(double z) { return z - z * z * z / 3.0; }

// int_0^z out_a dt for the unit sphere; s = sqrt(k^2 - z^2), k = sqrt(1 - a^2), a >= 0.
// At the segment's end (s = 0, z = +-k, the upper end of every segment that the cell bounds cover whole) the
// three arcs are +-pi/2 or 0: atan2(y, +0) is pi/2 rounded, the bits of kPi / 2, so the shortcut changes no
// result and saves three atan2 (a third of a typical ball's mapping, bench_fluid BM_WeightsCoupled).
double segment_primitive(double z, double s, double a, double k) {
    const double t = cubic_t(z);
    double asz, asn, asaz;
    if (s == 0 && z != 0) {
        asz = std::copysign(0.5 * kPi, z);
        asn = a > 0 ? 0.5 * kPi : 0.0;
        asaz = a > 0 ? asz : 0.0;
    } else {
        asz = std::atan2(z, s);
        asn = a > 0 ? std::atan2(a, s) : 0.0;
        asaz = std::atan2(a * z, s);
    }
    const double i1 = 0.5 * (z * s + k * k * asz);
    const double i2 = t * asn - a * ((k * k * asz - z * s) / 6.0 - (2.0 / 3.0) * asz) - (2.0 / 3.0) * asaz;
    return 0.5 * kPi * t - i2 - a * i1;
}

inline double chord(double k, double z) { return std::sqrt(std::max((k - z) * (k + z), 0.0)); }

// int_{-1}^{c} out_a dt (a in [0, 1), c in [-1, 1])
double segment_volume(double a, double c) {
    if (a >= 1.0) return 0.0;
    const double k = std::sqrt((1.0 - a) * (1.0 + a));
    if (c <= -k) return 0.0;
    const double top = segment_primitive(k, 0.0, a, k);
    if (c >= k) return 2.0 * top;
    return segment_primitive(c, chord(k, c), a, k) + top;
}

// int_{-1}^{c} C_ab dt (a, b >= 0)
double corner_volume(double a, double b, double c) {
    const double kab2 = (1.0 - a) * (1.0 + a) - b * b;
    if (kab2 <= 0) return 0.0;
    const double kab = std::sqrt(kab2);
    if (c <= -kab) return 0.0;
    const double ka = std::sqrt((1.0 - a) * (1.0 + a));
    const double kb = std::sqrt((1.0 - b) * (1.0 + b));
    auto prim = [&](double z, double sa, double sb) {
        return 0.5 * (segment_primitive(z, sa, a, ka) + segment_primitive(z, sb, b, kb)) - 0.25 * kPi * cubic_t(z) +
               a * b * z;
    };
    const double top = prim(kab, b, a);
    if (c >= kab) return 2.0 * top;
    return prim(c, chord(ka, c), chord(kb, c)) + top;
}

// G for the unit sphere.
double unit_octant_volume(double a, double b, double c) {
    if (a <= -1.0 || b <= -1.0 || c <= -1.0) return 0.0;
    a = std::min(a, 1.0);
    b = std::min(b, 1.0);
    c = std::min(c, 1.0);
    const double aa = std::fabs(a), ab = std::fabs(b);
    if (a >= 0 && b >= 0) {
        const double slab = kPi * (cubic_t(c) + 2.0 / 3.0);  // int_{-1}^{c} pi r^2
        return slab - segment_volume(aa, c) - segment_volume(ab, c) + corner_volume(aa, ab, c);
    }
    if (a < 0 && b >= 0) return segment_volume(aa, c) - corner_volume(aa, ab, c);
    if (a >= 0) return segment_volume(ab, c) - corner_volume(aa, ab, c);
    return corner_volume(aa, ab, c);
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// Volume of the unit sphere in the box [lo, hi] (relative coordinates, bounds may be infinite): the
// inclusion-exclusion sum of G over the box's 8 corners. Each axis is first mirrored, if need be, so that
// the box lies on the negative side of the centre (the sphere is symmetric): the octants {x < a} at its
// corners are then the small ones, and a small cell near the surface is not the difference of volumes of the
// order of the sphere's (the rounding of G is ~1e-16 of the octant's volume, not of the sphere's).
double unit_box_volume(const double lo_in[3], const double hi_in[3]) {
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
        if (lo_in[k] + hi_in[k] > 0) {  // false for (-inf, inf): nothing to gain
            lo[k] = -hi_in[k];
            hi[k] = -lo_in[k];
        } else {
            lo[k] = lo_in[k];
            hi[k] = hi_in[k];
        }
        if (!(hi[k] > lo[k])) return 0.0;
    }
    double v = 0;
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
                const double g = unit_octant_volume(i ? hi[0] : lo[0], j ? hi[1] : lo[1], k ? hi[2] : lo[2]);
                v += ((i + j + k) % 2 == 1) ? g : -g;  // + at the upper corner (1,1,1)
            }
    return std::max(v, 0.0);  // a box the sphere misses can come out at -1e-17: no negative volumes
}


// The cells of one axis that a sphere's bounding box covers, clipped to [0, n-1], and the relative
// coordinates of the faces between them: bounds[0] = -inf, bounds[m] = +inf (the first and last cells of
// the range reach out to infinity: at a domain face that is what gives the outside part to the nearest
// cell inside; inside the domain the sphere does not reach past them).
struct AxisRange {
    int first = 0, count = 1;
};

AxisRange axis_range(double centre, double radius, double origin, double spacing, int n) {
    const double lo = std::floor((centre - radius - origin) / spacing);
    const double hi = std::floor((centre + radius - origin) / spacing);
    const int first = static_cast<int>(std::clamp(lo, 0.0, static_cast<double>(n - 1)));
    const int last = static_cast<int>(std::clamp(hi, 0.0, static_cast<double>(n - 1)));
    return {first, last - first + 1};
}

void axis_faces(const AxisRange& r, double centre, double radius, double origin, double spacing, double* out) {
    out[0] = -kInf;
    for (int p = 1; p < r.count; ++p) out[p] = (origin + (r.first + p) * spacing - centre) / radius;
    out[r.count] = kInf;
}

// The same faces in the frame build_cell_weights integrates in: ascending from out[0] = -inf, mirrored
// (x -> -x, the cells in reverse order) when the middle of the finite faces lies beyond the centre, so that
// the first cells of the frame are the ones further from the centre. Returns whether it mirrored.
bool oriented_axis_bounds(const AxisRange& r, double centre, double radius, double origin, double spacing,
                          double* out) {
    axis_faces(r, centre, radius, origin, spacing, out);
    const bool mirror = r.count > 1 && out[1] + out[r.count - 1] > 0;
    if (mirror) {
        std::reverse(out + 1, out + r.count);
        for (int p = 1; p < r.count; ++p) out[p] = -out[p];
    }
    return mirror;
}

// The weights of one ball from each cell's own 8 corners (unit_box_volume: each axis mirrored per cell), in
// its slots from `first`; b* are scratch arrays of count + 1.
void per_cell_volumes(const AxisRange& rx, const AxisRange& ry, const AxisRange& rz, double x, double y, double z,
                      double r, const cfd::GridGeometry& grid, double* bx, double* by, double* bz, CellWeights& w,
                      std::size_t first) {
    axis_faces(rx, x, r, grid.origin.x, grid.spacing.x, bx);
    axis_faces(ry, y, r, grid.origin.y, grid.spacing.y, by);
    axis_faces(rz, z, r, grid.origin.z, grid.spacing.z, bz);
    std::size_t e = first;
    double sum = 0;
    for (int k = 0; k < rz.count; ++k)
        for (int j = 0; j < ry.count; ++j)
            for (int i = 0; i < rx.count; ++i, ++e) {
                const double lo[3] = {bx[i], by[j], bz[k]}, hi[3] = {bx[i + 1], by[j + 1], bz[k + 1]};
                w.cell[e] = static_cast<std::uint32_t>(grid.cell_index(rx.first + i, ry.first + j, rz.first + k));
                w.weight[e] = unit_box_volume(lo, hi);
                sum += w.weight[e];
            }
    const double inv = 1.0 / sum;
    for (std::size_t q = first; q < e; ++q) w.weight[q] *= inv;
}

}  // namespace

double sphere_octant_volume(double a, double b, double c, double radius) {
    return radius * radius * radius * unit_octant_volume(a / radius, b / radius, c / radius);
}

double sphere_box_volume(Vec3 centre, double radius, Vec3 lo, Vec3 hi) {
    const double l[3] = {(lo.x - centre.x) / radius, (lo.y - centre.y) / radius, (lo.z - centre.z) / radius};
    const double h[3] = {(hi.x - centre.x) / radius, (hi.y - centre.y) / radius, (hi.z - centre.z) / radius};
    return unit_box_volume(l, h) * radius * radius * radius;
}

std::vector<double> sphere_volumes(std::span<const double> radius) {
    std::vector<double> v(radius.size());
    for (std::size_t i = 0; i < radius.size(); ++i) v[i] = 4.0 / 3.0 * kPi * radius[i] * radius[i] * radius[i];
    return v;
}

CellWeights build_cell_weights(const cfd::GridGeometry& grid, std::span<const double> x, std::span<const double> y,
                               std::span<const double> z, std::span<const double> radius) {
    CellWeights w;
    build_cell_weights(grid, x, y, z, radius, w);
    return w;
}

void build_cell_weights(const cfd::GridGeometry& grid, std::span<const double> x, std::span<const double> y,
                        std::span<const double> z, std::span<const double> radius, CellWeights& w) {
    const std::size_t n = radius.size();
    if (x.size() != n || y.size() != n || z.size() != n)
        throw std::invalid_argument("build_cell_weights: x, y, z and radius differ in length");
    if (grid.cell_count() > std::numeric_limits<std::uint32_t>::max() ||
        n > std::numeric_limits<std::uint32_t>::max())
        throw std::invalid_argument("build_cell_weights: more cells or particles than 32-bit indices hold");
    for (std::size_t p = 0; p < n; ++p)  // before the parallel passes, which must not throw
        if (!(radius[p] > 0) || !std::isfinite(radius[p]) || !std::isfinite(x[p]) || !std::isfinite(y[p]) ||
            !std::isfinite(z[p]))
            throw std::invalid_argument("build_cell_weights: a particle has a non-finite position or a radius <= 0");
    const int nx = grid.cells[0], ny = grid.cells[1], nz = grid.cells[2];
    if (nx < 1 || ny < 1 || nz < 1 || !(grid.spacing.x > 0) || !(grid.spacing.y > 0) || !(grid.spacing.z > 0))
        throw std::invalid_argument("build_cell_weights: the grid has no cells");
    w.offset.assign(n + 1, 0);

    // Pass 1: the entry count of each particle (its bounding box's cells), then a serial prefix sum.
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (std::size_t p = 0; p < n; ++p) {
        const AxisRange rx = axis_range(x[p], radius[p], grid.origin.x, grid.spacing.x, nx);
        const AxisRange ry = axis_range(y[p], radius[p], grid.origin.y, grid.spacing.y, ny);
        const AxisRange rz = axis_range(z[p], radius[p], grid.origin.z, grid.spacing.z, nz);
        w.offset[p + 1] = static_cast<std::size_t>(rx.count) * ry.count * rz.count;
    }
    for (std::size_t p = 0; p < n; ++p) w.offset[p + 1] += w.offset[p];
    const std::size_t entries = w.offset[n];
    w.cell.resize(entries);
    w.weight.resize(entries);

    // Pass 2: each particle fills its own slots. Its cells' volumes (in units of the radius) come from the
    // lattice of the faces between them: with F(i, j, k) = G at the lattice corner (i, j, k) (the volume of
    // the sphere in the octant below it), a cell is the inclusion-exclusion of the 8 corners around it, and
    // each corner's G is shared by up to 8 cells, so a ball over m_x x m_y x m_z cells evaluates m_x m_y m_z
    // octants instead of 8 per cell (corners at -inf are 0; at +inf, 1). Each axis is oriented first (the
    // coordinate mirrored if the middle of its finite faces lies beyond the centre) so that the lattice
    // starts on the side of the smaller cells: a cell cut thin by the surface is then an octant itself or a
    // difference of octants of its size, not of the sphere's (the rounding is ~1e-16 of the octant, as in
    // unit_box_volume; CouplingVoidFraction.LatticeMatchesEachCellsOwnVolume). A ball over more than 2 cells
    // of an axis (wider than a cell, rare where cells are several balls wide) takes each cell by its own
    // corners. The weights are the volumes over their sum, so they sum to 1 up to round-off whatever the
    // rounding of the volumes.
#pragma omp parallel if (n > kParallelMin)
    {
        std::vector<double> bx, by, bz, lattice, volume;
#pragma omp for schedule(static)
        for (std::size_t p = 0; p < n; ++p) {
            const double r = radius[p];
            const AxisRange rx = axis_range(x[p], r, grid.origin.x, grid.spacing.x, nx);
            const AxisRange ry = axis_range(y[p], r, grid.origin.y, grid.spacing.y, ny);
            const AxisRange rz = axis_range(z[p], r, grid.origin.z, grid.spacing.z, nz);
            const std::size_t first = w.offset[p];
            if (rx.count == 1 && ry.count == 1 && rz.count == 1) {  // wholly in one cell (or outside, clipped)
                w.cell[first] = static_cast<std::uint32_t>(grid.cell_index(rx.first, ry.first, rz.first));
                w.weight[first] = 1.0;
                continue;
            }
            bx.resize(rx.count + 1);
            by.resize(ry.count + 1);
            bz.resize(rz.count + 1);
            if (rx.count > 2 || ry.count > 2 || rz.count > 2) {
                // A ball wider than a cell: its far cells would be differences of octants of the sphere's size
                // (1e-16 of the sphere, not of the cell); each cell by its own mirrored corners instead.
                per_cell_volumes(rx, ry, rz, x[p], y[p], z[p], r, grid, bx.data(), by.data(), bz.data(), w, first);
                continue;
            }
            const bool fx = oriented_axis_bounds(rx, x[p], r, grid.origin.x, grid.spacing.x, bx.data());
            const bool fy = oriented_axis_bounds(ry, y[p], r, grid.origin.y, grid.spacing.y, by.data());
            const bool fz = oriented_axis_bounds(rz, z[p], r, grid.origin.z, grid.spacing.z, bz.data());
            const int mx = rx.count, my = ry.count, mz = rz.count;
            // F at the corners above each cell of the oriented frame: lattice[(k * my + j) * mx + i] is G at
            // (bx[i + 1], by[j + 1], bz[k + 1]); the corners at bx[0] = -inf etc. are 0.
            lattice.resize(static_cast<std::size_t>(mx) * my * mz);
            for (int k = 0; k < mz; ++k)
                for (int j = 0; j < my; ++j)
                    for (int i = 0; i < mx; ++i)
                        lattice[(static_cast<std::size_t>(k) * my + j) * mx + i] =
                            unit_octant_volume(bx[i + 1], by[j + 1], bz[k + 1]);
            auto corner = [&](int i, int j, int k) {  // F at the corner above oriented cell (i, j, k); 0 below
                return i < 0 || j < 0 || k < 0 ? 0.0 : lattice[(static_cast<std::size_t>(k) * my + j) * mx + i];
            };
            volume.resize(lattice.size());
            double sum = 0;
            for (int k = 0; k < mz; ++k)
                for (int j = 0; j < my; ++j)
                    for (int i = 0; i < mx; ++i) {
                        const double v = corner(i, j, k) - corner(i - 1, j, k) - corner(i, j - 1, k) -
                                         corner(i, j, k - 1) + corner(i - 1, j - 1, k) + corner(i - 1, j, k - 1) +
                                         corner(i, j - 1, k - 1) - corner(i - 1, j - 1, k - 1);
                        // back to the grid's order: oriented index i is cell first + i, or first + m - 1 - i
                        const int ci = fx ? mx - 1 - i : i, cj = fy ? my - 1 - j : j, ck = fz ? mz - 1 - k : k;
                        const double clipped = std::max(v, 0.0);  // a missed cell can come out at -1e-17
                        volume[(static_cast<std::size_t>(ck) * my + cj) * mx + ci] = clipped;
                        sum += clipped;
                    }
            const double inv = 1.0 / sum;
            std::size_t e = first;
            for (int k = 0; k < mz; ++k)
                for (int j = 0; j < my; ++j)
                    for (int i = 0; i < mx; ++i, ++e) {
                        w.cell[e] = static_cast<std::uint32_t>(grid.cell_index(rx.first + i, ry.first + j, rz.first + k));
                        w.weight[e] = volume[(static_cast<std::size_t>(k) * my + j) * mx + i] * inv;
                    }
        }
    }

    // The transposed CSR: a counting sort of the entries by cell, stable, so each cell lists its particles
    // in increasing index (serial, O(entries)).
    const std::size_t cells = grid.cell_count();
    w.cell_offset.assign(cells + 1, 0);
    for (std::size_t e = 0; e < entries; ++e) ++w.cell_offset[w.cell[e] + 1];
    for (std::size_t c = 0; c < cells; ++c) w.cell_offset[c + 1] += w.cell_offset[c];
    w.cell_particle.resize(entries);
    w.cell_weight.resize(entries);
    std::vector<std::size_t> fill(w.cell_offset.begin(), w.cell_offset.end() - 1);
    for (std::size_t p = 0; p < n; ++p)
        for (std::size_t e = w.offset[p]; e < w.offset[p + 1]; ++e) {
            const std::size_t slot = fill[w.cell[e]]++;
            w.cell_particle[slot] = static_cast<std::uint32_t>(p);
            w.cell_weight[slot] = w.weight[e];
        }
}

namespace {

// out[c] = scale * sum over cell c's entries (particle order) of weight * f(particle), per cell in parallel.
template <typename F>
void gather_cells(const CellWeights& w, double scale, std::vector<double>& out, F&& f) {
    const std::size_t cells = w.cell_count();
    out.assign(cells, 0.0);
#pragma omp parallel for schedule(static) if (cells > kParallelMin)
    for (std::size_t c = 0; c < cells; ++c) {
        double s = 0;
        for (std::size_t e = w.cell_offset[c]; e < w.cell_offset[c + 1]; ++e) s += w.cell_weight[e] * f(w.cell_particle[e]);
        out[c] = scale * s;
    }
}

void check_sizes(const cfd::GridGeometry& grid, const CellWeights& w, std::size_t particle_array) {
    if (w.cell_count() != grid.cell_count()) throw std::invalid_argument("coupling: weights built on another grid");
    if (particle_array != w.particle_count())
        throw std::invalid_argument("coupling: a per-particle array differs in length from the weights");
}

}  // namespace

VoidFractionField void_fraction(const cfd::GridGeometry& grid, const CellWeights& w,
                                std::span<const double> particle_volume, double eps_min) {
    check_sizes(grid, w, particle_volume.size());
    VoidFractionField out;
    std::vector<double> solid;
    gather_cells(w, 1.0, solid, [&](std::size_t p) { return particle_volume[p]; });
    const double vc = grid.cell_volume();
    out.eps.resize(solid.size());
    for (std::size_t c = 0; c < solid.size(); ++c) {  // serial: the lost volume is a sum in cell order
        const double eps = 1.0 - solid[c] / vc;
        if (eps < eps_min) {
            out.eps[c] = eps_min;
            out.lost_volume += solid[c] - (1.0 - eps_min) * vc;
            ++out.floored_cells;
        } else {
            out.eps[c] = eps;
        }
    }
    return out;
}

MomentumExchange momentum_exchange(const cfd::GridGeometry& grid, const CellWeights& w, std::span<const double> beta,
                                   std::span<const double> vx, std::span<const double> vy,
                                   std::span<const double> vz) {
    check_sizes(grid, w, beta.size());
    check_sizes(grid, w, vx.size());
    check_sizes(grid, w, vy.size());
    check_sizes(grid, w, vz.size());
    const double inv = 1.0 / grid.cell_volume();
    MomentumExchange m;
    gather_cells(w, inv, m.ksl, [&](std::size_t p) { return beta[p]; });
    gather_cells(w, inv, m.ksl_us_x, [&](std::size_t p) { return beta[p] * vx[p]; });
    gather_cells(w, inv, m.ksl_us_y, [&](std::size_t p) { return beta[p] * vy[p]; });
    gather_cells(w, inv, m.ksl_us_z, [&](std::size_t p) { return beta[p] * vz[p]; });
    return m;
}

CellVector reaction_force_density(const cfd::GridGeometry& grid, const CellWeights& w, std::span<const double> fx,
                                  std::span<const double> fy, std::span<const double> fz) {
    check_sizes(grid, w, fx.size());
    check_sizes(grid, w, fy.size());
    check_sizes(grid, w, fz.size());
    const double scale = -1.0 / grid.cell_volume();
    CellVector out;
    gather_cells(w, scale, out.x, [&](std::size_t p) { return fx[p]; });
    gather_cells(w, scale, out.y, [&](std::size_t p) { return fy[p]; });
    gather_cells(w, scale, out.z, [&](std::size_t p) { return fz[p]; });
    return out;
}

void cells_to_particles(const CellWeights& w, std::span<const std::span<const double>> fields,
                        std::span<std::vector<double>* const> out) {
    const std::size_t m = fields.size();
    if (m > kMaxGatherFields || out.size() != m) throw std::invalid_argument("cells_to_particles: fields and outputs");
    for (const std::span<const double>& f : fields)
        if (f.size() != w.cell_count()) throw std::invalid_argument("cells_to_particles: field is not on the weights' grid");
    const std::size_t n = w.particle_count();
    for (std::vector<double>* o : out) o->resize(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (std::size_t p = 0; p < n; ++p) {
        double s[kMaxGatherFields] = {};
        for (std::size_t e = w.offset[p]; e < w.offset[p + 1]; ++e) {
            const double we = w.weight[e];
            const std::uint32_t c = w.cell[e];
            for (std::size_t f = 0; f < m; ++f) s[f] += we * fields[f][c];
        }
        for (std::size_t f = 0; f < m; ++f) (*out[f])[p] = s[f];
    }
}

std::vector<double> cells_to_particles(const CellWeights& w, std::span<const double> cell_field) {
    if (cell_field.size() != w.cell_count()) throw std::invalid_argument("cells_to_particles: field is not on the weights' grid");
    const std::size_t n = w.particle_count();
    std::vector<double> out(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (std::size_t p = 0; p < n; ++p) {
        double s = 0;
        for (std::size_t e = w.offset[p]; e < w.offset[p + 1]; ++e) s += w.weight[e] * cell_field[w.cell[e]];
        out[p] = s;
    }
    return out;
}

double interpolate_trilinear(const cfd::GridGeometry& grid, std::span<const double> cell_field, Vec3 p) {
    if (cell_field.size() != grid.cell_count()) throw std::invalid_argument("interpolate_trilinear: field is not on the grid");
    int i0[3], i1[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        const int n = grid.cells[a];
        // position in units of cells from the first cell centre, held within [0, n - 1]
        const double s = std::clamp((p[a] - grid.origin[a]) / grid.spacing[a] - 0.5, 0.0, static_cast<double>(n - 1));
        const int lo = std::min(static_cast<int>(s), n - 1);
        i0[a] = lo;
        i1[a] = std::min(lo + 1, n - 1);
        f[a] = s - lo;
    }
    double v = 0;
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
                const double wgt = (i ? f[0] : 1 - f[0]) * (j ? f[1] : 1 - f[1]) * (k ? f[2] : 1 - f[2]);
                if (wgt == 0) continue;
                v += wgt * cell_field[grid.cell_index(i ? i1[0] : i0[0], j ? i1[1] : i0[1], k ? i1[2] : i0[2])];
            }
    return v;
}

}  // namespace topple::coupling
