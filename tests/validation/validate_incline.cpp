// Validation: a solid sphere on an inclined plane, rolling or sliding (Coulomb friction).
//
// Reference: classical rigid-body mechanics (e.g. Goldstein; any textbook "sphere on an incline"). A
// solid sphere (I = 2/5 m R^2) on a plane of slope theta with friction coefficient mu:
//   - rolls without slipping when tan(theta) <= (7/2) mu, with a = (5/7) g sin(theta), alpha = a / R;
//   - slides otherwise, with a = g (sin(theta) - mu cos(theta)) and angular acceleration
//     alpha = (5 mu g cos(theta)) / (2 R); the contact point then slips with acceleration
//     a - alpha R = g cos(theta) (tan(theta) - 3.5 mu).
//
// Set-up: the plane is a wall through the origin whose normal is tilted by theta about y,
// n = (sin(theta), 0, cos(theta)); the downslope direction is s = (cos(theta), 0, -sin(theta)) and
// the final gravity is vertical, (0, 0, -9.81). The ball first settles on the plane under gravity
// along -n (small normal and shear dashpots, beta = 0.3), then the gravity direction is turned
// smoothly from -n to -z (so the shear spring loads quasi-statically and a case just below the
// rolling limit does not slip from an overshoot), then a and alpha are measured by least-squares fits
// of v.s and omega_y against time over a window. Dashpots do no work in steady rolling (the contact
// point does not move) and the shear dashpot is off while sliding, so they do not bias the result.
// The lever arm of the engine is l = R - overlap/2; overlap/R ~ 1e-5 here, far below the tolerance.
// Tolerance: 1% relative on a (and alpha when sliding).
#include <gtest/gtest.h>

#include <algorithm>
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
constexpr double kSettle = 0.01, kRamp = 0.02, kWait = 0.005, kWindow = 0.1;  // [s]

struct Measured {
    double accel = 0;        ///< along the slope [m/s2]
    double alpha = 0;        ///< angular acceleration about n x s = +y [rad/s2]
    double slip_accel = 0;   ///< of the contact point along the slope [m/s2]
    double max_slip = 0;     ///< largest |slip velocity| over the window [m/s]
    double final_speed = 0;  ///< v.s at the end [m/s]
};

Measured run_incline(double theta, double mu) {
    const Vec3 n{std::sin(theta), 0, std::cos(theta)};
    const Vec3 s{std::cos(theta), 0, -std::sin(theta)};
    DemSystem sys;
    sys.settings = validation::fixed_step_settings(kDt, -kG * n, {-1, -1, -1}, {1, 1, 1}, 0.1 * kRadius);
    sys.settings.contact = validation::linear_model(kKn, kKs, mu);
    LinearModel wall = validation::linear_model(kKn, kKs, mu);
    wall.dashpot = Dashpot::critical;
    wall.damping_normal = 0.3;
    wall.damping_shear = 0.3;
    sys.walls.push_back({"incline", {0, 0, 0}, n, {0, 0, 0}, wall, {}, 0, {}, 0});
    sys.balls.add(0, kRadius * n, {0, 0, 0}, {0, 0, 0}, kRadius, kDensity);
    sys.initialize();

    const auto steps = [](double t) { return static_cast<long long>(std::llround(t / kDt)); };
    for (long long k = 0; k < steps(kSettle); ++k) sys.step();
    // Turn gravity from -n to -z: g(psi) = g (-cos(psi) n + sin(psi) s), psi from 0 to theta.
    const long long ramp = steps(kRamp);
    for (long long k = 1; k <= ramp; ++k) {
        const double psi = theta * 0.5 * (1.0 - std::cos(std::numbers::pi * static_cast<double>(k) / ramp));
        sys.settings.gravity = kG * (-std::cos(psi) * n + std::sin(psi) * s);
        sys.step();
    }
    sys.settings.gravity = {0, 0, -kG};
    for (long long k = 0; k < steps(kWait); ++k) sys.step();

    std::vector<double> t, v, w, slip;
    Measured m;
    const long long window = steps(kWindow);
    for (long long k = 0; k <= window; ++k) {
        if (k > 0) sys.step();
        if (k % 10 != 0) continue;
        const Vec3 vel = sys.balls.velocity(0), omega = sys.balls.angular_velocity(0);
        const double overlap = kRadius - dot(sys.balls.position(0), n);
        const double l = kRadius - 0.5 * overlap;
        const Vec3 vc = vel - l * cross(omega, n);  // contact-point velocity, the wall at rest
        t.push_back(sys.time);
        v.push_back(dot(vel, s));
        w.push_back(omega.y);
        slip.push_back(dot(vc, s));
        m.max_slip = std::max(m.max_slip, norm(vc - dot(vc, n) * n));
    }
    m.accel = validation::fit_slope(t, v);
    m.alpha = validation::fit_slope(t, w);
    m.slip_accel = validation::fit_slope(t, slip);
    m.final_speed = v.back();
    return m;
}

