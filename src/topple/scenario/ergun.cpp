#include "topple/scenario/ergun.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "topple/coupling/drag.h"
#include "topple/coupling/void_fraction.h"

namespace topple::scenario {

namespace {

/// The length of cell layer k's z-extent inside the slab [z_low, z_high] (0 outside it).
double layer_overlap(const cfd::GridGeometry& grid, int k, double z_low, double z_high) {
    const double z0 = grid.origin.z + k * grid.spacing.z, z1 = z0 + grid.spacing.z;
    return std::max(0.0, std::min(z1, z_high) - std::max(z0, z_low));
}

}  // namespace

ErgunBed measure_ergun_bed(const dem::Particles& balls, const cfd::GridGeometry& grid, double z_low, double z_high) {
    // The slab [z_low, z_high] over the box's section; a ball sticking out of the box sideways counts whole in
    // the slab (the coupling gives the part outside to the nearest cell: the fluid sees it so).
    const double inf = std::numeric_limits<double>::infinity();
    const Vec3 lo{-inf, -inf, z_low}, hi{inf, inf, z_high};
    double solid = 0, d3 = 0, d2 = 0;
    for (std::size_t b = 0; b < balls.size(); ++b) {
        const double r = balls.radius[b];
        solid += coupling::sphere_box_volume(balls.position(b), r, lo, hi);
        d3 += 8 * r * r * r, d2 += 4 * r * r;
    }
    ErgunBed bed;
    bed.length = z_high - z_low;
    const Vec3 size = grid.upper() - grid.origin;
    bed.porosity = 1 - solid / (size.x * size.y * bed.length);
    bed.sauter_diameter = d2 > 0 ? d3 / d2 : 0;
    return bed;
}

double ergun_pressure_drop(const ErgunBed& bed, double u, double density, double viscosity) {
    const double e = bed.porosity, d = bed.sauter_diameter;
    const double viscous = 150 * viscosity * u * (1 - e) * (1 - e) / (e * e * e * d * d);
    const double inertial = 1.75 * density * u * u * (1 - e) / (e * e * e * d);
    return (viscous + inertial) * bed.length;
}

double ergun_columns_pressure_drop(const cfd::GridGeometry& grid, const std::vector<double>& eps, double z_low,
                                   double z_high, double d, double u, double density, double viscosity) {
    // Per column: dp = a U_c + b U_c^2 with a, b summed over its cells' overlaps with the slab.
    const int nx = grid.cells[0], ny = grid.cells[1], nz = grid.cells[2];
    std::vector<double> a(static_cast<std::size_t>(nx) * ny, 0.0), b(a.size(), 0.0);
    for (int k = 0; k < nz; ++k) {
        const double overlap = layer_overlap(grid, k, z_low, z_high);
        if (overlap <= 0) continue;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const double e = eps[grid.cell_index(i, j, k)];
                const std::size_t c = static_cast<std::size_t>(i) + static_cast<std::size_t>(nx) * j;
                a[c] += overlap * 150 * viscosity * (1 - e) * (1 - e) / (e * e * e * d * d);
                b[c] += overlap * 1.75 * density * (1 - e) / (e * e * e * d);
            }
    }
    auto mean_velocity = [&](double dp) {  // the columns' mean superficial velocity under the drop dp
        double sum = 0;
        for (std::size_t c = 0; c < a.size(); ++c)
            sum += b[c] > 0 ? 2 * dp / (a[c] + std::sqrt(a[c] * a[c] + 4 * b[c] * dp)) : (a[c] > 0 ? dp / a[c] : 0.0);
        return sum / static_cast<double>(a.size());
    };
    double lo = 0, hi = 1;
    while (mean_velocity(hi) < u) hi *= 2;
    for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        (mean_velocity(mid) < u ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

double law_columns_pressure_drop(const cfd::GridGeometry& grid, const std::vector<double>& eps, double z_low,
                                 double z_high, double d, double u, double density, double viscosity,
                                 coupling::DragLaw law, coupling::Formulation form) {
    const bool model_b = form == coupling::Formulation::model_b;
    const double volume = coupling::sphere_volume_of_diameter(d);
    const int nx = grid.cells[0], ny = grid.cells[1], nz = grid.cells[2];
    // The drop over one column at superficial velocity uc.
    auto column_drop = [&](int i, int j, double uc) {
        double dp = 0;
        for (int k = 0; k < nz; ++k) {
            const double overlap = layer_overlap(grid, k, z_low, z_high);
            if (overlap <= 0) continue;
            const double e = eps[grid.cell_index(i, j, k)];
            const double slip = uc / e;
            const double beta = coupling::drag_coefficient(law, form, d, e, slip, density, viscosity);
            dp += overlap * (1 - e) / volume * beta * slip / (model_b ? 1.0 : e);
        }
        return dp;
    };
    auto column_velocity = [&](int i, int j, double dp) {  // inverse of column_drop (increasing in uc)
        double lo = 0, hi = 1e-3;
        while (column_drop(i, j, hi) < dp) hi *= 2;
        for (int it = 0; it < 100 && hi - lo > 1e-14 * hi; ++it) {
            const double mid = 0.5 * (lo + hi);
            (column_drop(i, j, mid) < dp ? lo : hi) = mid;
        }
        return 0.5 * (lo + hi);
    };
    auto mean_velocity = [&](double dp) {
        double sum = 0;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) sum += column_velocity(i, j, dp);
        return sum / (static_cast<double>(nx) * ny);
    };
    double lo = 0, hi = 1;
    while (mean_velocity(hi) < u) hi *= 2;
    for (int it = 0; it < 100 && hi - lo > 1e-12 * hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        (mean_velocity(mid) < u ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

}  // namespace topple::scenario
