// The slope builder (scenario/slope.h) on the small determinism slope (tests/determinism/slope_small.toml):
// the outline's geometry by hand (seed Table 2's shape: crest, a face at face_angle, the base), every ball
// under the outline, the fixed layer only at the bottom, the bulk density scaling exact, a joint plane
// through the toe, the gauges at their points, and the slope at rest at 1 g afterwards.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "topple/config/load_case.h"
#include "topple/dem/models/smooth_joint.h"
#include "topple/scenario/lab_test.h"
#include "topple/scenario/slope.h"

using namespace topple;
using namespace topple::scenario;

namespace {

const std::string kCase = std::string(TOPPLE_SOURCE_DIR) + "/tests/determinism/slope_small.toml";

double ball_volume(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }

}  // namespace

TEST(SlopeGeometry, OutlineByHand) {
    const Case c = load_case(kCase);
    const SlopeGeometry g = slope_geometry(c);
    const double run = 0.08 / std::tan(61 * std::numbers::pi / 180);  // the face's horizontal extent
    EXPECT_DOUBLE_EQ(g.x_crest, 0.05);
    EXPECT_NEAR(g.x_toe, 0.05 + run, 1e-15);
    EXPECT_NEAR(g.x_front, 0.05 + run + 0.02, 1e-15);
    EXPECT_DOUBLE_EQ(g.z_base, 0.02);
    EXPECT_DOUBLE_EQ(g.z_top, 0.10);
    EXPECT_DOUBLE_EQ(g.surface_z(0.01), 0.10);
    EXPECT_NEAR(g.surface_z(0.05 + 0.5 * run), 0.06, 1e-15);
    EXPECT_DOUBLE_EQ(g.surface_z(g.x_toe + 0.01), 0.02);
    // base + crest rectangle + the triangle under the face
    EXPECT_NEAR(g.area(), g.x_front * 0.02 + 0.05 * 0.08 + 0.5 * run * 0.08, 1e-15);
    // The block the loader made holds the outline.
    EXPECT_NEAR(c.particles.region_max.x, g.x_front, 1e-15);
    EXPECT_DOUBLE_EQ(c.particles.region_max.y, 0.011);
    EXPECT_NEAR(c.particles.region_max.z, 0.10, 1e-15);
}

TEST(SlopeBuilder, BallsUnderTheOutlineFixedBottomBulkDensityJointsThroughTheToe) {
    // bulk_density: the balls are scaled so that mass / (outline area x thickness) is exactly it.
    Case c = load_case(kCase, {"slope.bulk_density=2430.0"});
    SlopeReport report;
    const dem::DemSystem s = build_slope(c, report);
    const SlopeGeometry g = slope_geometry(c);
    const dem::Particles& p = s.balls;
    ASSERT_GT(p.size(), 500u);
    EXPECT_EQ(report.balls, static_cast<long long>(p.size()));

    double mass = 0, solid = 0;
    long long fixed = 0;
    for (std::size_t b = 0; b < p.size(); ++b) {
        // x0 is the 1 g state; at rest the balls have hardly moved from where they were carved.
        EXPECT_LE(p.z0[b], g.surface_z(p.x0[b]) + 1e-4) << b;
        mass += p.mass[b];
        solid += ball_volume(p.radius[b]);
        if (p.is_fixed(b)) {
            ++fixed;
            EXPECT_LT(p.z[b], 2 * c.particles.radius_max) << "fixed balls are the bottom layer only";
        }
    }
    EXPECT_EQ(fixed, report.fixed_balls);
    EXPECT_GT(fixed, 10);
    const double volume = g.area() * g.thickness;
    EXPECT_NEAR(mass / volume, 2430.0, 2430.0 * 1e-12);
    EXPECT_NEAR(report.bulk_density, 2430.0, 2430.0 * 1e-12);
    EXPECT_NEAR(report.ball_density, 2430.0 * volume / solid, 1e-9 * report.ball_density);

    // A plane of the anti-dip set passes through the toe: the toe's signed distance to the planes is a
    // whole number of spacings.
    ASSERT_EQ(s.settings.joints.size(), 1u);
    const dem::JointSet& set = s.settings.joints[0].planes;
    const double d = dot(dem::joint_normal(set), Vec3{g.x_toe, 0, g.z_base}) - set.offset;
    EXPECT_NEAR(d / set.spacing - std::round(d / set.spacing), 0.0, 1e-9);

    // At rest at 1 g: the equilibrium reached its ratio, and the loading starts at step 0.
    EXPECT_LT(report.equilibrium_ratio, c.slope.equilibrium_ratio * 1.0000001);
    EXPECT_EQ(s.step_index, 0);
    EXPECT_DOUBLE_EQ(s.settings.gravity.z, -9.81);

    // The gauges: A at the crest edge, B half-way up the face, each with balls near its point.
    const std::vector<SlopeGauge> gauges = slope_gauges(g, p, 2 * c.particles.radius_max);
    ASSERT_GE(gauges.size(), 2u);
    EXPECT_EQ(gauges[0].name, "A");
    EXPECT_DOUBLE_EQ(gauges[0].x, g.x_crest);
    EXPECT_DOUBLE_EQ(gauges[0].z, g.z_top);
    EXPECT_EQ(gauges[1].name, "B");
    EXPECT_NEAR(gauges[1].z, 0.5 * (g.z_base + g.z_top), 1e-15);
    EXPECT_NEAR(gauges[1].x, 0.5 * (g.x_crest + g.x_toe), 1e-15);
    for (const SlopeGauge& gauge : gauges) {
        EXPECT_FALSE(gauge.balls.empty()) << gauge.name;
        for (std::size_t b : gauge.balls) EXPECT_FALSE(p.is_fixed(b));
        EXPECT_EQ(gauge_displacement(gauge, p), gauge_displacement(gauge, p));  // finite
    }
}

