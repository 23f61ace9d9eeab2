// Validation: a pair's law follows the rock it belongs to, not the fixed joint planes (PHYSICS.md 4.4), and
// joint rows in the automatic timestep (PHYSICS.md 1.4).
//
// 1. Membership by ball. A vertical joint plane x = 0 (dip 90 deg, dip direction 90 deg, a single plane)
//    separates two bonded columns of balls (R = 2 mm, pitch 1.98 R, so neighbours touch and are bonded):
//    column A just left of the plane and column C just right of it; a third column B, left of A, belongs
//    to A's slab but starts half a pitch higher, out of reach of A (no pair, no bond). Every ball is driven
//    (fixed, prescribed velocity). During 2,000 steps the whole rock moves +x by 1.5 R, so that the plane
//    x = 0 ends up between B and A, inside the left slab; C slides +z along the joint by two pitches, so
//    that each A ball meets two new C balls; and B slides -z by half a pitch, so that each B ball meets its A
//    neighbour. Classified by the centres against the fixed plane, the new A-C pairs (both now at x > 0)
//    would be linear rows and the new A-B pairs (either side of x = 0) joint rows. Classified by the slab
//    each ball had at installation (Particles::joint_slab), every A-C pair is a joint row and every A-B
//    pair a linear row. Checked after every step: no joint row joins balls of one slab, no linear row
//    crosses the joint; at the end the A-C pairs that touch are active joint rows (normal +x from the left
//    slab to the right) and the A-B pairs that touch are linear rows.
// 2. Timestep. A pair held only by a joint row: k_tran = (kn + ks) A, and the rotational stiffness has the
//    lever arm of both springs, k_rot = (kn + ks) A R^2 (the joint normal is not along the centre line);
//    dt = f_s min(sqrt(m/k_tran), sqrt(I/k_rot)) exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kR = 2e-3;
constexpr double kRho = 2500.0;
constexpr double kPitch = 1.98 * kR;  // neighbours overlap by 0.02 R
constexpr int kRows = 8;
// Ids: column A (left slab, at the joint), B (left slab, behind A), C (right slab).
constexpr long long kA = 0, kB = 100, kC = 200;

char column_of(long long id) { return id >= kC ? 'C' : id >= kB ? 'B' : 'A'; }
bool left_slab(long long id) { return column_of(id) != 'C'; }

SmoothJointModel unbonded_joint() {
    SmoothJointModel m;
    m.kn = 2e11, m.ks = 1e11;
    m.friction = 0.5;
    return m;
}

}  // namespace

