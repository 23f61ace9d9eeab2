// Exact sphere-cell overlap, particle-cell weights, void fraction and the exchange fields
// (coupling/void_fraction.h; PHYSICS.md 8, 9).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "topple/core/rng.h"
#include "topple/coupling/void_fraction.h"

using namespace topple;
using namespace topple::coupling;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = INFINITY;
constexpr double kUnitSphere = 4.0 / 3.0 * kPi;

double ball(double r) { return kUnitSphere * r * r * r; }

double u01(std::uint64_t stream, std::uint64_t k) { return uniform01(20261220, stream, k); }

struct Cloud {
    std::vector<double> x, y, z, r;
};

// n spheres of radius in [rmin, rmax] with centres uniform in [lo - pad, hi + pad] (so some cross the
// domain faces and a few lie outside).
Cloud random_cloud(std::size_t n, Vec3 lo, Vec3 hi, double pad, double rmin, double rmax, std::uint64_t stream) {
    Cloud c;
    for (std::size_t i = 0; i < n; ++i) {
        c.x.push_back(lo.x - pad + (hi.x - lo.x + 2 * pad) * u01(stream, 4 * i));
        c.y.push_back(lo.y - pad + (hi.y - lo.y + 2 * pad) * u01(stream, 4 * i + 1));
        c.z.push_back(lo.z - pad + (hi.z - lo.z + 2 * pad) * u01(stream, 4 * i + 2));
        c.r.push_back(rmin + (rmax - rmin) * u01(stream, 4 * i + 3));
    }
    return c;
}

CellWeights weights_of(const cfd::GridGeometry& g, const Cloud& c) { return build_cell_weights(g, c.x, c.y, c.z, c.r); }

double weight_in(const CellWeights& w, std::size_t p, std::size_t cell) {
    double s = 0;
    for (std::size_t e = w.offset[p]; e < w.offset[p + 1]; ++e)
        if (w.cell[e] == cell) s += w.weight[e];
    return s;
}

cfd::GridGeometry grid(Vec3 origin, Vec3 spacing, int nx, int ny, int nz) {
    cfd::GridGeometry g;
    g.origin = origin;
    g.spacing = spacing;
    g.cells = {nx, ny, nz};
    return g;
}

}  // namespace

// G(a, b, c) of the unit sphere against an independent reference: python3 mpmath at 20 digits, a nested
// quadrature (over z, then over x of the chord in y clipped to y < b), split at the kinks, using none of
// the closed forms of void_fraction.cpp:
//   (0.3, -0.2, 0.5)    0.91460074396145435     (-0.7, 0.4, 0.1)   0.13998505305261346
//   (0.05, 0.9, -0.3)   0.6381698307077168      (-0.45, -0.5, 0.6) 0.081292618184937929
//   (0.6, 0.6, 0.6)     2.9200335729125301      (0.999, 0.01, 0.0) 1.0629039150297179
//   (-0.1, 0.2, -0.85)  0.018673511944963233
// Checked at R = 1 and, scaled, at R = 0.37 mm; every permutation of (a, b, c) (another integration axis).
// Measured: worst 1.1e-16 of the sphere's volume (printed).
TEST(CouplingVoidFraction, OctantVolumeMatchesIndependentQuadrature) {
    struct Ref {
        double a, b, c, g;
    };
    const Ref refs[] = {{0.3, -0.2, 0.5, 0.91460074396145435},  {-0.7, 0.4, 0.1, 0.13998505305261346},
                        {0.05, 0.9, -0.3, 0.6381698307077168},   {-0.45, -0.5, 0.6, 0.081292618184937929},
                        {0.6, 0.6, 0.6, 2.9200335729125301},     {0.999, 0.01, 0.0, 1.0629039150297179},
                        {-0.1, 0.2, -0.85, 0.018673511944963233}};
    double worst = 0;
    for (const Ref& q : refs) {
        const double p[3] = {q.a, q.b, q.c};
        const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
        for (const auto& s : perm) {
            worst = std::max(worst, std::fabs(sphere_octant_volume(p[s[0]], p[s[1]], p[s[2]], 1.0) - q.g) / kUnitSphere);
            const double r = 0.37e-3;
            const double scaled = sphere_octant_volume(r * p[s[0]], r * p[s[1]], r * p[s[2]], r) / (r * r * r);
            worst = std::max(worst, std::fabs(scaled - q.g) / kUnitSphere);
        }
    }
    std::printf("octant volume vs quadrature: worst error %.3g of the sphere volume\n", worst);
    EXPECT_LT(worst, 1e-15);
}

