// The smooth-joint law (dem/models/smooth_joint.h) against hand-computed numbers.
// References: PHYSICS.md 4 (Mas Ivars et al. 2011, PFC smoothjoint, Yade JCFpm) and 5 (energies);
// seed paper Table 2 (IGM 01): joint dip 80 deg, spacing 10 mm, joint friction 26 deg, cohesion 15 kPa.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "topple/dem/models/smooth_joint.h"

using namespace topple;
using namespace topple::dem;

namespace {
constexpr double deg = std::numbers::pi / 180.0;
constexpr double kArea = 1e-4;  // A [m^2]
constexpr double kDt = 1e-6;    // [s]

SmoothJointModel seed_joint(bool bonded) {
    SmoothJointModel m;
    m.kn = 2e10, m.ks = 1e10;                 // [Pa/m]
    m.friction = std::tan(26 * deg);          // mu_j = tan 26 deg (seed Table 2)
    m.bonded = bonded;
    m.cohesion = 15e3;                        // c = 15 kPa (seed Table 2)
    m.friction_angle_bonded = 26 * deg;       // phi_b = 26 deg (seed Table 2)
    m.tensile_strength = 50e3;                // sigma_c [Pa] (not in Table 2; chosen for the test)
    return m;
}

/// A joint contact driven by a prescribed relative displacement per step (ball 2 relative to ball 1),
/// keeping the energy books of PHYSICS.md 5.
struct Joint {
    SmoothJointModel m;
    SmoothJointState s;
    Vec3 nj{0, 0, 1};
    double slip = 0, dil = 0, work = 0;  // accumulated [J]; work = work done on the joint by the balls
    double last_slip = 0, last_dil = 0;

    explicit Joint(const SmoothJointModel& model) : m(model), s(smooth_joint_state(model)) {}
    JointBreak move(Vec3 du) {
        const Vec3 f_old = smooth_joint_force(s, nj);
        const JointBreak b =
            smooth_joint_update(s, m, kArea, nj.x, nj.y, nj.z, du.x / kDt, du.y / kDt, du.z / kDt, kDt,
                                &last_slip, &last_dil);
        const Vec3 f_new = smooth_joint_force(s, nj);
        work += -0.5 * dot(f_old + f_new, du);  // F is the force on ball 2; du moves ball 2
        slip += last_slip, dil += last_dil;
        return b;
    }
    double shear() const { return std::sqrt(s.fsx * s.fsx + s.fsy * s.fsy + s.fsz * s.fsz); }
    double strain() const { return joint_strain_energy(s, kArea, m); }
};
}  // namespace

// ---------------------------------------------------------------- geometry (PHYSICS.md 4.2, 4.4)

TEST(SmoothJointGeometry, NormalOfSeedJointIsTenDegreesFromHorizontal) {
    // PHYSICS.md 4.2: n = (sin d sin a, sin d cos a, cos d); d = 80 deg (seed Table 2) -> 10 deg.
    const Vec3 n = joint_normal(80 * deg, 90 * deg);
    EXPECT_NEAR(n.x, std::sin(80 * deg), 1e-15);
    EXPECT_NEAR(n.y, 0.0, 1e-15);
    EXPECT_NEAR(n.z, std::cos(80 * deg), 1e-15);
    EXPECT_NEAR(norm(n), 1.0, 1e-15);
    EXPECT_NEAR(std::asin(n.z) / deg, 10.0, 1e-12);  // angle between the normal and the horizontal
    // Anti-dip in the x-z section (joint dips toward -x, dip direction west): (-sin d, 0, cos d).
    const Vec3 w = joint_normal(80 * deg, 270 * deg);
    EXPECT_NEAR(w.x, -std::sin(80 * deg), 1e-15);
    EXPECT_NEAR(w.y, 0.0, 1e-15);
    EXPECT_NEAR(w.z, std::cos(80 * deg), 1e-15);
    const Vec3 h = joint_normal(0, 1.0);  // horizontal plane: upward normal
    EXPECT_DOUBLE_EQ(h.z, 1.0);
}

