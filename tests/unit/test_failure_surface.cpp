// The failure surface and mode of a toppled slope (scenario/failure_surface.h), on synthetic slopes built in
// code (no DEM run): the geometry of the centrifuge models of Adhikary, Dyskin, Jewell & Stewart (1997) Rock
// Mech. Rock Eng. 30:75 (330 mm high, 61 degree face, joints 10 mm apart dipping 80 degrees into the slope),
// with the columns cut and moved on known planes. The angle of a known basal plane comes back within 0.5
// degrees; rigid short blocks are "block", long bent columns "flexural" (Goodman & Bray 1976); too few
// toppled columns is no fit; debris is left out; the order of the arrays does not matter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <numeric>
#include <random>

#include "topple/scenario/failure_surface.h"

using namespace topple;

namespace {

// Balls of radius 1.25 mm on a simple-cubic grid of pitch 2.5 mm (touching neighbours), two balls thick in
// y: four balls across a 10 mm column.
constexpr double kRadius = 1.25e-3, kPitch = 2 * kRadius, kDensity = 2650.0;
constexpr double kHeight = 0.330, kFaceDeg = 61, kSpacing = 0.010, kDipDeg = 80;
constexpr double kToeX = 0, kBaseZ = 0, kBaseDepth = 0.020, kFront = 0.020;
constexpr double kFixedBelow = kBaseZ - 0.015;  // the two lowest rows of the base are fixed
constexpr double kRotationDeg = 5;              // how far the toppled columns rotate

double rad(double deg) { return deg * std::numbers::pi / 180.0; }

struct Slope {
    dem::Particles balls;
    std::vector<std::pair<uint32_t, uint32_t>> bonds;
    scenario::SlopeGeometry geometry;
};

/// u = n . (p - toe), n = (-sin dip, cos dip): the coordinate normal to the joints; slab k is
/// [k s, (k + 1) s). n points into the slope, so a slab's downslope (+x) face is u = k s.
double joint_normal_coordinate(double x, double z) {
    return -std::sin(rad(kDipDeg)) * (x - kToeX) + std::cos(rad(kDipDeg)) * (z - kBaseZ);
}

/// The slope profile from x_back to the toe, on a base 20 mm deep that runs 20 mm past the toe; bonds between
/// touching neighbours inside a column (slab of joint set 0).
Slope build_slope(double x_back) {
    Slope slope;
    const double x_crest = kToeX - kHeight / std::tan(rad(kFaceDeg));
    slope.geometry = {x_back, x_crest, kToeX, kBaseZ, kBaseZ + kHeight, kDipDeg, kSpacing};
    const int nx = static_cast<int>((kToeX + kFront - x_back) / kPitch);
    const int nz = static_cast<int>((kHeight + kBaseDepth) / kPitch);
    std::vector<int> at(static_cast<std::size_t>(nx * nz * 2), -1);
    auto cell = [&](int i, int k, int j) { return static_cast<std::size_t>((i * nz + k) * 2 + j); };
    std::vector<long long> slabs;
    long long next_id = 0;
    for (int i = 0; i < nx; ++i)
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < 2; ++j) {
                const double x = x_back + kRadius + i * kPitch, z = kBaseZ - kBaseDepth + kRadius + k * kPitch;
                const bool in_base = z < kBaseZ;
                const bool in_slope = z < kBaseZ + kHeight && x < kToeX - (z - kBaseZ) / std::tan(rad(kFaceDeg));
                if (!in_base && !in_slope) continue;
                at[cell(i, k, j)] = static_cast<int>(slope.balls.size());
                slope.balls.add(next_id++, {x, kRadius + j * kPitch, z}, {}, {}, kRadius, kDensity);
                slabs.push_back(static_cast<long long>(std::floor(joint_normal_coordinate(x, z) / kSpacing)));
                if (z < kFixedBelow) slope.balls.fix(slope.balls.size() - 1);
            }
    slope.balls.joint_slab = slabs;
    auto bond = [&](int a, int b) {
        if (a >= 0 && b >= 0 && slabs[static_cast<std::size_t>(a)] == slabs[static_cast<std::size_t>(b)])
            slope.bonds.emplace_back(static_cast<uint32_t>(a), static_cast<uint32_t>(b));
    };
    for (int i = 0; i < nx; ++i)
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < 2; ++j) {
                const int here = at[cell(i, k, j)];
                if (i + 1 < nx) bond(here, at[cell(i + 1, k, j)]);
                if (k + 1 < nz) bond(here, at[cell(i, k + 1, j)]);
                if (j + 1 < 2) bond(here, at[cell(i, k, j + 1)]);
            }
    return slope;
}