// Cell volumes (sphere_box_volume, the 8-corner inclusion-exclusion) against the same independent
// quadrature (mpmath, 20 digits), unit sphere at the origin:
//   [0.2, 0.7] x [-0.3, 0.4] x [-1, 0.1]       0.33332078274333774
//   [0.9, 2] x [-0.1, 0.1] x [-0.2, 0.2]       0.0073289765617864259  (a sliver beyond x = 0.9)
//   [-0.5, -0.45] x [0.6, 0.7] x [0.3, 0.5]    0.001 exactly          (a box wholly inside)
//   [0.5, 0.6]^3                               0.0009460956347069751  (a corner cut by the surface)
// Relative to each cell's own volume; measured worst 5.1e-14, on the sliver (printed). sphere_box_volume
// mirrors each axis so the box is on the negative side; without that (the plain 8-corner sum of octants of
// the sphere's size) the corner box came out at 1.1e-12 and the inside box at 2.2e-13.
TEST(CouplingVoidFraction, CellVolumesMatchIndependentQuadrature) {
    struct Box {
        Vec3 lo, hi;
        double v;
    };
    const Box boxes[] = {{{0.2, -0.3, -1.0}, {0.7, 0.4, 0.1}, 0.33332078274333774},
                         {{0.9, -0.1, -0.2}, {2.0, 0.1, 0.2}, 0.0073289765617864259},
                         {{-0.5, 0.6, 0.3}, {-0.45, 0.7, 0.5}, 0.001},
                         {{0.5, 0.5, 0.5}, {0.6, 0.6, 0.6}, 0.0009460956347069751}};
    double worst = 0;
    for (const Box& b : boxes) worst = std::max(worst, std::fabs(sphere_box_volume({0, 0, 0}, 1, b.lo, b.hi) / b.v - 1));
    std::printf("cell volumes vs quadrature: worst relative error %.3g\n", worst);
    EXPECT_LT(worst, 1e-12);
}

// Exact values and identities of G: the octant 1/8, the half 1/2, the caps pi h^2 (3 - h)/3, the whole
// sphere; reflection G(a, b, inf) + G(a, -b, inf) = G(a, inf, inf); permutation symmetry over random
// arguments (each permutation integrates along another axis). Measured worst deviation printed.
TEST(CouplingVoidFraction, OctantVolumeIdentities) {
    EXPECT_NEAR(sphere_octant_volume(0, 0, 0, 1) / kUnitSphere, 0.125, 1e-15);
    EXPECT_NEAR(sphere_octant_volume(kInf, 0, kInf, 1) / kUnitSphere, 0.5, 1e-15);
    EXPECT_NEAR(sphere_octant_volume(0, 0, kInf, 1) / kUnitSphere, 0.25, 1e-15);
    EXPECT_NEAR(sphere_octant_volume(kInf, kInf, kInf, 1) / kUnitSphere, 1.0, 1e-15);
    EXPECT_NEAR(sphere_octant_volume(5, 2, 1.0001, 1) / kUnitSphere, 1.0, 1e-15);
    EXPECT_EQ(sphere_octant_volume(-1.0, 0.3, 0.2, 1), 0.0);
    EXPECT_EQ(sphere_octant_volume(0.3, -kInf, 0.2, 1), 0.0);
    double worst = 0;
    for (int k = 0; k < 400; ++k) {
        const double a = -1.2 + 2.4 * u01(1, 3 * k), b = -1.2 + 2.4 * u01(1, 3 * k + 1), c = -1.2 + 2.4 * u01(1, 3 * k + 2);
        const double h = std::clamp(a + 1, 0.0, 2.0);  // cap {x < a}
        const double cap = kPi * h * h * (3 - h) / 3;
        worst = std::max(worst, std::fabs(sphere_octant_volume(a, kInf, kInf, 1) - cap) / kUnitSphere);
        worst = std::max(worst, std::fabs(sphere_octant_volume(kInf, a, kInf, 1) - cap) / kUnitSphere);
        worst = std::max(worst, std::fabs(sphere_octant_volume(kInf, kInf, a, 1) - cap) / kUnitSphere);
        worst = std::max(worst, std::fabs(sphere_octant_volume(a, b, kInf, 1) + sphere_octant_volume(a, -b, kInf, 1) - cap) /
                                    kUnitSphere);
        const double g = sphere_octant_volume(a, b, c, 1);
        for (double other : {sphere_octant_volume(b, c, a, 1), sphere_octant_volume(c, a, b, 1),
                             sphere_octant_volume(b, a, c, 1), sphere_octant_volume(a, c, b, 1)})
            worst = std::max(worst, std::fabs(g - other) / kUnitSphere);
        // reflection through each axis: {x < a} and {x < -a} together are the slab
        const double both = sphere_octant_volume(a, b, c, 1) + sphere_octant_volume(-a, b, c, 1);
        worst = std::max(worst, std::fabs(both - sphere_octant_volume(kInf, b, c, 1)) / kUnitSphere);
    }
    std::printf("octant volume identities: worst deviation %.3g of the sphere volume\n", worst);
    EXPECT_LT(worst, 1e-15);
}

