// Validation: parallel bonds through the engine (PHYSICS.md 3 and 5; Potyondy & Cundall 2004, IJRMMS
// 41:1329-1364; PFC 5/6 linearpbond). Two balls of radius R = 2 mm, density 2500 kg/m3, are bonded by
// DemSystem::install_bonds and then loaded through DemSystem::step(): no gravity, no local damping, a
// fixed timestep. The balls start a small gap g0 = 0.05 R apart (within the installation gap 0.1 R), so
// the pair gets one bond while the linear part of the contact stays inactive (it never touches): the
// whole contact force is the bond's.
//
// Bond (PHYSICS.md 3.1-3.2): R-bar = R, A = pi R^2, I = pi R^4/4, J = pi R^4/2,
// kn-bar = E-bar/(R1 + R2) = E-bar/(2R), ks-bar = kn-bar/kappa-bar.
//
//  1. Stiffness, prescribed kinematics. Both balls are fixed (inv_mass = inv_inertia = 0, so the kicks
//     leave their velocities as set) and driven: ball 2 translates along n (normal), both spin the same
//     way about an axis normal to n (shear at the contact point, no relative rotation, n constant),
//     opposite ways about an axis normal to n (bending) or about n (twist). The analytic loads are
//     F_n = kn-bar A delta, F_s = ks-bar A delta_s, M_b = kn-bar I theta, M_t = ks-bar J theta. The law is
//     incremental, but with n constant each increment is exactly the prescribed one, so the sums agree
//     with the closed forms to round-off: 1e-9 relative.
//  2. Strength (PHYSICS.md 3.4-3.5). Slow monotonic loading until the bond breaks; the breaking load is
//     compared with sigma-bar_c A (tension), c-bar A (shear, phi = 0), (c - sigma_n tan phi) A (shear
//     with a normal stress of either sign), sigma_c I/(beta R) (bending), c J/(beta R) (twist), for
//     beta = 1 and 0.5. The load is checked once per step, so it breaks at the first step whose load is
//     at or above the strength: the measured breaking load lies in [strength, strength + one step's
//     load increment], and that increment (computed from the loading rate) is the tolerance.
//  3. Free oscillation of two free equal balls: the separation oscillates at omega = sqrt(k/m_eff),
//     k = kn-bar A, m_eff = m/2. Velocity Verlet's period is shorter by (omega dt)^2/24 (from
//     sin(omega_d dt/2) = omega dt/2); with omega dt = 0.01 that is 4e-6, far inside the 1e-3 tolerance.
//  4. Energy: kinetic + bond strain is conserved to the leapfrog's bounded oscillation, relative
//     amplitude (omega dt)^2/4 = 2.5e-5 (tolerance 1e-4). At breakage the released (booked) energy is
//     the bond's strain energy 1/2 F^2/(kn-bar A) at the breaking step.
//  5. Strength scatter: normal draws per bond, checked by sample statistics (3 standard errors) and for
//     determinism in the seed and independence of the ball order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <utility>
#include <vector>

#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;
using topple::validation::index_of;
using topple::validation::rel_err;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kR = 2e-3;         // ball radius [m]
constexpr double kRho = 2500.0;     // [kg/m3]
constexpr double kEmod = 1e9;       // E-bar [Pa]
constexpr double kKratio = 2.5;     // kappa-bar
constexpr double kGap = 0.05 * kR;  // initial gap [m]
constexpr double kDt = 1e-7;        // timestep of the prescribed-kinematics tests [s]
constexpr double kTensile = 5e6;    // sigma-bar_c [Pa]
constexpr double kCohesion = 8e6;   // c-bar [Pa]

const double kKn = kEmod / (2 * kR);  // kn-bar [Pa/m]
const double kKs = kKn / kKratio;     // ks-bar [Pa/m]
const double kA = kPi * kR * kR;      // A-bar [m^2]
const double kI = kPi * std::pow(kR, 4) / 4;
const double kJ = kPi * std::pow(kR, 4) / 2;

struct Pair {
    DemSystem sys;
    std::size_t b1 = 0, b2 = 0;  // array indices of ids 1 (at -x) and 2 (at +x)
    double d0 = 0;               // centre distance at installation
};

ParallelBondModel bond_model(double friction_angle = 0, double beta = 1) {
    ParallelBondModel m;
    m.emod = kEmod;
    m.kratio = kKratio;
    m.friction_angle = friction_angle;
    m.moment_contribution = beta;
    return m;
}

/// Two balls on the x axis, gap `gap`, velocities v1, v2, bonded with the given strengths. `fixed`: both
/// balls get inv_mass = inv_inertia = 0 (driven by prescribed velocities).
Pair bonded_pair(const ParallelBondModel& bond, double tensile, double cohesion, bool fixed, double dt, Vec3 v1 = {},
                 Vec3 v2 = {}, double gap = kGap) {
    Pair p;
    DemSystem& s = p.sys;
    s.settings = validation::fixed_step_settings(dt, {0, 0, 0}, {-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05}, 0.1 * kR);
    s.settings.contact = validation::linear_model(1e5, 1e5, 0.5);  // never active here (the balls never touch)
    s.settings.bond = bond;
    s.balls.add(1, {-(kR + 0.5 * gap), 0, 0}, v1, {}, kR, kRho);
    s.balls.add(2, {kR + 0.5 * gap, 0, 0}, v2, {}, kR, kRho);
    s.initialize();
    p.b1 = index_of(s.balls, 1), p.b2 = index_of(s.balls, 2);
    if (fixed) {
        validation::fix_ball(s.balls, p.b1);
        validation::fix_ball(s.balls, p.b2);
    }
    BondInstallation inst;
    inst.gap_ratio = 0.1;
    inst.tensile_strength = tensile;
    inst.cohesion = cohesion;
    const std::size_t n = s.install_bonds(inst);
    EXPECT_EQ(n, 1u);
    p.d0 = norm(s.balls.position(p.b2) - s.balls.position(p.b1));
    return p;
}

