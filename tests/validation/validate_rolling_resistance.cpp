// Validation: rolling resistance (PFC rrlinear, dem/models/linear.h) against rigid-body mechanics.
//
// Reference: Newton-Euler equations of a solid sphere (I = 2/5 m R^2) rolling without slipping on a plane
// under a resisting moment of constant magnitude M_r = mu_r R_eff F_n (the model's limit, reached once the
// rolling spring is loaded; Ai, Chen, Rotter & Ooi 2011, Powder Technol. 206:269, section 2, "type C"
// models; Iwashita & Oda 1998). With the contact point at distance l = R - delta/2 from the centre, the
// rolling constraint v = l omega and the plane's friction force F:
//   m a = m g sin(theta) - F,   I a / l = l F - M_r   =>
//   a = g (sin(theta) - mu_r (R_eff / l) cos(theta)) / (1 + I / (m l^2)),
// which for l = R_eff = R is (5/7) g (sin(theta) - mu_r cos(theta)). Hence:
//   - on a level plane a ball rolling at v0 decelerates at (5/7) mu_r g and stops after v0^2 / (2 |a|);
//   - on an incline a ball at rest stays at rest while tan(theta) <= mu_r R_eff / l (the moment the plane's
//     friction exerts about the centre, l F = l m g sin(theta) (at rest), is then within the limit) and
//     rolls with the acceleration above when the slope is steeper.
// Tolerances: 1% on accelerations; the lever arm differs from R by overlap/2 ~ 5e-6 R here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;
using topple::validation::rel_err;

namespace {

constexpr double kRadius = 0.01;
constexpr double kDensity = 2500.0;
constexpr double kG = 9.81;
constexpr double kKn = 1e6, kKs = 1e6;
constexpr double kDt = 2e-6;
constexpr double kMu = 0.5;  // sliding friction, high enough that the ball never slips

long long steps_of(double t) { return static_cast<long long>(std::llround(t / kDt)); }

/// Spin of a ball rolling at speed v on a level plane: v / l, l = R - delta/2 at the static overlap.
double rolling_spin(double v) {
    const double overlap = validation::sphere_mass(kRadius, kDensity) * kG / kKn;
    return v / (kRadius - 0.5 * overlap);
}

/// A ball on a wall through the origin with normal n, rolling resistance mu_r on the wall contact.
DemSystem ball_on_wall(Vec3 n, Vec3 gravity, double mu_r, Vec3 v0 = {}, Vec3 w0 = {}) {
    DemSystem sys;
    sys.settings = validation::fixed_step_settings(kDt, gravity, {-2, -2, -2}, {2, 2, 2}, 0.1 * kRadius);
    sys.settings.contact = validation::linear_model(kKn, kKs, kMu);
    LinearModel wall = validation::linear_model(kKn, kKs, kMu);
    wall.dashpot = Dashpot::critical;  // settles the normal bounce; no work in steady rolling
    wall.damping_normal = 0.3;
    wall.damping_shear = 0.3;
    wall.rolling_friction = mu_r;
    sys.walls.push_back({"plane", {0, 0, 0}, n, {0, 0, 0}, wall, {}, 0, {}, 0});
    // Start at the static overlap m g / kn, so that the normal spring does not ring.
    const double overlap = validation::sphere_mass(kRadius, kDensity) * norm(gravity) / kKn;
    sys.balls.add(0, (kRadius - overlap) * n, v0, w0, kRadius, kDensity);
    sys.initialize();
    return sys;
}

/// The acceleration of rolling under the resisting moment (header), with the engine's lever arm l.
double rolling_accel(double theta, double mu_r, double overlap) {
    const double l = kRadius - 0.5 * overlap;
    const double i_over_ml2 = 0.4 * kRadius * kRadius / (l * l);
    return kG * (std::sin(theta) - mu_r * (kRadius / l) * std::cos(theta)) / (1.0 + i_over_ml2);
}

}  // namespace