TEST(SmoothJointGeometry, PlaneIndicesAndJointContacts) {
    // PHYSICS.md 4.4: index floor((n.x - c0)/s); joint contact iff the indices differ.
    // Seed joints: dip 80 deg, spacing 10 mm; c0 = 2 mm.
    const JointSet set{80 * deg, 90 * deg, 0.010, 0.002};
    const Vec3 n = joint_normal(set);
    const Vec3 along{0, 1, 0};                                     // in the plane
    const Vec3 down_dip{std::cos(80 * deg), 0, -std::sin(80 * deg)};  // in the plane
    EXPECT_NEAR(dot(down_dip, n), 0.0, 1e-15);
    auto at = [&](double t, double a, double b) { return t * n + a * along + b * down_dip; };

    EXPECT_EQ(joint_plane_index(set, at(0.0015, 0, 0)), -1);  // floor(-0.05)
    EXPECT_EQ(joint_plane_index(set, at(0.0025, 0, 0)), 0);   // floor(0.05)
    EXPECT_EQ(joint_plane_index(set, at(0.0115, 0.3, -0.2)), 0);  // in-plane offsets do not matter
    EXPECT_EQ(joint_plane_index(set, at(0.0125, -1.0, 5.0)), 1);
    EXPECT_EQ(joint_plane_index(set, at(-0.0185, 0, 0)), -3);

    // A joint contact when the slabs differ. Either side of the plane n.x = 2 mm: a joint contact.
    auto crosses = [&](Vec3 x1, Vec3 x2) { return joint_plane_index(set, x1) != joint_plane_index(set, x2); };
    EXPECT_TRUE(crosses(at(0.0015, 0, 0), at(0.0025, 0.001, 0)));
    // Same slab, even 9 mm apart normal to the joints and far apart along them: not a joint contact.
    EXPECT_FALSE(crosses(at(0.0025, 0, 0), at(0.0115, 0.5, 0.5)));
    // Either side of the plane n.x = 12 mm.
    EXPECT_TRUE(crosses(at(0.0125, 0, 0), at(0.0115, 0, 0)));

    // n_j oriented from ball 1's side to ball 2's side (PHYSICS.md 4.3), by the slab indices: slab -1 to
    // slab 0 is along +n_j, slab 0 to slab -1 along -n_j.
    const Vec3 o12 = orient_joint_normal(n, -1, 0);
    const Vec3 o21 = orient_joint_normal(n, 0, -1);
    EXPECT_DOUBLE_EQ(o12.x, n.x);
    EXPECT_DOUBLE_EQ(o21.x, -n.x);
    EXPECT_DOUBLE_EQ(o21.z, -n.z);
}

TEST(SmoothJointGeometry, AreaAndStrainEnergy) {
    // PHYSICS.md 4.3: A = pi (lambda min R)^2; PHYSICS.md 5: E = (Fn^2/(A kn) + |Fs|^2/(A ks))/2.
    SmoothJointModel m = seed_joint(false);
    m.radius_multiplier = 0.5;
    EXPECT_NEAR(smooth_joint_area(m, 2e-3, 1e-3), std::numbers::pi * 0.25e-6, 1e-20);
    SmoothJointState s;
    s.fn = 10, s.fsx = 3, s.fsy = 4;
    EXPECT_DOUBLE_EQ(joint_strain_energy(s, kArea, m), 0.5 * (100.0 / (kArea * 2e10) + 25.0 / (kArea * 1e10)));
}

// ---------------------------------------------------------------- bonded joint: Coulomb envelope

TEST(SmoothJointBonded, BlockOnJointHoldsBelowCoulombEnvelopeThenSlidesAtResidual) {
    // Mas Ivars et al. 2011 / PHYSICS.md 4.3, Coulomb: a bonded joint holds while tau < c + sigma tan phi_b
    // and breaks in shear when it exceeds it; afterwards it slides at mu sigma A.
    // Seed Table 2: c = 15 kPa, phi = 26 deg. Shear increment per step: ks A du = 1e10*1e-4*1e-8 = 0.01 N.
    const double du = 1e-8;
    for (const double sigma : {0.0, 100e3, 500e3}) {
        SCOPED_TRACE(sigma);
        Joint j(seed_joint(true));
        // Normal stress sigma: close the joint by sigma/kn along n_j (compression raises F_n by kn A du_n).
        EXPECT_EQ(j.move({0, 0, -sigma / j.m.kn}), JointBreak::none);
        EXPECT_NEAR(j.s.fn, sigma * kArea, 1e-12 * (1 + sigma * kArea));
        const double peak_expected = (15e3 + sigma * std::tan(26 * deg)) * kArea;  // 1.5 N, 6.377 N, 25.89 N

        double peak = 0;
        JointBreak b = JointBreak::none;
        int steps = 0;
        while (b == JointBreak::none && steps < 100000) {
            peak = j.shear();
            b = j.move({du, 0, 0});
            ++steps;
        }
        ASSERT_EQ(b, JointBreak::shear);
        EXPECT_FALSE(j.s.bonded);
        EXPECT_LT(peak, peak_expected);                        // it held below the envelope
        EXPECT_GT(peak, peak_expected - j.m.ks * kArea * du);  // and broke within one increment of it
        EXPECT_LE(j.s.fsx, 0);                                 // the force on ball 2 opposes its motion

        // Residual: the broken joint slides at mu sigma A, with the normal force unchanged.
        const double residual = std::tan(26 * deg) * sigma * kArea;
        EXPECT_NEAR(j.shear(), residual, 1e-12 * (1 + residual));
        for (int i = 0; i < 200; ++i) EXPECT_EQ(j.move({du, 0, 0}), JointBreak::none);
        EXPECT_NEAR(j.shear(), residual, 1e-12 * (1 + residual));
        EXPECT_NEAR(j.s.fn, sigma * kArea, 1e-12 * (1 + sigma * kArea));
        // Energy balance (PHYSICS.md 5): work done on the joint = strain energy + slip dissipation.
        EXPECT_NEAR(j.work, j.strain() + j.slip, 1e-9 * j.work + 1e-18);
    }
}

