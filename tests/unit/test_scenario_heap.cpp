// The free-surface fit of a heap (scenario/heap.h): on synthetic cones of known angle built in code on
// a rough base of fixed balls it recovers the angle within 0.5 degrees, with a small spread over the
// sectors; balls below the base are not on the heap; too few balls is no fit; the array order does not
// matter; without a base the floor is the lowest ball.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "topple/scenario/heap.h"

using namespace topple;

namespace {

// The geometry of cases/repose.toml (tools/cases/make_repose_csv.py): a base of fixed balls of radius
// 2 mm on a hexagonal layer with 0.2 mm gaps, centres at z = 2 mm, and free balls of radii 1.8-2.2 mm on
// a jittered simple-cubic lattice of spacing 4.6 mm. A jitter of +-(4.6 - 2 x 2.2)/2 = 0.1 mm per axis
// keeps any two lattice neighbours from overlapping.
constexpr double kBaseRadius = 2.0e-3, kBaseGap = 0.2e-3;
constexpr double kRadiusMin = 1.8e-3, kRadiusMax = 2.2e-3;
constexpr double kSpacing = 4.6e-3, kJitter = 0.5 * (kSpacing - 2 * kRadiusMax);
constexpr double kDensity = 2500.0;
constexpr double kBaseTop = 2 * kBaseRadius;  // the top of the base: centres at z = r
constexpr double kConeRadius = 0.09;          // the cone's foot, inside the base's disc of 110 mm

double rad(double deg) { return deg * std::numbers::pi / 180.0; }

/// A hexagonal layer of fixed balls covering a disc of radius `disc` centred on the origin.
void add_base(dem::Particles& balls, long long& next_id, double disc) {
    const double pitch = 2 * kBaseRadius + kBaseGap, row = pitch * std::sqrt(3.0) / 2;
    const int rows = static_cast<int>(disc / row) + 1, columns = static_cast<int>(disc / pitch) + 1;
    for (int j = -rows; j <= rows; ++j)
        for (int i = -columns; i <= columns; ++i) {
            const double x = (i + 0.5 * (j & 1)) * pitch, y = j * row;
            if (std::hypot(x, y) > disc) continue;
            balls.add(next_id++, {x, y, kBaseRadius}, {}, {}, kBaseRadius, kDensity);
            balls.inv_mass.back() = 0, balls.inv_inertia.back() = 0;
        }
}

/// A cone of free balls of angle `theta_deg` on the floor z = floor_z, axis at the origin, foot radius
/// kConeRadius, surface floor_z + (kConeRadius - rho) tan(theta). It is filled column by column of a
/// jittered square lattice, from the top down: each column's top ball sits a random depth of up to about
/// a radius under the surface, as the top balls of a heap sit in the pockets of the ones below (a column
/// that ended anywhere up to a spacing under it would make a surface rougher than a poured heap's, and
/// horizontal layers would make it a staircase of terraces one spacing high). Columns are at least
/// 2 r_max apart horizontally, so no balls overlap. Returns the number of balls added.
int add_cone(dem::Particles& balls, long long& next_id, double theta_deg, double floor_z, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> jitter(-kJitter, kJitter), radius(kRadiusMin, kRadiusMax),
        depth(0, kRadiusMin);
    const double slope = std::tan(rad(theta_deg));
    auto surface = [&](double rho) { return floor_z + (kConeRadius - rho) * slope; };
    const int half = static_cast<int>(kConeRadius / kSpacing) + 1;
    int added = 0;
    for (int j = -half; j <= half; ++j)
        for (int i = -half; i <= half; ++i) {
            const double top_site = surface(std::hypot(i * kSpacing, j * kSpacing)) - kRadiusMax - kJitter - depth(rng);
            for (double site = top_site; site - kJitter - kRadiusMax >= floor_z; site -= kSpacing) {
                const double x = i * kSpacing + jitter(rng), y = j * kSpacing + jitter(rng), z = site + jitter(rng);
                const double r = radius(rng);
                if (z + r > surface(std::hypot(x, y))) continue;  // the jitter can push a top ball through it
                balls.add(next_id++, {x, y, z}, {}, {}, r, kDensity);
                ++added;
            }
        }
    return added;
}

struct SyntheticHeap {
    dem::Particles balls;
    int cone_balls = 0;
};

SyntheticHeap heap_on_base(double theta_deg, uint64_t seed = 7) {
    SyntheticHeap heap;
    long long next_id = 0;
    add_base(heap.balls, next_id, 0.11);
    heap.cone_balls = add_cone(heap.balls, next_id, theta_deg, kBaseTop, seed);
    return heap;
}

void expect_same_fit(const scenario::HeapFit& a, const scenario::HeapFit& b) {
    EXPECT_EQ(a.ok, b.ok);
    EXPECT_EQ(a.angle_deg, b.angle_deg);
    EXPECT_EQ(a.robust_angle_deg, b.robust_angle_deg);
    EXPECT_EQ(a.r_squared, b.r_squared);
    EXPECT_EQ(a.angle_sd_deg, b.angle_sd_deg);
    EXPECT_EQ(a.centre_x, b.centre_x);
    EXPECT_EQ(a.centre_y, b.centre_y);
    EXPECT_EQ(a.balls_on_heap, b.balls_on_heap);
    EXPECT_EQ(a.profile, b.profile);
}

}  // namespace