// A ball launched rolling on a level plane decelerates at (5/7) mu_r g and stops where the analysis says.
TEST(RollingResistance, BallRollingOnAPlaneDeceleratesAndStops) {
    const double mu_r = 0.1, v0 = 0.2;
    const Vec3 n{0, 0, 1};
    DemSystem sys = ball_on_wall(n, {0, 0, -kG}, mu_r, {v0, 0, 0}, {0, rolling_spin(v0), 0});
    const double a = rolling_accel(0.0, mu_r, validation::sphere_mass(kRadius, kDensity) * kG / kKn);  // < 0
    const double t_stop = v0 / -a, x_stop = v0 * v0 / (2.0 * -a);
    std::vector<double> t, v;
    double stop_time = -1;
    const double x_start = sys.balls.x[0];
    const double e0 = sys.energy().kinetic_translation + sys.energy().kinetic_rotation;
    for (long long k = 1; k <= steps_of(1.3 * t_stop); ++k) {
        sys.step();
        const double vx = sys.balls.vx[0];
        // the fit window: after the spring has loaded, before the stop
        if (sys.time > 0.1 * t_stop && sys.time < 0.9 * t_stop && k % 50 == 0) t.push_back(sys.time), v.push_back(vx);
        if (stop_time < 0 && vx <= 0) stop_time = sys.time;
    }
    const double accel = validation::fit_slope(t, v);
    const double distance = sys.balls.x[0] - x_start;
    const EnergyReport e = sys.energy();
    std::printf("level plane, mu_r %.2f, v0 %.2f m/s: a = %.6f m/s2 (analytic %.6f, rel err %.2e); stopped at "
                "t = %.5f s (analytic %.5f), after %.6f m (analytic %.6f, rel err %.2e); speed at the end "
                "%.2e m/s; rolling dissipation %.6e J of %.6e J kinetic, residual %.2e of it\n",
                mu_r, v0, accel, a, rel_err(accel, a), stop_time, t_stop, distance, x_stop,
                rel_err(distance, x_stop), sys.balls.vx[0], e.rolling, e0, std::fabs(e.residual) / e0);
    EXPECT_LT(rel_err(accel, a), 0.01);
    EXPECT_LT(rel_err(stop_time, t_stop), 0.01);
    EXPECT_LT(rel_err(distance, x_stop), 0.01);
    // Stopped: what is left is the rocking of the unloaded rolling spring, ~1e-4 of v0 (kr = ks R^2).
    EXPECT_LT(std::fabs(sys.balls.vx[0]), 1e-3 * v0);
    // The ledger (PHYSICS.md 5): the kinetic energy went into the rolling limit, and it closes.
    EXPECT_LT(rel_err(e.rolling, e0), 0.02);
    EXPECT_LT(std::fabs(e.residual), 1e-3 * e0);
}

// The same launch without rolling resistance: the ball rolls on at constant speed (today's law).
TEST(RollingResistance, WithoutItTheBallRollsOn) {
    const double v0 = 0.2;
    DemSystem sys = ball_on_wall({0, 0, 1}, {0, 0, -kG}, 0.0, {v0, 0, 0}, {0, rolling_spin(v0), 0});
    for (long long k = 0; k < steps_of(0.1); ++k) sys.step();
    std::printf("mu_r = 0: speed after 0.1 s %.9f m/s (launched at %.2f), rolling dissipation %.3g J\n",
                sys.balls.vx[0], v0, sys.energy().rolling);
    EXPECT_NEAR(sys.balls.vx[0], v0, 1e-6 * v0);
    EXPECT_EQ(sys.energy().rolling, 0.0);
}

namespace {

/// Settles a ball on a plane tilted by theta about y under gravity along -n, turns gravity to -z over
/// 0.02 s (so the springs load quasi-statically, as validate_incline.cpp does), waits, then returns the
/// downslope velocity over a 0.1 s window.
struct InclineRun {
    double accel = 0;        ///< least-squares slope of v.s [m/s2]
    double travel = 0;       ///< downslope displacement over the window [m]
    double final_speed = 0;  ///< v.s at the end [m/s]
};

InclineRun run_incline(double theta, double mu_r) {
    const Vec3 n{std::sin(theta), 0, std::cos(theta)};
    const Vec3 s{std::cos(theta), 0, -std::sin(theta)};
    DemSystem sys = ball_on_wall(n, -kG * n, mu_r);
    for (long long k = 0; k < steps_of(0.01); ++k) sys.step();
    const long long ramp = steps_of(0.02);
    for (long long k = 1; k <= ramp; ++k) {
        const double psi = theta * 0.5 * (1.0 - std::cos(std::numbers::pi * static_cast<double>(k) / ramp));
        sys.settings.gravity = kG * (-std::cos(psi) * n + std::sin(psi) * s);
        sys.step();
    }
    sys.settings.gravity = {0, 0, -kG};
    for (long long k = 0; k < steps_of(0.005); ++k) sys.step();
    InclineRun r;
    std::vector<double> t, v;
    const Vec3 x0 = sys.balls.position(0);
    for (long long k = 0; k <= steps_of(0.1); ++k) {
        if (k > 0) sys.step();
        if (k % 10 == 0) t.push_back(sys.time), v.push_back(dot(sys.balls.velocity(0), s));
    }
    r.accel = validation::fit_slope(t, v);
    r.travel = dot(sys.balls.position(0) - x0, s);
    r.final_speed = v.back();
    return r;
}

double deg(double rad) { return rad * 180.0 / std::numbers::pi; }

}  // namespace

