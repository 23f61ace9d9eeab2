#include "topple/scenario/failure_surface.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>

#include "fmt/format.h"
#include "topple/scenario/line_fit.h"

namespace topple::scenario {

namespace {

constexpr int kMinBasalPoints = 3;  // a line through fewer points says nothing about its scatter

double radians(double deg) { return deg * std::numbers::pi / 180.0; }
double degrees(double rad) { return rad * 180.0 / std::numbers::pi; }

/// Union-find with path halving; only the partition is used (segments are named by their least id), so
/// which element ends up the representative does not matter.
class DisjointSets {
  public:
    explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), std::size_t{0}); }
    std::size_t find(std::size_t a) {
        while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
        return a;
    }
    void unite(std::size_t a, std::size_t b) {
        a = find(a), b = find(b);
        if (a != b) parent_[std::max(a, b)] = std::min(a, b);
    }

  private:
    std::vector<std::size_t> parent_;
};

/// The best 2-D rigid motion (rotation + translation in x-z) from the balls' (x0, z0) to (x, z): the
/// least-squares (Procrustes) rotation of the centred points is atan2(sum p x q, sum p . q).
struct RigidMotion {
    double rotation_deg = 0;  ///< positive toward +x (clockwise in the x-z view, z up): toppling
    double rms_residual = 0;  ///< [m]
};

RigidMotion fit_rigid_motion(const dem::Particles& balls, const std::vector<std::size_t>& members) {
    const double n = static_cast<double>(members.size());
    double c0x = 0, c0z = 0, cx = 0, cz = 0;
    for (std::size_t b : members) c0x += balls.x0[b], c0z += balls.z0[b], cx += balls.x[b], cz += balls.z[b];
    c0x /= n, c0z /= n, cx /= n, cz /= n;
    double s_dot = 0, s_cross = 0;
    for (std::size_t b : members) {
        const double px = balls.x0[b] - c0x, pz = balls.z0[b] - c0z, qx = balls.x[b] - cx, qz = balls.z[b] - cz;
        s_dot += px * qx + pz * qz;
        s_cross += px * qz - pz * qx;
    }
    const double phi = std::atan2(s_cross, s_dot);  // counter-clockwise, from +x toward +z
    const double c = std::cos(phi), s = std::sin(phi);
    double squares = 0;  // summed point by point, not from the closed form, which cancels for a rigid body
    for (std::size_t b : members) {
        const double px = balls.x0[b] - c0x, pz = balls.z0[b] - c0z;
        const double ex = balls.x[b] - cx - (c * px - s * pz), ez = balls.z[b] - cz - (s * px + c * pz);
        squares += ex * ex + ez * ez;
    }
    return {-degrees(phi), std::sqrt(squares / n)};
}

/// L: the extent of the segment's centres along the column axis `axis` (x, z) in 1 g coordinates, plus
/// its mean diameter (so a segment one ball long is one diameter long).
double segment_length(const dem::Particles& balls, const std::vector<std::size_t>& members, double axis_x,
                      double axis_z) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, diameters = 0;
    for (std::size_t b : members) {
        const double along = balls.x0[b] * axis_x + balls.z0[b] * axis_z;
        lo = std::min(lo, along), hi = std::max(hi, along);
        diameters += 2 * balls.radius[b];
    }
    return hi - lo + diameters / static_cast<double>(members.size());
}

std::string invalid_geometry(const ColumnGeometry& g) {
    const bool finite = std::isfinite(g.x_back) && std::isfinite(g.x_crest) && std::isfinite(g.x_toe) &&
                        std::isfinite(g.z_base) && std::isfinite(g.z_top);
    if (!finite || !(g.x_back < g.x_crest && g.x_crest < g.x_toe))
        return fmt::format("x_back = {}, x_crest = {}, x_toe = {} must be finite with x_back < x_crest < x_toe",
                           g.x_back, g.x_crest, g.x_toe);
    if (!(g.z_base < g.z_top)) return fmt::format("z_base = {} must be below z_top = {}", g.z_base, g.z_top);
    if (!(g.dip_deg > 0 && g.dip_deg < 90)) return fmt::format("dip = {} degrees must be in (0, 90)", g.dip_deg);
    if (!(g.joint_spacing > 0) || !std::isfinite(g.joint_spacing))
        return fmt::format("joint_spacing = {} must be > 0", g.joint_spacing);
    return {};
}

