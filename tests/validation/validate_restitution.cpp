// Validation: coefficient of restitution and contact duration of the linear spring-dashpot contact.
//
// Reference: the damped linear oscillator, as used for DEM by Schwager & Poeschel (2007), "Coefficient
// of restitution and linear-dashpot model revisited", Granular Matter 9:465-469 (and the waLBerla test
// CoefficientOfRestitutionLSD, which checks the same thing). For m_c x'' + c x' + k_n x = 0 with the
// contact ending when the overlap x returns to 0 (the dashpot may pull: dashpot_tension = true):
//   omega_0 = sqrt(k_n / m_c),   beta = c / (2 sqrt(m_c k_n)),
//   e   = exp(-pi beta / sqrt(1 - beta^2)),
//   t_c = pi / (omega_0 sqrt(1 - beta^2)).
// Dashpot::critical gives c = 2 beta sqrt(m_c k_n); Dashpot::gamma gives c = gamma m_c, so
// beta = gamma m_c / (2 sqrt(m_c k_n)).
// Ball-ball: m_c = m1 m2 / (m1 + m2) (= m/2 for equal balls); ball-wall: m_c = the ball's mass.
//
// Measured: e from the normal relative velocity after / before the impact; t_c from the times where
// the overlap (computed from the positions) changes sign, interpolated linearly between steps.
// Tolerance: 1% relative on both, with >= 500 steps per contact (here 1000).
// Note: with a dashpot the scheme is first order in dt for both e and t_c (the contact law sees the
// half-step velocity, and the pulling dashpot force stops at a step, not at the crossing). Measured
// worst errors, beta = 0.5: e 8.8e-3 / 4.4e-3 / 3.8e-4 and t_c 1.2e-3 / 6.1e-4 / 3.0e-4 at 500 /
// 1000 / 2000 steps per contact; without a dashpot t_c converges as dt^2 (1.6e-6 / 4.1e-7 / 1.0e-7).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;
using topple::validation::rel_err;

namespace {

constexpr double kRadius = 0.01;      // [m]
constexpr double kDensity = 2500.0;   // [kg/m3]
constexpr double kKn = 1e5;           // [N/m]
constexpr double kSpeed = 0.1;        // approach speed of each ball [m/s]
constexpr int kStepsPerContact = 1000;

struct Impact {
    double e = 0, duration = 0;
    bool ended = false;
};

struct Analytic {
    double beta, e, duration, mc;
};

Analytic analytic(Dashpot mode, double param, double mc) {
    const double omega0 = std::sqrt(kKn / mc);
    const double c = dashpot_coefficient(mode, param, mc, kKn);
    const double beta = c / (2.0 * std::sqrt(mc * kKn));
    // The formulas, written out (not taken from the engine): critical: beta = param; gamma: beta = gamma m_c / (2 sqrt(m_c k)).
    const double beta_direct = mode == Dashpot::critical ? param : param * mc / (2.0 * std::sqrt(mc * kKn));
    EXPECT_NEAR(beta, beta_direct, 1e-14);
    const double s = std::sqrt(1.0 - beta_direct * beta_direct);
    return {beta_direct, std::exp(-std::numbers::pi * beta_direct / s), std::numbers::pi / (omega0 * s), mc};
}

LinearModel dashpot_model(Dashpot mode, double param) {
    LinearModel m = validation::linear_model(kKn, kKn, 0.3);
    m.dashpot = mode;
    m.damping_normal = param;
    m.damping_shear = 0;
    m.dashpot_tension = true;
    return m;
}

/// Runs until the contact has ended and a few steps more. overlap(): from positions; normal_speed():
/// the relative velocity along the normal, > 0 when separating.
template <typename Overlap, typename Speed>
Impact run_impact(DemSystem& sys, Overlap overlap, Speed normal_speed) {
    Impact r;
    const double approach = normal_speed();
    double ov_prev = overlap(), t_prev = sys.time;
    double t_start = -1, t_end = -1;
    const long long max_steps = 20 * kStepsPerContact + 100000;
    for (long long s = 0; s < max_steps; ++s) {
        sys.step();
        const double ov = overlap();
        if (t_start < 0 && ov_prev <= 0 && ov > 0) t_start = validation::zero_crossing(t_prev, ov_prev, ov, sys.dt);
        if (t_start >= 0 && t_end < 0 && ov_prev > 0 && ov <= 0) {
            t_end = validation::zero_crossing(t_prev, ov_prev, ov, sys.dt);
            // A few more steps so the separated state is the one measured (no force acts after the end).
            for (int k = 0; k < 10; ++k) sys.step();
            r.ended = true;
            break;
        }
        ov_prev = ov, t_prev = sys.time;
    }
    r.duration = t_end - t_start;
    r.e = normal_speed() / -approach;
    return r;
}

double step_for(double duration) { return duration / kStepsPerContact; }

Impact sphere_sphere(Dashpot mode, double param, const Analytic& a) {
    DemSystem sys;
    const double gap = 0.05 * kRadius;
    sys.settings = validation::fixed_step_settings(step_for(a.duration), {0, 0, 0}, {-0.1, -0.1, -0.1}, {0.1, 0.1, 0.1},
                                                   0.1 * kRadius);
    sys.settings.contact = dashpot_model(mode, param);
    sys.balls.add(0, {-(kRadius + 0.5 * gap), 0, 0}, {kSpeed, 0, 0}, {0, 0, 0}, kRadius, kDensity);
    sys.balls.add(1, {kRadius + 0.5 * gap, 0, 0}, {-kSpeed, 0, 0}, {0, 0, 0}, kRadius, kDensity);
    sys.initialize();
    auto overlap = [&] {
        const Vec3 d = sys.balls.position(1) - sys.balls.position(0);
        return 2 * kRadius - norm(d);
    };
    auto speed = [&] { return sys.balls.vx[1] - sys.balls.vx[0]; };  // normal = +x from ball 0 to 1
    return run_impact(sys, overlap, speed);
}

Impact sphere_wall(Dashpot mode, double param, const Analytic& a) {
    DemSystem sys;
    const double gap = 0.05 * kRadius;
    sys.settings = validation::fixed_step_settings(step_for(a.duration), {0, 0, 0}, {-0.1, -0.1, -0.1}, {0.1, 0.1, 0.1},
                                                   0.1 * kRadius);
    sys.settings.contact = validation::linear_model(kKn, kKn, 0.3);
    sys.walls.push_back({"floor", {0, 0, 0}, {0, 0, 1}, {0, 0, 0}, dashpot_model(mode, param), {}, 0, {}, 0});
    sys.balls.add(0, {0, 0, kRadius + gap}, {0, 0, -kSpeed}, {0, 0, 0}, kRadius, kDensity);
    sys.initialize();
    auto overlap = [&] { return kRadius - sys.balls.z[0]; };
    auto speed = [&] { return sys.balls.vz[0]; };  // normal = +z from the wall to the ball
    return run_impact(sys, overlap, speed);
}

void check(const char* what, Dashpot mode, double param, const Analytic& a, const Impact& m) {
    ASSERT_TRUE(m.ended) << what << ": the contact did not end";
    const double err_e = rel_err(m.e, a.e), err_t = rel_err(m.duration, a.duration);
    std::printf("%-13s %-8s param %-8.4g beta %.4f: e = %.6f (analytic %.6f, rel err %.2e), t_c = %.6e s "
                "(analytic %.6e s, rel err %.2e)\n",
                what, mode == Dashpot::critical ? "critical" : "gamma", param, a.beta, m.e, a.e, err_e, m.duration,
                a.duration, err_t);
    EXPECT_LT(err_e, 0.01) << what << " restitution";
    EXPECT_LT(err_t, 0.01) << what << " contact duration";
}

const double kMass = validation::sphere_mass(kRadius, kDensity);

}  // namespace

