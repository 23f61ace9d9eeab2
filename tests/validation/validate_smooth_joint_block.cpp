// Validation: a block on a smooth joint, through the engine (PHYSICS.md 4; Mas Ivars et al. 2011, IJRMMS
// 48:219-244; PFC smoothjoint).
//
// Set-up. A fixed lower layer of balls (R = 2 mm, density 2500 kg/m3) on a square grid of pitch 2R at
// z = 0, and an upper block of n x n balls sitting in its pockets (centres at (2R i + R, 2R j + R, sqrt(2) R),
// each touching four lower balls). The upper balls are bonded to each other by install_bonds (strong
// bonds: the block is a rigid plate). A single horizontal joint plane (dip 0, spacing 0) at z = R/sqrt(2)
// separates the layers, so each upper ball has four joint contacts, each of area A = pi R^2 and normal
// +-z, and no parallel bond crosses it. The load is gravity: its direction makes an angle a with -z in the
// x-z plane (a "tilted table"), and its magnitude follows a smooth ramp g(t) = g_max (1 - cos(pi t/T))/2.
// A smooth ramp loads quasi-statically: the springs lag the load by O((1/(omega T))^2), not by the
// O(1/(omega T)) of a ramp that starts with a jump in rate; omega T > 500 in the bonded tests, where the
// load at failure is measured (> 87 in the unbonded ones, where only the state after the ramp matters).
//
// References (rigid block on a plane, Coulomb-Mohr joint):
//  - bonded joint: the block holds while m g sin a < 4 A c + m g cos a tan(phi_b) per ball, i.e. up to
//    g_c = 4 A c / (m (sin a - cos a tan phi_b)); in pure tension (g upward) up to g_t = 4 A sigma_c / m.
//  - unbonded joint: holds while tan a < tan phi_j, else slides with a_s = g (sin a - cos a tan phi_j).
//  - "no interlocking": on the smooth joint the block slides over the bumpy layer with that same a_s,
//    while with ordinary linear contacts (same friction) the pockets hold it.
// Joint values of the seed's Table 2: friction 26 deg, cohesion 15 kPa. With 2 mm balls the cohesive
// strength of a contact (A c = 0.19 N) is ~200 times a ball's weight at 1 g, so the bonded tests reach
// failure at g levels of ~10^3 g (as a centrifuge would at this scale); the unbonded tests run at 1 g.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <vector>

#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;
using topple::validation::rel_err;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kR = 2e-3;
constexpr double kRho = 2500.0;
const double kSqrt2 = std::sqrt(2.0);
const double kPhi = 26.0 * kPi / 180;  // joint friction angle (Table 2)
constexpr double kCohesion = 15e3;     // joint cohesion [Pa] (Table 2)
const double kArea = kPi * kR * kR;    // joint area per contact
constexpr long long kLowerIdBase = 0, kUpperIdBase = 100000;

struct BlockSpec {
    int n = 4;           // upper block: n x n balls
    int extra_x = 0;     // the lower layer extends this many more columns downslope (+x)
    bool joints = true;  // false: the layers meet by linear contacts (same friction)
    SmoothJointModel law;
    double bond_emod = 1e9;  // E-bar of the block's bonds [Pa]
    double linear_kn = 1e5;  // linear contacts [N/m]
    double dt = 5e-7;
    bool upper_rotates = true;  // false: inv_inertia = 0 for the upper balls (see the cohesive tests)
};

struct Block {
    DemSystem sys;
    std::vector<std::size_t> upper, lower;
    double m = 0;  // mass of one ball
};

SmoothJointModel joint_law(double kn, double ks, bool bonded, double tensile, double cohesion) {
    SmoothJointModel m;
    m.kn = kn, m.ks = ks;
    m.friction = std::tan(kPhi);
    m.bonded = bonded;
    m.tensile_strength = tensile;
    m.cohesion = cohesion;
    m.friction_angle_bonded = kPhi;
    return m;
}