// Known geometry, exact: a sphere wholly inside one cell (weight 1 in one entry), centred on a cell
// corner (1/8 in each of 8 cells), on an edge (1/4 x 4), on a face (1/2 x 2).
TEST(CouplingVoidFraction, KnownGeometry) {
    const double h = 1e-3, r = 0.3e-3;
    const auto g = grid({0, 0, 0}, {h, h, h}, 4, 4, 4);
    struct Case {
        Vec3 centre;
        std::size_t cells;
        double each;
    };
    const Case cases[] = {{{1.5 * h, 2.5 * h, 0.5 * h}, 1, 1.0},
                          {{2 * h, 2 * h, 2 * h}, 8, 0.125},
                          {{2 * h, 1 * h, 2.5 * h}, 4, 0.25},
                          {{1.5 * h, 3 * h, 2.5 * h}, 2, 0.5}};
    for (const Case& c : cases) {
        const std::vector<double> x{c.centre.x}, y{c.centre.y}, z{c.centre.z}, rad{r};
        const CellWeights w = build_cell_weights(g, x, y, z, rad);
        std::size_t nonzero = 0;
        for (std::size_t e = w.offset[0]; e < w.offset[1]; ++e) {
            if (w.weight[e] == 0) continue;
            ++nonzero;
            EXPECT_NEAR(w.weight[e], c.each, 1e-15);
        }
        EXPECT_EQ(nonzero, c.cells);
    }
    // wholly inside: one entry, exactly 1, in the right cell
    const std::vector<double> x{1.5 * h}, y{2.5 * h}, z{0.5 * h}, rad{r};
    const CellWeights w = build_cell_weights(g, x, y, z, rad);
    ASSERT_EQ(w.offset[1], 1u);
    EXPECT_EQ(w.weight[0], 1.0);
    EXPECT_EQ(w.cell[0], g.cell_index(1, 2, 0));
    // sphere_box_volume of the whole cell agrees
    EXPECT_NEAR(sphere_box_volume({2 * h, 2 * h, 2 * h}, r, {2 * h, 2 * h, 2 * h}, {3 * h, 3 * h, 3 * h}) / ball(r), 0.125,
                1e-15);
    EXPECT_NEAR(sphere_box_volume({0, 0, 0}, 1, {-kInf, -kInf, -kInf}, {kInf, kInf, kInf}) / kUnitSphere, 1.0, 1e-15);
}

