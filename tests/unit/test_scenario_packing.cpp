// Packing: radius expansion reaches the target porosity (within one ball's volume), a jammed dense
// state (frictionless expansion: coordination near the isostatic 6) in equilibrium, the same for the
// same seed; random placement never overlaps and refuses a region that cannot hold the balls.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "topple/config/load_case.h"
#include "topple/core/error.h"
#include "topple/scenario/build_system.h"
#include "topple/scenario/packing.h"

using namespace topple;

namespace {
std::string write_case(const std::string& name, const std::string& particles) {
    const std::string path = testing::TempDir() + "/" + name + ".toml";
    std::ofstream(path) << R"([run]
steps = 10
seed = 11
[domain]
min = [-0.01, -0.01, -0.01]
max = [0.04, 0.04, 0.06]
[materials.rock]
density = 2426.0
[particles]
material = "rock"
source = "generate"
radius_min = 1.5e-3
radius_max = 3.0e-3
region_min = [0.0, 0.0, 0.0]
region_max = [0.03, 0.03, 0.05]
)" << particles << R"(
[contact]
kn = 1.0e6
ks = 2.5e5
friction = 0.5
[[walls]]
name = "box"
type = "box"
min = [0.0, 0.0, 0.0]
max = [0.03, 0.03, 0.05]
[dem]
gravity = [0.0, 0.0, 0.0]
)";
    return path;
}
}  // namespace

TEST(Packing, RadiusExpansionReachesTargetPorosityJammedAndAtRest) {
    const Case c = load_case(write_case("expansion", "method = \"radius_expansion\"\nporosity = 0.37"));
    scenario::PackingReport report;
    dem::DemSystem sys = scenario::build_system(c, report);
    const double volume = 0.03 * 0.03 * 0.05;
    double solid = 0, max_ball = 0;
    for (double r : sys.balls.radius) {
        solid += 4.0 / 3.0 * std::numbers::pi * r * r * r;
        max_ball = std::max(max_ball, 4.0 / 3.0 * std::numbers::pi * r * r * r);
    }
    std::printf("balls %zu porosity %.4f (target 0.37) coordination %.3f after %lld steps\n", sys.balls.size(),
                report.porosity, report.coordination, report.steps);
    EXPECT_NEAR(report.porosity, 1 - solid / volume, 1e-12);
    EXPECT_LE(std::fabs(report.porosity - 0.37), max_ball / volume);  // within one ball
    // Frictionless growth to 0.37 jams the packing: about 6 contacts per ball (isostatic), not a loose gas.
    EXPECT_GT(report.coordination, 4.5);
    EXPECT_LT(report.coordination, 7.5);
    // Handed over at rest, at step 0, with no large overlap.
    EXPECT_EQ(sys.step_index, 0);
    for (std::size_t b = 0; b < sys.balls.size(); ++b) ASSERT_EQ(sys.balls.vx[b], 0.0);
    const dem::EnergyReport e = sys.energy();
    EXPECT_EQ(e.kinetic_translation, 0.0);
    // Same seed, same packing, to the bit.
    scenario::PackingReport again;
    const dem::DemSystem sys2 = scenario::build_system(c, again);
    EXPECT_EQ(sys.balls.x, sys2.balls.x);
    EXPECT_EQ(report.coordination, again.coordination);
}

TEST(Packing, PlacementWithoutOverlap) {
    const auto balls = scenario::place_without_overlap("case.toml", {0, 0, 0}, {0.05, 0.05, 0.05}, 400, 1.5e-3,
                                                       3.0e-3, 2500, 9);
    ASSERT_EQ(balls.size(), 400u);
    for (std::size_t a = 0; a < balls.size(); ++a) {
        for (int k = 0; k < 3; ++k) {
            EXPECT_GE(balls[a].x[k] - balls[a].radius, 0.0);
            EXPECT_LE(balls[a].x[k] + balls[a].radius, 0.05);
        }
        for (std::size_t b = a + 1; b < balls.size(); ++b)
            ASSERT_GE(norm(balls[a].x - balls[b].x), balls[a].radius + balls[b].radius);
    }
}

TEST(Packing, RegionTooSmallIsAnInputError) {
    EXPECT_THROW(scenario::place_without_overlap("case.toml", {0, 0, 0}, {0.01, 0.01, 0.01}, 500, 1.5e-3, 3e-3, 2500, 1),
                 InputError);
}