double separation(const Pair& p) { return norm(p.sys.balls.position(p.b2) - p.sys.balls.position(p.b1)); }

void set_motion(Pair& p, Vec3 v2, Vec3 w1, Vec3 w2) {
    Particles& b = p.sys.balls;
    b.vx[p.b2] = v2.x, b.vy[p.b2] = v2.y, b.vz[p.b2] = v2.z;
    b.wx[p.b1] = w1.x, b.wy[p.b1] = w1.y, b.wz[p.b1] = w1.z;
    b.wx[p.b2] = w2.x, b.wy[p.b2] = w2.y, b.wz[p.b2] = w2.z;
}

Vec3 moment(const Particles& b, std::size_t k) { return {b.tx[k], b.ty[k], b.tz[k]}; }

/// Largest |a - e| over the components, relative to |e|.
double vec_rel_err(Vec3 a, Vec3 e) { return norm(a - e) / norm(e); }

}  // namespace

// 1. Stiffness under prescribed kinematics: every load of the bond against its closed form, 1e-9.

TEST(BondedPair, NormalStiffness) {
    Pair p = bonded_pair(bond_model(), 1e12, 1e12, true, kDt);
    const double kna = kKn * kA;
    double worst = 0;
    // Pull ball 2 out along +x for 1000 steps (delta = 1e-5 m), then push it back for 2000 (net
    // compression 1e-5 m, still 9e-5 m apart: the linear part stays inactive).
    for (int phase = 0; phase < 2; ++phase) {
        set_motion(p, {phase == 0 ? 0.1 : -0.1, 0, 0}, {}, {});
        const int steps = phase == 0 ? 1000 : 2000;
        for (int k = 1; k <= steps; ++k) {
            p.sys.step();
            const double delta = separation(p) - p.d0;  // opening
            if (std::fabs(delta) < 2e-8) continue;      // round-off of a difference of ~4 mm numbers
            const Vec3 expected{-kna * delta, 0, 0};    // on ball 2 (at +x): pulled back when open
            const Vec3 f2 = p.sys.balls.force(p.b2), f1 = p.sys.balls.force(p.b1);
            worst = std::max({worst, vec_rel_err(f2, expected), vec_rel_err(f1, -expected)});
            // A central force: no moment on either ball.
            ASSERT_LE(norm(moment(p.sys.balls, p.b2)) + norm(moment(p.sys.balls, p.b1)), 1e-12 * norm(expected) * kR);
        }
    }
    const double delta = separation(p) - p.d0;
    std::printf(
        "normal: kn-bar A = %.6e N/m, final delta = %.4e m, F = %.6e N (expected %.6e); worst rel err %.2e "
        "(tolerance 1e-9)\n",
        kna, delta, p.sys.balls.fx[p.b2], -kna * delta, worst);
    EXPECT_LE(worst, 1e-9);
    EXPECT_EQ(p.sys.active_contacts(), 0u);
    EXPECT_EQ(p.sys.bonds.size(), 1u);
}

TEST(BondedPair, ShearStiffness) {
    // Both balls spin at w about z: the contact point of 2 moves by -d w dt y relative to that of 1
    // (d the centre distance), with no relative rotation and n constant. F_s on 2 = +ks-bar A d w t y,
    // acting at the contact point (the midpoint): lever-arm moment on each ball (x_c - x_b) x F =
    // -(d/2) F_s z (both resist the spin).
    Pair p = bonded_pair(bond_model(), 1e12, 1e12, true, kDt);
    const double w = 100.0, d = p.d0, ksa = kKs * kA;
    set_motion(p, {}, {0, 0, w}, {0, 0, w});
    double worst = 0;
    for (int k = 1; k <= 1000; ++k) {
        p.sys.step();
        if (k < 20) continue;
        const double fs = ksa * d * w * p.sys.time;
        const Vec3 f2 = p.sys.balls.force(p.b2), f1 = p.sys.balls.force(p.b1);
        worst = std::max({worst, vec_rel_err(f2, {0, fs, 0}), vec_rel_err(f1, {0, -fs, 0}),
                          vec_rel_err(moment(p.sys.balls, p.b2), {0, 0, -0.5 * d * fs}),
                          vec_rel_err(moment(p.sys.balls, p.b1), {0, 0, -0.5 * d * fs})});
    }
    std::printf("shear: ks-bar A = %.6e N/m, delta_s = %.4e m, F_s = %.6e N; worst rel err %.2e (tolerance 1e-9)\n",
                ksa, d * w * p.sys.time, p.sys.balls.fy[p.b2], worst);
    EXPECT_LE(worst, 1e-9);
    EXPECT_NEAR(separation(p), p.d0, 1e-15);
}

