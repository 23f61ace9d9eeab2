// Validation: the engine's side of the fluid coupling (dem::ExternalLoads, issue 12): an explicit force and
// moment per ball and a drag f_d = beta (u - v), applied semi-implicitly in both half kicks.
//
// Reference: a ball under gravity g and a linear drag beta (u - v) obeys m dv/dt = m g + beta (u - v), so
//   v(t) = v_t + (v0 - v_t) exp(-t / tau),   v_t = u + m g / beta,   tau = m / beta
// (Newtonian mechanics of a linear drag; the same ODE gives a sphere's Stokes settling). Each half kick is
// a backward-Euler step of this ODE, v' = (v + h (F + beta u)/m) / (1 + h beta/m) (issue 12's form), so:
// - its fixed point is v_t exactly (tested to round-off);
// - it is first order in dt: the error of v at a fixed time halves when dt halves (tested: ratio 1.9-2.1),
//   and is below dt / tau times the velocity change;
// - it is stable and does not overshoot for any beta dt / m (tested at 1e3: monotone, no sign change).
// The energy ledger books the drag's work in the kicks, h f_d (v + v')/2 per half kick (the kinetic energy
// it gives, exactly) and the explicit force's work as F . dx in the drift (like gravity), so
// kinetic - (body work + fluid work) stays at its initial value: the drag's booking is exact, gravity's
// m g . dx differs from the kinetic energy its kicks give by a second-order term once the total force varies
// (measured: 5.6e-9 of the work at dt = 1e-5 s, tau = 0.02 s; tested below 1e-7).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "topple/io/checkpoint.h"
#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;

namespace {

constexpr double kRadius = 0.001, kDensity = 2650.0;

/// One ball at the origin in a large empty domain, no contacts.
DemSystem one_ball(double dt, Vec3 g, Vec3 v0) {
    DemSystem s;
    s.settings = validation::fixed_step_settings(dt, g, {-100, -100, -100}, {100, 100, 100}, 0.1 * kRadius);
    s.settings.contact = validation::linear_model(1e5, 1e5, 0.5);
    s.balls.add(0, {0, 0, 0}, v0, {0, 0, 0}, kRadius, kDensity);
    s.initialize();
    return s;
}

ExternalLoads drag_loads(std::size_t n, double beta, Vec3 u) {
    ExternalLoads l;
    l.reset(n);
    for (std::size_t b = 0; b < n; ++b) l.beta[b] = beta, l.ux[b] = u.x, l.uy[b] = u.y, l.uz[b] = u.z;
    return l;
}

/// |v(t_end) - analytic| with the given dt, tau = m / beta.
double velocity_error(double dt, double tau, double t_end, double* v_end = nullptr) {
    const Vec3 g{0, 0, -9.81}, u{0.01, 0, 0.02};
    DemSystem s = one_ball(dt, g, {0, 0, 0});
    const double m = s.balls.mass[0], beta = m / tau;
    s.set_external_loads(drag_loads(1, beta, u));
    const long long steps = std::llround(t_end / dt);
    for (long long k = 0; k < steps; ++k) s.step();
    const double vt = u.z + m * g.z / beta;
    const double exact = vt + (0.0 - vt) * std::exp(-t_end / tau);
    if (v_end) *v_end = s.balls.vz[0];
    return std::fabs(s.balls.vz[0] - exact) / std::fabs(vt);
}

}  // namespace

TEST(ExternalLoads, DragRelaxesToTheTerminalVelocityFirstOrderInTime) {
    const double tau = 0.01, t_end = 0.01;  // one relaxation time: the error is largest around there
    const double e1 = velocity_error(1e-4, tau, t_end), e2 = velocity_error(5e-5, tau, t_end),
                 e3 = velocity_error(2.5e-5, tau, t_end);
    std::printf("relative error of v(tau): dt/tau 1e-2 %.3e, 5e-3 %.3e, 2.5e-3 %.3e; ratios %.3f %.3f (first order: 2)\n",
                e1, e2, e3, e1 / e2, e2 / e3);
    EXPECT_LT(e1, 1e-2);  // below dt / tau
    EXPECT_NEAR(e1 / e2, 2.0, 0.1);
    EXPECT_NEAR(e2 / e3, 2.0, 0.1);
}