TEST(SmoothJointBonded, TensionBreakAtTensileStrengthThenOpen) {
    // PHYSICS.md 4.3: the bond breaks in tension when -F_n/A >= sigma_c; then the unbonded law: open.
    // sigma_c A = 50e3 * 1e-4 = 5 N; tension increment per step kn A du = 2e10*1e-4*1e-8 = 0.02 N.
    Joint j(seed_joint(true));
    const double du = 1e-8;
    double peak = 0;
    JointBreak b = JointBreak::none;
    int steps = 0;
    while (b == JointBreak::none && steps < 100000) {
        peak = -j.s.fn;
        b = j.move({0, 0, du});
        ++steps;
    }
    ASSERT_EQ(b, JointBreak::tension);
    EXPECT_FALSE(j.s.bonded);
    EXPECT_LT(peak, 5.0);
    EXPECT_GT(peak, 5.0 - j.m.kn * kArea * du);
    EXPECT_GE(steps, 250);               // 250 steps of 0.02 N reach 5 N (251 if round-off leaves
    EXPECT_LE(steps, 251);               // the 250th a hair below)
    EXPECT_DOUBLE_EQ(j.s.fn, 0.0);       // open: no force
    EXPECT_DOUBLE_EQ(j.shear(), 0.0);
    EXPECT_EQ(j.move({0, 0, du}), JointBreak::none);  // a break is reported once
    // Displacement-based after the break: it carries load again only once the faces close,
    // i.e. after moving back by the whole opening u_n (steps + 1 increments), then kn A x the extra closure.
    const double open = j.s.un;
    EXPECT_NEAR(open, (steps + 1) * du, 1e-18);
    j.move({0, 0, -(open - 1e-9)});
    EXPECT_DOUBLE_EQ(j.s.fn, 0.0);
    j.move({0, 0, -(1e-9 + 1e-6)});
    EXPECT_NEAR(j.s.fn, j.m.kn * kArea * 1e-6, 1e-9);  // 2 N
}

TEST(SmoothJointBonded, CarriesTensionAndCompressionBelowStrength) {
    // PHYSICS.md 4.3: the bonded joint is a linear spring in both directions, F_n -= kn A du_n.
    Joint j(seed_joint(true));
    j.move({0, 0, 1e-6});  // 2 N of tension, below 5 N
    EXPECT_NEAR(j.s.fn, -2.0, 1e-12);
    EXPECT_TRUE(j.s.bonded);
    j.move({0, 0, -3e-6});  // back to 4 N of compression
    EXPECT_NEAR(j.s.fn, 4.0, 1e-12);
}

// ---------------------------------------------------------------- unbonded joint

