// The coupling chain on a fixed packed bed (PHYSICS.md 10a), without a fluid solver: particles -> exact
// cell weights -> void fraction per cell -> eps and u interpolated to each particle with the same weights ->
// beta_i from the drag law -> K_sl per cell -> the steady model-A momentum balance of each cell,
// 0 = -eps_c dp/dz - K_sl,c u_c with u_c = U/eps_c (uniform superficial flow U, particles at rest), summed
// over the column: dp = sum_c dz K_sl,c U / eps_c^2. Compared with the Ergun equation at the bed's eps.
//
// Set-up, after PHYSICS.md 10a: fluid box 32 x 32 x 100 mm on 8 x 8 x 30 cells (4 mm = 4 d across,
// 3.33 mm high); rho_f = 1000, mu = 1.5e-3. The bed: a simple cubic lattice of spacing 1 mm filling the
// cross-section (32 x 32 x 16 = 16 384 balls, the 10a bed has ~15 950) with d = (6 0.55/pi)^(1/3) mm =
// 1.0165 mm, so that the lattice's void fraction is exactly 0.45; the bed is 16 mm deep (10a: 15.6 mm) and
// its top cuts a fluid cell (13.3-16.7 mm), as a real bed's would. The balls overlap their neighbours by
// 1.6 % of d: the weights do not mind, and the lattice's solid fraction is 0.55 exactly.
//
// Acceptance (PHYSICS.md 10a): Gidaspow (Ergun below eps 0.8) within 5 % of Ergun; Di Felice 0.84-0.88
// of Ergun. Measured figures are printed. On the aligned grid: Gidaspow 0.9999 of Ergun, Di Felice
// 0.846-0.869 (the table's 0.85-0.87). On the grid of 10a: every law ~10 % lower (see the second test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "topple/coupling/drag.h"
#include "topple/coupling/void_fraction.h"

using namespace topple;
using namespace topple::coupling;

namespace {

struct Ratios {
    double gidaspow, di_felice, koch_hill, beetstra;
};

// The bed of the header on a grid of 8 x 8 x nz cells of 4 x 4 x dz mm; the pressure-drop ratios to Ergun
// at each of the 6 velocities of PHYSICS.md 10a.
std::vector<Ratios> bed_ratios(double dz, int nz) {
    const double a = 1e-3, eps_bed = 0.45;
    const double d = std::cbrt(6 * (1 - eps_bed) / std::numbers::pi) * a;
    const double rho = 1000, mu = 1.5e-3;
    const int layers = 16;
    const double depth = layers * a;

    cfd::GridGeometry g;
    g.origin = {0, 0, 0};
    g.spacing = {4e-3, 4e-3, dz};
    g.cells = {8, 8, nz};

    std::vector<double> x, y, z, r;
    for (int k = 0; k < layers; ++k)
        for (int j = 0; j < 32; ++j)
            for (int i = 0; i < 32; ++i) {
                x.push_back((i + 0.5) * a);
                y.push_back((j + 0.5) * a);
                z.push_back((k + 0.5) * a);
                r.push_back(0.5 * d);
            }
    const std::size_t n = r.size();
    const CellWeights w = build_cell_weights(g, x, y, z, r);
    const std::vector<double> vol = sphere_volumes(r);
    const VoidFractionField vf = void_fraction(g, w, vol, 0.05);
    EXPECT_EQ(vf.floored_cells, 0u);

    // conservation over the bed, and the void fraction per layer of cells
    double solid = 0, total = 0;
    for (double e : vf.eps) solid += (1 - e) * g.cell_volume();
    for (double v : vol) total += v;
    EXPECT_NEAR(solid / total, 1.0, 1e-12);
    std::printf("dz = %.3f mm: %zu balls, d = %.5f mm; eps of the lowest cells:", dz * 1e3, n, d * 1e3);
    for (int k = 0; k < 7; ++k) std::printf(" %.4f", vf.eps[g.cell_index(3, 3, k)]);
    std::printf("\n");
    // every column alike (the lattice is commensurate with the 4 mm cells across)
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < 8; ++j)
            for (int i = 0; i < 8; ++i) EXPECT_NEAR(vf.eps[g.cell_index(i, j, k)], vf.eps[g.cell_index(0, 0, k)], 1e-13);

