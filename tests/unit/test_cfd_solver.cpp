// Unit tests of the fluid solver (src/topple/cfd/): still water and hydrostatics, the implicit
// exchange at huge K_sl, a single cell across y, the checkpoint round trip, thread-count independence,
// the report of a pressure solve that does not converge, the time-step limits, the inlet ramp and
// model B. The accuracy tests (manufactured solution, Poiseuille, cavity, Darcy) are in
// tests/validation/validate_cfd_*.cpp.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "topple/cfd/fluid_solver.h"

using namespace topple;
using namespace topple::cfd;

namespace {

FaceBoundary kind(BoundaryKind k) {
    FaceBoundary b;
    b.kind = k;
    return b;
}

/// A column along z: inlet at z- (superficial u_in), pressure outlet at z+, `side` on the x and y faces.
FluidSettings column_settings(double u_in, BoundaryKind side) {
    FluidSettings s;
    s.fluid = {1000.0, 1.5e-3};
    for (int f = 0; f < 4; ++f) s.faces[f] = kind(side);
    s.faces[4] = kind(BoundaryKind::velocity_inlet);
    s.faces[4].velocity = u_in;
    s.faces[5] = kind(BoundaryKind::pressure_outlet);
    return s;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

// Still water (DESIGN.md "Physics conventions"): with no flow and a void fraction that varies in space
// but not in time, nothing drives a dynamic pressure, so p_d stays exactly 0 and the velocity exactly 0;
// the total pressure is the analytic hydrostatic part, rho_f g h at depth h, at 1 g and at 20 g alike.
TEST(CfdSolver, StillWaterKeepsZeroDynamicPressureAndExactHydrostatics) {
    GridGeometry g;
    g.cells = {4, 3, 10};
    g.spacing = {0.01, 0.02, 0.005};
    FluidSettings s;
    s.faces[5] = kind(BoundaryKind::pressure_outlet);  // open top, walls elsewhere
    FluidSolver fluid(g, s);
    std::vector<double> eps(g.cell_count());
    for (std::size_t c = 0; c < eps.size(); ++c) eps[c] = 0.4 + 0.6 * static_cast<double>(c % 7) / 6.0;
    fluid.set_void_fraction(eps);
    for (int n = 0; n < 20; ++n) ASSERT_EQ(fluid.step(1e-3).status, StepStatus::ok);
    for (double p : fluid.dynamic_pressure()) EXPECT_EQ(p, 0.0);
    for (int k = 0; k < g.cells[2]; ++k)
        for (int i = 0; i < g.cells[0]; ++i) {
            const Vec3 u = fluid.cell_velocity(i, 1, k);
            EXPECT_EQ(u.x, 0.0);
            EXPECT_EQ(u.z, 0.0);
            const Vec3 gp = fluid.pressure_gradient(i, 1, k);
            EXPECT_EQ(gp.z, 0.0);
        }
    const double height = g.upper().z;  // the water surface is the top of the box
    const Vec3 surface{0, 0, height};
    for (double level : {1.0, 20.0}) {
        const Vec3 gravity{0, 0, -9.81 * level};
        const double expected = 1000.0 * (9.81 * level) * height;
        EXPECT_DOUBLE_EQ(fluid.total_pressure_at({0.02, 0.03, 0.0}, gravity, surface), expected) << level << " g";
        // at a cell centre: rho g (depth of the centre)
        const double zc = g.cell_centre(0, 0, 0).z;
        EXPECT_DOUBLE_EQ(fluid.total_pressure(0, 0, 0, gravity, surface), 1000.0 * 9.81 * level * (height - zc));
    }
}

// PHYSICS.md 6.3 / 9: with -K_sl u implicit, a step stays stable when dt K_sl / (rho_f eps) >> 1. A bed
// with K_sl = 1e12 kg m^-3 s^-1 (dt K_sl / (rho_f eps) = 2e6): the flux through every layer equals the
// inflow, the interstitial velocity in the bed is U / eps, and the pressure gradient in the bed is
// the steady K_sl U / eps^2 (model A), all finite.
TEST(CfdSolver, HugeExchangeCoefficientIsStable) {
    GridGeometry g;
    g.cells = {2, 2, 20};
    g.spacing = {0.004, 0.004, 0.002};
    const double u_in = 0.01, eps_bed = 0.45, k_bed = 1e12, dt = 1e-3;
    FluidSolver fluid(g, column_settings(u_in, BoundaryKind::slip));
    std::vector<double> eps(g.cell_count(), 1.0);
    ExchangeFields ex;
    ex.k_sl.assign(g.cell_count(), 0.0);
    for (int k = 5; k < 15; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
                eps[g.cell_index(i, j, k)] = eps_bed;
                ex.k_sl[g.cell_index(i, j, k)] = k_bed;
            }
    fluid.set_void_fraction(eps);
    EXPECT_GT(dt * k_bed / (1000.0 * eps_bed), 1e6);
    for (int n = 0; n < 30; ++n) {
        const StepReport r = fluid.step(dt, ex);
        ASSERT_EQ(r.status, StepStatus::ok) << "step " << n;
    }
    const double area = 0.008 * 0.008;
    for (int layer = 0; layer <= g.cells[2]; ++layer)
        // continuity to the pressure solve's tolerance (1e-10 of the gross flux per cell, summed over layers)
        EXPECT_NEAR(fluid.flow_rate(2, layer), u_in * area, 1e-7 * u_in * area) << layer;
    for (int k = 6; k < 14; ++k) EXPECT_NEAR(fluid.cell_velocity(0, 0, k).z, u_in / eps_bed, 1e-9);
    const double expected_gradient = -k_bed * u_in / (eps_bed * eps_bed);
    const double measured = (fluid.mean_pressure(2, g.cell_centre(0, 0, 12).z) - fluid.mean_pressure(2, g.cell_centre(0, 0, 7).z)) /
                            (5 * g.spacing.z);
    EXPECT_NEAR(measured / expected_gradient, 1.0, 1e-6);
    EXPECT_NEAR(fluid.pressure_gradient(1, 1, 10).z / expected_gradient, 1.0, 1e-6);
}

// Model B (PHYSICS.md 6.1: -grad p instead of -eps grad p): in a uniform bed the steady gradient is
// K_sl U / eps, eps times model A's. The exchange force on the fluid is -K_sl u per unit volume in both.
TEST(CfdSolver, ModelBGradientIsEpsTimesModelA) {
    GridGeometry g;
    g.cells = {1, 1, 12};
    g.spacing = {0.01, 0.01, 0.01};
    const double u_in = 0.002, eps_bed = 0.5, k_bed = 2e5;
    double gradient[2];
    for (int m = 0; m < 2; ++m) {
        FluidSettings s = column_settings(u_in, BoundaryKind::slip);
        s.formulation = m == 0 ? Formulation::model_a : Formulation::model_b;
        FluidSolver fluid(g, s);
        fluid.set_void_fraction(std::vector<double>(g.cell_count(), eps_bed));
        ExchangeFields ex;
        ex.k_sl.assign(g.cell_count(), k_bed);
        for (int n = 0; n < 10; ++n) ASSERT_EQ(fluid.step(1e-3, ex).status, StepStatus::ok);
        gradient[m] = fluid.pressure_gradient(0, 0, 6).z;
        // the pressure is linear: the one-sided gradients at the inlet cell (zero normal gradient face)
        // and at the outlet cell (through the fixed p_d = 0 half a cell away) are the same
        EXPECT_NEAR(fluid.pressure_gradient(0, 0, 0).z / gradient[m], 1.0, 1e-9);
        EXPECT_NEAR(fluid.pressure_gradient(0, 0, 11).z / gradient[m], 1.0, 1e-9);
        EXPECT_EQ(fluid.mean_pressure(2, g.upper().z), 0.0);  // on the outlet face
        EXPECT_NEAR(fluid.mean_pressure(2, 0.115), -0.005 * gradient[m], 1e-9 * std::fabs(gradient[m]));
        // the exchange's force on the fluid: -K u V on each of the 11 faces inside the column
        const double expected_force = -k_bed * (u_in / eps_bed) * g.cell_volume() * 11;
        EXPECT_NEAR(fluid.exchange_force().z, expected_force, 1e-9 * std::fabs(expected_force));
        EXPECT_EQ(fluid.exchange_force().x, 0.0);
    }
    EXPECT_NEAR(gradient[0], -k_bed * u_in / (eps_bed * eps_bed), 1e-8 * std::fabs(gradient[0]));
    EXPECT_NEAR(gradient[1], -k_bed * u_in / eps_bed, 1e-8 * std::fabs(gradient[1]));
}

// The slope cases have one cell across y (30 x 26 in x-z). With walls on the y faces the single cell
// feels their shear; with slip faces the flow is the x-z flow: the same as with 3 cells across y.
TEST(CfdSolver, SingleCellAcrossY) {
    auto channel = [](int ny, BoundaryKind yface) {
        GridGeometry g;
        g.cells = {30, ny, 26};
        g.spacing = {0.01, 0.05 / ny, 0.004};  // cells of aspect ratio 2.5 and 12.5 (one in y)
        FluidSettings s;
        s.fluid = {1000.0, 1e-3};
        s.faces[0] = kind(BoundaryKind::velocity_inlet);
        s.faces[0].velocity = 0.002;
        s.faces[1] = kind(BoundaryKind::pressure_outlet);
        s.faces[2] = s.faces[3] = kind(yface);
        s.faces[4] = kind(BoundaryKind::wall);
        s.faces[5] = kind(BoundaryKind::slip);
        auto f = std::make_unique<FluidSolver>(g, s);
        std::vector<double> eps(g.cell_count(), 1.0);
        for (int k = 0; k < 10; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 10; i < 20; ++i) eps[g.cell_index(i, j, k)] = 0.45;  // a porous block on the floor
        f->set_void_fraction(eps);
        return f;
    };
    auto walls = channel(1, BoundaryKind::wall);
    auto slip1 = channel(1, BoundaryKind::slip);
    auto slip3 = channel(3, BoundaryKind::slip);
    ExchangeFields ex1, ex3;
    for (auto* ex : {&ex1, &ex3}) {
        const int ny = ex == &ex1 ? 1 : 3;
        ex->k_sl.assign(30u * ny * 26u, 0.0);
        for (int k = 0; k < 10; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 10; i < 20; ++i) ex->k_sl[i + 30 * (j + ny * k)] = 5e4;
    }
    const double dt = 0.02;
    for (int n = 0; n < 20; ++n) {
        ASSERT_EQ(walls->step(dt, ex1).status, StepStatus::ok);
        ASSERT_EQ(slip1->step(dt, ex1).status, StepStatus::ok);
        ASSERT_EQ(slip3->step(dt, ex3).status, StepStatus::ok);
    }
    const double inflow = 0.002 * 0.05 * 26 * 0.004;
    for (int layer = 0; layer <= 30; layer += 5) {
        EXPECT_NEAR(walls->flow_rate(0, layer), inflow, 1e-8 * inflow) << layer;
        EXPECT_NEAR(slip1->flow_rate(0, layer), inflow, 1e-8 * inflow) << layer;
    }
    EXPECT_LT(walls->last_report().continuity_residual, 1e-8);
    // the y walls slow the flow near the floor block; slip faces do not
    double differs = 0, worst = 0;
    for (int k = 0; k < 26; ++k)
        for (int i = 0; i < 30; ++i) {
            const Vec3 a = slip1->cell_velocity(i, 0, k);
            differs = std::max(differs, std::fabs(walls->cell_velocity(i, 0, k).x - a.x));
            for (int j = 0; j < 3; ++j) {
                const Vec3 b = slip3->cell_velocity(i, j, k);
                worst = std::max({worst, std::fabs(a.x - b.x), std::fabs(a.z - b.z), std::fabs(b.y)});
            }
        }
    EXPECT_LT(worst, 1e-9);
    // The y walls' shear (-4 nu u / dy^2 on the single cell) changes the x-z flow, if only a little in
    // water over 0.4 s (a relative 1e-4).
    EXPECT_GT(differs, 1e-8);
}

namespace {
/// A lid-driven box with a void fraction that moves in time and an exchange field: every term of the
/// step is active. 20 x 12 x 20 = 4800 cells, more than kParallelMin, so the loops do run in parallel.
struct Busy {
    GridGeometry g;
    FluidSettings s;
    Busy() {
        g.cells = {20, 12, 20};
        g.spacing = {0.05, 0.08, 0.05};
        s.fluid = {1.0, 0.01};
        s.faces[5].wall_velocity = {1.0, 0.3, 0};
        s.faces[0] = kind(BoundaryKind::velocity_inlet);
        s.faces[0].velocity = 0.2;
        s.faces[0].ramp_time = 0.05;
        s.faces[1] = kind(BoundaryKind::pressure_outlet);
        s.upwind_fraction = 0.25;
    }
    std::vector<double> eps_at(double t) const {
        std::vector<double> e(g.cell_count());
        for (int k = 0; k < g.cells[2]; ++k)
            for (int j = 0; j < g.cells[1]; ++j)
                for (int i = 0; i < g.cells[0]; ++i)
                    e[g.cell_index(i, j, k)] = 0.7 + 0.2 * std::sin(0.3 * i + 0.2 * j + 0.4 * k + 5 * t);
        return e;
    }
    ExchangeFields exchange() const {
        ExchangeFields ex;
        ex.k_sl.resize(g.cell_count());
        ex.k_sl_us_z.resize(g.cell_count());
        for (std::size_t c = 0; c < g.cell_count(); ++c) {
            ex.k_sl[c] = 5.0 * static_cast<double>(c % 5);
            ex.k_sl_us_z[c] = -0.3 * ex.k_sl[c];
        }
        return ex;
    }
    void run(FluidSolver& f, int steps, double dt) const {
        const ExchangeFields ex = exchange();
        for (int n = 0; n < steps; ++n) {
            f.set_next_void_fraction(eps_at(f.time() + dt));
            ASSERT_EQ(f.step(dt, ex).status, StepStatus::ok);
        }
    }
};
}  // namespace

// Checkpoints (DESIGN.md: a resumed run continues bitwise): save, continue N steps; restore the saved
// state into a new solver, N steps: the same bits.
TEST(CfdSolver, CheckpointRoundTripContinuesBitwise) {
    Busy b;
    const double dt = 2e-3;
    FluidSolver a(b.g, b.s);
    a.set_void_fraction(b.eps_at(0));
    b.run(a, 6, dt);
    const std::vector<double> saved = a.save_state();
    b.run(a, 6, dt);

    FluidSolver resumed(b.g, b.s);
    resumed.restore_state(saved);
    EXPECT_EQ(resumed.step_count(), 6);
    b.run(resumed, 6, dt);
    EXPECT_EQ(resumed.step_count(), 12);
    EXPECT_TRUE(same_bits(a.save_state(), resumed.save_state()));
    EXPECT_TRUE(same_bits(a.dynamic_pressure(), resumed.dynamic_pressure()));

    GridGeometry other = b.g;
    other.cells[0] = 19;
    FluidSolver wrong(other, b.s);
    EXPECT_THROW(wrong.restore_state(saved), std::invalid_argument);
}

// Results do not depend on the thread count (no atomics; CG dot products through deterministic_sum).
TEST(CfdSolver, OneAndTwoThreadsGiveTheSameBits) {
    Busy b;
    const int before = omp_get_max_threads();
    std::vector<double> state[2];
    for (int t = 0; t < 2; ++t) {
        omp_set_num_threads(t + 1);
        FluidSolver f(b.g, b.s);
        f.set_void_fraction(b.eps_at(0));
        b.run(f, 2, 2e-3);
        state[t] = f.save_state();
    }
    omp_set_num_threads(before);
    EXPECT_TRUE(same_bits(state[0], state[1]));
}

// A pressure solve that does not converge is reported (the step, the worst cell), not an exit, and the
// state stays that of the last good step, for the caller's checkpoint.
TEST(CfdSolver, NonConvergedPressureIsReportedAndStateKept) {
    Busy b;
    b.s.pressure_max_iterations = 2;
    FluidSolver f(b.g, b.s);
    f.set_void_fraction(b.eps_at(0));
    const std::vector<double> before = f.save_state();
    const StepReport r = f.step(2e-3, b.exchange());
    EXPECT_EQ(r.status, StepStatus::pressure_not_converged);
    EXPECT_EQ(r.step, 1);
    EXPECT_EQ(r.pressure_iterations, 2);
    EXPECT_GT(r.pressure_residual, b.s.pressure_tolerance);
    EXPECT_LT(r.worst_cell, b.g.cell_count());
    EXPECT_EQ(f.step_count(), 0);
    EXPECT_EQ(f.time(), 0.0);
    EXPECT_TRUE(same_bits(before, f.save_state()));
}

// The time-step limits for a known field, the Courant number of the step, the inlet ramp and the steady
// detector on a column.
TEST(CfdSolver, TimeStepLimitsRampAndSteadyState) {
    GridGeometry g;
    g.cells = {2, 1, 10};
    g.spacing = {0.01, 0.02, 0.005};
    FluidSettings s = column_settings(0.01, BoundaryKind::slip);
    s.faces[4].ramp_time = 0.1;
    // The plug flow is exact to 1e-14 below, and steady to 1e-9 /s: the pressure is solved to round-off
    // (with 1e-10, the default, a warm-started solve stops wherever the residual first falls below it)
    s.pressure_tolerance = 1e-14;
    FluidSolver f(g, s);
    const double nu = 1.5e-6;
    const double inv_h2 = 1 / (0.01 * 0.01) + 1 / (0.02 * 0.02) + 1 / (0.005 * 0.005);
    EXPECT_DOUBLE_EQ(f.time_step_limits(0.5).diffusion, 1 / (2 * nu * inv_h2));
    // At rest the inlet's full velocity sets the Courant limit (without it the first step could span the ramp).
    EXPECT_DOUBLE_EQ(f.time_step_limits(0.5).advection, 0.5 * 0.005 / 0.01);
    EXPECT_FALSE(f.is_steady(1.0));

    const double dt = 0.01;
    StepReport r{};
    for (int n = 0; n < 5; ++n) r = f.step(dt);
    ASSERT_EQ(r.status, StepStatus::ok);
    // t = 0.05: half the ramp
    EXPECT_NEAR(f.flow_rate(2, 0), 0.5 * 0.01 * 0.02 * 0.02, 1e-15);
    EXPECT_NEAR(f.flow_rate(2, 10), 0.5 * 0.01 * 0.02 * 0.02, 1e-12);
    EXPECT_NEAR(r.courant, dt * 0.005 / 0.005, 1e-12);
    const TimeStepLimits lim = f.time_step_limits(0.5);
    EXPECT_NEAR(lim.advection, 0.5 * 0.005 / 0.01, 1e-9);  // the inlet's full 0.01 m/s, not the ramp's 0.005
    EXPECT_NEAR(lim.central, 2 * nu / (0.005 * 0.005), 1e-12);
    EXPECT_DOUBLE_EQ(f.stable_time_step(0.5), lim.smallest());
    EXPECT_FALSE(f.is_steady(1e-6));
    for (int n = 0; n < 10; ++n) r = f.step(dt);  // past the ramp: the plug flow no longer changes
    EXPECT_TRUE(f.is_steady(1e-9));
    EXPECT_NEAR(f.cell_velocity(1, 0, 9).z, 0.01, 1e-14);
}

TEST(CfdSolver, RejectsBadInput) {
    GridGeometry g;
    g.cells = {2, 2, 2};
    FluidSettings s;
    FluidSolver f(g, s);
    EXPECT_THROW(f.set_void_fraction(std::vector<double>(8, 0.0)), std::invalid_argument);
    EXPECT_THROW(f.set_void_fraction(std::vector<double>(7, 0.5)), std::invalid_argument);
    ExchangeFields ex;
    ex.k_sl.assign(3, 1.0);
    EXPECT_THROW(f.step(1e-3, ex), std::invalid_argument);
    g.cells[1] = 0;
    EXPECT_THROW(FluidSolver(g, s), std::invalid_argument);
}

// A zero_gradient face fixes no pressure (boundary.h): a column with an inlet below and a zero-gradient
// top has only velocity faces, so the pressure reference is its mean (PHYSICS.md 6.4), and the
// extrapolated outflow carries the inflow.
TEST(CfdSolver, ZeroGradientOutflowWithMeanPressureReference) {
    GridGeometry g;
    g.cells = {2, 2, 8};
    g.spacing = {0.01, 0.01, 0.01};
    FluidSettings s = column_settings(0.005, BoundaryKind::wall);
    s.faces[5] = kind(BoundaryKind::zero_gradient);
    FluidSolver f(g, s);
    for (int n = 0; n < 50; ++n) ASSERT_EQ(f.step(0.01).status, StepStatus::ok);
    const double inflow = 0.005 * 0.02 * 0.02;
    EXPECT_NEAR(f.flow_rate(2, 8), inflow, 1e-9 * inflow);
    double mean = 0;
    for (double p : f.dynamic_pressure()) mean += p;
    EXPECT_NEAR(mean / g.cell_count(), 0.0, 1e-12);
    EXPECT_LT(f.last_report().continuity_residual, 1e-9);
}