TEST(BondedPair, BendingStiffness) {
    // Ball 2 spins at +w/2, ball 1 at -w/2 about z: relative rotation theta = w t z, no shear at the
    // contact point (equal lever arms). M_b on 2 = -kn-bar I theta, on 1 the opposite; no force.
    Pair p = bonded_pair(bond_model(), 1e12, 1e12, true, kDt);
    const double w = 50.0, kni = kKn * kI;
    set_motion(p, {}, {0, 0, -0.5 * w}, {0, 0, 0.5 * w});
    double worst = 0;
    for (int k = 1; k <= 1000; ++k) {
        p.sys.step();
        if (k < 20) continue;
        const double m = kni * w * p.sys.time;
        worst = std::max({worst, vec_rel_err(moment(p.sys.balls, p.b2), {0, 0, -m}),
                          vec_rel_err(moment(p.sys.balls, p.b1), {0, 0, m})});
        ASSERT_LE(norm(p.sys.balls.force(p.b2)), 1e-12 * m / kR);
    }
    std::printf(
        "bending: kn-bar I = %.6e N m/rad, theta = %.4e rad, M = %.6e N m; worst rel err %.2e (tolerance "
        "1e-9)\n",
        kni, w * p.sys.time, p.sys.balls.tz[p.b2], worst);
    EXPECT_LE(worst, 1e-9);
}

TEST(BondedPair, TwistStiffness) {
    // Opposite spins about n = x: twist theta = w t x, M_t on 2 = -ks-bar J theta.
    Pair p = bonded_pair(bond_model(), 1e12, 1e12, true, kDt);
    const double w = 50.0, ksj = kKs * kJ;
    set_motion(p, {}, {-0.5 * w, 0, 0}, {0.5 * w, 0, 0});
    double worst = 0;
    for (int k = 1; k <= 1000; ++k) {
        p.sys.step();
        if (k < 20) continue;
        const double m = ksj * w * p.sys.time;
        worst = std::max({worst, vec_rel_err(moment(p.sys.balls, p.b2), {-m, 0, 0}),
                          vec_rel_err(moment(p.sys.balls, p.b1), {m, 0, 0})});
        ASSERT_LE(norm(p.sys.balls.force(p.b2)), 1e-12 * m / kR);
    }
    std::printf("twist: ks-bar J = %.6e N m/rad, theta = %.4e rad, M = %.6e N m; worst rel err %.2e (tolerance 1e-9)\n",
                ksj, w * p.sys.time, p.sys.balls.tx[p.b2], worst);
    EXPECT_LE(worst, 1e-9);
}

// Rigid spin about the contact normal (PHYSICS.md 2.1 and 3.3: the bond's loads are rotated with the contact
// frame, rigid spin included). The bond is loaded first (200 steps: opening, shear from a common spin about
// z, bending and twist from opposite spins about y and x), then both balls spin at the same rate W about the
// normal x for 1,000 steps: the pair turns as a rigid body, nothing deforms, so F_n and M_t must stay as they
// are and F_s and M_b turn with the balls about x, keeping their magnitudes. Each step turns them by
// atan(W dt) (rotate_tangential's first-order turn, rescaled), 1 - (W dt)^2/3 of W dt. The staged bond pass
// must also give the bits of the scalar law (parallel_bond_update) fed the same kinematics.
TEST(BondedPair, LoadsTurnWithARigidSpinAboutTheNormal) {
    const ParallelBondModel model = bond_model();
    Pair p = bonded_pair(model, 1e12, 1e12, true, kDt);
    set_motion(p, {1e-3, 0, 0}, {-20, -30, 50}, {20, 30, 50});
    for (int k = 0; k < 200; ++k) p.sys.step();
    BondState before = p.sys.bonds.state(0);
    ASSERT_NE(before.fn, 0);
    ASSERT_GT(std::hypot(before.fsy, before.fsz), 0);
    ASSERT_GT(std::hypot(before.mby, before.mbz), 0);
    ASSERT_NE(before.mtx, 0);
    const double w = 1e4;  // W dt = 1e-3
    const int steps = 1000;
    set_motion(p, {}, {w, 0, 0}, {w, 0, 0});
    const BondGeometry g = bond_geometry(model, kR, kR);
    const BondStiffness ks = parallel_bond_stiffness(model, kR, kR);
    BondState scalar = before;
    bool same_bits = true;
    for (int k = 0; k < steps; ++k) {
        p.sys.step();
        parallel_bond_update(scalar, model, g, ks.kn, ks.ks, 1, 0, 0, 0, 0, 0, 0, 0, 0, kDt, 0.5 * (2 * w) * kDt);
        const BondState e = p.sys.bonds.state(0);
        same_bits = same_bits && e.fn == scalar.fn && e.fsx == scalar.fsx && e.fsy == scalar.fsy &&
                    e.fsz == scalar.fsz && e.mtx == scalar.mtx && e.mty == scalar.mty && e.mtz == scalar.mtz &&
                    e.mbx == scalar.mbx && e.mby == scalar.mby && e.mbz == scalar.mbz;
    }
    const BondState after = p.sys.bonds.state(0);
    // The angle each in-plane load turned about +x.
    auto turned = [](double y0, double z0, double y1, double z1) {
        return std::atan2(y0 * z1 - z0 * y1, y0 * y1 + z0 * z1);
    };
    const double turn_fs = turned(before.fsy, before.fsz, after.fsy, after.fsz);
    const double turn_mb = turned(before.mby, before.mbz, after.mby, after.mbz);
    const double expected = steps * std::atan(w * kDt), rigid = w * kDt * steps;
    const double fs_change = std::hypot(after.fsy, after.fsz) / std::hypot(before.fsy, before.fsz) - 1;
    const double mb_change = std::hypot(after.mby, after.mbz) / std::hypot(before.mby, before.mbz) - 1;
    std::printf("rigid spin about n, %d steps of W dt = %.0e: F_s turned %.9f rad, M_b %.9f rad (N atan(W dt) = "
                "%.9f, W t = %.9f); |F_s| and |M_b| changed by %.1e and %.1e; F_n, M_t kept: %s; staged pass = scalar "
                "law bitwise: %s\n",
                steps, w * kDt, turn_fs, turn_mb, expected, rigid, fs_change, mb_change,
                after.fn == before.fn && after.mtx == before.mtx ? "yes" : "no", same_bits ? "yes" : "no");
    EXPECT_TRUE(same_bits);
    EXPECT_NEAR(turn_fs, expected, 1e-9);
    EXPECT_NEAR(turn_mb, expected, 1e-9);
    EXPECT_NEAR(turn_fs, rigid, rigid * (w * kDt) * (w * kDt));
    EXPECT_LE(std::fabs(fs_change), 1e-12);
    EXPECT_LE(std::fabs(mb_change), 1e-12);
    EXPECT_EQ(after.fn, before.fn);
    EXPECT_EQ(after.mtx, before.mtx);
    EXPECT_EQ(after.fsx, 0.0);
    EXPECT_EQ(after.mbx, 0.0);
}