TEST(HeapFit, RecoversTheConeAngleOnARoughBase) {
    // Five cones per angle (seeds 1-5). Over seeds 1-20 the error of the angle has a mean of -0.1 degrees
    // (the inner bins hold fewer columns, so their highest top lies a little deeper) and a standard
    // deviation of 0.2 degrees: the 6 or 7 bins in the band each carry up to a radius of roughness. The
    // tolerance of 0.5 degrees is about 2.5 of those standard deviations.
    for (double theta : {20.0, 30.0, 40.0})
        for (uint64_t seed = 1; seed <= 5; ++seed) {
            SCOPED_TRACE(testing::Message() << "theta " << theta << " seed " << seed);
            const SyntheticHeap heap = heap_on_base(theta, seed);
            const scenario::HeapFit fit = scenario::fit_heap_surface(heap.balls, {});
            ASSERT_TRUE(fit.ok) << fit.reason;
            std::printf(
                "theta %.0f seed %d: angle %.3f (error %+.3f) robust %.3f (error %+.3f) r2 %.5f sector sd "
                "%.3f bins %d balls %d H %.4f toe %.4f sectors:",
                theta, static_cast<int>(seed), fit.angle_deg, fit.angle_deg - theta, fit.robust_angle_deg,
                fit.robust_angle_deg - theta, fit.r_squared, fit.angle_sd_deg, fit.bins_used, fit.balls_on_heap,
                fit.height, fit.toe_radius);
            for (double a : fit.sector_angle_deg) std::printf(" %.2f", a);
            std::printf("\n");
            // The reference is the cone's construction angle: every ball's top lies under the cone's surface,
            // the top of each column within about a radius of it.
            EXPECT_NEAR(fit.angle_deg, theta, 0.5);
            EXPECT_NEAR(fit.robust_angle_deg, theta, 0.5);
            EXPECT_GT(fit.r_squared, 0.99);
            // A sector sees an eighth of each ring: its points are rougher, but the sectors of a symmetric
            // cone agree to about half a degree (standard deviation; at most 0.8 over seeds 1-20).
            ASSERT_EQ(fit.sector_angle_deg.size(), 8u);
            for (double a : fit.sector_angle_deg) EXPECT_NEAR(a, theta, 2.5);
            EXPECT_LT(fit.angle_sd_deg, 1.0);
            EXPECT_EQ(fit.base_z, kBaseTop);
            EXPECT_EQ(fit.balls_on_heap, heap.cone_balls);
            EXPECT_LT(std::hypot(fit.centre_x, fit.centre_y), 1e-3);
            EXPECT_NEAR(fit.toe_radius, kConeRadius, 4e-3);  // the fitted line's foot is the cone's
            EXPECT_NEAR(fit.bin_width, 4 * 0.5 * (kRadiusMin + kRadiusMax), 0.1e-3);  // 2 x the mean diameter
        }
}