Block make_block(const BlockSpec& spec) {
    Block b;
    DemSystem& s = b.sys;
    const int nlx = spec.n + 1 + spec.extra_x, nly = spec.n + 1;
    s.settings = validation::fixed_step_settings(spec.dt, {0, 0, 0}, {-0.01, -0.01, -0.01},
                                                 {2 * kR * nlx + 0.01, 2 * kR * nly + 0.01, 0.02}, 0.2 * kR);
    s.settings.contact = validation::linear_model(spec.linear_kn, spec.linear_kn, std::tan(kPhi));
    s.settings.bond.emod = spec.bond_emod;
    s.settings.bond.kratio = 2.5;
    const double h = kSqrt2 * kR;  // upper centres: touching the four lower balls below
    if (spec.joints) {
        JointSetModel js;
        js.planes.dip = 0, js.planes.dip_direction = 0, js.planes.spacing = 0, js.planes.offset = 0.5 * h;
        js.law = spec.law;
        s.settings.joints.push_back(js);
    }
    // Without joints, install_bonds would also bond the layers to each other: the block is installed 0.19 R
    // higher (gap 0.13 R > 0.1 R) and lowered onto the pockets afterwards.
    const double install_h = spec.joints ? h : 1.6 * kR;
    for (int i = 0; i < nlx; ++i)
        for (int j = 0; j < nly; ++j)
            s.balls.add(kLowerIdBase + i * nly + j, {2 * kR * i, 2 * kR * j, 0}, {}, {}, kR, kRho);
    for (int i = 0; i < spec.n; ++i)
        for (int j = 0; j < spec.n; ++j)
            s.balls.add(kUpperIdBase + i * spec.n + j, {2 * kR * i + kR, 2 * kR * j + kR, install_h}, {}, {}, kR, kRho);
    s.initialize();
    for (std::size_t k = 0; k < s.balls.size(); ++k) {
        if (s.balls.id[k] >= kUpperIdBase) {
            b.upper.push_back(k);
            if (!spec.upper_rotates) s.balls.inv_inertia[k] = 0;
        } else {
            b.lower.push_back(k);
            validation::fix_ball(s.balls, k);
        }
    }
    BondInstallation inst;
    inst.gap_ratio = 0.1;
    inst.tensile_strength = 1e12, inst.cohesion = 1e12;  // the block itself never breaks
    const std::size_t nb = s.install_bonds(inst);
    // Bonds: 2 n (n - 1) in the block, 2 nlx nly - nlx - nly in the (fixed) lower layer; none across.
    EXPECT_EQ(nb, static_cast<std::size_t>(2 * spec.n * (spec.n - 1) + 2 * nlx * nly - nlx - nly));
    if (!spec.joints) {
        for (std::size_t k : b.upper) s.balls.z[k] = h;
        s.rebuild_neighbors();
    } else {
        std::size_t active = 0;
        for (std::size_t k = 0; k < s.joints.size(); ++k) active += s.joints.active[k];
        EXPECT_EQ(active, static_cast<std::size_t>(4 * spec.n * spec.n));  // four per upper ball
    }
    b.m = s.balls.mass[b.upper[0]];
    EXPECT_LE(spec.dt, s.estimate_timestep());  // within the engine's own stability estimate (f_s = 0.8)
    return b;
}

/// Gravity of magnitude g at angle a from -z, tilted toward +x.
Vec3 tilted(double g, double a) { return {g * std::sin(a), 0, -g * std::cos(a)}; }

double smooth_ramp(double t, double T) { return t >= T ? 1.0 : 0.5 * (1 - std::cos(kPi * t / T)); }

struct BlockState {
    Vec3 u, v;  // mean displacement and velocity of the upper balls
};

BlockState block_state(const Block& b) {
    BlockState r;
    const Particles& p = b.sys.balls;
    for (std::size_t k : b.upper) {
        r.u += Vec3{p.x[k] - p.x0[k], p.y[k] - p.y0[k], p.z[k] - p.z0[k]};
        r.v += p.velocity(k);
    }
    const double n = static_cast<double>(b.upper.size());
    r.u = (1.0 / n) * r.u, r.v = (1.0 / n) * r.v;
    return r;
}

