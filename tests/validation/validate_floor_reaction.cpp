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
#include <cstdio>
#include <string>

#include "topple/dem/walls.h"
#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;
using topple::validation::rel_err;

TEST(FloorReaction, SettledPackingWeighsOnTheFloor) {
    validation::SettledBox box = validation::settled_box();
    DemSystem& sys = box.sys;
    const Wall* floor = &sys.walls[box.floor];
    const double weight = box.weight, ratio = box.ratio, dt = box.dt;
    const long long steps = box.steps;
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
