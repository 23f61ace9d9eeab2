// Validation: a servo-controlled wall (dem/walls.h WallServo; PFC's servo mechanism, Potyondy 2012) holds its
// target stress on a packing, and the packing is then in static equilibrium under it.
//
// Reference: the servo law v = G (sigma_target - sigma) n with G = gain A / (sum kn dt) drives the wall until
// the balls push on it with sigma_target A; then, at rest, Newton's first law for the whole packing says the
// floor carries the weight plus the lid's load, F_floor = W + sigma_target A (the side walls and the lid are
// frictionless, so only the floor takes vertical load). Set-up: validation::settled_box (validate_floor_reaction's
// ~320 balls settled in a 0.1 x 0.1 m box, local damping 0.7), then the box's top face, 0.2 m up, becomes a servo
// wall with a target of 1 kPa (3.3 times the packing's own weight per area) and comes down at most 0.5 m/s. Checked: the lid's
// stress within 1e-3 of the target, the floor reaction within 5e-3 of W + sigma A, the lid at rest; and a lid
// with a target of 0 backs away (it does not pull).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "topple/dem/walls.h"
#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;
using topple::validation::rel_err;

TEST(ServoWall, HoldsItsStressAndThePackingCarriesItToTheFloor) {
    validation::SettledBox box = validation::settled_box();
    DemSystem& sys = box.sys;
    const double weight = box.weight;
    ASSERT_EQ(sys.walls[5].name, "box.zmax");
    ASSERT_EQ(box.floor, 4u);
    const double target = 1000.0, area = validation::SettledBox::width * validation::SettledBox::width;
    sys.walls[5].servo = {target, area, 0.5, 0.5};
    sys.update_servo_walls();  // the velocity for the first step (it touches nothing yet: the largest speed)
    EXPECT_NEAR(sys.walls[5].velocity.z, -0.5, 1e-15);

    long long steps = 0;
    double ratio = 1, stress_error = 1;
    while (steps < 400000) {
        for (int k = 0; k < 100; ++k) sys.step();
        steps += 100;
        ratio = sys.unbalanced_force_ratio();
        stress_error = rel_err(sys.walls[5].servo_measured, target);
        if (ratio < 1e-4 && stress_error < 1e-4) break;
    }
    const double floor_z = -sys.walls[4].force.z, expected = weight + target * area;
    std::printf("%lld steps: lid at z = %.5f m, its stress %.3f Pa (target %.0f), speed %.2e m/s; floor reaction "
                "%.5f N against W + sigma A = %.5f + %.5f N (rel err %.2e); unbalanced ratio %.2e\n",
                steps, sys.walls[5].point.z, sys.walls[5].servo_measured, target, norm(sys.walls[5].velocity), floor_z,
                weight, target * area, rel_err(floor_z, expected), ratio);
    EXPECT_LT(stress_error, 1e-3);
    EXPECT_LT(rel_err(floor_z, expected), 5e-3);
    EXPECT_LT(ratio, 1e-4);
    EXPECT_LT(norm(sys.walls[5].velocity), 1e-4) << "the lid is at rest once it holds the stress";
    EXPECT_LT(sys.walls[5].point.z, 0.08) << "the lid came down onto the packing";

    // Unloaded (target 0), the lid backs away from the balls until it no longer touches them: it never pulls.
    sys.walls[5].servo.stress = 0;
    for (int k = 0; k < 20000; ++k) sys.step();
    EXPECT_GE(sys.walls[5].servo_measured, 0.0);
    EXPECT_LT(sys.walls[5].servo_measured, 1e-3 * target);
    EXPECT_GE(sys.walls[5].velocity.z, 0.0);
}
