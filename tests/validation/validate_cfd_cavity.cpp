// Validation: the lid-driven square cavity at Re = 100 (clear fluid, eps = 1).
//
// Reference: Ghia, Ghia & Shin, "High-Re solutions for incompressible flow using the Navier-Stokes
// equations and a multigrid method", J. Comput. Phys. 48 (1982) 387-411, Table I (u along the vertical
// centre line) and Table II (v along the horizontal centre line), Re = 100 column, from a 129 x 129 grid.
//
// Set-up: the unit square in x-z (Ghia's x-y), one cell across y with slip faces, walls on the four
// sides, the top one moving at +1 m/s in x; rho_f = 1, nu = 0.01 (Re = 100). Central advection,
// dt = 0.9 x stable_time_step(0.5), run until the steady detector reports a relative velocity change
// below 1e-5 per second. The face velocities on the centre lines (the x-faces at x = 0.5, the z-faces at
// z = 0.5) are interpolated linearly between cell centres (and the wall values) to Ghia's points.
// Tolerance: every one of Ghia's points within 0.02 of the lid velocity. Grid: 24 x 24 (max error 0.0072).
// Measured on 2026-12-20 (TOPPLE_CAVITY_N=n by hand): 16 x 16 0.0188 (passes by a hair), 24 0.0072, 32
// 0.0084, 48 0.0082, 64 0.0085: from 24 cells on the difference no longer falls with h; it is the
// difference between this converged solution and Ghia's table, largest for v near the downstream wall
// (x = 0.86: -0.2327 against Ghia's -0.2245), so 24 x 24 is the coarsest grid that passes with margin.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "topple/cfd/fluid_solver.h"

using namespace topple;
using namespace topple::cfd;

namespace {

struct Point {
    double position, value;
};

// Ghia et al. (1982) Table I, Re = 100: u at x = 0.5 against y (walls y = 0 and 1 left out).
const std::vector<Point> kGhiaU = {
    {0.9766, 0.84123},  {0.9688, 0.78871},  {0.9609, 0.73722},  {0.9531, 0.68717},  {0.8516, 0.23151},
    {0.7344, 0.00332},  {0.6172, -0.13641}, {0.5000, -0.20581}, {0.4531, -0.21090}, {0.2813, -0.15662},
    {0.1719, -0.10150}, {0.1016, -0.06434}, {0.0703, -0.04775}, {0.0625, -0.04192}, {0.0547, -0.03717}};
// Table II, Re = 100: v at y = 0.5 against x.
const std::vector<Point> kGhiaV = {
    {0.9688, -0.05906}, {0.9609, -0.07391}, {0.9531, -0.08864}, {0.9453, -0.10313}, {0.9063, -0.16914},
    {0.8594, -0.22445}, {0.8047, -0.24533}, {0.5000, 0.05454},  {0.2344, 0.17527},  {0.2266, 0.17507},
    {0.1563, 0.16077},  {0.0938, 0.12317},  {0.0781, 0.10890},  {0.0703, 0.10091},  {0.0625, 0.09233}};

/// Linear interpolation of values at cell centres (h/2, 3h/2, ...) with the wall values at 0 and 1.
double interpolate(const std::vector<double>& centre_values, double lower_wall, double upper_wall, double x) {
    const int n = static_cast<int>(centre_values.size());
    const double s = x * n - 0.5;
    if (s < 0) return lower_wall + (centre_values[0] - lower_wall) * (x * n / 0.5);
    if (s >= n - 1) return centre_values[n - 1] + (upper_wall - centre_values[n - 1]) * ((s - (n - 1)) / 0.5);
    const int i = static_cast<int>(s);
    return centre_values[i] + (s - i) * (centre_values[i + 1] - centre_values[i]);
}

double max_error_against_ghia(int n) {
    GridGeometry g;
    g.cells = {n, 1, n};
    g.spacing = {1.0 / n, 1.0 / n, 1.0 / n};
    FluidSettings s;
    s.fluid = {1.0, 0.01};
    s.faces[2].kind = s.faces[3].kind = BoundaryKind::slip;
    s.faces[5].wall_velocity = {1.0, 0, 0};
    FluidSolver fluid(g, s);
    int steps = 0;
    do {
        const double dt = 0.9 * fluid.stable_time_step(0.5);
        EXPECT_EQ(fluid.step(dt).status, StepStatus::ok);
        ++steps;
    } while (!fluid.is_steady(1e-5) && steps < 100000);
    EXPECT_TRUE(fluid.is_steady(1e-5));

    std::vector<double> u(n), w(n);
    for (int k = 0; k < n; ++k) u[k] = fluid.face_velocity(0, n / 2, 0, k);  // x = 0.5
    for (int i = 0; i < n; ++i) w[i] = fluid.face_velocity(2, i, 0, n / 2);  // z = 0.5
    double worst = 0;
    const bool verbose = std::getenv("TOPPLE_CAVITY_VERBOSE") != nullptr;
    for (const Point& p : kGhiaU) {
        const double e = interpolate(u, 0.0, 1.0, p.position) - p.value;
        if (verbose) std::printf("  u(z = %.4f): %+.5f vs %+.5f (%+.4f)\n", p.position, e + p.value, p.value, e);
        worst = std::max(worst, std::fabs(e));
    }
    for (const Point& p : kGhiaV) {
        const double e = interpolate(w, 0.0, 0.0, p.position) - p.value;
        if (verbose) std::printf("  w(x = %.4f): %+.5f vs %+.5f (%+.4f)\n", p.position, e + p.value, p.value, e);
        worst = std::max(worst, std::fabs(e));
    }
    std::printf("Cavity Re 100, %d x %d: steady after %d steps (t = %.1f s), max |error| against Ghia %.4f U_lid\n", n,
                n, steps, fluid.time(), worst);
    return worst;
}

}  // namespace

TEST(CfdCavity, Re100AgainstGhia) {
    const char* env = std::getenv("TOPPLE_CAVITY_N");  // other grids, by hand only
    const int n = env ? std::atoi(env) : 24;
    EXPECT_LT(max_error_against_ghia(n), 0.02);
}