/// Rotates (x, z) about (px, pz) by `deg` toward +x (clockwise in the x-z view, z up).
void rotate_toward_face(double& x, double& z, double px, double pz, double deg) {
    const double c = std::cos(rad(deg)), s = std::sin(rad(deg)), dx = x - px, dz = z - pz;
    x = px + c * dx + s * dz;
    z = pz - s * dx + c * dz;
}

enum class Motion { rigid, blocks, bent };

/// Cuts every column on the basal plane through the toe that rises (90 - dip) + theta into the slope (the
/// bonds across it are removed) and moves the part above: rigid, a rotation of kRotationDeg about the
/// column's downslope basal corner; blocks, additionally cut into blocks 2t long along the column, each
/// rotated by kRotationDeg about its own downslope basal corner before the column's rotation; bent, a
/// displacement toward +x of `bend` h^2, h the height along the column above that corner. Only the columns
/// for which `topples` holds are cut and moved.
void topple_on_plane(Slope& slope, double theta_deg, Motion motion, double bend = 0,
                     const std::function<bool(long long)>& topples = [](long long) { return true; }) {
    dem::Particles& b = slope.balls;
    const double tan_rise = std::tan(rad(90 - kDipDeg + theta_deg));
    const double ax = std::cos(rad(kDipDeg)), az = std::sin(rad(kDipDeg));  // up the column
    const double block = 2 * kSpacing;
    auto above = [&](std::size_t k) {
        return b.z0[k] > kBaseZ && b.z0[k] > kBaseZ + (kToeX - b.x0[k]) * tan_rise && topples(b.slab(0, k));
    };
    // The downslope basal corner: the slab's face u = k s on the basal plane z = (toe - x) tan(rise).
    auto corner = [&](std::size_t k, double& px, double& pz) {
        const double u = static_cast<double>(b.slab(0, k)) * kSpacing;
        const double dx = -u / (std::sin(rad(kDipDeg)) + std::cos(rad(kDipDeg)) * tan_rise);
        px = kToeX + dx, pz = kBaseZ - dx * tan_rise;
    };
    auto block_of = [&](std::size_t k) {
        double px, pz;
        corner(k, px, pz);
        return std::max(0.0, std::floor(((b.x0[k] - px) * ax + (b.z0[k] - pz) * az) / block));
    };
    std::erase_if(slope.bonds, [&](const std::pair<uint32_t, uint32_t>& p) {
        if (above(p.first) != above(p.second)) return true;
        return motion == Motion::blocks && above(p.first) && block_of(p.first) != block_of(p.second);
    });
    for (std::size_t k = 0; k < b.size(); ++k) {
        if (!above(k)) continue;
        double px, pz;
        corner(k, px, pz);
        double x = b.x0[k], z = b.z0[k];
        if (motion == Motion::bent) {
            const double h = (x - px) * ax + (z - pz) * az;
            x += bend * h * h;
        } else {
            if (motion == Motion::blocks) {
                const double m = block_of(k);
                rotate_toward_face(x, z, px + m * block * ax, pz + m * block * az, kRotationDeg);
            }
            rotate_toward_face(x, z, px, pz, kRotationDeg);
        }
        b.x[k] = x, b.z[k] = z;
    }
}