// Each particle's weights sum to 1 (1e-9 asked; measured ~1e-16) and are >= 0, over random spheres that
// cross the domain faces or lie outside, with radii from 0.1 to 1.5 cells, and on a grid with a single cell
// in y whose spheres stick out of both y faces.
TEST(CouplingVoidFraction, WeightsSumToOneIncludingDomainFaces) {
    struct Setup {
        cfd::GridGeometry g;
        double pad, rmin, rmax;
    };
    const Setup setups[] = {
        {grid({-0.01, 0.02, 0.0}, {4e-3, 4e-3, 3.3e-3}, 8, 8, 30), 3e-3, 0.4e-3, 6e-3},
        // slope-like: 30 x 1 x 26 cells, the y slab 2 mm thick and the spheres up to 2.5 mm in radius
        {grid({0, 0, 0}, {5e-3, 2e-3, 5e-3}, 30, 1, 26), 4e-3, 1e-3, 2.5e-3},
    };
    double worst = 0;
    std::size_t outside_y = 0;
    for (const Setup& s : setups) {
        const Cloud c = random_cloud(3000, s.g.origin, s.g.upper(), s.pad, s.rmin, s.rmax, 7);
        const CellWeights w = weights_of(s.g, c);
        ASSERT_EQ(w.particle_count(), c.r.size());
        for (std::size_t p = 0; p < w.particle_count(); ++p) {
            double sum = 0;
            for (std::size_t e = w.offset[p]; e < w.offset[p + 1]; ++e) {
                ASSERT_GE(w.weight[e], 0.0);
                ASSERT_LT(w.cell[e], s.g.cell_count());
                sum += w.weight[e];
            }
            worst = std::max(worst, std::fabs(sum - 1));
            if (s.g.cells[1] == 1 && c.y[p] - c.r[p] < s.g.origin.y && c.y[p] + c.r[p] > s.g.upper().y) ++outside_y;
        }
    }
    std::printf("weights sum to 1: worst deviation %.3g (%zu spheres out of both y faces)\n", worst, outside_y);
    EXPECT_GT(outside_y, 100u);
    EXPECT_LT(worst, 1e-9);
    EXPECT_LT(worst, 1e-14);
}

// build_cell_weights differences G on the lattice of each ball's cell faces (each corner's octant once);
// sphere_box_volume takes each cell by its own 8 corners (CellVolumesMatchIndependentQuadrature). The two
// agree on every cell of 3,000 spheres wholly inside an 8 x 8 x 30 grid with radii from 0.1 to 1.5 cells (a
// third of them narrower than a cell, on the lattice; the wider ones take each cell by its own corners in
// build_cell_weights too): to 1e-15 of the sphere's volume, and to 1e-12 of the cell's own share where it
// holds more than 1e-6 of the sphere (the thin cells keep their precision: the lattice starts on their side).
// Measured 6.7e-16 and 1.6e-15 (printed).
TEST(CouplingVoidFraction, LatticeMatchesEachCellsOwnVolume) {
    const auto g = grid({-0.01, 0.02, 0.0}, {4e-3, 4e-3, 3.3e-3}, 8, 8, 30);
    const double rmax = 6e-3;
    const Cloud c = random_cloud(3000, g.origin, g.upper(), -rmax, 0.33e-3, rmax, 19);
    const CellWeights w = weights_of(g, c);
    double worst_abs = 0, worst_rel = 0;
    std::size_t cells_checked = 0, thin = 0;
    for (std::size_t p = 0; p < w.particle_count(); ++p) {
        for (std::size_t e = w.offset[p]; e < w.offset[p + 1]; ++e) {
            const std::size_t cell = w.cell[e];
            const int i = static_cast<int>(cell % 8), j = static_cast<int>(cell / 8 % 8), k = static_cast<int>(cell / 64);
            // the faces rounded as build_cell_weights rounds them (origin + index * spacing): a face 1 ulp away
            // moves a face near the centre by 1e-13 of the radius
            const Vec3 lo{g.origin.x + i * g.spacing.x, g.origin.y + j * g.spacing.y, g.origin.z + k * g.spacing.z};
            const Vec3 hi{g.origin.x + (i + 1) * g.spacing.x, g.origin.y + (j + 1) * g.spacing.y,
                          g.origin.z + (k + 1) * g.spacing.z};
            const double own = sphere_box_volume({c.x[p], c.y[p], c.z[p]}, c.r[p], lo, hi) / ball(c.r[p]);
            worst_abs = std::max(worst_abs, std::fabs(w.weight[e] - own));
            if (own > 1e-6) worst_rel = std::max(worst_rel, std::fabs(w.weight[e] / own - 1));
            if (own > 0 && own < 1e-3) ++thin;
            ++cells_checked;
        }
    }
    std::printf("lattice vs each cell's own volume: worst %.3g of the sphere, %.3g of the cell's share (%zu cells, %zu "
                "thin)\n",
                worst_abs, worst_rel, cells_checked, thin);
    EXPECT_GT(thin, 100u);
    EXPECT_LT(worst_abs, 1e-15);
    EXPECT_LT(worst_rel, 1e-12);
}

