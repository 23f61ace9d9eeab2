// Validation: the pressure drop of a uniform porous column (a fixed bed) against Darcy-Forchheimer in
// Ergun's form (PHYSICS.md 10a).
//
// Reference: Ergun, "Fluid flow through packed columns", Chem. Eng. Prog. 48 (1952) 89-94:
//   dp/L = 150 mu U (1-eps)^2 / (eps^3 d^2) + 1.75 rho_f U^2 (1-eps) / (eps^3 d),  U superficial.
// In model A a steady uniform bed has -dp/dz = K_sl u / eps = K_sl U / eps^2 (PHYSICS.md 10a), so the
// exchange coefficient that reproduces Ergun is K_sl = 150 mu (1-eps)^2 / (eps d^2) + 1.75 rho_f |U|
// (1-eps) / (eps d) (the Gidaspow dense beta per unit volume). The coupling computes K_sl per cell from
// the particles; here the test computes it per cell each step from the cell's current superficial
// velocity (the Forchheimer part is then lagged by one step, as in the coupled run).
//
// Set-up (PHYSICS.md 10a's bed): d = 1 mm, eps = 0.45, rho_f = 1000 kg/m^3, mu = 1.5e-3 Pa s, a bed
// L = 15.6 mm deep (10 cells of 1.56 mm) in a column 62.4 mm high (40 cells) and 8 x 8 mm across (2 x 2
// cells of 4 mm, slip sides), clear fluid (eps = 1, K_sl = 0) below and above; inlet at the bottom
// (ramped over 0.05 s), p_d = 0 at the top; dt = 1 ms until the steady detector reports a relative
// change below 1e-9 per second. U = 0.001, 0.01, 0.02 m/s (Re_p = 0.67 .. 13: Darcy to Forchheimer).
// Measured: (1) the pressure gradient between the centres of the bed's second and ninth cell layers,
// times L; (2) the whole drop, between planes 3 mm below and 3 mm above the bed (in clear fluid), which
// tests the face coefficients at the bed's two faces (fluid_solver.cpp: K_f = eps_f^2 mean(K/eps^2)).
// Tolerance: both within 1% of Ergun; the Ergun values themselves match PHYSICS.md 10a's table to 0.1%.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "topple/cfd/fluid_solver.h"

using namespace topple;
using namespace topple::cfd;

namespace {

constexpr double kD = 1e-3, kEps = 0.45, kRho = 1000, kMu = 1.5e-3, kL = 0.0156;

double ergun_drop(double u) {
    return kL * (150 * kMu * u * (1 - kEps) * (1 - kEps) / (kEps * kEps * kEps * kD * kD) +
                 1.75 * kRho * u * u * (1 - kEps) / (kEps * kEps * kEps * kD));
}

double ergun_k(double superficial) {
    return 150 * kMu * (1 - kEps) * (1 - kEps) / (kEps * kD * kD) + 1.75 * kRho * std::fabs(superficial) * (1 - kEps) / (kEps * kD);
}

}  // namespace

TEST(CfdDarcy, ErgunPressureDropOfAFixedBed) {
    const struct {
        double u, table;  // PHYSICS.md 10a, "Ergun dp [Pa]"
    } cases[] = {{0.001, 11.82}, {0.010, 133.0}, {0.020, 298.9}};
    for (const auto& c : cases) {
        EXPECT_NEAR(ergun_drop(c.u) / c.table, 1.0, 1e-3) << c.u;

        GridGeometry g;
        g.cells = {2, 2, 40};
        g.spacing = {0.004, 0.004, 0.00156};
        FluidSettings s;
        s.fluid = {kRho, kMu};
        for (int f = 0; f < 4; ++f) s.faces[f].kind = BoundaryKind::slip;
        s.faces[4].kind = BoundaryKind::velocity_inlet;
        s.faces[4].velocity = c.u;
        s.faces[4].ramp_time = 0.05;
        s.faces[5].kind = BoundaryKind::pressure_outlet;
        // steady to 1e-9 /s below: the pressure solved to round-off, so that a warm-started solve does not
        // leave a residual just under the tolerance that drifts from step to step
        s.pressure_tolerance = 1e-14;
        FluidSolver fluid(g, s);
        std::vector<double> eps(g.cell_count(), 1.0);
        auto in_bed = [](int k) { return k >= 10 && k < 20; };
        for (int k = 0; k < 40; ++k)
            for (int j = 0; j < 2; ++j)
                for (int i = 0; i < 2; ++i)
                    if (in_bed(k)) eps[g.cell_index(i, j, k)] = kEps;
        fluid.set_void_fraction(eps);

        ExchangeFields ex;
        ex.k_sl.assign(g.cell_count(), 0.0);
        int steps = 0;
        do {
            for (int k = 0; k < 40; ++k)
                for (int j = 0; j < 2; ++j)
                    for (int i = 0; i < 2; ++i)
                        if (in_bed(k)) ex.k_sl[g.cell_index(i, j, k)] = ergun_k(kEps * fluid.cell_velocity(i, j, k).z);
            ASSERT_EQ(fluid.step(1e-3, ex).status, StepStatus::ok);
            ++steps;
        } while ((fluid.time() < 0.05 || !fluid.is_steady(1e-9)) && steps < 5000);
        ASSERT_TRUE(fluid.is_steady(1e-9));

        const double z2 = g.cell_centre(0, 0, 11).z, z9 = g.cell_centre(0, 0, 18).z;
        const double drop = (fluid.mean_pressure(2, z2) - fluid.mean_pressure(2, z9)) / (z9 - z2) * kL;
        const double whole = fluid.mean_pressure(2, 0.0156 - 0.003) - fluid.mean_pressure(2, 0.0312 + 0.003);
        std::printf("Darcy-Forchheimer U = %.3f m/s: %d steps; bed dp %.4f Pa vs Ergun %.4f Pa (%.4f%%); "
                    "across the whole bed and 3 mm of clear fluid on each side %.4f Pa (%.2f%%)\n",
                    c.u, steps, drop, ergun_drop(c.u), 100 * (drop / ergun_drop(c.u) - 1), whole,
                    100 * (whole / ergun_drop(c.u) - 1));
        EXPECT_NEAR(drop / ergun_drop(c.u), 1.0, 0.01) << c.u;
        EXPECT_NEAR(whole / ergun_drop(c.u), 1.0, 0.01) << c.u;
    }
}