// Below the critical angle atan(mu_r R/l) the ball stays where it is; above it, it rolls with the
// acceleration of the analysis.
TEST(RollingResistance, InclineHoldsBelowTheCriticalAngleAndRollsAbove) {
    const double mu_r = 0.1;
    const double critical = std::atan(mu_r);  // R_eff / l = 1 + 5e-6
    const double below = std::atan(0.9 * mu_r), above = std::atan(1.5 * mu_r);

    const InclineRun held = run_incline(below, mu_r);
    std::printf("incline %.3f deg (critical %.3f deg, mu_r %.2f): travel over 0.1 s %.3e m, speed %.3e m/s\n",
                deg(below), deg(critical), mu_r, held.travel, held.final_speed);
    EXPECT_LT(std::fabs(held.travel), 1e-6);  // a thousandth of a millimetre: the springs' elastic creep at most
    EXPECT_LT(std::fabs(held.final_speed), 1e-4);

    const InclineRun rolled = run_incline(above, mu_r);
    const double overlap = validation::sphere_mass(kRadius, kDensity) * kG * std::cos(above) / kKn;
    const double a = rolling_accel(above, mu_r, overlap);
    std::printf("incline %.3f deg: a = %.6f m/s2 (analytic g(sin - mu_r cos)/(1 + I/ml^2) = %.6f, rel err %.2e); "
                "without rolling resistance it would be %.6f\n",
                deg(above), rolled.accel, a, rel_err(rolled.accel, a), rolling_accel(above, 0.0, overlap));
    EXPECT_LT(rel_err(rolled.accel, a), 0.01);
}

// Ball-ball rows in the vectorized contact pass: two touching balls, one fixed, the other spun about an
// axis normal to the contact. After one step the rolling moment is -kr w dt on the free ball, +kr w dt on
// the fixed one (hand-computed from linear.h), with kr = ks R_eff^2, R_eff = R1 R2 / (R1 + R2).
TEST(RollingResistance, BallPairMomentsAreEqualAndOpposite) {
    DemSystem sys;
    sys.settings = validation::fixed_step_settings(kDt, {0, 0, 0}, {-1, -1, -1}, {1, 1, 1}, 0.1 * kRadius);
    sys.settings.contact = validation::linear_model(kKn, kKs, kMu);
    sys.settings.contact.rolling_friction = 0.5;
    const double r1 = kRadius, r2 = 0.5 * kRadius, overlap = 1e-5;
    const double w = 2.0;  // rad/s about y, normal to the contact (along x)
    sys.balls.add(0, {0, 0, 0}, {}, {}, r1, kDensity);
    sys.balls.add(1, {r1 + r2 - overlap, 0, 0}, {}, {0, w, 0}, r2, kDensity);
    sys.balls.fix(0);
    sys.initialize();
    sys.step();
    const std::size_t a = validation::index_of(sys.balls, 0), b = validation::index_of(sys.balls, 1);
    const double kr = kKs * std::pow(r1 * r2 / (r1 + r2), 2);
    // Ball 1's spin after the first half kick is still w (no moment at step 0). The shear spring's lever-arm
    // moments are about y too: the rolling part is the difference from the same pair without rolling
    // resistance, whose shear force is the same.
    DemSystem ref;
    ref.settings = sys.settings;
    ref.settings.contact.rolling_friction = 0;
    ref.balls.add(0, {0, 0, 0}, {}, {}, r1, kDensity);
    ref.balls.add(1, {r1 + r2 - overlap, 0, 0}, {}, {0, w, 0}, r2, kDensity);
    ref.balls.fix(0);
    ref.initialize();
    ref.step();
    const double moment_b = sys.balls.ty[b] - ref.balls.ty[validation::index_of(ref.balls, 1)];
    const double moment_a = sys.balls.ty[a] - ref.balls.ty[validation::index_of(ref.balls, 0)];
    std::printf("ball pair: rolling moment on the spun ball %.6e N m, on the fixed ball %.6e (hand: -kr w dt = "
                "%.6e)\n",
                moment_b, moment_a, -kr * w * kDt);
    EXPECT_NEAR(moment_b, -kr * w * kDt, 1e-9 * kr * w * kDt);
    EXPECT_NEAR(moment_a, kr * w * kDt, 1e-9 * kr * w * kDt);
}