    const std::vector<double> eps_p = cells_to_particles(w, vf.eps);
    const std::vector<double> zero(n, 0.0);
    std::vector<Ratios> out;
    std::printf("  U [m/s]   Ergun [Pa]   Gidaspow [Pa] (ratio)   Di Felice [Pa] (ratio)   Koch-Hill (ratio)   Beetstra (ratio)\n");
    for (double u_sup : {0.0005, 0.001, 0.002, 0.005, 0.010, 0.020}) {
        std::vector<double> u_cell(g.cell_count());
        for (std::size_t c = 0; c < u_cell.size(); ++c) u_cell[c] = u_sup / vf.eps[c];
        const std::vector<double> u_p = cells_to_particles(w, u_cell);
        const double phi = 1 - eps_bed;
        const double ergun = depth * (150 * mu * u_sup * phi * phi / (eps_bed * eps_bed * eps_bed * d * d) +
                                      1.75 * rho * u_sup * u_sup * phi / (eps_bed * eps_bed * eps_bed * d));
        double dp[4];
        int l = 0;
        for (DragLaw law : {DragLaw::gidaspow, DragLaw::di_felice, DragLaw::koch_hill, DragLaw::beetstra}) {
            std::vector<double> beta(n);
            for (std::size_t i = 0; i < n; ++i)
                beta[i] = drag_coefficient(law, Formulation::model_a, d, eps_p[i], std::fabs(u_p[i]), rho, mu);
            const MomentumExchange m = momentum_exchange(g, w, beta, zero, zero, zero);
            double s = 0;  // one column (all alike)
            for (int k = 0; k < nz; ++k) {
                const std::size_t c = g.cell_index(2, 5, k);
                s += g.spacing.z * m.ksl[c] * u_sup / (vf.eps[c] * vf.eps[c]);
            }
            dp[l++] = s;
        }
        std::printf("  %.4f   %9.4f   %9.4f (%.4f)   %9.4f (%.4f)   %9.4f (%.4f)   %9.4f (%.4f)\n", u_sup, ergun, dp[0],
                    dp[0] / ergun, dp[1], dp[1] / ergun, dp[2], dp[2] / ergun, dp[3], dp[3] / ergun);
        out.push_back({dp[0] / ergun, dp[1] / ergun, dp[2] / ergun, dp[3] / ergun});
    }
    return out;
}

}  // namespace

// Cells 4 mm high: 4 lattice layers per cell, the bed top on a cell face. Every bed cell holds exactly
// eps = 0.45 (a slab of whole layers; the caps a ball loses across a face its neighbour brings back), so the
// chain must reproduce the fixed-bed relations of PHYSICS.md 10a: Gidaspow = Ergun (to the caps at the
// bed's bottom and top, which move between cells), Di Felice 0.84-0.88 of Ergun.
TEST(CouplingErgunBed, AlignedGridReproducesErgun) {
    for (const Ratios& q : bed_ratios(4e-3, 25)) {
        EXPECT_NEAR(q.gidaspow, 1.0, 0.01);
        EXPECT_GT(q.di_felice, 0.84);
        EXPECT_LT(q.di_felice, 0.88);
        // PHYSICS.md 10a: Koch-Hill and Beetstra "within ~10-20 %". At low Re both tend to
        // 30 pi mu d phi/eps, 180/150 = 1.2 times Ergun's viscous term (Carman's 180 against Ergun's 150);
        // Beetstra's extra eps^2 (1 + 1.5 sqrt phi) puts it at 1.21. Measured 1.08-1.20 and 1.10-1.21.
        EXPECT_GT(q.koch_hill, 1.0);
        EXPECT_LT(q.koch_hill, 1.21);
        EXPECT_GT(q.beetstra, 1.0);
        EXPECT_LT(q.beetstra, 1.22);
    }
}

// The grid of PHYSICS.md 10a (dz = 100/30 mm): the bed top (16 mm) lies inside a cell (13.3-16.7 mm), which
// then holds eps = 0.55 over its whole height instead of 0.45 over 80 % of it. Ergun's phi^2/eps^3 makes that
// cell carry 3.68 instead of 8.85 (units of dz phi^2/eps^3 mm) of the bed's 53: the pressure drop comes out
// ~10 % low for every law. This is the coarse grid's smearing of the bed top, not an error of the weights;
// a CFD-DEM run on this grid sees it too (the 10a acceptance of +-5 % needs the bed top on a cell face, or
// a finer grid near it). Asserted as measured, to catch a change.
TEST(CouplingErgunBed, GridOfTable10aSmearsTheBedTop) {
    for (const Ratios& q : bed_ratios(0.1 / 30, 30)) {
        EXPECT_GT(q.gidaspow, 0.88);
        EXPECT_LT(q.gidaspow, 0.91);
        EXPECT_GT(q.di_felice, 0.74);
        EXPECT_LT(q.di_felice, 0.78);
    }
}