void print_fit(const char* label, const scenario::FailureSurface& fit) {
    std::printf(
        "%s: ok %d angle %.3f robust %.3f r2 %.6f z_at_toe %.2f mm ends_on %s columns %d toppled %d used %d "
        "mode %s (flexural %d block %d block-flexure %d)\n",
        label, fit.ok, fit.angle_deg, fit.robust_angle_deg, fit.r_squared, fit.z_at_toe * 1e3, fit.ends_on.c_str(),
        fit.columns_total, fit.columns_toppled, fit.columns_used, scenario::failure_mode_name(fit.mode),
        fit.columns_flexural, fit.columns_block, fit.columns_block_flexure);
}

scenario::FailureSurface measure(const Slope& slope, const scenario::FailureSurfaceSettings& settings = {}) {
    return scenario::measure_failure_surface({slope.balls, slope.bonds, slope.geometry}, settings);
}

void expect_same(const scenario::FailureSurface& a, const scenario::FailureSurface& b) {
    EXPECT_EQ(a.ok, b.ok);
    EXPECT_EQ(a.angle_deg, b.angle_deg);
    EXPECT_EQ(a.robust_angle_deg, b.robust_angle_deg);
    EXPECT_EQ(a.r_squared, b.r_squared);
    EXPECT_EQ(a.z_at_toe, b.z_at_toe);
    EXPECT_EQ(a.ends_on, b.ends_on);
    EXPECT_EQ(a.columns_toppled, b.columns_toppled);
    EXPECT_EQ(a.columns_used, b.columns_used);
    EXPECT_EQ(a.mode, b.mode);
}

}  // namespace

TEST(FailureSurface, RecoversTheAngleOfAKnownBasalPlane) {
    // Reference: the plane the columns were cut on, theta above the joints' normal; 12.95 degrees is within
    // the 12-20 degrees of Adhikary et al. (1997). x_back is 400 mm behind the toe, where even the 30 degree
    // plane (theta 20) is still 99 mm below the top: the surface ends on the back boundary.
    for (double theta : {0.0, 12.95, 20.0}) {
        SCOPED_TRACE(testing::Message() << "theta " << theta);
        Slope slope = build_slope(-0.400);
        topple_on_plane(slope, theta, Motion::rigid);
        const scenario::FailureSurface fit = measure(slope);
        char label[64];
        std::snprintf(label, sizeof label, "theta %.2f", theta);
        print_fit(label, fit);
        ASSERT_TRUE(fit.ok) << fit.reason;
        EXPECT_NEAR(fit.angle_deg, theta, 0.5);
        EXPECT_NEAR(fit.robust_angle_deg, theta, 0.5);
        EXPECT_GT(fit.r_squared, 0.99);
        EXPECT_NEAR(fit.z_at_toe, kBaseZ, 3e-3);  // it emanates from the toe
        EXPECT_EQ(fit.ends_on, "back");
        EXPECT_GE(fit.columns_used, 30);
        for (const scenario::ColumnFailure& c : fit.columns) {
            if (c.basal_sites == 0) continue;
            // each part above the plane moved as one rigid body, rotated as it was
            EXPECT_EQ(c.segments_above_root, 1);
            EXPECT_NEAR(c.basal_rotation_deg, kRotationDeg, 1e-9);
            EXPECT_LT(c.basal_residual_ratio, 1e-9);
        }
    }
}

TEST(FailureSurface, EndsOnTheCrestWhenThePlaneReachesTheTop) {
    // The 30 degree plane (theta 20) reaches the top 572 mm behind the toe, here inside the slope (the back
    // is 650 mm behind the toe, the crest 183 mm): the columns behind it stand.
    Slope slope = build_slope(-0.650);
    topple_on_plane(slope, 20.0, Motion::rigid);
    const scenario::FailureSurface fit = measure(slope);
    print_fit("crest", fit);
    ASSERT_TRUE(fit.ok) << fit.reason;
    EXPECT_NEAR(fit.angle_deg, 20.0, 0.5);
    EXPECT_EQ(fit.ends_on, "crest");
    EXPECT_LT(fit.columns_toppled, fit.columns_total - 5);
}
