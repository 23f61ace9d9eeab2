// The linear contact law (dem/models/linear.h) against hand-computed numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "topple/dem/models/linear.h"

using namespace topple::dem;

namespace {
LinearInput base_input() {
    LinearInput in{};
    in.nx = 0, in.ny = 0, in.nz = 1;
    in.overlap = 1e-4;
    in.kn = 1e5, in.ks = 5e4;
    in.friction = 0.5;
    in.dashpot_tension = true;
    in.dt = 1e-5;
    return in;
}
}  // namespace

TEST(LinearModel, NormalSpringOnly) {
    LinearInput in = base_input();
    double sx = 0, sy = 0, sz = 0;
    const LinearOutput out = linear_force(in, sx, sy, sz);
    EXPECT_DOUBLE_EQ(out.fz, 1e5 * 1e-4);  // F_n = k_n delta_n = 10 N, on body 2 along +n
    EXPECT_DOUBLE_EQ(out.fx, 0);
    EXPECT_DOUBLE_EQ(out.normal_force, 10.0);
    EXPECT_DOUBLE_EQ(out.slip_energy, 0);
}

TEST(LinearModel, ShearIncrementAndStick) {
    LinearInput in = base_input();
    in.vx = 0.01;  // body 2 slides +x relative to body 1
    double sx = 0, sy = 0, sz = 0;
    const LinearOutput out = linear_force(in, sx, sy, sz);
    // F_s = -k_s v_t dt = -5e4 * 0.01 * 1e-5 = -5e-3 N, below mu F_n = 5 N: sticks.
    EXPECT_DOUBLE_EQ(sx, -5e-3);
    EXPECT_DOUBLE_EQ(out.fx, -5e-3);
    EXPECT_DOUBLE_EQ(out.slip_energy, 0);
}

TEST(LinearModel, CoulombLimitAndSlipEnergy) {
    LinearInput in = base_input();
    in.vx = 100.0;  // increment -5e4*100*1e-5 = -50 N, limit 5 N
    double sx = -4.0, sy = 0, sz = 0;
    const LinearOutput out = linear_force(in, sx, sy, sz);
    EXPECT_NEAR(sx, -5.0, 1e-12);
    // Slip displacement: v dt + (F_new - F_old)/k_s = 1e-3 + (-5 + 4)/5e4 = 9.8e-4 m;
    // dissipated -1/2 (F_old + F_new) d_slip = 0.5 * 9 * 9.8e-4 = 4.41e-3 J.
    EXPECT_NEAR(out.slip_energy, 4.41e-3, 1e-12);
}

TEST(LinearModel, ShearForceRotatesIntoNewTangentPlaneKeepingMagnitude) {
    LinearInput in = base_input();
    const double a = 0.1;  // the normal tilted by 0.1 rad about y
    in.nx = std::sin(a), in.ny = 0, in.nz = std::cos(a);
    double sx = 2.0, sy = 0, sz = 0;
    linear_force(in, sx, sy, sz);
    EXPECT_NEAR(sx * in.nx + sz * in.nz, 0.0, 1e-12);          // in the tangent plane
    EXPECT_NEAR(std::sqrt(sx * sx + sy * sy + sz * sz), 2.0, 1e-12);  // magnitude kept
}

// PHYSICS.md 2.1: two touching balls spinning together about their normal (a rigid turn of the pair, no
// relative velocity at the contact) carry the stored shear force round with them. n = z, spin = ((w1 + w2)/2
// . n) dt = 1e-3 rad a step for 1,000 steps: F_s = 2 N (below mu F_n = 5 N) turns by 1000 atan(1e-3) about z
// (the first-order turn, rescaled to the old magnitude) and keeps its magnitude; nothing slips.
TEST(LinearModel, ShearForceTurnsWithTheRigidSpinOfThePair) {
    LinearInput in = base_input();
    in.spin = 1e-3;
    double sx = 2.0, sy = 0, sz = 0;
    for (int i = 0; i < 1000; ++i) {
        const LinearOutput out = linear_force(in, sx, sy, sz);
        ASSERT_EQ(out.slip_energy, 0.0);
        ASSERT_NEAR(out.fz, 10.0, 1e-12);
    }
    const double turn = 1000 * std::atan(1e-3);
    EXPECT_NEAR(sx, 2 * std::cos(turn), 1e-12);
    EXPECT_NEAR(sy, 2 * std::sin(turn), 1e-12);
    EXPECT_EQ(sz, 0.0);
    EXPECT_NEAR(std::sqrt(sx * sx + sy * sy), 2.0, 1e-12);
    EXPECT_NEAR(turn, 1.0, 1e-6);  // W t = 1 rad, less (W dt)^2/3 of it
}

TEST(LinearModel, DashpotCriticalAndGamma) {
    // 2 beta sqrt(m k) and gamma m
    EXPECT_DOUBLE_EQ(dashpot_coefficient(Dashpot::critical, 0.1, 2.0, 8.0), 2 * 0.1 * 4.0);
    EXPECT_DOUBLE_EQ(dashpot_coefficient(Dashpot::gamma, 8.6e3, 1e-4, 1e5), 0.86);
    EXPECT_DOUBLE_EQ(dashpot_coefficient(Dashpot::none, 0.5, 1, 1), 0);
}