TEST(SmoothJointUnbonded, SlidingAtConstantNormalLoadDissipatesMuFnTimesSlip) {
    // PHYSICS.md 4.3 (Coulomb, |Fs| = mu Fn while sliding) and 5 (slip energy
    // -1/2 (F_old + F_new) . slip displacement). Fn = 10 N, mu = tan 26 deg -> mu Fn = 4.8773 N.
    Joint j(seed_joint(false));
    j.move({0, 0, -10.0 / (j.m.kn * kArea)});  // close by 5 um: Fn = 10 N
    const double fn0 = j.s.fn;
    EXPECT_NEAR(fn0, 10.0, 1e-9);
    const double mu_fn = j.m.friction * fn0;
    const double du = 1e-6;  // ks A du = 1 N per step: sticks for 4 steps, slides from the 5th
    for (int i = 0; i < 4; ++i) {
        j.move({du, 0, 0});
        EXPECT_DOUBLE_EQ(j.last_slip, 0.0);
        EXPECT_NEAR(j.shear(), (i + 1) * 1.0, 1e-12);
    }
    j.move({du, 0, 0});  // first sliding step: hand numbers
    EXPECT_DOUBLE_EQ(j.shear(), mu_fn);
    // F_old = -4 N, F_new = -mu Fn; slip part = du + (F_new - F_old)/(ks A) = 1e-6 - (mu Fn - 4)/1e6
    EXPECT_NEAR(j.last_slip, 0.5 * (4.0 + mu_fn) * (du - (mu_fn - 4.0) / 1e6), 1e-18);

    const double slip_before = j.slip;
    const int n = 1000;
    for (int i = 0; i < n; ++i) {
        j.move({du, 0, 0});
        EXPECT_DOUBLE_EQ(j.shear(), mu_fn);  // exactly mu Fn
        EXPECT_DOUBLE_EQ(j.s.fn, fn0);       // Fn unchanged
    }
    // Steady sliding: all of each increment is slip: E = mu Fn x slip distance = 4.8773 N x 1 mm.
    EXPECT_NEAR(j.slip - slip_before, mu_fn * n * du, 1e-12 * mu_fn * n * du);
    EXPECT_NEAR(j.work, j.strain() + j.slip, 1e-12 * j.work);
}

TEST(SmoothJointUnbonded, NoInterlockingWhenBallNormalDiffersFromJointNormal) {
    // The point of the smooth joint (Mas Ivars 2011; PHYSICS.md 4.1): balls slide along the joint plane.
    // Ball 1 at the origin, ball 2 up and to the right, centre-to-centre direction 45 deg from the
    // horizontal joint's normal. Ball 2 slides in -x (over ball 1, its ball-ball overlap grows: a
    // ball-ball law would push it up), but the smooth joint only sees the joint normal: Fn is constant.
    const double r = 1e-3;
    const Vec3 x1{0, 0, 0};
    Vec3 x2{1.4e-3, 0, 1.4e-3};
    const JointSet set{0, 0, 1.0, 0.7e-3};  // horizontal plane z = 0.7 mm between the balls
    ASSERT_EQ(joint_plane_index(set, x1), -1);
    ASSERT_EQ(joint_plane_index(set, x2), 0);
    Joint j(seed_joint(false));
    j.nj = orient_joint_normal(joint_normal(set), joint_plane_index(set, x1), joint_plane_index(set, x2));
    EXPECT_DOUBLE_EQ(j.nj.z, 1.0);
    const double dclose = -10.0 / (j.m.kn * kArea);
    j.move(dclose * j.nj);
    x2 += dclose * j.nj;
    const double fn0 = j.s.fn;
    const double overlap0 = 2 * r - norm(x2 - x1);
    const Vec3 nc = normalized(x2 - x1);
    EXPECT_NEAR(std::acos(dot(nc, j.nj)) / deg, 45.0, 0.2);

    const Vec3 du{-1e-6, 0.3e-6, 0};  // parallel to the joint plane, not along the ball-ball tangent
    for (int i = 0; i < 200; ++i) {
        j.move(du);
        x2 += du;
        EXPECT_DOUBLE_EQ(j.s.fn, fn0);
        EXPECT_NEAR(j.s.fsx * j.nj.x + j.s.fsy * j.nj.y + j.s.fsz * j.nj.z, 0.0, 1e-15);  // in the plane
    }
    const double overlap1 = 2 * r - norm(x2 - x1);
    EXPECT_GT(overlap1, 5 * overlap0);  // the ball-ball overlap grew from 24 um to 159 um
    EXPECT_DOUBLE_EQ(j.s.fn, fn0);
    EXPECT_NEAR(j.shear(), j.m.friction * fn0, 1e-12);
    EXPECT_DOUBLE_EQ(j.s.un, dclose);  // no normal displacement along n_j
}