TEST(SlopeBuilder, RigidBaseFixesTheWholeBase) {
    Case c = load_case(kCase, {"slope.base=\"rigid\"", "slope.equilibrium_cycles=100"});  // no need to settle
    SlopeReport report;
    const dem::DemSystem s = build_slope(c, report);
    const dem::Particles& p = s.balls;
    long long fixed = 0;
    for (std::size_t b = 0; b < p.size(); ++b) {
        // Fixed balls stay where they were carved; the free ones may have settled by far less than 0.1 mm.
        if (p.is_fixed(b)) {
            ++fixed;
            EXPECT_LT(p.z[b], 0.02) << b;
        } else {
            EXPECT_GT(p.z0[b], 0.02 - 1e-4) << b;
        }
    }
    EXPECT_EQ(fixed, report.fixed_balls);
    EXPECT_GT(fixed, 50);
}

TEST(SlopeBuilder, PackingCacheGivesTheFreshBalls) {
    // A slope built from a cached packing (`--packing-cache`) is the slope built afresh, to the bit: the
    // packing file keeps the masses and inertias the overlap reduction gave the balls (it recomputes them
    // with r*r*r grouped otherwise than Particles::add), and the bulk density scale sums those masses.
    // Format version 1 derived them again, and a quick slope of seed 2 from the cache failed at 91 g against
    // 86 g fresh. The reference is the fresh build itself: the cache must not change what it caches.
    const std::string cache = testing::TempDir() + "/slope_packing_cache";
    std::filesystem::remove_all(cache);
    Case c = load_case(kCase, {"slope.bulk_density=2430.0", "slope.equilibrium_cycles=200"});
    Case block = c;
    block.dem.gravity = {};
    PackingReport fresh_report, written_report, read_report;
    const dem::DemSystem fresh = pack_lab_box(block, fresh_report);
    ASSERT_GT(fresh_report.steps, 1000) << "no overlap reduction rounds: the test would not see the masses";
    const dem::DemSystem written = pack_lab_box(block, written_report, cache);
    const dem::DemSystem read = pack_lab_box(block, read_report, cache);
    ASSERT_EQ(std::distance(std::filesystem::directory_iterator(cache), std::filesystem::directory_iterator()), 1);
    for (const dem::DemSystem* s : {&written, &read}) {
        EXPECT_EQ(s->balls.x, fresh.balls.x);
        EXPECT_EQ(s->balls.radius, fresh.balls.radius);
        EXPECT_EQ(s->balls.density, fresh.balls.density);
        EXPECT_EQ(s->balls.mass, fresh.balls.mass);
        EXPECT_EQ(s->balls.inv_mass, fresh.balls.inv_mass);
        EXPECT_EQ(s->balls.inv_inertia, fresh.balls.inv_inertia);
    }
    EXPECT_EQ(read_report.porosity, fresh_report.porosity);
    EXPECT_EQ(read_report.steps, fresh_report.steps);

    SlopeReport a, b;
    const dem::DemSystem slope_fresh = build_slope(c, a);
    const dem::DemSystem slope_cached = build_slope(c, b, cache);
    EXPECT_EQ(a.ball_density, b.ball_density);
    EXPECT_EQ(slope_cached.balls.mass, slope_fresh.balls.mass);
    EXPECT_EQ(slope_cached.balls.x, slope_fresh.balls.x);
}