TEST(LinearModel, NormalDashpotNoTensionClamps) {
    LinearInput in = base_input();
    in.vz = 10.0;  // separating fast
    in.cn = 1.0;   // dashpot pulls 10 N, spring pushes 10 N -> 0
    in.cn = 2.0;
    double sx = 0, sy = 0, sz = 0;
    EXPECT_LT(linear_force(in, sx, sy, sz).fz, 0);  // with tension allowed: net pull
    in.dashpot_tension = false;
    EXPECT_DOUBLE_EQ(linear_force(in, sx, sy, sz).fz, 0);
}

TEST(LinearModel, DeformabilityStiffness) {
    LinearModel m;
    m.deformability = true;
    m.emod = 1e9;
    m.kratio = 2.0;
    // ball-ball, R = 1 mm and 2 mm: A = pi (1e-3)^2, L = 3e-3 -> kn = pi e-6 * 1e9 / 3e-3
    const Stiffness s = linear_stiffness(m, 1e-3, 2e-3);
    EXPECT_NEAR(s.kn, std::numbers::pi * 1e-6 * 1e9 / 3e-3, 1e-6);
    EXPECT_NEAR(s.ks, s.kn / 2, 1e-9);
    // ball-wall: A = pi R^2, L = R -> kn = pi R E
    EXPECT_NEAR(linear_stiffness(m, 1e-3, 0).kn, std::numbers::pi * 1e-3 * 1e9, 1e-3);
}

TEST(LinearModel, StrainEnergy) {
    EXPECT_DOUBLE_EQ(linear_strain_energy(10.0, 4.0, 1e5, 5e4), 0.5 * (100.0 / 1e5 + 4.0 / 5e4));
}

// Rolling resistance, PFC rrlinear (linear.h): hand-computed numbers.
TEST(RollingResistance, StiffnessAndRadius) {
    // R_eff = R1 R2/(R1 + R2) = 1 * 2 / 3 mm; on a wall R1. kr = ks R_eff^2.
    EXPECT_DOUBLE_EQ(rolling_radius(1e-3, 2e-3), 2e-6 / 3e-3);
    EXPECT_DOUBLE_EQ(rolling_radius(1e-3, 0), 1e-3);
    EXPECT_DOUBLE_EQ(rolling_stiffness(5e4, 1e-3, 0), 5e4 * 1e-6);
}

TEST(RollingResistance, SpringIncrementIgnoresTwist) {
    // n = z; relative spin (3, 4, 7) rad/s: the bend part is (3, 4, 0), the twist 7 about n does not count.
    double mx = 0, my = 0, mz = 0;
    const double kr = 0.05, dt = 1e-5, limit = 1.0;
    const double e = rolling_resistance(mx, my, mz, 0, 0, 1, 0.0, 3, 4, 7, kr, limit, dt);
    EXPECT_DOUBLE_EQ(mx, -kr * 3 * dt);  // -1.5e-6 N m
    EXPECT_DOUBLE_EQ(my, -kr * 4 * dt);
    EXPECT_DOUBLE_EQ(mz, 0);
    EXPECT_DOUBLE_EQ(e, 0);  // elastic: nothing dissipated
}

TEST(RollingResistance, LimitAndDissipation) {
    // Stored moment (-4e-3, 0, 0), increment -kr w dt = -0.05 * 100 * 1e-3 = -5e-3 -> trial -9e-3, capped at
    // limit 5e-3. Slip rotation: w dt + (M_new - M_old)/kr = 0.1 + (-5e-3 + 4e-3)/0.05 = 0.08 rad;
    // dissipated -1/2 (M_old + M_new) dtheta_slip = 0.5 * 9e-3 * 0.08 = 3.6e-4 J.
    double mx = -4e-3, my = 0, mz = 0;
    const double e = rolling_resistance(mx, my, mz, 0, 0, 1, 0.0, 100, 0, 0, 0.05, 5e-3, 1e-3);
    EXPECT_NEAR(mx, -5e-3, 1e-15);
    EXPECT_NEAR(e, 3.6e-4, 1e-15);
}

TEST(RollingResistance, StoredMomentTurnsWithTheFrameKeepingItsSize) {
    // The normal tilted by 0.1 rad and a rigid spin of 0.2 rad about it: the stored moment stays in the
    // contact plane with its magnitude, turned by the spin (no relative rotation, so no increment).
    const double a = 0.1;
    const double nx = std::sin(a), nz = std::cos(a);
    double mx = 2.0, my = 0, mz = 0;
    rolling_resistance(mx, my, mz, nx, 0, nz, 0.2, 0, 0, 0, 0.05, 10.0, 1e-3);
    EXPECT_NEAR(mx * nx + mz * nz, 0.0, 1e-12);
    EXPECT_NEAR(std::sqrt(mx * mx + my * my + mz * mz), 2.0, 1e-12);
    // first order: the turn about n moves it by atan(0.2) towards n x m (+y here)
    EXPECT_NEAR(std::atan2(my, std::sqrt(mx * mx + mz * mz)), std::atan(0.2), 1e-12);
}