TEST(ExternalLoads, TerminalVelocityIsTheSchemesFixedPointExactly) {
    const Vec3 g{0, 0, -9.81}, u{0.01, -0.02, 0.02};
    DemSystem s = one_ball(1e-4, g, {0, 0, 0});
    const double m = s.balls.mass[0], beta = m / 1e-3;
    s.set_external_loads(drag_loads(1, beta, u));
    for (int k = 0; k < 20000; ++k) s.step();  // 2,000 relaxation times
    const Vec3 vt = u + (m / beta) * g;
    std::printf("terminal velocity (%.15g, %.15g, %.15g), analytic (%.15g, %.15g, %.15g)\n", s.balls.vx[0],
                s.balls.vy[0], s.balls.vz[0], vt.x, vt.y, vt.z);
    EXPECT_NEAR(s.balls.vx[0], vt.x, 1e-14);
    EXPECT_NEAR(s.balls.vy[0], vt.y, 1e-14);
    EXPECT_NEAR(s.balls.vz[0], vt.z, 1e-14);
    // The total force as the kicks apply it vanishes there.
    EXPECT_LT(norm(s.total_force(0)), 1e-12 * m * 9.81);
}

TEST(ExternalLoads, StiffDragIsStableAndDoesNotOvershoot) {
    // beta dt / m = 1e3: an explicit drag would blow up after a step (it needs beta dt / m < 2).
    const Vec3 g{0, 0, 0}, u{0.5, 0, 0};
    const double dt = 1e-4;
    DemSystem s = one_ball(dt, g, {-1.0, 0, 0});
    const double beta = 1e3 * s.balls.mass[0] / dt;
    s.set_external_loads(drag_loads(1, beta, u));
    double previous = s.balls.vx[0];
    for (int k = 0; k < 50; ++k) {
        s.step();
        EXPECT_GE(s.balls.vx[0], previous);  // monotone towards u
        EXPECT_LE(s.balls.vx[0], u.x + 1e-15);
        previous = s.balls.vx[0];
    }
    EXPECT_NEAR(s.balls.vx[0], u.x, 1e-12);
}

TEST(ExternalLoads, ExplicitForceBalancingGravityKeepsABallAtRest) {
    // Buoyancy of a neutrally buoyant ball: an explicit force -m g (and a moment that must spin it up).
    const Vec3 g{0, 0, -9.81};
    DemSystem s = one_ball(1e-4, g, {0, 0, 0});
    ExternalLoads l;
    l.reset(1);
    l.fz[0] = -s.balls.mass[0] * g.z;
    l.ty[0] = 1e-9;
    s.set_external_loads(l);
    EXPECT_EQ(s.balls.fz[0], 0.0);  // the stored total the next kick uses already holds the load
    for (int k = 0; k < 1000; ++k) s.step();
    EXPECT_EQ(s.balls.vz[0], 0.0);
    EXPECT_EQ(s.balls.z[0], 0.0);
    const double wy = 1e-9 * s.balls.inv_inertia[0] * 1000 * 1e-4;  // constant moment: exact
    EXPECT_NEAR(s.balls.wy[0], wy, 1e-12 * wy);
    EXPECT_EQ(s.energy().fluid_work, s.energy().body_work * -1.0);  // both exactly zero at rest
}