std::string invalid_settings(const FailureSurfaceSettings& s) {
    if (!(s.toppled_displacement >= 0) || !std::isfinite(s.toppled_displacement))
        return fmt::format("toppled_displacement = {} must be >= 0 (0: half the mean radius)", s.toppled_displacement);
    if (s.min_segment_balls < 1) return fmt::format("min_segment_balls = {} must be >= 1", s.min_segment_balls);
    if (!(s.contact_gap >= 0) || !std::isfinite(s.contact_gap))
        return fmt::format("contact_gap = {} must be >= 0", s.contact_gap);
    if (!(s.block_max_length_ratio > 0 && s.block_max_length_ratio < s.flexural_min_length_ratio) ||
        !std::isfinite(s.flexural_min_length_ratio))
        return fmt::format(
            "the length ratios must satisfy 0 < block_max_length_ratio = {} < flexural_min_length_ratio = {}",
            s.block_max_length_ratio, s.flexural_min_length_ratio);
    if (!(s.rigid_max_residual_ratio >= 0) || !std::isfinite(s.rigid_max_residual_ratio))
        return fmt::format("rigid_max_residual_ratio = {} must be >= 0", s.rigid_max_residual_ratio);
    // Above one half, at most one mode can hold the majority.
    if (!(s.mode_majority > 0.5 && s.mode_majority <= 1))
        return fmt::format("mode_majority = {} must be in (0.5, 1]", s.mode_majority);
    return {};
}

std::string invalid_input(const FailureSurfaceInput& in) {
    const dem::Particles& balls = in.balls;
    const std::size_t n = balls.size();
    if (n == 0) return "there are no balls";
    if (balls.joint_slab.size() < n || balls.joint_slab.size() % n != 0)
        return fmt::format(
            "the balls have no joint slabs ({} slab indices for {} balls): the columns are the slabs "
            "of joint set 0",
            balls.joint_slab.size(), n);
    for (const auto& [i, j] : in.intact_bonds)
        if (i >= n || j >= n) return fmt::format("bond ({}, {}) names a ball beyond the {} balls", i, j, n);
    return {};
}

/// One segment above the root of a column.
struct Segment {
    std::vector<std::size_t> members;  ///< id order
    double length_ratio = 0, residual_ratio = 0, rotation_deg = 0;
    int basal_sites = 0;
};

FailureMode column_mode(const std::vector<Segment>& above, const FailureSurfaceSettings& s) {
    std::size_t total = 0, long_balls = 0, block_balls = 0;
    for (const Segment& seg : above) {
        total += seg.members.size();
        if (seg.length_ratio >= s.flexural_min_length_ratio) long_balls += seg.members.size();
        if (seg.length_ratio <= s.block_max_length_ratio && seg.residual_ratio <= s.rigid_max_residual_ratio)
            block_balls += seg.members.size();
    }
    const double needed = s.mode_majority * static_cast<double>(total);
    if (static_cast<double>(long_balls) >= needed) return FailureMode::flexural;
    if (static_cast<double>(block_balls) >= needed) return FailureMode::block;
    return FailureMode::block_flexure;
}

}  // namespace

const char* failure_mode_name(FailureMode mode) {
    switch (mode) {
        case FailureMode::flexural:
            return "flexural";
        case FailureMode::block:
            return "block";
        case FailureMode::block_flexure:
            return "block-flexure";
        case FailureMode::none:
            break;
    }
    return "none";
}

std::vector<std::pair<uint32_t, uint32_t>> intact_bond_pairs(const dem::BondTable& bonds) {
    std::vector<std::pair<uint32_t, uint32_t>> pairs(bonds.size());
    for (std::size_t k = 0; k < bonds.size(); ++k) pairs[k] = {bonds.i[k], bonds.j[k]};
    return pairs;
}

