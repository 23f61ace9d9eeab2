#include "topple/scenario/packing.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <unordered_map>

#include "topple/core/error.h"
#include "topple/core/rng.h"
#include "topple/core/signals.h"

namespace topple::scenario {
namespace {
// RNG streams of the packing, so that each draw has its own sequence.
constexpr uint64_t kStreamRadius = 1, kStreamPosition = 2;

/// The packing's physics for the time it runs: no friction (balls and walls), local damping 0.7, no
/// gravity; the case's settings and wall laws come back when it goes out of scope. Gravity changes through
/// set_gravity: on a system whose forces are evaluated, the next half kick must not keep the old m g.
class PackingPhysics {
public:
    explicit PackingPhysics(dem::DemSystem& sys) : sys_(sys), settings_(sys.settings) {
        for (auto& w : sys.walls) walls_.push_back(w.contact), w.contact.friction = 0;
        sys.settings.contact.friction = 0;
        sys.settings.local_damping = 0.7;
        sys.set_gravity({});
    }
    ~PackingPhysics() {
        sys_.settings = settings_;
        for (std::size_t w = 0; w < sys_.walls.size(); ++w) sys_.walls[w].contact = walls_[w];
        sys_.set_gravity(settings_.gravity);
    }
    PackingPhysics(const PackingPhysics&) = delete;
    PackingPhysics& operator=(const PackingPhysics&) = delete;

private:
    dem::DemSystem& sys_;
    const dem::DemSettings settings_;
    std::vector<dem::LinearModel> walls_;
};

}  // namespace

double seeded_radius(uint64_t seed, long long k, double r_min, double r_max) {
    return r_min + (r_max - r_min) * uniform01(seed, kStreamRadius, static_cast<uint64_t>(k));
}

std::vector<ParticleInit> place_without_overlap(const std::string& case_file, Vec3 lo, Vec3 hi, long long count,
                                                double r_min, double r_max, double density, uint64_t seed) {
    // A hash grid of cell 2 r_max: a candidate overlaps only balls in its own and adjacent cells.
    const double cell = 2.0 * r_max;
    auto key = [&](long long a, long long b, long long c) { return (a * 73856093LL) ^ (b * 19349663LL) ^ (c * 83492791LL); };
    std::unordered_map<long long, std::vector<int>> grid;
    std::vector<ParticleInit> balls;
    balls.reserve(static_cast<std::size_t>(count));
    const long long max_tries = 1000 * count + 10000;
    uint64_t draw = 0;
    for (long long tries = 0; static_cast<long long>(balls.size()) < count && tries < max_tries; ++tries) {
        const long long k = static_cast<long long>(balls.size());
        const double r = seeded_radius(seed, k, r_min, r_max);
        Vec3 x;
        for (int a = 0; a < 3; ++a) {
            const double u = uniform01(seed, kStreamPosition, draw++);
            x[a] = lo[a] + r + u * (hi[a] - lo[a] - 2 * r);
        }
        const long long cx = static_cast<long long>(std::floor(x.x / cell)),
                        cy = static_cast<long long>(std::floor(x.y / cell)),
                        cz = static_cast<long long>(std::floor(x.z / cell));
        bool free = true;
        for (long long a = -1; a <= 1 && free; ++a)
            for (long long b = -1; b <= 1 && free; ++b)
                for (long long c = -1; c <= 1 && free; ++c) {
                    auto it = grid.find(key(cx + a, cy + b, cz + c));
                    if (it == grid.end()) continue;
                    for (int q : it->second) {
                        const Vec3 d = balls[q].x - x;
                        const double reach = balls[q].radius + r;
                        if (dot(d, d) < reach * reach) {
                            free = false;
                            break;
                        }
                    }
                }
        if (!free) continue;
        grid[key(cx, cy, cz)].push_back(static_cast<int>(k));
        ParticleInit p;
        p.id = k;
        p.x = x;
        p.radius = r;
        p.density = density;
        balls.push_back(p);
    }
    if (static_cast<long long>(balls.size()) < count)
        throw InputError(case_file, 0, "particles.count",
                         "only " + std::to_string(balls.size()) + " of " + std::to_string(count) +
                             " balls fit in particles.region without overlap: enlarge the region or lower the count");
    return balls;
}

long long balls_for_porosity(double volume, double porosity, double r_min, double r_max, uint64_t seed) {
    const double solid_target = (1 - porosity) * volume;
    double solid = 0;
    long long n = 0;
    while (solid < solid_target) {
        const double r = seeded_radius(seed, n, r_min, r_max);
        const double v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
        // Stop at the count whose total is nearer the target.
        if (solid + v - solid_target > solid_target - solid) break;
        solid += v;
        ++n;
    }
    return std::max(1LL, n);
}

double expansion_start_scale(double target_porosity) {
    return std::min(1.0, std::cbrt((1 - 0.8) / std::max(1e-9, 1 - target_porosity)));
}

ExpansionResult expand_radii(dem::DemSystem& sys, Vec3 lo, Vec3 hi, double start_scale, long long relax_cap) {
    dem::Particles& p = sys.balls;
    const std::size_t n = p.size();
    const SoaVector<double> final_radius = p.radius;
    double solid = 0;
    for (double r : final_radius) solid += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const Vec3 size = hi - lo;
    const double volume = size.x * size.y * size.z;

    const double target = 1 - solid / volume;
    std::optional<PackingPhysics> physics(std::in_place, sys);
    sys.settings.max_overlap = 1.0;

    // Each ball's final radius by its id: initialize() sorts the balls spatially, after which the array
    // order is no longer that of final_radius.
    std::unordered_map<long long, double> final_of;
    for (std::size_t b = 0; b < n; ++b) final_of[p.id[b]] = final_radius[b];
    auto set_scale = [&](double s) {
        for (std::size_t b = 0; b < n; ++b) p.radius[b] = s * final_of.at(p.id[b]);
    };
    set_scale(start_scale);
    for (double r : final_radius) sys.radius_bound = std::max(sys.radius_bound, r);
    sys.initialize();  // the grid is sized for the largest final radius
    const int growth_stages = 20;
    const int steps_per_stage = 200;
    long long steps = 0;
    for (int g = 1; g <= growth_stages; ++g) {
        set_scale(start_scale + (1.0 - start_scale) * g / growth_stages);
        sys.rebuild_neighbors();
        // The stiffness grows with the radii (deformability: k ~ R): the step must follow it.
        if (sys.settings.timestep_auto) sys.dt = sys.estimate_timestep();
        throw_if_stop_requested("the packing (radius expansion)");
        for (int s = 0; s < steps_per_stage; ++s, ++steps) sys.step();
    }
    // Relax to equilibrium: unbalanced-force ratio below 1e-3, checked every 100 steps.
    steps += sys.relax(1e-3, relax_cap, 100, [] { throw_if_stop_requested("the packing (its relaxation)"); });
    const double coordination = 2.0 * static_cast<double>(sys.active_contacts()) / static_cast<double>(n);

    // Back to the case's physics, at rest, at step 0. The packing's frictionless contact history is dropped:
    // initialize() builds the tables of the case's run afresh.
    physics.reset();
    sys.restart_at_rest();
    sys.contacts = {};
    sys.wall_contacts = {};
    sys.rebuilds = 0;
    return {target, coordination, steps};
}

namespace {
double mean_relative_overlap(const dem::DemSystem& sys, long long& touching) {
    const dem::Particles& p = sys.balls;
    const dem::ContactTable& c = sys.contacts;
    double rel = 0;
    touching = 0;
    for (std::size_t k = 0; k < c.size(); ++k) {
        const uint32_t a = c.i[k], b = c.j[k];
        const double rsum = p.radius[a] + p.radius[b];
        const double overlap = rsum - norm(p.position(b) - p.position(a));
        if (overlap > 0) rel += overlap / rsum, ++touching;
    }
    return touching > 0 ? rel / static_cast<double>(touching) : 0.0;
}
}  // namespace

OverlapReduction reduce_locked_in_overlap(dem::DemSystem& sys, Vec3 lo, Vec3 hi, double target) {
    dem::Particles& p = sys.balls;
    const std::size_t n = p.size();
    std::optional<PackingPhysics> physics(std::in_place, sys);
    long long touching = 0;
    OverlapReduction r{mean_relative_overlap(sys, touching), 0, 0, 0};
    double overlap = r.overlap_before;
    for (; r.rounds < 30 && overlap > target && touching > 0; ++r.rounds) {
        const double scale = 1.0 - (overlap - target);
        for (std::size_t b = 0; b < n; ++b) {
            p.radius[b] *= scale;
            const double r3 = p.radius[b] * p.radius[b] * p.radius[b];
            p.mass[b] = p.density[b] * 4.0 / 3.0 * std::numbers::pi * r3;
            p.inv_mass[b] = 1.0 / p.mass[b];
            p.inv_inertia[b] = 1.0 / (0.4 * p.mass[b] * p.radius[b] * p.radius[b]);
        }
        sys.rebuild_neighbors();
        if (sys.settings.timestep_auto) sys.dt = sys.estimate_timestep();
        throw_if_stop_requested("the packing (its overlap reduction)");
        for (int s = 0; s < 500; ++s) sys.step();
        overlap = mean_relative_overlap(sys, touching);
    }
    r.overlap_after = overlap;
    double solid = 0;
    for (double radius : p.radius) solid += 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
    const Vec3 size = hi - lo;
    r.porosity = 1.0 - solid / (size.x * size.y * size.z);
    physics.reset();  // back to the case's physics
    for (std::size_t b = 0; b < n; ++b) p.vx[b] = p.vy[b] = p.vz[b] = p.wx[b] = p.wy[b] = p.wz[b] = 0;
    return r;
}

}  // namespace topple::scenario
