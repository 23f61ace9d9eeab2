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
    scenario::ColumnGeometry geometry;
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
void topple_on_plane(
    Slope& slope, double theta_deg, Motion motion, double bend = 0,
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

TEST(FailureSurface, ShortRigidBlocksAreBlockToppling) {
    // Reference: Goodman & Bray (1976), block toppling: columns cut by cross joints into blocks one to a few
    // widths long, each rotating as a whole. Here blocks 2t long, each rotated about its own corner.
    Slope slope = build_slope(-0.400);
    topple_on_plane(slope, 12.95, Motion::blocks);
    const scenario::FailureSurface fit = measure(slope);
    print_fit("blocks", fit);
    ASSERT_TRUE(fit.ok) << fit.reason;
    EXPECT_EQ(fit.mode, scenario::FailureMode::block);
    EXPECT_GE(3 * fit.columns_block, 2 * fit.columns_toppled);
    EXPECT_NEAR(fit.angle_deg, 12.95, 0.5);  // the basal break is that of the lowest block
    // The columns cut off by the back boundary have no fixed balls: their root is their lowest block,
    // which moved, so the break above it gives no basal point (with it the least-squares angle is 15.3).
    int rootless = 0;
    for (const scenario::ColumnFailure& c : fit.columns) {
        if (!c.toppled) continue;
        if (c.root_displacement > fit.toppled_displacement) {
            EXPECT_EQ(c.basal_sites, 0) << "slab " << c.slab;
            ++rootless;
        }
        EXPECT_LE(c.max_length_ratio, 2.5);  // 2t, and the top and bottom blocks cut shorter
        EXPECT_LT(c.max_residual_ratio, 1e-9);
        if (c.basal_sites > 0 && c.basal_x < slope.geometry.x_crest) {
            EXPECT_GE(c.segments_above_root, 2) << "slab " << c.slab;  // a column behind the crest is many blocks
        }
    }
    EXPECT_EQ(rootless, 2);
    EXPECT_EQ(fit.columns_used, fit.columns_toppled - rootless);
}

TEST(FailureSurface, LongBentColumnsAreFlexuralToppling) {
    // Reference: Goodman & Bray (1976), flexural toppling: continuous columns bend forward and break in
    // flexure at their base. Here one segment above the basal plane, displaced toward the face by
    // 0.4 h^2 / m (h along the column): a column 300 mm long moves 36 mm at its top.
    Slope slope = build_slope(-0.400);
    topple_on_plane(slope, 12.95, Motion::bent, 0.4);
    const scenario::FailureSurface fit = measure(slope);
    print_fit("bent", fit);
    ASSERT_TRUE(fit.ok) << fit.reason;
    EXPECT_EQ(fit.mode, scenario::FailureMode::flexural);
    EXPECT_GE(3 * fit.columns_flexural, 2 * fit.columns_toppled);
    EXPECT_NEAR(fit.angle_deg, 12.95, 0.5);  // the basal points are in 1 g coordinates: the bend moves none
    int bent = 0;
    for (const scenario::ColumnFailure& c : fit.columns) {
        if (!c.toppled) continue;
        EXPECT_EQ(c.segments_above_root, 1);
        // A parabola whose tip moves f L off the chord leaves an RMS residual of about 0.075 f L after the
        // best rigid motion: here f = 0.4 L, so columns longer than 170 mm are bent past the block limit.
        if (c.basal_length_ratio > 17) {
            EXPECT_GT(c.basal_residual_ratio, 0.005) << "slab " << c.slab;
            ++bent;
        }
    }
    EXPECT_GE(bent, 5);
}

TEST(FailureSurface, TooFewToppledColumnsIsNoFit) {
    Slope slope = build_slope(-0.400);
    const long long first = slope.balls.slab(0, 0);  // the back columns
    topple_on_plane(slope, 12.95, Motion::rigid, 0, [&](long long slab) { return slab == first || slab == first + 1; });
    const scenario::FailureSurface fit = measure(slope);
    print_fit("two columns", fit);
    EXPECT_FALSE(fit.ok);
    EXPECT_NE(fit.reason.find("only 2"), std::string::npos) << fit.reason;
    EXPECT_EQ(fit.columns_toppled, 2);
    EXPECT_EQ(fit.columns_used, 2);

    const scenario::FailureSurface untouched = measure(build_slope(-0.400));
    EXPECT_FALSE(untouched.ok);
    EXPECT_EQ(untouched.columns_toppled, 0);
    EXPECT_EQ(untouched.mode, scenario::FailureMode::none);
}

TEST(FailureSurface, RefusesInputItCannotMeasure) {
    Slope slope = build_slope(-0.400);
    topple_on_plane(slope, 12.95, Motion::rigid);
    scenario::ColumnGeometry tilted = slope.geometry;
    tilted.dip_deg = 95;
    EXPECT_FALSE(scenario::measure_failure_surface({slope.balls, slope.bonds, tilted}, {}).ok);
    dem::Particles unjointed = slope.balls;
    unjointed.joint_slab.clear();
    const scenario::FailureSurface fit =
        scenario::measure_failure_surface({unjointed, slope.bonds, slope.geometry}, {});
    EXPECT_FALSE(fit.ok);
    EXPECT_NE(fit.reason.find("joint slabs"), std::string::npos) << fit.reason;
}

TEST(FailureSurface, TheOrderOfTheArraysDoesNotMatter) {
    Slope slope = build_slope(-0.400);
    topple_on_plane(slope, 12.95, Motion::blocks);
    const scenario::FailureSurface before = measure(slope);
    ASSERT_TRUE(before.ok) << before.reason;

    std::mt19937_64 rng(11);
    std::vector<uint32_t> order(slope.balls.size());
    std::iota(order.begin(), order.end(), 0u);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<uint32_t> new_index(order.size());
    for (uint32_t k = 0; k < order.size(); ++k) new_index[order[k]] = k;
    slope.balls.permute(order);
    for (auto& [i, j] : slope.bonds) {
        i = new_index[i], j = new_index[j];
        if (rng() & 1) std::swap(i, j);
    }
    std::shuffle(slope.bonds.begin(), slope.bonds.end(), rng);
    const scenario::FailureSurface after = measure(slope);
    expect_same(before, after);
    ASSERT_EQ(before.columns.size(), after.columns.size());
    for (std::size_t c = 0; c < before.columns.size(); ++c) {
        const scenario::ColumnFailure &a = before.columns[c], &b = after.columns[c];
        EXPECT_EQ(a.slab, b.slab);
        EXPECT_EQ(a.basal_x, b.basal_x);
        EXPECT_EQ(a.basal_z, b.basal_z);
        EXPECT_EQ(a.mean_displacement, b.mean_displacement);
        EXPECT_EQ(a.basal_rotation_deg, b.basal_rotation_deg);
        EXPECT_EQ(a.basal_length_ratio, b.basal_length_ratio);
        EXPECT_EQ(a.segments_above_root, b.segments_above_root);
        EXPECT_EQ(a.mode, b.mode);
    }
}

TEST(FailureSurface, DebrisIsLeftOut) {
    // The crest slope: the columns more than 20 mm behind where the plane reaches the top stand. Balls of
    // their top row come loose, alone or in pairs, and fly 30 mm toward the face; so do single balls off the
    // top of toppled columns behind the crest. Pieces smaller than min_segment_balls (4) are debris: the
    // fit is exactly as before. Counted as segments, they would topple the standing columns.
    Slope slope = build_slope(-0.650);
    topple_on_plane(slope, 20.0, Motion::rigid);
    const scenario::FailureSurface before = measure(slope);
    ASSERT_TRUE(before.ok) << before.reason;
    int debris_before = 0;  // pieces of a ball or two above the plane where it meets the face or the top
    for (const scenario::ColumnFailure& c : before.columns) debris_before += c.debris_balls;
    dem::Particles& b = slope.balls;
    const double top_row = kBaseZ + kHeight - kPitch;
    auto loose = [&](std::size_t k) {
        return b.z0[k] > top_row && (b.x0[k] < -0.592 || (b.x0[k] > -0.40 && b.x0[k] < -0.20));
    };
    auto alone = [&](std::size_t k) { return b.x0[k] < -0.620 || b.x0[k] > -0.40; };  // else in y pairs
    std::erase_if(slope.bonds, [&](const std::pair<uint32_t, uint32_t>& p) {
        const bool a = loose(p.first), c = loose(p.second);
        if (a != c) return true;
        return a && (alone(p.first) || b.x0[p.first] != b.x0[p.second]);
    });
    int moved = 0;
    for (std::size_t k = 0; k < b.size(); ++k)
        if (loose(k)) b.x[k] += 0.030, ++moved;
    const scenario::FailureSurface after = measure(slope);
    print_fit("debris", after);
    expect_same(before, after);
    int debris = 0;
    for (const scenario::ColumnFailure& c : after.columns) debris += c.debris_balls;
    EXPECT_EQ(debris - debris_before, moved);

    scenario::FailureSurfaceSettings keep_all;
    keep_all.min_segment_balls = 1;
    EXPECT_GT(measure(slope, keep_all).columns_toppled, after.columns_toppled);
}

TEST(FailureSurface, FitsTheRotatedColumnsNotTheRockThatCreptBehindThem) {
    // The paper-scale slope at the early stop (results/slope_dry_g5): the columns near the face have toppled
    // about their basal breaks (7-14 degrees) while the rock behind them has crept a few mm, its columns bent
    // a little and separated low down, by 1-3 degrees. Here: the front columns (slabs 0-14) rotated by
    // kRotationDeg on the 12.95 degree plane, the ones behind bent by 0.03 h^2 on the plane normal to the
    // joints (0 degrees, deeper). The surface is the front's plane (rotated_fraction 0.5); fitting every
    // displaced column instead mixes in the deeper separations and flattens it.
    Slope slope = build_slope(-0.400);
    topple_on_plane(slope, 12.95, Motion::rigid, 0, [](long long slab) { return slab < 15; });
    topple_on_plane(slope, 0.0, Motion::bent, 0.03, [](long long slab) { return slab >= 15; });
    const scenario::FailureSurface fit = measure(slope);
    scenario::FailureSurfaceSettings all;
    all.rotated_fraction = 0;
    const scenario::FailureSurface mixed = measure(slope, all);
    print_fit("rotated columns", fit);
    print_fit("every toppled column", mixed);
    std::printf("rotation threshold %.3f deg; angle over every toppled column %.3f deg\n", fit.rotation_threshold_deg,
                fit.angle_all_toppled_deg);
    ASSERT_TRUE(fit.ok) << fit.reason;
    ASSERT_TRUE(mixed.ok) << mixed.reason;
    EXPECT_NEAR(fit.angle_deg, 12.95, 0.5);
    EXPECT_GE(fit.columns_used, 10);
    EXPECT_LT(fit.columns_used, mixed.columns_used);
    EXPECT_LT(mixed.angle_deg, 11.0);  // the creeping rock's deeper separations pull the line down
    EXPECT_DOUBLE_EQ(fit.angle_all_toppled_deg, mixed.angle_deg);
    for (const scenario::ColumnFailure& c : fit.columns) {
        if (c.on_surface) {
            EXPECT_NEAR(c.basal_rotation_deg, kRotationDeg, 1e-9);
        }
    }
}

// The crack band (fit_crack_band): rock cracks of the collapse stage scattered about a known basal plane,
// theta above the joints' normal (80 degree joints: the plane rises at theta + 10 degrees into the slope from
// the toe), with cracks of earlier stages at the face, joint cracks everywhere and cracks outside the slope
// that the fit must leave out. Reference: the plane they were drawn on (Adhikary et al. 1997: 12-20 degrees).
TEST(FailureSurface, CrackBandRecoversTheBasalPlaneOfTheCollapseStageCracks) {
    scenario::ColumnGeometry geo;
    geo.x_back = 0, geo.x_crest = 0.25, geo.x_toe = 0.433, geo.z_base = 0.05, geo.z_top = 0.38;
    geo.dip_deg = 80, geo.joint_spacing = 0.02;
    const double g_collapse = 86 * 9.81;
    for (double theta : {0.0, 12.95, 20.0}) {
        SCOPED_TRACE(testing::Message() << "theta " << theta);
        const double rise = (theta + 10) * std::numbers::pi / 180;
        std::mt19937_64 rng(7);
        std::uniform_real_distribution<double> along(0.0, 0.42), scatter(-0.004, 0.004);
        std::vector<dem::Crack> cracks;
        auto add = [&](double x, double z, double g, dem::CrackSite site) {
            dem::Crack c;
            c.x = x, c.z = z, c.gravity = g, c.site = site;
            cracks.push_back(c);
        };
        for (int k = 0; k < 200; ++k) {
            const double d = along(rng);  // distance behind the toe
            const double z = geo.z_base + d * std::tan(rise) + scatter(rng);
            if (z > geo.z_top || z < geo.z_base) continue;  // the fit takes the slope above the toe's level
            add(geo.x_toe - d, z, g_collapse, dem::CrackSite::matrix);
        }
        const int on_plane = static_cast<int>(cracks.size());
        for (int k = 0; k < 50; ++k) add(0.30 + 0.001 * k, 0.30, 6 * 9.81, dem::CrackSite::matrix);  // an early stage
        for (int k = 0; k < 50; ++k) add(0.01 * k, 0.35, g_collapse, dem::CrackSite::joint);          // the joints
        add(0.50, 0.06, g_collapse, dem::CrackSite::matrix);                                         // the apron
        add(-0.01, 0.20, g_collapse, dem::CrackSite::matrix);                                        // behind the back
        const scenario::CrackBandFit fit = scenario::fit_crack_band(cracks, geo, g_collapse);
        ASSERT_TRUE(fit.ok) << fit.reason;
        EXPECT_EQ(fit.cracks_used, on_plane);
        EXPECT_NEAR(fit.angle_deg, theta, 0.5);
        EXPECT_NEAR(fit.robust_angle_deg, theta, 0.5);
        EXPECT_NEAR(fit.z_at_toe, geo.z_base, 2e-3);
    }
    // Too few cracks: no fit, and why.
    std::vector<dem::Crack> few(3);
    for (dem::Crack& c : few) c.x = 0.2, c.z = 0.2, c.gravity = g_collapse;
    const scenario::CrackBandFit none = scenario::fit_crack_band(few, geo, g_collapse);
    EXPECT_FALSE(none.ok);
    EXPECT_NE(none.reason.find("3 rock cracks"), std::string::npos) << none.reason;
}