TEST(JointMembership, NewPairsFollowTheBallsSlabsNotTheFixedPlanes) {
    DemSystem s;
    s.settings = validation::fixed_step_settings(1e-6, {0, 0, 0}, {-0.05, -0.05, -0.05}, {0.05, 0.05, 0.1}, 0.1 * kR);
    s.settings.contact = validation::linear_model(1e5, 1e5, 0.5);
    s.settings.bond.emod = 1e9, s.settings.bond.kratio = 2.5;
    JointSetModel js;
    js.planes = {0.5 * kPi, 0.5 * kPi, 0.0, 0.0};  // the vertical plane x = 0, normal +x
    js.law = unbonded_joint();
    s.settings.joints.push_back(js);
    for (int k = 0; k < kRows; ++k) {
        s.balls.add(kA + k, {-0.5 * kPitch, 0, kPitch * k}, {}, {}, kR, kRho);
        s.balls.add(kB + k, {-1.5 * kPitch, 0, kPitch * (k + 0.5)}, {}, {}, kR, kRho);
        s.balls.add(kC + k, {0.5 * kPitch, 0, kPitch * k}, {}, {}, kR, kRho);
    }
    s.initialize();
    BondInstallation inst;
    inst.tensile_strength = inst.cohesion = 1e12;
    const std::size_t bonds = s.install_bonds(inst);
    EXPECT_EQ(bonds, static_cast<std::size_t>(3 * (kRows - 1)));  // along each column; none across the joint
    ASSERT_EQ(s.joints.size(), static_cast<std::size_t>(kRows));   // A_k - C_k
    // Every ball driven: the rock moves +x by 1.5 R, C slides +z two pitches, B -z half a pitch.
    const long long steps = 2000;
    const double duration = steps * s.dt;
    Particles& p = s.balls;
    for (std::size_t b = 0; b < p.size(); ++b) {
        validation::fix_ball(p, b);
        const char col = column_of(p.id[b]);
        p.vx[b] = 1.5 * kR / duration;
        p.vz[b] = col == 'C' ? 2 * kPitch / duration : col == 'B' ? -0.5 * kPitch / duration : 0.0;
    }
    std::size_t wrong_joint = 0, wrong_linear = 0, joint_rows_seen = 0;
    for (long long k = 0; k < steps; ++k) {
        s.step();
        for (std::size_t r = 0; r < s.joints.size(); ++r)
            wrong_joint += left_slab(p.id[s.joints.i[r]]) == left_slab(p.id[s.joints.j[r]]) ? 1 : 0;
        for (std::size_t r = 0; r < s.contacts.size(); ++r)
            wrong_linear += left_slab(p.id[s.contacts.i[r]]) != left_slab(p.id[s.contacts.j[r]]) ? 1 : 0;
        joint_rows_seen += s.joints.size();
    }
    // The fixed plane now runs between B and A, inside the left slab.
    for (std::size_t b = 0; b < p.size(); ++b)
        EXPECT_EQ(p.x[b] > 0, column_of(p.id[b]) != 'B') << "ball " << p.id[b];
    std::size_t touching_ac = 0, touching_ab = 0;
    for (std::size_t r = 0; r < s.joints.size(); ++r) {
        const uint32_t i = s.joints.i[r], j = s.joints.j[r];
        if (norm(p.position(j) - p.position(i)) >= 2 * kR) continue;
        ++touching_ac;
        EXPECT_TRUE(s.joints.active[r]);
        const double from_left_to_right = left_slab(p.id[i]) ? 1.0 : -1.0;  // i's side to j's side
        EXPECT_NEAR(s.joints.njx[r], from_left_to_right, 1e-12);
    }
    for (std::size_t r = 0; r < s.contacts.size(); ++r) {
        const char ci = column_of(p.id[s.contacts.i[r]]), cj = column_of(p.id[s.contacts.j[r]]);
        if (ci != cj && s.contacts.normal_force[r] > 0) ++touching_ab;
    }
    std::printf("after a 1.5 R shift across the plane and a %.2f R slide along the joint: %zu touching A-C pairs "
                "(joint rows), %zu touching A-B pairs (linear rows); rows on the wrong side over %lld steps: %zu "
                "joint, %zu linear (%zu joint rows seen)\n",
                2 * kPitch / kR, touching_ac, touching_ab, steps, wrong_joint, wrong_linear, joint_rows_seen);
    EXPECT_EQ(wrong_joint, 0u);
    EXPECT_EQ(wrong_linear, 0u);
    EXPECT_EQ(touching_ac, static_cast<std::size_t>(kRows - 2));  // A_k + 2 meets C_k
    EXPECT_EQ(touching_ab, static_cast<std::size_t>(kRows));      // B_k meets A_k
}

TEST(JointMembership, JointRowsCountBothSpringsInTheRotationalStiffness) {
    DemSystem s;
    s.settings = validation::fixed_step_settings(1e-7, {0, 0, 0}, {-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05}, 0.1 * kR);
    s.settings.timestep_auto = true;
    s.settings.contact = validation::linear_model(1e5, 1e5, 0.5);
    JointSetModel js;
    js.planes = {0.0, 0.0, 0.0, 0.0};  // the horizontal plane z = 0
    js.law = unbonded_joint();
    s.settings.joints.push_back(js);
    s.balls.add(1, {0, 0, -0.99 * kR}, {}, {}, kR, kRho);
    s.balls.add(2, {0, 0, 0.99 * kR}, {}, {}, kR, kRho);
    s.initialize();
    ASSERT_EQ(s.joints.size(), 1u);
    ASSERT_EQ(s.contacts.size(), 0u);
    const double area = kPi * kR * kR;
    const double k_joint = (js.law.kn + js.law.ks) * area;
    const double m = s.balls.mass[0], inertia = 0.4 * m * kR * kR;
    const double expected = 0.8 * std::fmin(std::sqrt(m / k_joint), std::sqrt(inertia / (k_joint * kR * kR)));
    const double shear_only = 0.8 * std::sqrt(inertia / (js.law.ks * area * kR * kR));
    std::printf("joint pair: dt = %.6e s (expected %.6e; with the shear spring's lever arm only %.6e)\n", s.dt,
                expected, shear_only);
    EXPECT_NEAR(s.dt, expected, 1e-12 * expected);
}

