#pragma once
// Small helpers shared by the validation tests (tests/validation/validate_*.cpp): building a
// DemSystem in code, a least-squares line fit, relative errors. Header-only; not a test itself.
#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

#include "topple/core/vec3.h"
#include "topple/dem/dem_system.h"
#include "topple/dem/walls.h"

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

/// A uniform draw in [lo, hi) from the 53 high bits.
inline double uniform(std::mt19937_64& g, double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(g() >> 11) * 0x1.0p-53;
}

/// A packing settled in a box (validate_floor_reaction, validate_servo_wall): 320 polydisperse balls (R in [0.8, 1]
/// x 5 mm, 2500 kg/m3, kn 1e4 N/m, ks kn/2, mu 0.5) on a loose 8 x 8 x 5 lattice with small random horizontal
/// velocities drop into a 0.1 x 0.1 x 0.2 m box ("box.xmin" .. "box.zmax": smooth, the floor box.zmin mu 0.5) and
/// settle under gravity -9.81 z with local damping 0.7 until the unbalanced-force ratio is below 1e-4 (checked every
/// 100 steps after the first 2,000; at most 200,000 steps).
struct SettledBox {
    dem::DemSystem sys;
    double weight = 0;       ///< sum m g [N]
    double dt = 0;
    long long steps = 0;
    double ratio = 1;        ///< the unbalanced-force ratio at the end
    std::size_t floor = 0;   ///< the index of box.zmin in sys.walls
    static constexpr double width = 0.1, height = 0.2;
};

inline SettledBox settled_box() {
    const double radius = 0.005, density = 2500.0, kn = 1e4, g = 9.81;
    SettledBox b;
    b.dt = 0.2 * std::sqrt(sphere_mass(0.8 * radius, density) / kn);
    dem::DemSystem& sys = b.sys;
    sys.settings = fixed_step_settings(b.dt, {0, 0, -g}, {-0.01, -0.01, -0.01},
                                       {SettledBox::width + 0.01, SettledBox::width + 0.01, SettledBox::height + 0.01},
                                       0.1 * radius);
    sys.settings.local_damping = 0.7;
    sys.settings.contact = linear_model(kn, 0.5 * kn, 0.5);
    sys.walls = dem::box_walls("box", {0, 0, 0}, {SettledBox::width, SettledBox::width, SettledBox::height}, {0, 0, 0},
                               linear_model(kn, 0.5 * kn, 0.0));
    for (std::size_t w = 0; w < sys.walls.size(); ++w)
        if (sys.walls[w].name == "box.zmin") b.floor = w;
    sys.walls[b.floor].contact.friction = 0.5;  // the floor may be frictional; the side walls are not
    std::mt19937_64 rng(2024);
    const int per_side = 8, layers = 5;
    const double spacing = SettledBox::width / per_side;
    long long id = 0;
    for (int k = 0; k < layers; ++k)
        for (int i = 0; i < per_side; ++i)
            for (int j = 0; j < per_side; ++j) {
                const Vec3 pos{(i + 0.5) * spacing, (j + 0.5) * spacing, radius + 0.002 + k * spacing};
                const Vec3 vel{uniform(rng, -0.05, 0.05), uniform(rng, -0.05, 0.05), 0};
                const double r = radius * uniform(rng, 0.8, 1.0);
                sys.balls.add(id++, pos, vel, {0, 0, 0}, r, density);
                b.weight += sphere_mass(r, density) * g;
            }
    sys.initialize();
    const long long max_steps = 200000;
    while (b.steps < max_steps) {
        for (int k = 0; k < 100; ++k) sys.step();
        b.steps += 100;
        b.ratio = sys.unbalanced_force_ratio();
        if (b.steps > 2000 && b.ratio < 1e-4) break;
    }
    return b;
}

}  // namespace topple::validation