FailureSurface measure_failure_surface(const FailureSurfaceInput& input, const FailureSurfaceSettings& settings) {
    FailureSurface result;
    const ColumnGeometry& geo = input.geometry;
    const dem::Particles& balls = input.balls;
    result.reason = invalid_geometry(geo);
    if (result.reason.empty()) result.reason = invalid_settings(settings);
    if (result.reason.empty()) result.reason = invalid_input(input);
    if (!result.reason.empty()) return result;
    const std::size_t n = balls.size();
    auto column_of = [&](std::size_t b) { return balls.slab(0, b); };

    // Visit the balls in id order: every sum and tie then is the same for any order of the arrays.
    std::vector<std::size_t> by_id(n);
    std::iota(by_id.begin(), by_id.end(), std::size_t{0});
    std::sort(by_id.begin(), by_id.end(), [&](std::size_t a, std::size_t b) { return balls.id[a] < balls.id[b]; });

    double radii = 0, free_radii = 0;
    std::size_t free_count = 0;
    for (std::size_t b : by_id) {
        radii += balls.radius[b];
        if (!balls.is_fixed(b)) free_radii += balls.radius[b], ++free_count;
    }
    const double mean_radius =
        free_count > 0 ? free_radii / static_cast<double>(free_count) : radii / static_cast<double>(n);
    result.toppled_displacement = settings.toppled_displacement > 0 ? settings.toppled_displacement : 0.5 * mean_radius;

    // Segments: intact bonds inside a column, and each column's fixed balls as one piece (the stable base).
    DisjointSets pieces(n);
    for (const auto& [i, j] : input.intact_bonds)
        if (column_of(i) == column_of(j)) pieces.unite(i, j);
    std::map<long long, std::vector<std::size_t>> columns;  // slab -> balls in id order
    std::map<long long, std::size_t> first_fixed;
    for (std::size_t b : by_id) {
        columns[column_of(b)].push_back(b);
        if (!balls.is_fixed(b)) continue;
        const auto [it, inserted] = first_fixed.emplace(column_of(b), b);
        if (!inserted) pieces.unite(it->second, b);
    }

    const double dip = radians(geo.dip_deg);
    const double axis_x = std::cos(dip), axis_z = std::sin(dip);  // up the column, leaning toward the face
    std::vector<line_fit::Point> basal_points;
    for (const auto& [slab, members] : columns) {
        ColumnFailure column;
        column.slab = slab;
        column.balls = static_cast<int>(members.size());

        // The column's segments, in the order of their least id.
        std::map<std::size_t, std::size_t> segment_of_rep;
        std::vector<std::vector<std::size_t>> segments;
        for (std::size_t b : members) {
            const auto [it, inserted] = segment_of_rep.emplace(pieces.find(b), segments.size());
            if (inserted) segments.emplace_back();
            segments[it->second].push_back(b);
        }
        std::size_t root = 0;
        if (const auto fixed = first_fixed.find(slab); fixed != first_fixed.end()) {
            root = segment_of_rep.at(pieces.find(fixed->second));
        } else {
            std::size_t lowest = members.front();
            for (std::size_t b : members)
                if (balls.z0[b] < balls.z0[lowest]) lowest = b;  // members in id order: ties keep the lower id
            root = segment_of_rep.at(pieces.find(lowest));
        }
        // The segments above the root; debris is counted and left out.
        std::vector<Segment> above;
        for (std::size_t s = 0; s < segments.size(); ++s) {
            if (s == root) continue;
            if (segments[s].size() < static_cast<std::size_t>(settings.min_segment_balls)) {
                column.debris_balls += static_cast<int>(segments[s].size());
                continue;
            }
            above.push_back({segments[s]});
        }
        column.segments_above_root = static_cast<int>(above.size());
        if (!above.empty()) {
            std::size_t count = 0;
            for (const Segment& seg : above)
                for (std::size_t b : seg.members) column.mean_displacement += balls.x[b] - balls.x0[b], ++count;
            column.mean_displacement /= static_cast<double>(count);
        }
        column.toppled = !above.empty() && column.mean_displacement > result.toppled_displacement;
        if (!column.toppled) {
            result.columns.push_back(column);
            continue;
        }
        for (std::size_t b : segments[root]) column.root_displacement += std::abs(balls.x[b] - balls.x0[b]);
        column.root_displacement /= static_cast<double>(segments[root].size());
        const bool stable_root = column.root_displacement <= result.toppled_displacement;

        // The basal break: pairs (root ball, ball above) that touched at 1 g, by a sweep in z0.
        struct Candidate {
            std::size_t ball;
            long long above;  ///< index into `above`, -1 for the root
        };
        std::vector<Candidate> candidates;
        double max_radius = 0;
        for (std::size_t b : segments[root])
            candidates.push_back({b, -1}), max_radius = std::max(max_radius, balls.radius[b]);
        for (std::size_t a = 0; a < above.size(); ++a)
            for (std::size_t b : above[a].members)
                candidates.push_back({b, static_cast<long long>(a)}),
                    max_radius = std::max(max_radius, balls.radius[b]);
        std::sort(candidates.begin(), candidates.end(), [&](const Candidate& p, const Candidate& q) {
            return balls.z0[p.ball] != balls.z0[q.ball] ? balls.z0[p.ball] < balls.z0[q.ball]
                                                        : balls.id[p.ball] < balls.id[q.ball];
        });
        const double reach = 1 + settings.contact_gap;
        double sum_x = 0, sum_z = 0;
        for (std::size_t p = 0; p < candidates.size(); ++p) {
            const std::size_t a = candidates[p].ball;
            for (std::size_t q = p + 1; q < candidates.size(); ++q) {
                const std::size_t b = candidates[q].ball;
                if (balls.z0[b] - balls.z0[a] > reach * (balls.radius[a] + max_radius)) break;
                if ((candidates[p].above < 0) == (candidates[q].above < 0)) continue;  // not across the break
                const double dx = balls.x0[b] - balls.x0[a], dy = balls.y0[b] - balls.y0[a],
                             dz = balls.z0[b] - balls.z0[a];
                const double touch = reach * (balls.radius[a] + balls.radius[b]);
                if (dx * dx + dy * dy + dz * dz > touch * touch) continue;
                const double share = balls.radius[a] / (balls.radius[a] + balls.radius[b]);
                sum_x += balls.x0[a] + share * dx, sum_z += balls.z0[a] + share * dz;
                ++column.basal_sites;
                ++above[static_cast<std::size_t>(std::max(candidates[p].above, candidates[q].above))].basal_sites;
            }
        }

        // Each segment's length and rigid motion; the one on the basal break reports its own.
        const double t = geo.joint_spacing;
        column.min_length_ratio = std::numeric_limits<double>::infinity();
        std::size_t on_break = 0;
        for (std::size_t a = 0; a < above.size(); ++a) {
            Segment& seg = above[a];
            const double length = segment_length(balls, seg.members, axis_x, axis_z);
            const RigidMotion motion = fit_rigid_motion(balls, seg.members);
            seg.length_ratio = length / t;
            seg.residual_ratio = motion.rms_residual / length;
            seg.rotation_deg = motion.rotation_deg;
            column.min_length_ratio = std::min(column.min_length_ratio, seg.length_ratio);
            column.max_length_ratio = std::max(column.max_length_ratio, seg.length_ratio);
            column.max_residual_ratio = std::max(column.max_residual_ratio, seg.residual_ratio);
            if (seg.basal_sites > above[on_break].basal_sites) on_break = a;  // ties keep the lower least id
        }
        column.basal_length_ratio = above[on_break].length_ratio;
        column.basal_residual_ratio = above[on_break].residual_ratio;
        column.basal_rotation_deg = above[on_break].rotation_deg;
        column.mode = column_mode(above, settings);
        if (!stable_root) column.basal_sites = 0;  // a break above a root that moved is not on the surface
        if (column.basal_sites > 0) {
            column.basal_x = sum_x / column.basal_sites, column.basal_z = sum_z / column.basal_sites;
            basal_points.push_back({column.basal_x, column.basal_z});
        }
        result.columns.push_back(column);
    }
    // The columns on the surface: rotated about their basal break by at least rotated_fraction of the most.
    double most = 0;
    for (const ColumnFailure& c : result.columns)
        if (c.toppled && c.basal_sites > 0) most = std::max(most, c.basal_rotation_deg);
    result.rotation_threshold_deg = settings.rotated_fraction * most;
    std::vector<line_fit::Point> surface_points;
    for (ColumnFailure& c : result.columns) {
        c.on_surface = c.toppled && c.basal_sites > 0 && c.basal_rotation_deg >= result.rotation_threshold_deg;
        if (c.on_surface) surface_points.push_back({c.basal_x, c.basal_z});
    }

    result.columns_total = static_cast<int>(result.columns.size());
    for (const ColumnFailure& c : result.columns) {
        if (!c.toppled) continue;
        ++result.columns_toppled;
        result.columns_with_basal_point += c.basal_sites > 0;
        result.columns_used += c.on_surface;
        result.columns_flexural += c.mode == FailureMode::flexural;
        result.columns_block += c.mode == FailureMode::block;
        result.columns_block_flexure += c.mode == FailureMode::block_flexure;
    }
    if (result.columns_toppled > 0) {
        const double needed = settings.mode_majority * result.columns_toppled;
        result.mode = result.columns_flexural >= needed ? FailureMode::flexural
                      : result.columns_block >= needed  ? FailureMode::block
                                                        : FailureMode::block_flexure;
    }

    if (result.columns_used < kMinBasalPoints) {
        result.reason = fmt::format(
            "only {} of the {} columns toppled with a basal break rotated by at least {:.3g} degrees (of {} toppled: "
            "mean x - x0 above the root > {:.4g} m; {} with a basal break); the fit needs {}",
            result.columns_used, result.columns_total, result.rotation_threshold_deg, result.columns_toppled,
            result.toppled_displacement, result.columns_with_basal_point, kMinBasalPoints);
        return result;
    }
    if (basal_points.size() >= 2)
        result.angle_all_toppled_deg =
            line_fit::degrees_of_descent(line_fit::least_squares(basal_points).slope) - (90 - geo.dip_deg);
    basal_points = std::move(surface_points);
    const line_fit::Line line = line_fit::least_squares(basal_points);
    result.intercept = line.intercept, result.slope = line.slope, result.r_squared = line.r_squared;
    result.rise_deg = line_fit::degrees_of_descent(line.slope);
    result.angle_deg = result.rise_deg - (90 - geo.dip_deg);
    result.robust_angle_deg =
        line_fit::degrees_of_descent(line_fit::theil_sen_slope(basal_points)) - (90 - geo.dip_deg);
    result.z_at_toe = line.intercept + line.slope * geo.x_toe;
    const double z_at_back = line.intercept + line.slope * geo.x_back;
    const double z_at_crest = line.intercept + line.slope * geo.x_crest;
    result.ends_on = z_at_back < geo.z_top ? "back" : z_at_crest <= geo.z_top ? "crest" : "face";
    result.ok = true;
    return result;
}