TEST(ExternalLoads, LedgerClosesWithTheFluidsWork) {
    // A ball thrown sideways falls through a moving fluid with drag and an explicit lift: the kinetic energy
    // equals the initial energy plus the body work and the fluid work.
    const Vec3 g{0, 0, -9.81};
    DemSystem s = one_ball(1e-5, g, {0.3, 0, 0.5});
    const double m = s.balls.mass[0];
    ExternalLoads l = drag_loads(1, m / 0.02, {0.0, 0.05, 0.1});
    l.fz[0] = 0.4 * m * 9.81;
    s.set_external_loads(l);
    double worst = 0, scale = 0;
    for (int k = 0; k < 20000; ++k) {
        s.step();
        const EnergyReport e = s.energy();
        scale = std::max(scale, std::fabs(e.body_work) + std::fabs(e.fluid_work));
        worst = std::max(worst, std::fabs(e.residual));
    }
    const EnergyReport e = s.energy();
    std::printf("after 0.2 s: body work %.6e J, fluid work %.6e J, kinetic %.6e J, worst |residual| %.3e J "
                "(%.2e of the work)\n",
                e.body_work, e.fluid_work, e.kinetic_translation, worst, worst / scale);
    EXPECT_LT(e.fluid_work, 0.0);
    EXPECT_LT(worst, 1e-7 * scale);
}

TEST(ExternalLoads, UnbalancedRatioCountsTheFluidsLoad) {
    // A ball resting on a fixed one, brought to rest by local damping: an explicit load lifting it by half its
    // weight leaves an unbalanced force of half the contact force (the ratio is a diagnostic of the
    // resultant, so it must see the fluid's loads).
    DemSystem s;
    s.settings = validation::fixed_step_settings(1e-6, {0, 0, -9.81}, {-1, -1, -1}, {1, 1, 1}, 0.1 * kRadius);
    s.settings.local_damping = 0.7;
    s.settings.contact = validation::linear_model(1e4, 1e4, 0.5);
    s.balls.add(0, {0, 0, 0}, {}, {}, kRadius, kDensity);
    s.balls.add(1, {0, 0, 2 * kRadius}, {}, {}, kRadius, kDensity);
    s.balls.fix(0);
    s.initialize();
    s.relax(1e-6, 200000, 100);
    const double before = s.unbalanced_force_ratio();
    ExternalLoads l;
    l.reset(2);
    const std::size_t top = s.balls.id[0] == 1 ? 0 : 1;
    l.fz[top] = 0.5 * s.balls.mass[top] * 9.81;
    s.set_external_loads(l);
    const double after = s.unbalanced_force_ratio();
    std::printf("unbalanced ratio at rest %.3e, with a lift of half the weight %.3e\n", before, after);
    EXPECT_LT(before, 1e-6);
    EXPECT_NEAR(after, 0.5, 1e-3);  // the lift is half the contact force
}

TEST(ExternalLoads, CheckpointKeepsTheLoadsAndResumesBitwise) {
    const Vec3 g{0, 0, -9.81};
    DemSystem s = one_ball(1e-5, g, {0.3, 0, 0.5});
    ExternalLoads l = drag_loads(1, s.balls.mass[0] / 0.02, {0.0, 0.05, 0.1});
    l.fx[0] = 1e-6, l.tz[0] = 1e-10;
    s.set_external_loads(l);
    for (int k = 0; k < 100; ++k) s.step();
    const std::string path = (std::filesystem::temp_directory_path() / "topple_external_loads.ck").string();
    io::write_checkpoint(path, "", {}, "", s);
    io::Checkpoint c = io::read_checkpoint(path);
    DemSystem r = std::move(c.system);
    r.settings = s.settings;
    r.initialize(true);
    ASSERT_TRUE(r.external.active());
    EXPECT_EQ(r.external.beta[0], s.external.beta[0]);
    EXPECT_EQ(r.external.tz[0], s.external.tz[0]);
    for (int k = 0; k < 100; ++k) s.step(), r.step();
    EXPECT_EQ(r.balls.x[0], s.balls.x[0]);
    EXPECT_EQ(r.balls.z[0], s.balls.z[0]);
    EXPECT_EQ(r.balls.vz[0], s.balls.vz[0]);
    EXPECT_EQ(r.balls.wz[0], s.balls.wz[0]);
    EXPECT_EQ(r.energy_ledger.fluid_work, s.energy_ledger.fluid_work);
    std::filesystem::remove(path);
}