// 2. Strength. `load` measures the bond's governing load from the state (after a step); the pair is driven
// until the first crack, and the breaking load is compared with the analytic strength.

namespace {

struct BreakResult {
    long long step = -1;  // the step in which the bond broke
    double before = 0;    // the load after the last intact step
    double at_break = 0;  // the load the bond reached in the breaking step (from the kinematics)
};

/// Steps until the first crack; `load` is the governing load of the intact bond after a step, `load_at` the
/// same load computed from the kinematics (valid at the breaking step, when the bond's loads are gone).
template <typename Load, typename LoadAt>
BreakResult drive_to_break(Pair& p, long long max_steps, Load load, LoadAt load_at) {
    BreakResult r;
    for (long long k = 1; k <= max_steps; ++k) {
        p.sys.step();
        if (!p.sys.cracks.empty()) {
            r.step = p.sys.step_index;
            r.at_break = load_at();
            return r;
        }
        r.before = load();
    }
    return r;
}

/// The checks common to every breakage: one crack, at the breaking step, of the given mode, site matrix, ids
/// {1, 2}, at the midpoint, normal +-x, size R-bar, energy = the ledger's breakage; the bond is gone and the
/// balls feel no force (they do not touch) in this and the next 100 steps.
void check_single_crack(Pair& p, const BreakResult& r, CrackMode mode) {
    ASSERT_GT(r.step, 0) << "the bond never broke";
    ASSERT_EQ(p.sys.cracks.size(), 1u);
    const Crack c = p.sys.cracks[0];
    EXPECT_EQ(c.step, r.step);
    EXPECT_NEAR(c.time, static_cast<double>(r.step) * p.sys.dt, 1e-12 * c.time);
    EXPECT_EQ(c.mode, mode);
    EXPECT_EQ(c.site, CrackSite::matrix);
    EXPECT_EQ(std::min(c.id1, c.id2), 1);
    EXPECT_EQ(std::max(c.id1, c.id2), 2);
    const Particles& b = p.sys.balls;
    const Vec3 mid = 0.5 * (b.position(p.b1) + b.position(p.b2));
    EXPECT_LE(norm(Vec3{c.x, c.y, c.z} - mid), 1e-12);
    // The normal points from ball id1 to ball id2.
    const std::size_t k1 = index_of(b, c.id1), k2 = index_of(b, c.id2);
    const Vec3 n = normalized(b.position(k2) - b.position(k1));
    EXPECT_LE(norm(Vec3{c.nx, c.ny, c.nz} - n), 1e-12);
    EXPECT_DOUBLE_EQ(c.radius, kR);
    EXPECT_GT(c.energy, 0);
    EXPECT_DOUBLE_EQ(p.sys.energy_ledger.breakage, c.energy);
    EXPECT_EQ(p.sys.bonds.size(), 0u);
    for (int k = 0; k <= 100; ++k) {
        if (k > 0) p.sys.step();
        for (std::size_t q : {p.b1, p.b2}) {
            ASSERT_EQ(norm(b.force(q)), 0.0) << "step " << p.sys.step_index;
            ASSERT_EQ(norm(moment(b, q)), 0.0) << "step " << p.sys.step_index;
        }
    }
    EXPECT_EQ(p.sys.cracks.size(), 1u);
}

/// Breaking load within [strength, strength + increment].
void check_breaking_load(const char* what, const BreakResult& r, double strength, double increment) {
    const double err = (r.at_break - strength) / strength;
    std::printf(
        "%s: strength %.6e, breaking load %.6e (last intact %.6e) at step %lld; rel err %.2e, one-step "
        "increment %.2e\n",
        what, strength, r.at_break, r.before, r.step, err, increment / strength);
    EXPECT_LT(r.before, strength);
    EXPECT_GE(r.at_break, strength * (1 - 1e-9));  // the load from the kinematics: round-off ~1e-12
    EXPECT_LE(r.at_break - strength, increment * (1 + 1e-9));
    EXPECT_NEAR(r.at_break - r.before, increment, 1e-6 * increment);
}

}  // namespace

