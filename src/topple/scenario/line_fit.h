#pragma once
// Straight-line fits of a set of points (x, y): ordinary least squares and the Theil-Sen estimator, which
// the scenario measurements share (the heap's free surface, scenario/heap.h; the failure surface of a
// toppled slope, scenario/failure_surface.h). Header-only: a few lines each, no state.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <vector>

namespace topple::scenario::line_fit {

struct Point {
    double x = 0, y = 0;
};

struct Line {
    double intercept = 0, slope = 0, r_squared = 0;  ///< y = intercept + slope x; R^2 of the fit
};

/// The angle [deg] of a line that descends with x at `slope` (dy/dx): atan(-slope). A heap's surface
/// falls with rho; a toppled slope's basal surface rises going into the slope (toward -x).
inline double degrees_of_descent(double slope) { return std::atan(-slope) * 180.0 / std::numbers::pi; }

/// Ordinary least squares y = intercept + slope x (needs two distinct x; slope 0 otherwise).
inline Line least_squares(const std::vector<Point>& points) {
    const double n = static_cast<double>(points.size());
    double mean_x = 0, mean_y = 0;
    for (const Point& p : points) mean_x += p.x, mean_y += p.y;
    mean_x /= n, mean_y /= n;
    double s_xx = 0, s_xy = 0, s_yy = 0;  // centred sums: no cancellation for points far from the origin
    for (const Point& p : points) {
        s_xx += (p.x - mean_x) * (p.x - mean_x);
        s_xy += (p.x - mean_x) * (p.y - mean_y);
        s_yy += (p.y - mean_y) * (p.y - mean_y);
    }
    Line fit;
    fit.slope = s_xx > 0 ? s_xy / s_xx : 0;
    fit.intercept = mean_y - fit.slope * mean_x;
    // R^2 = 1 - SS_res / SS_tot, with SS_res = s_yy - slope s_xy for the least-squares line
    fit.r_squared = s_yy > 0 ? 1.0 - (s_yy - fit.slope * s_xy) / s_yy : 1.0;
    return fit;
}

/// The median of v (the mean of the two middle values for an even count; v must not be empty).
inline double median(std::vector<double> v) {
    const std::size_t half = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(half), v.end());
    const double upper = v[half];
    if (v.size() % 2 == 1) return upper;
    return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(half)));
}

/// Theil-Sen estimator (Sen 1968): the median of the slopes of all pairs of points with distinct x (0
/// when there is no such pair). A few outlying points do not move it (breakdown point 29 %).
inline double theil_sen_slope(const std::vector<Point>& points) {
    std::vector<double> slopes;
    for (std::size_t i = 0; i < points.size(); ++i)
        for (std::size_t j = i + 1; j < points.size(); ++j)
            if (points[j].x != points[i].x) slopes.push_back((points[j].y - points[i].y) / (points[j].x - points[i].x));
    return slopes.empty() ? 0.0 : median(std::move(slopes));
}

}  // namespace topple::scenario::line_fit
