// A contact that opens loses its force and shear history (PHYSICS.md 2: the shear spring exists only while the
// balls touch; PFC deletes the contact, LIGGGHTS clears the history), also when it opens at the step of a
// neighbour-list rebuild, which carries only the shear history of the pairs that stay in the list: the row must
// still be known as loaded there, or its old shear force would come back when the balls touch again.
#include <gtest/gtest.h>

#include <cmath>

#include "topple/dem/dem_system.h"

using namespace topple;
using namespace topple::dem;

namespace {

constexpr double kR = 0.01, kDensity = 2500, kDt = 1e-6, kSkin = 0.2 * kR;

LinearModel sticky_model() {
    LinearModel m;
    m.kn = 1e6, m.ks = 1e6, m.friction = 0.5;
    return m;
}

/// No gravity, no damping, a fixed step: the contacts alone move the balls.
DemSettings free_space() {
    DemSettings s;
    s.timestep_auto = false;
    s.timestep = kDt;
    s.gravity = {0, 0, 0};
    s.domain_min = {-1, -1, -1};
    s.domain_max = {1, 1, 1};
    s.skin = kSkin;
    s.local_damping = 0;
    s.contact = sticky_model();
    return s;
}

DemSystem sliding_pair() {
    DemSystem sys;
    sys.settings = free_space();
    // Overlapping by 1e-4 R, ball 1 moving across the normal: the shear spring loads.
    sys.balls.add(0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, kR, kDensity);
    sys.balls.add(1, {2 * kR - 1e-6, 0, 0}, {0, 1e-3, 0}, {0, 0, 0}, kR, kDensity);
    sys.initialize();
    for (int k = 0; k < 20; ++k) sys.step();
    return sys;
}

}  // namespace

TEST(ContactOpening, ShearHistoryGoesWhenTheBallsPartAtARebuild) {
    DemSystem sys = sliding_pair();
    ASSERT_EQ(sys.contacts.size(), 1u);
    ASSERT_GT(std::fabs(sys.contacts.sy[0]), 0.0) << "the shear spring should be loaded";
    // Ball 1 moves 0.7 skin away within one step: more than half the skin, so the step rebuilds the list, and
    // the pair (2R + 0.7 skin apart) stays in it, apart.
    sys.balls.x[1] += 0.7 * kSkin;
    sys.step();
    ASSERT_EQ(sys.contacts.size(), 1u) << "the pair should still be in the Verlet list";
    EXPECT_EQ(sys.contacts.normal_force[0], 0.0);
    EXPECT_EQ(sys.contacts.sx[0], 0.0);
    EXPECT_EQ(sys.contacts.sy[0], 0.0);
    EXPECT_EQ(sys.contacts.sz[0], 0.0);
    // Back in touch: the shear force starts from nothing, one step's increment k_s |v_t| dt.
    sys.balls.x[1] -= 0.7 * kSkin;
    sys.step();
    const double increment = sticky_model().ks * 1e-3 * kDt;
    EXPECT_LE(std::fabs(sys.contacts.sy[0]), 1.5 * increment);
}

TEST(ContactOpening, WallShearHistoryGoesWhenTheBallLeavesAtARebuild) {
    DemSystem sys;
    sys.settings = free_space();
    sys.walls.push_back({"floor", {0, 0, 0}, {0, 0, 1}, {0, 0, 0}, sticky_model(), {}, 0, {}, 0});
    sys.balls.add(0, {0, 0, kR - 1e-6}, {1e-3, 0, 0}, {0, 0, 0}, kR, kDensity);
    sys.initialize();
    for (int k = 0; k < 20; ++k) sys.step();
    ASSERT_EQ(sys.wall_contacts.size(), 1u);
    ASSERT_GT(std::fabs(sys.wall_contacts.sx[0]), 0.0);
    sys.balls.z[0] += 0.7 * kSkin;
    sys.step();
    ASSERT_EQ(sys.wall_contacts.size(), 1u);
    EXPECT_EQ(sys.wall_contacts.sx[0], 0.0);
    EXPECT_EQ(sys.wall_contacts.fx[0], 0.0);
    EXPECT_EQ(sys.wall_contacts.normal_force[0], 0.0);
}