// Volume conservation: sum_c (1 - eps_c) V_c = sum_i V_i (1e-9 asked) with no floor hit; with a floor, the
// lost volume closes the balance, sum_c (1 - eps_c) V_c + lost = sum_i V_i.
TEST(CouplingVoidFraction, VolumeConservation) {
    const auto g = grid({0, 0, 0}, {4e-3, 4e-3, 10e-3 / 3}, 8, 8, 30);
    const Cloud c = random_cloud(4000, g.origin, g.upper(), 1e-3, 0.3e-3, 0.6e-3, 11);
    const CellWeights w = weights_of(g, c);
    const std::vector<double> vol = sphere_volumes(c.r);
    double total = 0;
    for (double v : vol) total += v;
    const VoidFractionField f = void_fraction(g, w, vol, 0.0);
    EXPECT_EQ(f.floored_cells, 0u);
    EXPECT_EQ(f.lost_volume, 0.0);
    double solid = 0;
    for (double e : f.eps) {
        EXPECT_LE(e, 1.0);
        solid += (1 - e) * g.cell_volume();
    }
    std::printf("volume conservation: relative error %.3g\n", std::fabs(solid - total) / total);
    EXPECT_NEAR(solid / total, 1.0, 1e-9);

    // a dense clump in a few small cells hits the floor
    const auto small = grid({0, 0, 0}, {1e-3, 1e-3, 1e-3}, 3, 3, 3);
    const Cloud d = random_cloud(200, {1e-3, 1e-3, 1e-3}, {2e-3, 2e-3, 2e-3}, 0, 0.3e-3, 0.4e-3, 12);
    const CellWeights wd = weights_of(small, d);
    const std::vector<double> vd = sphere_volumes(d.r);
    double td = 0;
    for (double v : vd) td += v;
    const VoidFractionField fd = void_fraction(small, wd, vd, 0.1);
    EXPECT_GT(fd.floored_cells, 0u);
    EXPECT_GT(fd.lost_volume, 0.0);
    double sd = 0;
    for (double e : fd.eps) {
        EXPECT_GE(e, 0.1);
        sd += (1 - e) * small.cell_volume();
    }
    EXPECT_NEAR((sd + fd.lost_volume) / td, 1.0, 1e-12);
}