CrackBandFit fit_crack_band(const std::vector<dem::Crack>& cracks, const ColumnGeometry& geo, double min_gravity,
                            int min_cracks) {
    CrackBandFit fit;
    std::vector<line_fit::Point> points;
    const double g_floor = min_gravity * (1 - 1e-12);  // the stage's own |g|, within round-off
    for (const dem::Crack& c : cracks)
        if (c.site == dem::CrackSite::matrix && c.gravity >= g_floor && c.x >= geo.x_back && c.x <= geo.x_toe &&
            c.z >= geo.z_base && c.z <= geo.z_top)
            points.push_back({c.x, c.z});
    fit.cracks_used = static_cast<int>(points.size());
    if (fit.cracks_used < std::max(min_cracks, 2)) {
        fit.reason = fmt::format("{} rock cracks at or above the collapse load inside the slope (at least {} needed)",
                                 fit.cracks_used, std::max(min_cracks, 2));
        return fit;
    }
    const line_fit::Line line = line_fit::least_squares(points);
    fit.ok = true;
    fit.angle_deg = line_fit::degrees_of_descent(line.slope) - (90 - geo.dip_deg);
    fit.robust_angle_deg = line_fit::degrees_of_descent(line_fit::theil_sen_slope(points)) - (90 - geo.dip_deg);
    fit.r_squared = line.r_squared;
    fit.z_at_toe = line.intercept + line.slope * geo.x_toe;
    return fit;
}

}  // namespace topple::scenario