class RestitutionCritical : public ::testing::TestWithParam<double> {};

TEST_P(RestitutionCritical, SphereSphere) {
    const double beta = GetParam();
    const Analytic a = analytic(Dashpot::critical, beta, 0.5 * kMass);
    check("sphere-sphere", Dashpot::critical, beta, a, sphere_sphere(Dashpot::critical, beta, a));
}

TEST_P(RestitutionCritical, SphereWall) {
    const double beta = GetParam();
    const Analytic a = analytic(Dashpot::critical, beta, kMass);
    check("sphere-wall", Dashpot::critical, beta, a, sphere_wall(Dashpot::critical, beta, a));
}

INSTANTIATE_TEST_SUITE_P(Beta, RestitutionCritical, ::testing::Values(0.05, 0.2, 0.5));

// Gamma mode: c = gamma m_c. gamma is chosen so that beta = 0.3 for the contact's own m_c; the two
// cases then use different gammas, which also checks that each uses the right m_c.
TEST(RestitutionGamma, SphereSphere) {
    const double mc = 0.5 * kMass;
    const double gamma = 0.3 * 2.0 * std::sqrt(kKn / mc);
    const Analytic a = analytic(Dashpot::gamma, gamma, mc);
    check("sphere-sphere", Dashpot::gamma, gamma, a, sphere_sphere(Dashpot::gamma, gamma, a));
}

TEST(RestitutionGamma, SphereWall) {
    const double mc = kMass;
    const double gamma = 0.3 * 2.0 * std::sqrt(kKn / mc);
    const Analytic a = analytic(Dashpot::gamma, gamma, mc);
    check("sphere-wall", Dashpot::gamma, gamma, a, sphere_wall(Dashpot::gamma, gamma, a));
}

// No dashpot: e = 1 and t_c = pi / omega_0 (the undamped limit).
TEST(RestitutionElastic, SphereSphereAndWall) {
    const Analytic pair = analytic(Dashpot::critical, 0.0, 0.5 * kMass);
    check("sphere-sphere", Dashpot::critical, 0.0, pair, sphere_sphere(Dashpot::critical, 0.0, pair));
    const Analytic wall = analytic(Dashpot::critical, 0.0, kMass);
    check("sphere-wall", Dashpot::critical, 0.0, wall, sphere_wall(Dashpot::critical, 0.0, wall));
}