TEST(BondedPair, BreaksInTension) {
    // sigma = -F_n/A reaches sigma-bar_c: pull at v, increment kn-bar A v dt per step. The loading rates of
    // these tests are not round numbers, so that the strength falls inside a step's increment, not on its end.
    Pair p = bonded_pair(bond_model(), kTensile, kCohesion, true, kDt);
    const double v = 0.0913, inc = kKn * kA * v * kDt;
    set_motion(p, {v, 0, 0}, {}, {});
    const BreakResult r = drive_to_break(
        p, 10000, [&] { return -p.sys.balls.fx[p.b2]; }, [&] { return kKn * kA * (separation(p) - p.d0); });
    check_breaking_load("tension", r, kTensile * kA, inc);
    const long long analytic_step = static_cast<long long>(std::ceil(kTensile / (kKn * v * kDt)));
    EXPECT_LE(std::llabs(r.step - analytic_step), 1);
    // The released energy is the strain energy at the breaking step, 1/2 F^2/(kn-bar A).
    check_single_crack(p, r, CrackMode::tension);
    EXPECT_NEAR(p.sys.cracks[0].energy, 0.5 * r.at_break * r.at_break / (kKn * kA), 1e-9 * p.sys.cracks[0].energy);
}

namespace {

/// Shear by co-rotation at w (after an optional normal preload: ball 2 moved by `preload_opening` along x).
/// Checks the breaking shear force against the analytic (c - sigma_n tan phi) A, sigma_n = -F_n/A.
void shear_break_case(const char* what, double phi, double preload_opening) {
    Pair p = bonded_pair(bond_model(phi), kTensile, kCohesion, true, kDt);
    // Normal preload at 0.1 m/s, then stop.
    const double v = 0.1;
    const long long preload_steps = std::llround(std::fabs(preload_opening) / (v * kDt));
    set_motion(p, {preload_opening > 0 ? v : -v, 0, 0}, {}, {});
    for (long long k = 0; k < preload_steps; ++k) p.sys.step();
    ASSERT_TRUE(p.sys.cracks.empty());
    ASSERT_EQ(p.sys.active_contacts(), 0u);
    // The bond's normal force, compression positive: compression pushes ball 2 (at +x) to +x, whichever of
    // the two is the bond's ball j, so F_x on ball 2 = F_n.
    const double fn = p.sys.balls.fx[p.b2];
    const double sigma_n = -fn / kA;
    const double strength = (kCohesion - std::min(sigma_n, kTensile) * std::tan(phi)) * kA;
    const double w = 97.3, d = separation(p), inc = kKs * kA * d * w * kDt;
    set_motion(p, {}, {0, 0, w}, {0, 0, w});
    const BreakResult r = drive_to_break(
        p, 100000, [&] { return std::hypot(p.sys.balls.fy[p.b2], p.sys.balls.fz[p.b2]); },
        [&] { return kKs * kA * d * w * (p.sys.time - static_cast<double>(preload_steps) * kDt); });
    std::printf("  (normal stress sigma_n = %.4e Pa, phi = %.1f deg)\n", sigma_n, phi * 180 / kPi);
    check_breaking_load(what, r, strength, inc);
    check_single_crack(p, r, CrackMode::shear);
    // The released energy: the shear strain energy at the break plus the normal preload's.
    const double expected = 0.5 * r.at_break * r.at_break / (kKs * kA) + 0.5 * fn * fn / (kKn * kA);
    EXPECT_NEAR(p.sys.cracks[0].energy, expected, 1e-9 * expected);
}

}  // namespace

TEST(BondedPair, BreaksInShear) {
    // tau = |F_s|/A reaches c-bar (phi-bar = 0, no normal stress).
    shear_break_case("shear, phi = 0", 0.0, 0.0);
}

TEST(BondedPair, BreaksInShearUnderCompression) {
    // Compression sigma_n = -20 MPa (closing 8e-5 m of the 1e-4 m gap), phi = 30 deg: tau_c = c + 20 MPa tan 30.
    shear_break_case("shear, compressed", 30.0 * kPi / 180, -8e-5);
}

TEST(BondedPair, BreaksInShearUnderTension) {
    // Tension sigma_n = +2.5 MPa (< sigma_c), phi = 30 deg: tau_c = c - 2.5 MPa tan 30 (tension weakens).
    shear_break_case("shear, tensioned", 30.0 * kPi / 180, 1e-5);
}

namespace {

void bending_break_case(double beta) {
    Pair p = bonded_pair(bond_model(0, beta), kTensile, kCohesion, true, kDt);
    const double w = 51.7, inc = kKn * kI * w * kDt;
    set_motion(p, {}, {0, 0, -0.5 * w}, {0, 0, 0.5 * w});
    const BreakResult r = drive_to_break(
        p, 100000, [&] { return std::fabs(p.sys.balls.tz[p.b2]); }, [&] { return kKn * kI * w * p.sys.time; });
    char what[64];
    std::snprintf(what, sizeof what, "bending, beta = %.2f", beta);
    // sigma-bar = beta |M_b| R/I reaches sigma-bar_c.
    check_breaking_load(what, r, kTensile * kI / (beta * kR), inc);
    check_single_crack(p, r, CrackMode::tension);
}

void twist_break_case(double beta) {
    Pair p = bonded_pair(bond_model(0, beta), kTensile, kCohesion, true, kDt);
    const double w = 203.9, inc = kKs * kJ * w * kDt;
    set_motion(p, {}, {-0.5 * w, 0, 0}, {0.5 * w, 0, 0});
    const BreakResult r = drive_to_break(
        p, 100000, [&] { return std::fabs(p.sys.balls.tx[p.b2]); }, [&] { return kKs * kJ * w * p.sys.time; });
    char what[64];
    std::snprintf(what, sizeof what, "twist, beta = %.2f", beta);
    // tau-bar = beta |M_t| R/J reaches c-bar.
    check_breaking_load(what, r, kCohesion * kJ / (beta * kR), inc);
    check_single_crack(p, r, CrackMode::shear);
}

}  // namespace

