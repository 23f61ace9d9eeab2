// Validation: a settled packing carries its own weight on the floor.
//
// Reference: static equilibrium (Newton's first law for the whole packing): when every ball is at
// rest, the external forces on the packing sum to zero, so the walls' reactions balance the total
// weight. The side walls are frictionless (friction = 0): a frictionless vertical wall can only push
// horizontally, so the floor alone carries the weight, F_floor,z = sum m g. (With frictional side
// walls part of the weight hangs on the walls by friction, the Janssen effect, and the floor
// reaction is smaller: that is why the side walls are smooth here.) The floor and the ball-ball
// contacts are frictional (mu = 0.5).
//
// Set-up: ~320 polydisperse balls (R in [0.8, 1] x 5 mm) on a loose lattice drop into a 0.1 x 0.1 m
// box and settle with PFC local damping 0.7 and gravity -9.81 z, until the unbalanced-force ratio is
// below 1e-4. Checked: |F_floor,z - W| / W < 0.5% (W = sum m g), and the side walls carry no
// vertical force.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>

#include "topple/dem/walls.h"
#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;
using topple::validation::rel_err;

namespace {

double uniform(std::mt19937_64& g, double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(g() >> 11) * 0x1.0p-53;
}

}  // namespace

TEST(FloorReaction, SettledPackingWeighsOnTheFloor) {
    const double radius = 0.005, density = 2500.0, kn = 1e4, g = 9.81;
    const double width = 0.1, height = 0.2;
    const double dt = 0.2 * std::sqrt(validation::sphere_mass(0.8 * radius, density) / kn);
    DemSystem sys;
    sys.settings = validation::fixed_step_settings(dt, {0, 0, -g}, {-0.01, -0.01, -0.01},
                                                   {width + 0.01, width + 0.01, height + 0.01}, 0.1 * radius);
    sys.settings.local_damping = 0.7;
    sys.settings.contact = validation::linear_model(kn, 0.5 * kn, 0.5);
    sys.walls = box_walls("box", {0, 0, 0}, {width, width, height}, {0, 0, 0},
                          validation::linear_model(kn, 0.5 * kn, 0.0));
    Wall* floor = nullptr;
    for (Wall& w : sys.walls)
        if (w.name == "box.zmin") floor = &w;
    ASSERT_NE(floor, nullptr);
    floor->contact.friction = 0.5;  // the floor may be frictional; the side walls are not

    std::mt19937_64 rng(2024);
    const int per_side = 8, layers = 5;
    const double spacing = width / per_side;
    long long id = 0;
    double weight = 0;
    for (int k = 0; k < layers; ++k)
        for (int i = 0; i < per_side; ++i)
            for (int j = 0; j < per_side; ++j) {
                const Vec3 pos{(i + 0.5) * spacing, (j + 0.5) * spacing, radius + 0.002 + k * spacing};
                const Vec3 vel{uniform(rng, -0.05, 0.05), uniform(rng, -0.05, 0.05), 0};
                const double r = radius * uniform(rng, 0.8, 1.0);
                sys.balls.add(id++, pos, vel, {0, 0, 0}, r, density);
                weight += validation::sphere_mass(r, density) * g;
            }
    sys.initialize();

    double ratio = 1;
    long long steps = 0;
    const long long max_steps = 200000;
    while (steps < max_steps) {
        for (int k = 0; k < 100; ++k) sys.step();
        steps += 100;
        ratio = sys.unbalanced_force_ratio();
        if (steps > 2000 && ratio < 1e-4) break;
    }
    const EnergyReport e = sys.energy();
    const double floor_z = -floor->force.z;  // force of the balls on the floor is -z; the reaction +z
    double side_z = 0;
    for (const Wall& w : sys.walls)
        if (&w != floor) side_z += std::fabs(w.force.z);
    std::printf("%zu balls, %lld steps (dt %.3e s, t = %.3f s): unbalanced-force ratio %.2e, kinetic energy %.3e J; "
                "floor reaction %.6f N vs weight %.6f N: rel err %.2e (tolerance 5e-3); |vertical force on the side "
                "walls| %.2e N; %zu ball-ball and %zu ball-wall contacts\n",
                sys.balls.size(), steps, dt, sys.time, ratio, e.kinetic_translation + e.kinetic_rotation, floor_z,
                weight, rel_err(floor_z, weight), side_z, sys.active_contacts(), sys.active_wall_contacts());
    EXPECT_LT(ratio, 1e-4) << "the packing did not settle";
    EXPECT_LT(rel_err(floor_z, weight), 5e-3);
    EXPECT_LT(side_z, 1e-9 * weight);
}