TEST(JointMembership, AnEndedJointContactLoadsNothing) {
    // PHYSICS.md 4.3: an unbonded joint contact ends when the balls have slid past each other along the joint
    // (the discs projected on the plane no longer overlap), and its force goes at once. Ball B (right slab) is
    // pressed 0.01 R into the plane against a fixed ball A (left slab), slid +z along the joint until the
    // contact ends, then held still: from the step the contact ends, neither ball feels a force, and the ended
    // row's j side stays zero while no rebuild (a large skin: none in the slide and the hold) drops the row.
    DemSystem s;
    s.settings = validation::fixed_step_settings(1e-6, {0, 0, 0}, {-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05}, 6 * kR);
    s.settings.contact = validation::linear_model(1e5, 1e5, 0.5);
    JointSetModel js;
    js.planes = {0.5 * kPi, 0.5 * kPi, 0.0, 0.0};  // the vertical plane x = 0, normal +x
    js.law = unbonded_joint();
    s.settings.joints.push_back(js);
    s.balls.add(0, {-0.99 * kR, 0, 0}, {}, {}, kR, kRho);
    s.balls.add(1, {0.99 * kR, 0, 0}, {}, {}, kR, kRho);
    s.initialize();
    Particles& p = s.balls;
    validation::fix_ball(p, 0), validation::fix_ball(p, 1);
    const std::size_t b = p.id[0] == 1 ? 0 : 1;  // ball B's index
    auto force_on = [&](std::size_t k) { return std::hypot(p.fx[k], p.fy[k], p.fz[k]); };
    // Press: 100 steps at -x, 0.01 R in all.
    p.vx[b] = -0.01 * kR / (100 * s.dt);
    for (int k = 0; k < 100; ++k) s.step();
    p.vx[b] = 0;
    ASSERT_EQ(s.joints.size(), 1u);
    ASSERT_TRUE(s.joints.active[0]);
    const double pressed = s.joints.state[0].fn;
    EXPECT_NEAR(pressed, unbonded_joint().kn * s.joints.area[0] * 0.01 * kR, 1e-6 * pressed);
    // Slide +z at 0.002 R a step until the contact ends (a tangential offset past 2 R: about 1,000 steps).
    p.vz[b] = 0.002 * kR / s.dt;
    const long long rebuilds = s.rebuilds;
    double loaded_before_end = 0;
    int slide = 0;
    for (; slide < 2000 && s.joints.active[0]; ++slide) {
        loaded_before_end = force_on(b);
        s.step();
    }
    p.vz[b] = 0;
    ASSERT_FALSE(s.joints.active[0]) << "the joint contact did not end in the slide";
    EXPECT_GT(loaded_before_end, 0.5 * pressed);  // the contact was carrying its load when it ended
    for (int k = 0; k < 50; ++k) {
        EXPECT_EQ(force_on(0), 0.0) << "hold step " << k;
        EXPECT_EQ(force_on(b), 0.0) << "hold step " << k;
        s.step();
    }
    EXPECT_EQ(s.rebuilds, rebuilds);  // the ended row was never dropped by a rebuild
    ASSERT_EQ(s.joints.size(), 1u);
    const SideForce& f = s.joints.second_force[s.joints.second_slot[0]];
    EXPECT_EQ(std::hypot(f.fx, f.fy, f.fz), 0.0);
    std::printf("pressed %.4g N, slid %d steps until the joint contact ended (load then %.4g N); after it: no force\n",
                pressed, slide, loaded_before_end);
}