TEST(BondedPair, BreaksInBending) {
    bending_break_case(1.0);
    bending_break_case(0.5);
}

TEST(BondedPair, BreaksInTwist) {
    twist_break_case(1.0);
    twist_break_case(0.5);
}

// 3-4. Free oscillation and energy.

namespace {

struct FreePair {
    Pair p;
    double omega = 0, dt = 0, amplitude = 0, m = 0, u = 0;
};

/// Two free equal balls, bonded 0.05 R apart, opening at relative speed u such that the amplitude u/omega is
/// 1e-3 R (the balls never touch). omega dt = 0.01.
FreePair free_pair(double tensile) {
    FreePair f;
    f.m = validation::sphere_mass(kR, kRho);
    f.omega = std::sqrt(kKn * kA / (0.5 * f.m));
    f.dt = 0.01 / f.omega;
    f.amplitude = 1e-3 * kR;
    f.u = f.amplitude * f.omega;
    f.p = bonded_pair(bond_model(), tensile, 1e12, false, f.dt, {-0.5 * f.u, 0, 0}, {0.5 * f.u, 0, 0});
    return f;
}

}  // namespace

TEST(BondedPair, OscillationFrequency) {
    FreePair f = free_pair(1e12);
    DemSystem& s = f.p.sys;
    const double period = 2 * kPi / f.omega;
    // Velocity Verlet on x'' = -omega^2 x: sin(omega_d dt/2) = omega dt/2.
    const double period_leapfrog = kPi * f.dt / std::asin(0.5 * f.omega * f.dt);
    std::vector<double> crossings;
    double prev = separation(f.p) - f.p.d0, worst_momentum = 0;
    const long long steps = std::llround(10.25 * period / f.dt);
    for (long long k = 1; k <= steps; ++k) {
        const double t0 = s.time;
        s.step();
        const double now = separation(f.p) - f.p.d0;
        if (k > 1 && (prev > 0) != (now > 0)) crossings.push_back(validation::zero_crossing(t0, prev, now, f.dt));
        prev = now;
        const Particles& b = s.balls;
        const double px = b.mass[f.p.b1] * b.vx[f.p.b1] + b.mass[f.p.b2] * b.vx[f.p.b2];
        worst_momentum = std::max(worst_momentum, std::fabs(px) / (f.m * f.u));
    }
    ASSERT_GE(crossings.size(), 20u);
    std::vector<double> index(crossings.size());
    for (std::size_t k = 0; k < index.size(); ++k) index[k] = static_cast<double>(k);
    const double measured = 2 * validation::fit_slope(index, crossings);
    std::printf(
        "oscillation: omega = %.6e rad/s, omega dt = %.3f, %zu half periods; period %.9e s, analytic %.9e "
        "(rel err %.2e, tolerance 1e-3), leapfrog %.9e (rel err %.2e); max |p|/(m u) = %.1e\n",
        f.omega, f.omega * f.dt, crossings.size(), measured, period, rel_err(measured, period), period_leapfrog,
        rel_err(measured, period_leapfrog), worst_momentum);
    EXPECT_LE(rel_err(measured, period), 1e-3);
    // The measured period is the leapfrog's (the crossing interpolation error is O(dt^3) at a zero of a sine).
    EXPECT_LE(rel_err(measured, period_leapfrog), 1e-6);
    EXPECT_LE(worst_momentum, 1e-12);
    EXPECT_EQ(s.active_contacts(), 0u);
}

TEST(BondedPair, EnergyConservedWhileBonded) {
    FreePair f = free_pair(1e12);
    DemSystem& s = f.p.sys;
    const double e0 = s.energy_ledger.initial;
    EXPECT_NEAR(e0, 0.25 * f.m * f.u * f.u, 1e-12 * e0);  // two balls at u/2
    double worst = 0, worst_residual = 0, max_strain = 0;
    const long long steps = std::llround(10 * 2 * kPi / f.omega / f.dt);
    for (long long k = 1; k <= steps; ++k) {
        s.step();
        const EnergyReport e = s.energy();
        const double total = e.kinetic_translation + e.kinetic_rotation + e.bond_strain;
        worst = std::max(worst, std::fabs(total - e0) / e0);
        worst_residual = std::max(worst_residual, std::fabs(e.residual) / e0);
        max_strain = std::max(max_strain, e.bond_strain);
        ASSERT_EQ(e.strain, 0.0);
    }
    std::printf(
        "energy: E0 = %.6e J, max bond strain %.6e J; max |E - E0|/E0 = %.2e, max |residual|/E0 = %.2e "
        "(tolerance 1e-4; leapfrog (omega dt)^2/4 = %.1e)\n",
        e0, max_strain, worst, worst_residual, 0.25 * std::pow(f.omega * f.dt, 2));
    EXPECT_GT(max_strain, 0.99 * e0);  // all of it goes through the bond
    EXPECT_LE(worst, 1e-4);
    EXPECT_LE(worst_residual, 1e-4);
}