/// Kinetic energy of the free balls (EnergyReport's is not finite with fixed balls: see the skipped test).
double kinetic_of_free_balls(const Block& b) {
    const Particles& p = b.sys.balls;
    double e = 0;
    for (std::size_t k : b.upper) {
        e += 0.5 * p.mass[k] * dot(p.velocity(k), p.velocity(k));
        if (p.inv_inertia[k] > 0) e += 0.5 / p.inv_inertia[k] * dot(p.angular_velocity(k), p.angular_velocity(k));
    }
    return e;
}

/// The ledger's residual (PHYSICS.md 5) with the kinetic energy of the free balls, relative to the work of
/// gravity.
double balance(const Block& b) {
    const EnergyReport e = b.sys.energy();  // its kinetic terms are not finite with fixed balls; the others are
    const double stored = kinetic_of_free_balls(b) + e.strain + e.bond_strain + e.joint_strain;
    return (stored + e.slip + e.dashpot + e.local_damping + e.breakage -
            (b.sys.energy_ledger.initial + e.body_work + e.wall_work + e.dilation)) /
           e.body_work;
}

/// Least-squares slope of the block's mean x velocity over the samples.
struct SlopeFit {
    std::vector<double> t, v;
    void add(double time, double value) { t.push_back(time), v.push_back(value); }
    double slope() const { return validation::fit_slope(t, v); }
};

}  // namespace

