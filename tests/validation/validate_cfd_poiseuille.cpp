// Validation: plane Poiseuille flow between two walls, driven through a velocity inlet and a pressure
// outlet (PHYSICS.md 6.4 boundary conditions).
//
// Reference: the fully developed laminar flow between parallel plates a distance H apart (e.g. White,
// Viscous Fluid Flow, 3rd ed., section 3-3.2): u(z) = 6 U z (H - z) / H^2 with U the mean velocity, and
// dp/dx = -12 mu U / H^2.
//
// Set-up: H = 1 m, channel 5 H long, rho_f = 1, nu = 0.1 m^2/s, U = 1 m/s (Re = U H / nu = 10; the
// entrance length is about (0.6 + 0.056 Re) H = 1.2 H), a uniform (plug) superficial inlet at x = 0,
// p_d = 0 at x = 5 H, walls at z = 0 and H, one cell across y with slip faces. 50 x 1 x 20 cells (dz =
// H/20), dt = 0.9 x stable_time_step(0.5), run until the steady detector reports a relative velocity
// change below 1e-8 per second.
// Tolerance: the profile at x = 3.5 H within 1% of the parabola's maximum 1.5 U at every cell, and the
// pressure gradient between x = 3 H and 4 H within 1% of -12 mu U / H^2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "topple/cfd/fluid_solver.h"

using namespace topple;
using namespace topple::cfd;

TEST(CfdPoiseuille, DevelopedProfileAndPressureGradient) {
    const double height = 1.0, length = 5.0, mean_u = 1.0, nu = 0.1;
    GridGeometry g;
    g.cells = {50, 1, 20};
    g.spacing = {length / 50, 1.0, height / 20};
    FluidSettings s;
    s.fluid = {1.0, nu};
    s.faces[0].kind = BoundaryKind::velocity_inlet;
    s.faces[0].velocity = mean_u;
    s.faces[1].kind = BoundaryKind::pressure_outlet;
    s.faces[2].kind = s.faces[3].kind = BoundaryKind::slip;
    s.faces[4].kind = s.faces[5].kind = BoundaryKind::wall;
    FluidSolver fluid(g, s);

    int steps = 0;
    double dt = 0;
    do {
        dt = 0.9 * fluid.stable_time_step(0.5);
        ASSERT_EQ(fluid.step(dt).status, StepStatus::ok);
        ++steps;
    } while (!fluid.is_steady(1e-8) && steps < 20000);
    ASSERT_TRUE(fluid.is_steady(1e-8));

    const int i_probe = 35;  // the x-faces at x = 3.5 H
    double worst = 0;
    for (int k = 0; k < g.cells[2]; ++k) {
        const double z = g.cell_centre(0, 0, k).z;
        const double exact = 6 * mean_u * z * (height - z) / (height * height);
        worst = std::max(worst, std::fabs(fluid.face_velocity(0, i_probe, 0, k) - exact) / (1.5 * mean_u));
    }
    const double gradient = fluid.mean_pressure(0, 4.0) - fluid.mean_pressure(0, 3.0);
    const double expected = -12 * nu * mean_u / (height * height);  // mu = nu with rho_f = 1
    std::printf("Poiseuille: %d steps to t = %.2f s (dt = %.4f s); profile max error %.3f%% of u_max; "
                "dp/dx %.5f vs %.5f (%.3f%%)\n",
                steps, fluid.time(), dt, 100 * worst, gradient, expected, 100 * std::fabs(gradient / expected - 1));
    EXPECT_LT(worst, 0.01);
    EXPECT_NEAR(gradient / expected, 1.0, 0.01);
}