double rolling_accel(double theta) { return 5.0 / 7.0 * kG * std::sin(theta); }
double sliding_accel(double theta, double mu) { return kG * (std::sin(theta) - mu * std::cos(theta)); }
double sliding_alpha(double theta, double mu) { return 5.0 * mu * kG * std::cos(theta) / (2.0 * kRadius); }
double deg(double rad) { return rad * 180.0 / std::numbers::pi; }

}  // namespace

TEST(Incline, RollsWithoutSlipping) {
    const double mu = 0.2, theta = 20.0 * std::numbers::pi / 180.0;  // tan = 0.364 < 3.5 mu = 0.7
    const Measured m = run_incline(theta, mu);
    const double a = rolling_accel(theta);
    std::printf("rolling, theta %.2f deg, mu %.2f: a = %.6f m/s2 (analytic 5/7 g sin = %.6f, rel err %.2e); "
                "alpha R = %.6f (rel err %.2e); max slip speed %.2e m/s at speed %.3f m/s\n",
                deg(theta), mu, m.accel, a, rel_err(m.accel, a), m.alpha * kRadius, rel_err(m.alpha * kRadius, a),
                m.max_slip, m.final_speed);
    EXPECT_LT(rel_err(m.accel, a), 0.01);
    EXPECT_LT(rel_err(m.alpha * kRadius, a), 0.01);
    EXPECT_LT(m.max_slip, 1e-4 * m.final_speed);
}

TEST(Incline, Slides) {
    const double mu = 0.2, theta = 45.0 * std::numbers::pi / 180.0;  // tan = 1 > 0.7
    const Measured m = run_incline(theta, mu);
    const double a = sliding_accel(theta, mu), alpha = sliding_alpha(theta, mu);
    std::printf("sliding, theta %.2f deg, mu %.2f: a = %.6f m/s2 (analytic g(sin - mu cos) = %.6f, rel err %.2e); "
                "alpha = %.4f rad/s2 (analytic 5 mu g cos/(2R) = %.4f, rel err %.2e)\n",
                deg(theta), mu, m.accel, a, rel_err(m.accel, a), m.alpha, alpha, rel_err(m.alpha, alpha));
    EXPECT_LT(rel_err(m.accel, a), 0.01);
    EXPECT_LT(rel_err(m.alpha, alpha), 0.01);
}

// The rolling/sliding transition at tan(theta) = 3.5 mu: 2% below it the ball rolls (slip speed ~0),
// 2% above it the contact point slips with acceleration g cos(theta) (tan(theta) - 3.5 mu).
TEST(Incline, TransitionAtTanThetaEqualsThreeAndAHalfMu) {
    const double mu = 0.2;
    const double below = std::atan(0.98 * 3.5 * mu), above = std::atan(1.02 * 3.5 * mu);

    const Measured r = run_incline(below, mu);
    const double a_roll = rolling_accel(below);
    std::printf("just below (theta %.3f deg, tan/3.5mu = 0.98): a = %.6f (rolling %.6f, rel err %.2e), max slip "
                "speed %.2e m/s at speed %.3f m/s\n",
                deg(below), r.accel, a_roll, rel_err(r.accel, a_roll), r.max_slip, r.final_speed);
    EXPECT_LT(rel_err(r.accel, a_roll), 0.01);
    EXPECT_LT(r.max_slip, 1e-4 * r.final_speed);

    const Measured sl = run_incline(above, mu);
    const double a_slide = sliding_accel(above, mu);
    const double slip_accel = kG * std::cos(above) * (std::tan(above) - 3.5 * mu);
    std::printf("just above (theta %.3f deg, tan/3.5mu = 1.02): a = %.6f (sliding %.6f, rel err %.2e), slip "
                "acceleration %.6f (analytic %.6f, rel err %.2e), slip speed at the end %.2e m/s\n",
                deg(above), sl.accel, a_slide, rel_err(sl.accel, a_slide), sl.slip_accel, slip_accel,
                rel_err(sl.slip_accel, slip_accel), sl.max_slip);
    EXPECT_LT(rel_err(sl.accel, a_slide), 0.01);
    EXPECT_LT(rel_err(sl.slip_accel, slip_accel), 0.05);
    EXPECT_GT(sl.max_slip, 100 * r.max_slip);
}