TEST(HeapFit, BallsBelowTheBaseAreNotOnTheHeap) {
    SyntheticHeap heap = heap_on_base(30.0);
    const scenario::HeapFit before = scenario::fit_heap_surface(heap.balls, {});
    ASSERT_TRUE(before.ok) << before.reason;
    // Balls that rolled off the base and fell to the floor below it, all on one side: on the heap they
    // would pull the axis towards them and put a ring of low surface points far out.
    long long next_id = 1000000;
    for (int k = 0; k < 60; ++k) {
        const double phi = 0.02 * k;
        heap.balls.add(next_id++, {0.13 * std::cos(phi), 0.13 * std::sin(phi), -0.02}, {}, {}, 2e-3, kDensity);
    }
    const scenario::HeapFit after = scenario::fit_heap_surface(heap.balls, {});
    expect_same_fit(before, after);
    EXPECT_EQ(after.balls_on_heap, heap.cone_balls);
}

TEST(HeapFit, TooFewBallsIsNoFit) {
    dem::Particles balls;
    long long next_id = 0;
    add_base(balls, next_id, 0.05);
    scenario::HeapFit fit = scenario::fit_heap_surface(balls, {});
    EXPECT_FALSE(fit.ok);
    EXPECT_NE(fit.reason.find("no free balls"), std::string::npos) << fit.reason;

    balls.add(next_id++, {0.01, 0.0, -0.01}, {}, {}, 2e-3, kDensity);  // fell below the base
    fit = scenario::fit_heap_surface(balls, {});
    EXPECT_FALSE(fit.ok);
    EXPECT_NE(fit.reason.find("no free ball has its centre above the base"), std::string::npos) << fit.reason;

    // A small pile: three balls on the base and one on top of them, all in the first bin (one point, not three).
    for (int k = 0; k < 3; ++k) {
        const double phi = 2 * std::numbers::pi * k / 3;
        balls.add(next_id++, {2.4e-3 * std::cos(phi), 2.4e-3 * std::sin(phi), kBaseTop + 2e-3}, {}, {}, 2e-3, kDensity);
    }
    balls.add(next_id++, {0, 0, kBaseTop + 5e-3}, {}, {}, 2e-3, kDensity);
    fit = scenario::fit_heap_surface(balls, {});
    EXPECT_FALSE(fit.ok);
    EXPECT_EQ(fit.balls_on_heap, 4);
    EXPECT_NE(fit.reason.find("radial bins"), std::string::npos) << fit.reason;

    scenario::HeapFitSettings bad;
    bad.fit_low = 0.9;
    fit = scenario::fit_heap_surface(heap_on_base(30.0).balls, bad);
    EXPECT_FALSE(fit.ok);
    EXPECT_NE(fit.reason.find("fit_low"), std::string::npos) << fit.reason;
}

TEST(HeapFit, TheOrderOfTheArraysDoesNotMatter) {
    SyntheticHeap heap = heap_on_base(40.0);
    const scenario::HeapFit before = scenario::fit_heap_surface(heap.balls, {});
    std::vector<uint32_t> reversed(heap.balls.size());
    for (std::size_t k = 0; k < reversed.size(); ++k) reversed[k] = static_cast<uint32_t>(reversed.size() - 1 - k);
    heap.balls.permute(reversed);
    expect_same_fit(before, scenario::fit_heap_surface(heap.balls, {}));
}

TEST(HeapFit, WithoutABaseTheFloorIsTheLowestBall) {
    dem::Particles balls;
    long long next_id = 0;
    add_cone(balls, next_id, 30.0, 0.0, 3);
    const scenario::HeapFit fit = scenario::fit_heap_surface(balls, {});
    ASSERT_TRUE(fit.ok) << fit.reason;
    double lowest = 1;
    for (std::size_t b = 0; b < balls.size(); ++b) lowest = std::min(lowest, balls.z[b] - balls.radius[b]);
    EXPECT_EQ(fit.base_z, lowest);
    EXPECT_NEAR(fit.angle_deg, 30.0, 0.5);
    std::printf("no base: angle %.3f base_z %.5f balls %d of %zu\n", fit.angle_deg, fit.base_z, fit.balls_on_heap,
                balls.size());
}