// A bonded joint under a rising tilted load (a = 45 deg): the block holds, with the elastic shear
// displacement m g sin a/(4 k_s A) of its joints, until g reaches g_c = 4 A c/(m (sin a - cos a tan phi_b));
// then all 4 n^2 joint contacts break in shear in the same step (every upper ball carries the same load),
// each recorded as a crack of site joint with the joint normal, and the block slides with
// a_s = g (sin a - cos a tan phi_j).
// The upper balls do not rotate (inv_inertia = 0): the block's shear load acts at the ball centres, R/sqrt(2)
// above the joint, and with free rotation the overturning couple would redistribute the joint normal forces
// (front contacts more, rear ones less, by ~3 tan(a)/n); the first contact would then break below the
// rigid-block g_c. Without rotation every contact carries exactly m g/4 and the rigid-block load is exact.
// Tolerances:
//  - g at the break lies in [g_c, g_c + 2 increments] (the break is decided on the positions that the
//    previous step's load produced, and the check itself is once per step), up to the quasi-static lag
//    below (~1e-5).
//  - Holding: the block's displacement is the elastic one to 1e-3 for g > 0.1 g_c. The smooth ramp's
//    quasi-static lag is f''/(omega^2 f) <= 2/(omega t)^2 <= 2e-4 there, and the oscillation the ramp's
//    start leaves is (pi/(omega T))^2/2 of g_max, <= 1e-4 of g: <= 4e-4 together.
//  - Sliding: the ramp goes on; the block's velocity gain is the sum of g_k (sin a - cos a tan phi_j) dt
//    over the steps (leapfrog's trapezoid of a force that is exactly the friction limit), up to the lag
//    of the normal force, 2 (pi/(omega_n T))^2 mu cos a/(sin a - mu cos a) (lag + start-up oscillation).
TEST(SmoothJointBlock, BondedJointHoldsUntilCohesionAndFrictionThenSlides) {
    BlockSpec spec;
    spec.law = joint_law(1e10, 5e9, true, 1e12, kCohesion);
    spec.upper_rotates = false;
    Block b = make_block(spec);
    DemSystem& s = b.sys;
    const double a = 45.0 * kPi / 180, mu = std::tan(kPhi);
    const double gc = 4 * kArea * kCohesion / (b.m * (std::sin(a) - std::cos(a) * std::tan(kPhi)));
    const double T = 0.01, gmax = 1.25 * gc;
    const double ks_total = 4 * spec.law.ks * kArea;  // per ball
    const double omega_s = std::sqrt(ks_total / b.m), omega_n = std::sqrt(4 * spec.law.kn * kArea / b.m);
    double worst_elastic = 0, g_break = 0, g = 0, max_rate = 0;
    auto advance = [&] {
        const double next = gmax * smooth_ramp(s.time + s.dt, T);
        max_rate = std::max(max_rate, next - g);
        g = next;
        s.settings.gravity = tilted(g, a);
        s.step();
    };
    long long break_step = -1;
    while (s.time < T) {
        advance();
        if (!s.cracks.empty()) {
            break_step = s.step_index, g_break = g;
            break;
        }
        const double elastic = b.m * g * std::sin(a) / ks_total;
        if (g > 0.1 * gc) worst_elastic = std::max(worst_elastic, std::fabs(block_state(b).u.x - elastic) / elastic);
    }
    ASSERT_GT(break_step, 0) << "the block never broke loose";
    const double inc = max_rate / gc;
    std::printf(
        "bonded joint, a = 45 deg: g_c = %.6e m/s2 (%.0f g); broke at g = %.6e (rel err %.2e, one-step "
        "increment %.1e, omega_s T = %.0f) in step %lld; holding displacement elastic within %.2e (tolerance "
        "1e-3)\n",
        gc, gc / 9.81, g_break, (g_break - gc) / gc, inc, omega_s * T, break_step, worst_elastic);
    EXPECT_GE(g_break, gc * (1 - 1e-5));
    EXPECT_LE(g_break, gc * (1 + 2 * inc + 1e-5));
    EXPECT_LE(worst_elastic, 1e-3);
    // All the joint contacts broke, in shear, in this step (or the next, for round-off in the positions).
    advance();
    ASSERT_EQ(s.cracks.size(), static_cast<std::size_t>(4 * spec.n * spec.n));
    for (const Crack& c : s.cracks) {
        EXPECT_EQ(c.site, CrackSite::joint);
        EXPECT_EQ(c.mode, CrackMode::shear);
        EXPECT_LE(c.step - break_step, 1);
        EXPECT_NEAR(std::fabs(c.nz), 1.0, 1e-15);
        EXPECT_NEAR(c.z, 0.5 * kSqrt2 * kR, 1e-3 * kR);  // on the joint plane
        EXPECT_NEAR(c.radius, kR, 1e-15);
        EXPECT_GT(c.energy, 0);
        EXPECT_TRUE((c.id1 >= kUpperIdBase) != (c.id2 >= kUpperIdBase));  // across the joint
    }
    EXPECT_EQ(s.bonds.size(), static_cast<std::size_t>(2 * spec.n * (spec.n - 1) + 2 * 5 * 5 - 10));
    // Then it slides.
    const double factor = std::sin(a) - std::cos(a) * mu;
    const BlockState start = block_state(b);
    double predicted = 0, a_prev = g * factor;
    for (int k = 0; k < 400; ++k) {
        advance();
        predicted += 0.5 * s.dt * (a_prev + g * factor);
        a_prev = g * factor;
    }
    const BlockState end = block_state(b);
    const double measured = end.v.x - start.v.x;
    const double tol = 2 * std::pow(kPi / (omega_n * T), 2) * mu * std::cos(a) / factor;
    const double elastic = b.m * g_break * std::sin(a) / ks_total;
    std::printf(
        "  after the break: slid %.3e m (%.0f x the elastic displacement) in 400 steps, velocity gain %.6e m/s, "
        "analytic %.6e (rel err %.2e, tolerance %.1e)\n",
        end.u.x - start.u.x, (end.u.x - start.u.x) / elastic, measured, predicted, rel_err(measured, predicted), tol);
    EXPECT_LE(rel_err(measured, predicted), tol);
    EXPECT_GT(end.u.x - start.u.x, 10 * elastic);
    double booked = 0;
    for (const Crack& c : s.cracks) booked += c.energy;
    const EnergyReport e = s.energy();
    std::printf(
        "  energy: released %.4e J (ledger %.4e), slip %.4e J, body work %.4e J, residual/body work %.2e "
        "(tolerance 1e-4)\n",
        booked, e.breakage, e.slip, e.body_work, balance(b));
    // (Crack::energy of a joint that breaks in shear and goes on sliding is ~0: the engine books the drop of
    // its shear force from the cohesive to the friction level as that step's slip. Not asserted: see the
    // report.)
    EXPECT_NEAR(e.breakage, booked, 1e-12 * booked);
    // The ledger: slip by the trapezoid rule while the friction force grows by one increment (1e-4) a step
    // is off by ~1/2 increment of the slip work, about half the work of gravity here: ~3e-5.
    EXPECT_LE(std::fabs(balance(b)), 1e-4);
}