// A sphere moved through a cell face at constant speed in small steps: the weight in the cell it enters
// grows smoothly. Its rate is the sphere's cross-section at the face over its volume, at most
// pi R^2 / V = 3/(4R) per unit length, so no step may change the weight by more than 3 ds/(4R) (the
// "centre" method would jump by 1 in one step), and the change per step itself changes by O(ds^2).
// The same through a cell edge diagonally (4 cells), and out through a domain face (the weight stays in the
// boundary cell, constant). The force sent to a cell, w_ic f_i, follows the weight.
TEST(CouplingVoidFraction, WeightHistoryAcrossAFaceHasNoJumps) {
    const double h = 1e-3, r = 0.4e-3;
    const auto g = grid({0, 0, 0}, {h, h, h}, 4, 4, 4);
    const int steps = 2000;
    const double travel = 2.2 * r, ds = travel / steps;
    struct Path {
        Vec3 start, dir;
        std::size_t cell;
    };
    const double s2 = std::sqrt(0.5);
    const Path paths[] = {{{2 * h - 1.1 * r, 1.5 * h, 1.5 * h}, {1, 0, 0}, g.cell_index(2, 1, 1)},
                          {{2 * h - 1.1 * r * s2, 2 * h - 1.1 * r * s2, 1.3 * h}, {s2, s2, 0}, g.cell_index(2, 2, 1)}};
    for (const Path& path : paths) {
        std::vector<double> wh;
        const std::vector<double> fx{2e-5}, fy{0.0}, fz{-1e-5};  // a fluid force on the particle [N]
        for (int k = 0; k <= steps; ++k) {
            const Vec3 p = path.start + (k * ds) * path.dir;
            const std::vector<double> x{p.x}, y{p.y}, z{p.z}, rad{r};
            const CellWeights w = build_cell_weights(g, x, y, z, rad);
            wh.push_back(weight_in(w, 0, path.cell));
            // the reaction force sent to the cell follows the weight: -w f / V_c
            const CellVector rf = reaction_force_density(g, w, fx, fy, fz);
            ASSERT_NEAR(rf.x[path.cell], -wh.back() * fx[0] / g.cell_volume(), 1e-15 * fx[0] / g.cell_volume());
            ASSERT_NEAR(rf.z[path.cell], -wh.back() * fz[0] / g.cell_volume(), 1e-15 * fx[0] / g.cell_volume());
        }
        EXPECT_NEAR(wh.front(), 0.0, 1e-15);
        if (path.dir.y == 0) {
            EXPECT_NEAR(wh.back(), 1.0, 1e-15);
        } else {
            EXPECT_GT(wh.back(), 0.5);
        }
        double max_step = 0, max_jerk = 0;
        for (int k = 1; k <= steps; ++k) max_step = std::max(max_step, std::fabs(wh[k] - wh[k - 1]));
        for (int k = 2; k <= steps; ++k)
            max_jerk = std::max(max_jerk, std::fabs((wh[k] - wh[k - 1]) - (wh[k - 1] - wh[k - 2])));
        const double bound = 3 * ds / (4 * r);
        std::printf("crossing (dir %.2f %.2f): largest step %.4g = %.4f of 3 ds/(4R), largest change of step %.3g\n",
                    path.dir.x, path.dir.y, max_step, max_step / bound, max_jerk);
        EXPECT_LE(max_step, bound * (1 + 1e-9));
        // smooth: the step changes by about d2w/ds2 ds^2 <= 1.5 ds^2/R^2 per step, far below one step
        EXPECT_LT(max_jerk, 2.0 * ds * ds / (r * r));
        EXPECT_LT(max_jerk, 0.01 * max_step);
    }
    // out through the domain face x = 0: the part outside stays in cell (0, 1, 1), all of it
    for (int k = 0; k <= 50; ++k) {
        const std::vector<double> x{0.5 * r - k * (2 * r / 50)}, y{1.5 * h}, z{1.5 * h}, rad{r};
        EXPECT_NEAR(weight_in(build_cell_weights(g, x, y, z, rad), 0, g.cell_index(0, 1, 1)), 1.0, 1e-15);
    }
}