TEST(BondedPair, BreakageBooksTheStrainEnergy) {
    // sigma_c = 0.6 of the peak tension kn-bar a: it breaks in the first opening, at delta ~ 0.6 a.
    // Booked: E_break = 1/2 kn-bar A delta_b^2, delta_b the opening at the breaking step. After it the
    // balls coast, and the ledger's residual is what the explicit scheme leaves at a release (ARCHITECTURE 4,
    // "contact onset and release within a step"): the breaking step ends without its second half-kick,
    // so the pair keeps h F_b v of kinetic energy the spring would have taken back (h = dt/2, F_b the
    // breaking force, v the relative speed after the break); that prediction is checked to 1e-4 E0 (the
    // leapfrog's bounded energy oscillation), and it is at most (omega dt)/2 E0.
    const double peak_stress = kKn * 1e-3 * kR;
    FreePair f = free_pair(0.6 * peak_stress);
    DemSystem& s = f.p.sys;
    const double e0 = s.energy_ledger.initial;
    long long broke = -1;
    double delta_b = 0;
    for (long long k = 1; k <= 2000 && broke < 0; ++k) {
        s.step();
        if (!s.cracks.empty()) broke = s.step_index, delta_b = separation(f.p) - f.p.d0;
    }
    ASSERT_GT(broke, 0);
    for (int k = 0; k < 1000; ++k) s.step();
    ASSERT_EQ(s.cracks.size(), 1u);
    const Crack& c = s.cracks[0];
    EXPECT_EQ(c.mode, CrackMode::tension);
    const double fb = kKn * kA * delta_b;
    const double expected = 0.5 * fb * fb / (kKn * kA);
    const Particles& b = s.balls;
    const double v_rel = b.vx[f.p.b2] - b.vx[f.p.b1];
    const EnergyReport e = s.energy();
    const double predicted_residual = 0.5 * f.dt * fb * v_rel;
    std::printf(
        "breakage: delta_b = %.4e m (%.3f a), booked %.6e J, 1/2 F^2/(kn A) = %.6e J (rel err %.1e); "
        "kinetic after %.6e J; residual %.3e E0, predicted h F v = %.3e E0 (bound omega dt/2 = %.1e)\n",
        delta_b, delta_b / f.amplitude, e.breakage, expected, rel_err(e.breakage, expected), e.kinetic_translation,
        e.residual / e0, predicted_residual / e0, 0.5 * f.omega * f.dt);
    EXPECT_NEAR(c.energy, expected, 1e-9 * expected);
    EXPECT_DOUBLE_EQ(e.breakage, c.energy);
    EXPECT_EQ(e.bond_strain, 0.0);
    EXPECT_NEAR(e.residual, predicted_residual, 1e-4 * e0);
    EXPECT_LE(std::fabs(e.residual), 0.5 * f.omega * f.dt * e0);
    EXPECT_GT(v_rel, 0);  // they fly apart
}

// Breakage of one bond must not disturb the others: three free balls in a row, bonds 1-2 (weak) and 2-3
// (strong), the outer balls pulled apart. No external force: the total momentum stays zero to round-off
// (1e-12 m u) at every step, the step of the breakage included, as Newton's third law gives for every
// bond row (each applies +F on one ball and -F on the other).
TEST(BondedPair, BreakageLeavesOtherBondsIntact) {
    // Regression test: before 89768a1 BondTable::remove_rows zeroed the surviving bonds' j-side forces
    // before the gather of the breaking step (momentum jumped by dt/2 times their force, 7.5e-4 m u here).
    DemSystem s;
    s.settings = validation::fixed_step_settings(1e-8, {0, 0, 0}, {-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05}, 0.1 * kR);
    s.settings.contact = validation::linear_model(1e5, 1e5, 0.5);
    s.settings.bond = bond_model();
    const double m = validation::sphere_mass(kR, kRho), u = 2.0, pitch = 2 * kR + kGap;
    s.balls.add(1, {-pitch, 0, 0}, {-u, 0, 0}, {}, kR, kRho);
    s.balls.add(2, {0, 0, 0}, {}, {}, kR, kRho);
    s.balls.add(3, {pitch, 0, 0}, {u, 0, 0}, {}, kR, kRho);
    s.initialize();
    BondInstallation inst;
    inst.tensile_strength = 1e12;
    inst.cohesion = 1e12;
    ASSERT_EQ(s.install_bonds(inst), 2u);
    const std::size_t one = index_of(s.balls, 1);
    for (std::size_t k = 0; k < s.bonds.size(); ++k)
        if (s.bonds.i[k] == one || s.bonds.j[k] == one) s.bonds.tensile_strength[k] = 1e6;
    double worst = 0, jump = 0, survivor = 0;
    for (int k = 1; k <= 5000; ++k) {
        const std::size_t cracks_before = s.cracks.size();
        s.step();
        const Particles& b = s.balls;
        Vec3 p{};
        for (std::size_t q = 0; q < b.size(); ++q) p += b.mass[q] * b.velocity(q);
        worst = std::max(worst, norm(p) / (m * u));
        if (s.cracks.size() > cracks_before && s.bonds.size() == 1) {
            jump = norm(p);
            survivor = std::fabs(s.bonds.fn[0]);  // the surviving bond's force in the breaking step
        }
    }
    std::printf(
        "three balls: %zu cracks, %zu bonds left; max |total momentum|/(m u) = %.2e (tolerance 1e-12); "
        "momentum after the breaking step %.4e N s, dt/2 x surviving bond force %.4e N s\n",
        s.cracks.size(), s.bonds.size(), worst, jump, 0.5 * s.dt * survivor);
    ASSERT_EQ(s.cracks.size(), 1u);
    EXPECT_EQ(s.bonds.size(), 1u);
    EXPECT_LE(worst, 1e-12);
}

// 5. Strength scatter over a 10 x 10 x 10 simple cubic lattice of touching balls (2700 bonds, one per
// face-adjacent pair; diagonal pairs are 0.83 R apart, beyond the 0.1 R installation gap).