// A bonded joint pulled apart (gravity upward): it breaks in tension when m g/4 reaches sigma_c A, i.e. at
// g_t = 4 A sigma_c/m; the released energy of each contact is its normal strain energy 1/2 F_n^2/(k_n A),
// F_n = sigma_c A within the increment; afterwards the joint is open and the block moves off at g (no
// force). Same non-rotating block and tolerances as above. The ledger's residual: the joints release their
// strain at a step's end (ARCHITECTURE 4, release within a step), the lost half-kick h F v with v the
// block's quasi-static speed: ~1e-5 of the work of gravity here (tolerance 1e-4).
TEST(SmoothJointBlock, BondedJointBreaksInTension) {
    BlockSpec spec;
    const double sigma_c = 1e4;  // joint tensile strength [Pa]
    spec.law = joint_law(1e10, 5e9, true, sigma_c, kCohesion);
    spec.upper_rotates = false;
    Block b = make_block(spec);
    DemSystem& s = b.sys;
    const double gt = 4 * kArea * sigma_c / b.m;
    const double T = 0.01, gmax = 1.25 * gt;
    double g_break = 0, g_prev = 0, max_rate = 0;
    long long break_step = -1;
    while (s.time < T) {
        const double g = gmax * smooth_ramp(s.time + s.dt, T);
        max_rate = std::max(max_rate, g - g_prev);
        g_prev = g;
        s.settings.gravity = {0, 0, g};
        s.step();
        if (!s.cracks.empty()) {
            break_step = s.step_index, g_break = g;
            break;
        }
    }
    ASSERT_GT(break_step, 0);
    const double inc = max_rate / gt;
    std::printf(
        "bonded joint in tension: g_t = %.6e m/s2; broke at g = %.6e (rel err %.2e, one-step increment "
        "%.1e) in step %lld\n",
        gt, g_break, (g_break - gt) / gt, inc, break_step);
    EXPECT_GE(g_break, gt * (1 - 1e-5));
    EXPECT_LE(g_break, gt * (1 + 2 * inc + 1e-5));
    s.step();
    ASSERT_EQ(s.cracks.size(), static_cast<std::size_t>(4 * spec.n * spec.n));
    const double fn = sigma_c * kArea, e_min = 0.5 * fn * fn / (spec.law.kn * kArea);
    for (const Crack& c : s.cracks) {
        EXPECT_EQ(c.site, CrackSite::joint);
        EXPECT_EQ(c.mode, CrackMode::tension);
        EXPECT_NEAR(std::fabs(c.nz), 1.0, 1e-15);
        EXPECT_GE(c.energy, e_min * (1 - 1e-6));
        EXPECT_LE(c.energy, e_min * std::pow(1 + 2 * inc, 2) * (1 + 1e-6));
    }
    double booked = 0;
    for (const Crack& c : s.cracks) booked += c.energy;
    EXPECT_NEAR(s.energy_ledger.breakage, booked, 1e-12 * booked);
    // Free flight: the open joint carries nothing.
    s.settings.gravity = {0, 0, g_break};
    SlopeFit fit;
    for (int k = 0; k < 200; ++k) {
        s.step();
        fit.add(s.time, block_state(b).v.z);
    }
    std::printf("  after the break: vertical acceleration %.6e m/s2 (g = %.6e, rel err %.1e), joint strain %.1e J\n",
                fit.slope(), g_break, rel_err(fit.slope(), g_break), s.energy().joint_strain);
    EXPECT_LE(rel_err(fit.slope(), g_break), 1e-9);
    EXPECT_EQ(s.energy().joint_strain, 0.0);
    std::printf("  energy: released %.4e J, body work %.4e J, residual/body work %.2e (tolerance 1e-4)\n", booked,
                s.energy().body_work, balance(b));
    EXPECT_LE(std::fabs(balance(b)), 1e-4);
}