// Momentum conservation (PHYSICS.md 8-9): with u_i interpolated by the same weights, the force the particles
// get, sum_i beta_i (u_i - v_i), is exactly what the fluid loses, sum_c V_c (K_sl,c u_c - (K_sl U_s)_c); and
// the reaction force density integrates to minus the particle forces.
TEST(CouplingVoidFraction, MomentumConservation) {
    const auto g = grid({0, 0, 0}, {4e-3, 4e-3, 10e-3 / 3}, 8, 8, 30);
    const Cloud c = random_cloud(3000, g.origin, g.upper(), 1e-3, 0.3e-3, 0.8e-3, 21);
    const CellWeights w = weights_of(g, c);
    const std::size_t n = c.r.size(), cells = g.cell_count();
    std::vector<double> beta(n), vx(n), vy(n), vz(n), ux(cells), uy(cells), uz(cells);
    for (std::size_t i = 0; i < n; ++i) {
        beta[i] = 1e-4 * (0.5 + u01(22, 4 * i));
        vx[i] = 0.01 * (u01(22, 4 * i + 1) - 0.5);
        vy[i] = 0.01 * (u01(22, 4 * i + 2) - 0.5);
        vz[i] = 0.01 * (u01(22, 4 * i + 3) - 0.5);
    }
    for (std::size_t k = 0; k < cells; ++k) {
        ux[k] = 0.02 * (u01(23, 3 * k) - 0.3);
        uy[k] = 0.02 * (u01(23, 3 * k + 1) - 0.5);
        uz[k] = 0.02 * (u01(23, 3 * k + 2) - 0.7);
    }
    const std::vector<double> uix = cells_to_particles(w, ux), uiy = cells_to_particles(w, uy), uiz = cells_to_particles(w, uz);
    {
        // the several-field pass (the exchange's) gives the same bits as one field at a time
        std::vector<double> ax, ay, az;
        const std::span<const double> fields[] = {ux, uy, uz};
        std::vector<double>* const out[] = {&ax, &ay, &az};
        cells_to_particles(w, fields, out);
        EXPECT_TRUE(ax == uix && ay == uiy && az == uiz);
        CellWeights again;  // rebuilt into used arrays: the same weights
        again.cell.assign(5, 7u);
        build_cell_weights(g, c.x, c.y, c.z, c.r, again);
        EXPECT_TRUE(again.offset == w.offset && again.cell == w.cell && again.weight == w.weight &&
                    again.cell_offset == w.cell_offset && again.cell_particle == w.cell_particle &&
                    again.cell_weight == w.cell_weight);
    }
    const MomentumExchange m = momentum_exchange(g, w, beta, vx, vy, vz);
    const double vc = g.cell_volume();
    double worst = 0;
    const std::vector<double>* u[3] = {&ux, &uy, &uz};
    const std::vector<double>* ui[3] = {&uix, &uiy, &uiz};
    const std::vector<double>* v[3] = {&vx, &vy, &vz};
    const std::vector<double>* kus[3] = {&m.ksl_us_x, &m.ksl_us_y, &m.ksl_us_z};
    std::vector<double> f[3];
    for (int a = 0; a < 3; ++a) {
        double to_particles = 0, scale = 0;
        f[a].resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            f[a][i] = beta[i] * ((*ui[a])[i] - (*v[a])[i]);
            to_particles += f[a][i];
            scale += std::fabs(f[a][i]);
        }
        double from_fluid = 0;
        for (std::size_t k = 0; k < cells; ++k) from_fluid += vc * (m.ksl[k] * (*u[a])[k] - (*kus[a])[k]);
        worst = std::max(worst, std::fabs(to_particles - from_fluid) / scale);
        EXPECT_NEAR(to_particles, from_fluid, 1e-12 * scale) << a;
    }
    const CellVector rf = reaction_force_density(g, w, f[0], f[1], f[2]);
    const std::vector<double>* rfa[3] = {&rf.x, &rf.y, &rf.z};
    for (int a = 0; a < 3; ++a) {
        double on_particles = 0, on_fluid = 0, scale = 0;
        for (std::size_t i = 0; i < n; ++i) {
            on_particles += f[a][i];
            scale += std::fabs(f[a][i]);
        }
        for (std::size_t k = 0; k < cells; ++k) on_fluid += vc * (*rfa[a])[k];
        worst = std::max(worst, std::fabs(on_particles + on_fluid) / scale);
        EXPECT_NEAR(on_particles, -on_fluid, 1e-12 * scale) << a;
    }
    std::printf("momentum conservation: worst imbalance %.3g of sum |f_i|\n", worst);
    // K_sl sums the drag coefficients: sum_c V_c K_sl,c = sum_i beta_i
    double kb = 0, bb = 0;
    for (std::size_t k = 0; k < cells; ++k) kb += vc * m.ksl[k];
    for (double b : beta) bb += b;
    EXPECT_NEAR(kb / bb, 1.0, 1e-12);
}

