#include "topple/scenario/heap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "fmt/format.h"
#include "topple/scenario/line_fit.h"

namespace topple::scenario {

namespace {

constexpr int kMinBins = 3;  // a line through fewer points says nothing about its scatter

/// One point of the free-surface profile: the top of the highest ball of a radial bin.
struct SurfacePoint {
    double rho = 0;     ///< radial distance of that ball's centre from the axis [m]
    double height = 0;  ///< its z + r above base_z [m]
    long long id = 0;   ///< its id (ties go to the lower id)
    std::size_t bin = 0;
};

/// The surface profile of the heap balls `members` (indices into `balls`): one point per non-empty
/// bin of width w, rho ascending.
std::vector<SurfacePoint> surface_profile(const dem::Particles& balls, const std::vector<std::size_t>& members,
                                          double axis_x, double axis_y, double base_z, double w) {
    std::vector<SurfacePoint> highest;
    std::vector<bool> filled;
    for (std::size_t b : members) {
        const double rho = std::hypot(balls.x[b] - axis_x, balls.y[b] - axis_y);
        const auto bin = static_cast<std::size_t>(rho / w);
        if (bin >= highest.size()) highest.resize(bin + 1), filled.resize(bin + 1, false);
        const SurfacePoint p{rho, balls.z[b] + balls.radius[b] - base_z, balls.id[b], bin};
        SurfacePoint& top = highest[bin];
        if (!filled[bin] || p.height > top.height || (p.height == top.height && p.id < top.id)) top = p;
        filled[bin] = true;
    }
    std::vector<SurfacePoint> profile;
    for (std::size_t k = 0; k < highest.size(); ++k)
        if (filled[k]) profile.push_back(highest[k]);
    return profile;
}

/// The points of `profile` whose height lies in [low, high], from the bins whose ring segment, in a slice
/// of `sectors` equal angles, is at least as wide at its middle as the bin is deep: (k + 1/2) w 2 pi /
/// sectors >= w. Nearer the axis a sector's segment is a sliver that holds a ball or two, which seldom
/// include the top of the surface there (with 8 sectors that leaves out bin 0; the whole heap keeps all).
std::vector<SurfacePoint> in_band(const std::vector<SurfacePoint>& profile, double low, double high, int sectors) {
    std::vector<SurfacePoint> band;
    for (const SurfacePoint& p : profile)
        if (p.height >= low && p.height <= high && (static_cast<double>(p.bin) + 0.5) * 2 * std::numbers::pi >= sectors)
            band.push_back(p);
    return band;
}

/// The profile points as (rho, height) for the line fits.
std::vector<line_fit::Point> as_points(const std::vector<SurfacePoint>& points) {
    std::vector<line_fit::Point> xy;
    xy.reserve(points.size());
    for (const SurfacePoint& p : points) xy.push_back({p.rho, p.height});
    return xy;
}

std::string invalid_settings(const HeapFitSettings& s) {
    if (!(s.bin_width >= 0) || !std::isfinite(s.bin_width))
        return fmt::format("bin_width = {} must be >= 0 (0: twice the mean diameter)", s.bin_width);
    if (!(s.fit_low >= 0 && s.fit_low < s.fit_high && s.fit_high <= 1))
        return fmt::format("the band fit_low = {}, fit_high = {} must satisfy 0 <= fit_low < fit_high <= 1", s.fit_low,
                           s.fit_high);
    if (s.sectors < 1) return fmt::format("sectors = {} must be >= 1", s.sectors);
    return {};
}

}  // namespace

HeapFit fit_heap_surface(const dem::Particles& balls, const HeapFitSettings& settings) {
    HeapFit fit;
    fit.reason = invalid_settings(settings);
    if (!fit.reason.empty()) return fit;

    // Visit the balls in id order: sums and ties then do not depend on the order of the arrays.
    std::vector<std::size_t> by_id(balls.size());
    for (std::size_t b = 0; b < by_id.size(); ++b) by_id[b] = b;
    std::sort(by_id.begin(), by_id.end(), [&](std::size_t a, std::size_t b) { return balls.id[a] < balls.id[b]; });

    // The base: the top of the fixed balls, else the bottom of the free ones.
    double base_top = -std::numeric_limits<double>::infinity();
    double free_bottom = std::numeric_limits<double>::infinity();
    double free_diameters = 0;
    std::size_t free_count = 0;
    for (std::size_t b : by_id) {
        if (balls.inv_mass[b] == 0) {
            base_top = std::max(base_top, balls.z[b] + balls.radius[b]);
        } else {
            free_bottom = std::min(free_bottom, balls.z[b] - balls.radius[b]);
            free_diameters += 2 * balls.radius[b];
            ++free_count;
        }
    }
    if (free_count == 0) {
        fit.reason = "no heap: there are no free balls (inv_mass > 0)";
        return fit;
    }
    fit.base_z = std::isfinite(base_top) ? base_top : free_bottom;
    fit.bin_width = settings.bin_width > 0 ? settings.bin_width : 2 * free_diameters / static_cast<double>(free_count);

    // The heap: free balls with their centre above the base.
    std::vector<std::size_t> heap;
    for (std::size_t b : by_id)
        if (balls.inv_mass[b] > 0 && balls.z[b] > fit.base_z) heap.push_back(b);
    fit.balls_on_heap = static_cast<int>(heap.size());
    if (heap.empty()) {
        fit.reason = fmt::format("no heap: no free ball has its centre above the base (base_z = {:.6g} m)", fit.base_z);
        return fit;
    }
    for (std::size_t b : heap) fit.centre_x += balls.x[b], fit.centre_y += balls.y[b];
    fit.centre_x /= static_cast<double>(heap.size());
    fit.centre_y /= static_cast<double>(heap.size());

    const std::vector<SurfacePoint> profile =
        surface_profile(balls, heap, fit.centre_x, fit.centre_y, fit.base_z, fit.bin_width);
    for (const SurfacePoint& p : profile) {
        fit.height = std::max(fit.height, p.height);
        fit.profile.emplace_back(p.rho, p.height);
    }
    const double band_low = settings.fit_low * fit.height, band_high = settings.fit_high * fit.height;

    const std::vector<SurfacePoint> band = in_band(profile, band_low, band_high, 1);
    fit.bins_used = static_cast<int>(band.size());
    if (fit.bins_used < kMinBins) {
        fit.reason = fmt::format(
            "only {} radial bins (width {:.4g} m) have their surface between {} and {} of the heap height "
            "H = {:.4g} m above the base; the fit needs {}",
            fit.bins_used, fit.bin_width, settings.fit_low, settings.fit_high, fit.height, kMinBins);
        return fit;
    }
    const std::vector<line_fit::Point> band_points = as_points(band);
    const line_fit::Line line = line_fit::least_squares(band_points);
    fit.angle_deg = line_fit::degrees_of_descent(line.slope);
    fit.r_squared = line.r_squared;
    fit.robust_angle_deg = line_fit::degrees_of_descent(line_fit::theil_sen_slope(band_points));
    fit.toe_radius = line.slope < 0 ? -line.intercept / line.slope : std::numeric_limits<double>::quiet_NaN();

    // Sectors: the same bins and band, one azimuthal slice of the heap at a time.
    std::vector<std::vector<std::size_t>> sector_members(static_cast<std::size_t>(settings.sectors));
    for (std::size_t b : heap) {
        const double phi = std::atan2(balls.y[b] - fit.centre_y, balls.x[b] - fit.centre_x) + std::numbers::pi;
        const int s = std::min(settings.sectors - 1, static_cast<int>(phi / (2 * std::numbers::pi) * settings.sectors));
        sector_members[static_cast<std::size_t>(s)].push_back(b);
    }
    std::vector<double> fitted;
    for (const std::vector<std::size_t>& members : sector_members) {
        const std::vector<SurfacePoint> sector_band =
            in_band(surface_profile(balls, members, fit.centre_x, fit.centre_y, fit.base_z, fit.bin_width), band_low,
                    band_high, settings.sectors);
        if (sector_band.size() < static_cast<std::size_t>(kMinBins)) {
            fit.sector_angle_deg.push_back(std::numeric_limits<double>::quiet_NaN());
            continue;
        }
        fit.sector_angle_deg.push_back(
            line_fit::degrees_of_descent(line_fit::least_squares(as_points(sector_band)).slope));
        fitted.push_back(fit.sector_angle_deg.back());
    }
    if (fitted.size() >= 2) {
        double mean = 0, squares = 0;
        for (double a : fitted) mean += a;
        mean /= static_cast<double>(fitted.size());
        for (double a : fitted) squares += (a - mean) * (a - mean);
        fit.angle_sd_deg = std::sqrt(squares / static_cast<double>(fitted.size() - 1));
    }
    fit.ok = true;
    return fit;
}

}  // namespace topple::scenario