namespace {

struct SlideResult {
    double accel = 0;     // fitted acceleration along x after the ramp [m/s2]
    double elastic = 0;   // elastic shear displacement of the joints under the final load, m g sin a/(4 k_s A) [m]
    double max_disp = 0;  // largest |mean x displacement| [m]
    double final_disp = 0;
    double slip = 0, body_work = 0, balance = 0;  // energies [J]; balance = residual / body work
    std::size_t cracks = 0;
};

/// Unbonded joint (or linear contacts), free rotation, soft springs, 1 g tilted by a, ramped over T_ramp,
/// then held until T_end; the acceleration is fitted over [T_ramp + 0.005 s, T_end].
SlideResult slide(double a_deg, bool joints, double T_ramp, double T_end, int extra_x) {
    BlockSpec spec;
    spec.joints = joints;
    spec.law = joint_law(1e9, 5e8, false, 0, 0);
    spec.bond_emod = 1e8;
    spec.dt = 2e-6;  // half the engine's estimate (3.8e-6); omega dt = 0.05 for the joints' normal mode
    spec.extra_x = extra_x;
    Block b = make_block(spec);
    DemSystem& s = b.sys;
    const double a = a_deg * kPi / 180, g = 9.81;
    SlopeFit fit;
    SlideResult r;
    while (s.time < T_end) {
        s.settings.gravity = tilted(g * smooth_ramp(s.time + s.dt, T_ramp), a);
        s.step();
        const BlockState st = block_state(b);
        r.max_disp = std::max(r.max_disp, std::fabs(st.u.x));
        r.final_disp = st.u.x;
        if (s.time > T_ramp + 0.005 && s.step_index % 10 == 0) fit.add(s.time, st.v.x);
    }
    r.accel = fit.slope();
    r.elastic = b.m * g * std::sin(a) / (4 * spec.law.ks * kArea);
    r.cracks = s.cracks.size();
    const EnergyReport e = s.energy();  // its kinetic terms are not finite with fixed balls; the others are
    r.slip = e.slip, r.body_work = e.body_work;
    r.balance = balance(b);
    return r;
}

}  // namespace

// Unbonded joint, friction angle 26 deg, at 1 g tilted 2 deg either side of it (free rotation).
//  - Below: the block holds: its displacement stays within twice the joints' elastic shear displacement
//    m g sin a/(4 k_s A) = 1.3e-8 m (twice: the most any load history rising to the final load can
//    overshoot an elastic system; a slip of any size would exceed it).
//  - Above: it slides with a_s = g (sin a - cos a tan phi) = 0.38 m/s2 (4% of g sin a: a 1e-4 error in the
//    friction force is 1.2e-3 in a_s). The block travels 0.2 R in the window, no joint contact is handed
//    over. The least-squares slope over omega T_w ~ 1000 rad rejects the joints' normal oscillation
//    (excited by the ramp and by the onset of slip) to second order, 6 A_v/(omega T_w^2) with A_v <
//    mu g cos a/omega: < 1e-4 of a_s even for an oscillation of the full normal load. Tolerance 1e-3:
//    the smallest extra resistance it admits is 1e-4 of the friction force. The ledger (PHYSICS.md 5
//    asks < 1%) closes to 1e-4 of the work of gravity (slip by the trapezoid rule, leapfrog's bounded
//    oscillation of the tiny elastic energy).
TEST(SmoothJointBlock, UnbondedJointHoldsBelowFrictionAngle) {
    const SlideResult r = slide(24.0, true, 0.005, 0.05, 0);
    std::printf(
        "unbonded joint, a = 24 deg (phi_j = 26): max |u_x| = %.3e m, elastic %.3e m (tolerance 2x); slip "
        "energy %.3e J\n",
        r.max_disp, r.elastic, r.slip);
    EXPECT_LE(r.max_disp, 2 * r.elastic);
    EXPECT_EQ(r.cracks, 0u);
}

TEST(SmoothJointBlock, UnbondedJointSlidesAboveFrictionAngle) {
    const SlideResult r = slide(28.0, true, 0.005, 0.05, 0);
    const double as = 9.81 * (std::sin(28.0 * kPi / 180) - std::cos(28.0 * kPi / 180) * std::tan(kPhi));
    std::printf(
        "unbonded joint, a = 28 deg: slid %.3e m, acceleration %.6e m/s2, analytic %.6e (rel err %.2e, "
        "tolerance 1e-3); energy residual/body work %.2e (tolerance 1e-4)\n",
        r.final_disp, r.accel, as, rel_err(r.accel, as), r.balance);
    EXPECT_LE(rel_err(r.accel, as), 1e-3);
    EXPECT_GT(r.final_disp, 1000 * r.elastic);
    EXPECT_LE(std::fabs(r.balance), 1e-4);
}