// The weights and every field are bitwise the same on 1 and 2 threads (more particles and cells than
// kParallelMin, so the parallel paths run).
TEST(CouplingVoidFraction, ThreadCountIndependent) {
    const auto g = grid({0, 0, 0}, {2e-3, 2e-3, 2e-3}, 20, 20, 12);  // 4800 cells
    const Cloud c = random_cloud(6000, g.origin, g.upper(), 1e-3, 0.3e-3, 1.2e-3, 31);
    const std::size_t n = c.r.size();
    std::vector<double> beta(n), v(n), cell_u(g.cell_count());
    for (std::size_t i = 0; i < n; ++i) {
        beta[i] = 1e-4 * (1 + u01(32, i));
        v[i] = u01(33, i) - 0.5;
    }
    for (std::size_t k = 0; k < cell_u.size(); ++k) cell_u[k] = u01(34, k);
    const int saved = omp_get_max_threads();
    struct Result {
        CellWeights w;
        VoidFractionField eps;
        MomentumExchange m;
        std::vector<double> ui;
    };
    auto run = [&](int threads) {
        omp_set_num_threads(threads);
        Result r{weights_of(g, c), {}, {}, {}};
        r.eps = void_fraction(g, r.w, sphere_volumes(c.r), 0.05);
        r.m = momentum_exchange(g, r.w, beta, v, v, v);
        r.ui = cells_to_particles(r.w, cell_u);
        return r;
    };
    const Result a = run(1), b = run(2);
    omp_set_num_threads(saved);
    EXPECT_EQ(a.w.offset, b.w.offset);
    EXPECT_EQ(a.w.cell, b.w.cell);
    EXPECT_EQ(a.w.weight, b.w.weight);
    EXPECT_EQ(a.w.cell_offset, b.w.cell_offset);
    EXPECT_EQ(a.w.cell_particle, b.w.cell_particle);
    EXPECT_EQ(a.w.cell_weight, b.w.cell_weight);
    EXPECT_EQ(a.eps.eps, b.eps.eps);
    EXPECT_EQ(a.eps.lost_volume, b.eps.lost_volume);
    EXPECT_EQ(a.m.ksl, b.m.ksl);
    EXPECT_EQ(a.m.ksl_us_z, b.m.ksl_us_z);
    EXPECT_EQ(a.ui, b.ui);
    // the transposed CSR lists each cell's particles in increasing order
    for (std::size_t k = 0; k < a.w.cell_count(); ++k)
        for (std::size_t e = a.w.cell_offset[k] + 1; e < a.w.cell_offset[k + 1]; ++e)
            ASSERT_LT(a.w.cell_particle[e - 1], a.w.cell_particle[e]);
}

// Trilinear cell-centre interpolation: exact for a linear field between the outermost centres, constant
// beyond them, and constant along a direction of one cell.
TEST(CouplingVoidFraction, RefusesBadInput) {
    const auto g = grid({0, 0, 0}, {1, 1, 1}, 2, 2, 2);
    const std::vector<double> x{0.5, 1.0}, y{0.5, 1.0}, z{0.5, NAN}, r{0.1, 0.1}, r0{0.1, 0.0}, shorter{0.1};
    EXPECT_THROW((void)build_cell_weights(g, x, y, z, r), std::invalid_argument);
    EXPECT_THROW((void)build_cell_weights(g, x, y, x, r0), std::invalid_argument);
    EXPECT_THROW((void)build_cell_weights(g, x, y, shorter, r), std::invalid_argument);
    const CellWeights w = build_cell_weights(g, x, y, x, r);
    EXPECT_THROW((void)void_fraction(g, w, shorter, 0.1), std::invalid_argument);
    EXPECT_THROW((void)void_fraction(grid({0, 0, 0}, {1, 1, 1}, 3, 2, 2), w, r, 0.1), std::invalid_argument);
}

TEST(CouplingVoidFraction, TrilinearInterpolation) {
    const auto g = grid({1, 2, 3}, {0.5, 2.0, 0.25}, 4, 1, 6);
    std::vector<double> f(g.cell_count());
    auto lin = [](Vec3 p) { return 2 * p.x - 3 * p.z + 0.5; };
    for (int k = 0; k < 6; ++k)
        for (int i = 0; i < 4; ++i) f[g.cell_index(i, 0, k)] = lin(g.cell_centre(i, 0, k));
    for (int t = 0; t < 50; ++t) {
        const Vec3 p{1.25 + 1.5 * u01(41, 3 * t), 2 + 2 * u01(41, 3 * t + 1), 3.125 + 1.25 * u01(41, 3 * t + 2)};
        EXPECT_NEAR(interpolate_trilinear(g, f, p), lin(p), 1e-12);
        const Vec3 q{p.x, -5.0, p.z};  // outside in y: still the same (one cell)
        EXPECT_NEAR(interpolate_trilinear(g, f, q), lin(p), 1e-12);
    }
    // beyond the last centre in x: held at the centre value
    EXPECT_NEAR(interpolate_trilinear(g, f, {10, 3, 3.125}), lin({2.75, 3, 3.125}), 1e-12);
    EXPECT_NEAR(interpolate_trilinear(g, f, {0, 3, 0}), lin({1.25, 3, 3.125}), 1e-12);
}
