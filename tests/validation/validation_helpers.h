#pragma once
// Small helpers shared by the validation tests (tests/validation/validate_*.cpp): building a
// DemSystem in code, a least-squares line fit, relative errors. Header-only; not a test itself.
#include <cmath>
#include <cstddef>
#include <vector>

#include "topple/core/vec3.h"
#include "topple/dem/dem_system.h"

namespace topple::validation {

/// Settings with a fixed timestep, the given gravity, domain and skin; everything else default.
inline dem::DemSettings fixed_step_settings(double dt, Vec3 gravity, Vec3 domain_min, Vec3 domain_max, double skin) {
    dem::DemSettings s;
    s.timestep_auto = false;
    s.timestep = dt;
    s.gravity = gravity;
    s.domain_min = domain_min;
    s.domain_max = domain_max;
    s.skin = skin;
    s.local_damping = 0;
    return s;
}

/// A linear model with direct stiffnesses kn, ks and the given friction; no dashpot.
inline dem::LinearModel linear_model(double kn, double ks, double friction) {
    dem::LinearModel m;
    m.kn = kn;
    m.ks = ks;
    m.friction = friction;
    return m;
}

/// Mass of a solid sphere.
inline double sphere_mass(double radius, double density) {
    return density * 4.0 / 3.0 * 3.14159265358979323846 * radius * radius * radius;
}

/// |measured - expected| / |expected|.
inline double rel_err(double measured, double expected) { return std::fabs(measured - expected) / std::fabs(expected); }

/// Least-squares slope of y(t).
inline double fit_slope(const std::vector<double>& t, const std::vector<double>& y) {
    const std::size_t n = t.size();
    double st = 0, sy = 0;
    for (std::size_t k = 0; k < n; ++k) st += t[k], sy += y[k];
    const double mt = st / static_cast<double>(n), my = sy / static_cast<double>(n);
    double num = 0, den = 0;
    for (std::size_t k = 0; k < n; ++k) {
        num += (t[k] - mt) * (y[k] - my);
        den += (t[k] - mt) * (t[k] - mt);
    }
    return num / den;
}

/// The time where a quantity that was `a` at time ta and `b` at ta + dt crosses zero (linear).
inline double zero_crossing(double ta, double a, double b, double dt) { return ta + dt * a / (a - b); }

/// The array index of the ball with global id `id` (initialize() reorders the balls), or p.size() if none.
inline std::size_t index_of(const dem::Particles& p, long long id) {
    for (std::size_t k = 0; k < p.size(); ++k)
        if (p.id[k] == id) return k;
    return p.size();
}

/// Makes ball k immune to forces and moments (inv_mass = inv_inertia = 0): the kicks leave its velocity
/// and spin as they are, so it stays where it is, or moves exactly as prescribed.
inline void fix_ball(dem::Particles& p, std::size_t k) {
    p.inv_mass[k] = 0;
    p.inv_inertia[k] = 0;
}

}  // namespace topple::validation