// No interlocking: at a = 45 deg the block slides 1.07 cm (2.7 ball pitches) across the bumpy lower layer;
// on the smooth joint its acceleration is the flat-plane a_s = g (sin a - cos a tan phi_j) = 3.55 m/s2.
// At each handover (a row of trailing joint contacts leaves the table at a neighbour rebuild, still
// loaded; the new ones start unloaded when their balls first touch) the block drops by its joints'
// compression (~1e-8 m) and its normal force oscillates between 0 and 2 m g cos a; the friction force
// mu F_n then oscillates about mu m g cos a, and the least-squares slope over omega T_w ~ 1700 rad rejects
// it to 6 A_v/(omega T_w^2) < 1e-5 of a_s. Tolerance 1e-3, as above: the bumps add no resistance, where
// interlocking is an O(1) effect. The ledger closes to 1e-4 of the work of gravity; what it misses is the
// strain energy of the joint rows that leave the table loaded (~1e-5 of it here: see the report).
// With linear contacts instead of the joint (same friction), the upper balls sit in the pockets of the lower
// layer and must climb 35 deg slopes to move: at 45 < 35 + 26 deg the block stays put.
TEST(SmoothJointBlock, NoInterlockingAcrossBumpyJoint) {
    const double a = 45.0 * kPi / 180;
    const double as = 9.81 * (std::sin(a) - std::cos(a) * std::tan(kPhi));
    const double T_end = 0.08;
    const SlideResult joint = slide(45.0, true, 0.005, T_end, 5);
    // The comparison needs less time: in 0.03 s the flat-plane block travels 1.3 mm.
    const double T_linear = 0.03, travel = 0.5 * as * std::pow(T_linear - 0.0025, 2);
    const SlideResult linear = slide(45.0, false, 0.005, T_linear, 0);
    std::printf(
        "a = 45 deg, smooth joint: slid %.4e m (%.2f pitches), acceleration %.6e m/s2, analytic %.6e (rel err "
        "%.2e, tolerance 1e-3); energy residual/body work %.2e (slip %.3e J, body work %.3e J)\n",
        joint.final_disp, joint.final_disp / (2 * kR), joint.accel, as, rel_err(joint.accel, as), joint.balance,
        joint.slip, joint.body_work);
    std::printf("a = 45 deg, linear contacts: max |u_x| over %.2f s = %.3e m (%.2e of the flat-plane travel)\n",
                T_linear, linear.max_disp, linear.max_disp / travel);
    EXPECT_GT(joint.final_disp, 2 * 2 * kR);  // over at least two bumps
    EXPECT_LE(rel_err(joint.accel, as), 1e-3);
    EXPECT_LE(std::fabs(joint.balance), 1e-4);
    EXPECT_LE(linear.max_disp, 1e-3 * travel);
    EXPECT_EQ(linear.cracks, 0u);
}

// EnergyReport with fixed balls. A fixed ball (inv_mass = inv_inertia = 0, as the lower layer here) must
// not make the report non-finite.
TEST(SmoothJointBlock, EnergyReportFiniteWithFixedBalls) {
    // Regression: energy() once took 1.0 / inv_inertia for a fixed ball (+inf) and 0.5 * inf * 0 = NaN.
    BlockSpec spec;
    spec.law = joint_law(1e9, 5e8, false, 0, 0);
    spec.bond_emod = 1e8;
    spec.dt = 1e-6;
    Block b = make_block(spec);
    b.sys.settings.gravity = {0, 0, -9.81};
    for (int k = 0; k < 10; ++k) b.sys.step();
    const EnergyReport e = b.sys.energy();
    EXPECT_TRUE(std::isfinite(e.kinetic_rotation));
    EXPECT_TRUE(std::isfinite(e.residual));
}