TEST(SmoothJointUnbonded, OpenAndReCloseReturnsToThePreviousForce) {
    // PHYSICS.md 4.3: the unbonded F_n comes from the total normal displacement, not from increments
    // reset on opening: F_n = kn A max(0, -u_n). Close by 5 um (10 N), open by d = 20 um, close by d.
    // (An incremental law reset on opening would end at kn A d = 40 N instead.)
    Joint j(seed_joint(false));
    j.move({0, 0, -5e-6});
    j.move({0.5e-7, 0, 0});  // a little shear force: 0.05 N
    const double fn0 = j.s.fn;
    EXPECT_NEAR(fn0, 10.0, 1e-9);
    EXPECT_NEAR(j.shear(), 0.05, 1e-12);
    const double d = 20e-6, step = d / 10;
    for (int i = 0; i < 10; ++i) {
        j.move({1e-7, 0, step});  // opening, and sliding while open
        if (j.s.un > 0) {
            EXPECT_DOUBLE_EQ(j.s.fn, 0.0);  // open: no force
            EXPECT_DOUBLE_EQ(j.shear(), 0.0);
        } else {
            EXPECT_NEAR(j.s.fn, -j.m.kn * kArea * j.s.un, 1e-9);
        }
    }
    EXPECT_NEAR(j.s.un, 15e-6, 1e-18);
    EXPECT_DOUBLE_EQ(j.s.fn, 0.0);
    for (int i = 0; i < 10; ++i) {
        j.move({0, 0, -step});
        if (j.s.un > 1e-18) EXPECT_DOUBLE_EQ(j.s.fn, 0.0);
        else EXPECT_NEAR(j.s.fn, -j.m.kn * kArea * j.s.un, 1e-9);
    }
    EXPECT_NEAR(j.s.fn, fn0, 1e-9);  // back to 10 N
    // Opening released the stored shear energy into slip: the books still balance
    // (the normal trapezoid is exact here because no step straddled the contact point u_n = 0).
    EXPECT_NEAR(j.work, j.strain() + j.slip, 1e-12);
}

TEST(SmoothJointUnbonded, DilationRaisesNormalForceByHandComputedStep) {
    // PHYSICS.md 4.3 (Mas Ivars 2011, PFC sj_da): on slip F_n += (|Fs*| - mu Fn)(kn/ks) tan psi.
    // Fn = 10 N, Fs = 0, du_s = 10 um: Fs* = ks A du = 10 N; mu Fn = 4.87733 N; excess 5.12267 N;
    // kn/ks = 2, tan 10 deg = 0.176327 -> Fn = 10 + 5.12267 * 2 * 0.176327 = 11.80653 N.
    SmoothJointModel m = seed_joint(false);
    m.dilation_angle = 10 * deg;
    Joint j(m);
    j.move({0, 0, -5e-6});
    const double fn0 = j.s.fn;
    EXPECT_NEAR(fn0, 10.0, 1e-9);
    j.move({10e-6, 0, 0});
    const double mu_fn = m.friction * fn0;
    const double excess = 10.0 - mu_fn;
    const double fn1 = fn0 + excess * (m.kn / m.ks) * std::tan(m.dilation_angle);
    EXPECT_NEAR(fn1, 11.80653, 1e-5);
    EXPECT_NEAR(j.s.fn, fn1, 1e-12);
    EXPECT_NEAR(j.shear(), mu_fn, 1e-12);  // the limit uses F_n before this step's dilation
    const double dd = excess / (m.ks * kArea) * std::tan(m.dilation_angle);  // opening forced by slip
    EXPECT_NEAR(j.s.dilation, dd, 1e-20);
    EXPECT_NEAR(j.last_dil, 0.5 * (fn0 + fn1) * dd, 1e-18);
    // Balance with dilation as a source (PHYSICS.md 5): work + dilation work = strain + slip.
    EXPECT_NEAR(j.work + j.dil, j.strain() + j.slip, 1e-15);

    // The dilated joint stays displacement-based: it opens when u_n passes u_d - u_n0 = 5 um + dd.
    j.move({0, 0, 5e-6 + dd + 1e-9});
    EXPECT_DOUBLE_EQ(j.s.fn, 0.0);
    j.move({0, 0, -1e-9 - 1e-6});
    EXPECT_NEAR(j.s.fn, m.kn * kArea * 1e-6, 1e-9);

    // No dilation angle: no change of F_n while sliding.
    Joint flat(seed_joint(false));
    flat.move({0, 0, -5e-6});
    flat.move({10e-6, 0, 0});
    EXPECT_DOUBLE_EQ(flat.s.fn, fn0);
    EXPECT_DOUBLE_EQ(flat.last_dil, 0.0);
}