namespace {

struct Lattice {
    std::map<std::pair<long long, long long>, std::pair<double, double>> strength;  // by (id1 < id2)
    std::size_t bonds = 0;
};

Lattice lattice_bonds(uint64_t seed, bool reverse_order) {
    DemSystem s;
    s.settings = validation::fixed_step_settings(1e-7, {0, 0, 0}, {-0.01, -0.01, -0.01}, {0.05, 0.05, 0.05}, 0.1 * kR);
    s.settings.contact = validation::linear_model(1e5, 1e5, 0.5);
    s.settings.bond = bond_model();
    const int n = 10;
    std::vector<std::pair<long long, Vec3>> balls;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) balls.push_back({(i * n + j) * n + k, {2 * kR * i, 2 * kR * j, 2 * kR * k}});
    if (reverse_order) std::reverse(balls.begin(), balls.end());
    for (const auto& [id, pos] : balls) s.balls.add(id, pos, {}, {}, kR, kRho);
    s.initialize();
    BondInstallation inst;
    inst.tensile_strength = kTensile, inst.tensile_strength_sd = 1e6;
    inst.cohesion = kCohesion, inst.cohesion_sd = 2e6;
    inst.seed = seed;
    Lattice out;
    out.bonds = s.install_bonds(inst);
    const BondTable& t = s.bonds;
    for (std::size_t k = 0; k < t.size(); ++k) {
        const long long a = s.balls.id[t.i[k]], b = s.balls.id[t.j[k]];
        out.strength[{std::min(a, b), std::max(a, b)}] = {t.tensile_strength[k], t.cohesion[k]};
    }
    return out;
}

struct Stats {
    double mean = 0, sd = 0;
};

Stats stats(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    Stats r;
    r.mean = s / static_cast<double>(v.size());
    double q = 0;
    for (double x : v) q += (x - r.mean) * (x - r.mean);
    r.sd = std::sqrt(q / static_cast<double>(v.size() - 1));
    return r;
}

}  // namespace

TEST(BondedPair, StrengthScatter) {
    const Lattice a = lattice_bonds(7, false);
    ASSERT_EQ(a.bonds, 2700u);
    ASSERT_EQ(a.strength.size(), 2700u);
    std::vector<double> ten, coh;
    for (const auto& [pair, st] : a.strength) ten.push_back(st.first), coh.push_back(st.second);
    const double n = static_cast<double>(ten.size());
    // Standard errors of the mean (sd/sqrt(n)) and of the sample sd (sd/sqrt(2(n-1)), normal samples). The
    // truncation at zero is 5 (tensile) and 4 (cohesion) sd below the mean: its effect (< 1e-4 sd) is negligible.
    const Stats st = stats(ten), sc = stats(coh);
    const double se_mean_t = 1e6 / std::sqrt(n), se_sd_t = 1e6 / std::sqrt(2 * (n - 1));
    const double se_mean_c = 2e6 / std::sqrt(n), se_sd_c = 2e6 / std::sqrt(2 * (n - 1));
    // Correlation of the two draws of a bond: 0 within 3/sqrt(n).
    double cov = 0;
    for (std::size_t k = 0; k < ten.size(); ++k) cov += (ten[k] - st.mean) * (coh[k] - sc.mean);
    const double corr = cov / (n - 1) / (st.sd * sc.sd);
    std::printf(
        "scatter over %zu bonds: tensile mean %.5e (input %.1e, %.2f SE), sd %.5e (input 1e6, %.2f SE); "
        "cohesion mean %.5e (%.2f SE), sd %.5e (input 2e6, %.2f SE); correlation %.3f (3/sqrt(n) = %.3f)\n",
        ten.size(), st.mean, kTensile, (st.mean - kTensile) / se_mean_t, st.sd, (st.sd - 1e6) / se_sd_t, sc.mean,
        (sc.mean - kCohesion) / se_mean_c, sc.sd, (sc.sd - 2e6) / se_sd_c, corr, 3 / std::sqrt(n));
    EXPECT_LE(std::fabs(st.mean - kTensile), 3 * se_mean_t);
    EXPECT_LE(std::fabs(st.sd - 1e6), 3 * se_sd_t);
    EXPECT_LE(std::fabs(sc.mean - kCohesion), 3 * se_mean_c);
    EXPECT_LE(std::fabs(sc.sd - 2e6), 3 * se_sd_c);
    EXPECT_LE(std::fabs(corr), 3 / std::sqrt(n));
    for (double x : ten) EXPECT_GT(x, 0);
    for (double x : coh) EXPECT_GT(x, 0);

    // Same seed: identical strengths, bond by bond, also with the balls given in the reverse order (the draw
    // is keyed by the two ids). Another seed: every bond's strengths differ.
    const Lattice same = lattice_bonds(7, true);
    const Lattice other = lattice_bonds(8, false);
    ASSERT_EQ(same.strength.size(), a.strength.size());
    ASSERT_EQ(other.strength.size(), a.strength.size());
    std::size_t equal_same = 0, equal_other = 0;
    for (const auto& [pair, st_a] : a.strength) {
        const auto it = same.strength.find(pair);
        ASSERT_NE(it, same.strength.end());
        equal_same += it->second == st_a ? 1 : 0;
        const auto jt = other.strength.find(pair);
        ASSERT_NE(jt, other.strength.end());
        equal_other += (jt->second.first == st_a.first || jt->second.second == st_a.second) ? 1 : 0;
    }
    std::printf("same seed, reversed ball order: %zu of %zu identical; other seed: %zu with an equal value\n",
                equal_same, a.strength.size(), equal_other);
    EXPECT_EQ(equal_same, a.strength.size());
    EXPECT_EQ(equal_other, 0u);
}
