#include "topple/coupling/fluid_coupling.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "topple/core/parallel.h"

namespace topple::coupling {

namespace {

constexpr double kStateTag = 7.0e7 + 3;  // "coupling state", then a version
constexpr double kStateVersion = 1;

/// Adds the wall-clock seconds of its lifetime to `sum`.
class Timer {
public:
    explicit Timer(double& sum) : sum_(sum), t0_(std::chrono::steady_clock::now()) {}
    ~Timer() { sum_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
    Timer(const Timer&) = delete;
    Timer& operator=(const Timer&) = delete;

private:
    double& sum_;
    std::chrono::steady_clock::time_point t0_;
};

Formulation drag_formulation(cfd::Formulation f) {
    return f == cfd::Formulation::model_a ? Formulation::model_a : Formulation::model_b;
}

}  // namespace

dem::ExternalLoads still_water_loads(const dem::Particles& balls, double rho_f, Vec3 g) {
    dem::ExternalLoads loads;
    loads.reset(balls.size());
    for (std::size_t b = 0; b < balls.size(); ++b) {
        const double d = 2 * balls.radius[b];
        const Vec3 f = buoyancy_force(rho_f, sphere_volume_of_diameter(d), g);
        loads.fx[b] = f.x, loads.fy[b] = f.y, loads.fz[b] = f.z;
    }
    return loads;
}

FluidCoupling::FluidCoupling(const cfd::GridGeometry& grid, const cfd::FluidSettings& fluid,
                             const CouplingSettings& settings)
    : grid_(grid), settings_(settings), fluid_(grid, fluid) {
    if (settings.interval < 1) throw std::invalid_argument("coupling interval below 1");
    if (!(settings.max_courant > 0)) throw std::invalid_argument("max_courant must be > 0");
}

void FluidCoupling::map_balls(const dem::DemSystem& s) {
    const Timer timer(times_.map);
    const dem::Particles& p = s.balls;
    build_cell_weights(grid_, p.x, p.y, p.z, p.radius, weights_);
    floor_ = coupling::void_fraction(grid_, weights_, sphere_volumes(p.radius), settings_.void_fraction_min);
    eps_new_ = floor_.eps;
}

ExchangeReport FluidCoupling::initialize(dem::DemSystem& s) {
    map_balls(s);
    eps_ = eps_new_;
    fluid_.set_void_fraction(eps_);
    time_offset_ = s.time - fluid_.time();
    return loads_and_exchange_fields(s);
}

cfd::StepReport FluidCoupling::advance_to(double t, int& steps) {
    const Timer timer(times_.fluid);
    steps = 0;
    cfd::StepReport last;
    last.step = fluid_.step_count();
    last.time = fluid_.time();
    const double elapsed = t - (fluid_.time() + time_offset_);
    if (!(elapsed > 0)) return last;
    // Sub-steps of equal length, each within the explicit limits for the velocity now (the drag is implicit).
    const double limit = fluid_.stable_time_step(settings_.max_courant);
    const int n = std::max(1, static_cast<int>(std::ceil(elapsed / limit * (1 - 1e-12))));
    const double dt = elapsed / n;
    const cfd::ExchangeFields fields = fluid_exchange_fields();
    std::vector<double> eps_step(eps_.size());
    for (int k = 1; k <= n; ++k) {
        // eps ramped from the last exchange's to this one's (CFDEM voidfractionPrev/Next).
        const double f = static_cast<double>(k) / n;
        for (std::size_t c = 0; c < eps_.size(); ++c) eps_step[c] = k == n ? eps_new_[c] : eps_[c] + f * (eps_new_[c] - eps_[c]);
        fluid_.set_next_void_fraction(eps_step);
        last = fluid_.step(dt, fields);
        if (last.status != cfd::StepStatus::ok) return last;
        ++steps;
    }
    return last;
}

cfd::ExchangeFields FluidCoupling::fluid_exchange_fields() const {
    cfd::ExchangeFields fields;
    fields.k_sl = exchange_fields_.ksl;
    fields.k_sl_us_x = exchange_fields_.ksl_us_x;
    fields.k_sl_us_y = exchange_fields_.ksl_us_y;
    fields.k_sl_us_z = exchange_fields_.ksl_us_z;
    return fields;
}

ExchangeReport FluidCoupling::exchange(dem::DemSystem& s) {
    map_balls(s);
    int steps = 0;
    const cfd::StepReport fluid = advance_to(s.time, steps);
    if (fluid.status != cfd::StepStatus::ok) {
        ExchangeReport failed;
        failed.fluid = fluid;
        failed.fluid_steps = steps;
        return failed;
    }
    eps_ = eps_new_;
    ExchangeReport r = loads_and_exchange_fields(s);
    r.fluid = fluid;
    r.fluid_steps = steps;
    return r;
}

ExchangeReport FluidCoupling::advance_fixed(dem::DemSystem& s, double duration) {
    time_offset_ -= duration;  // the fluid is now `duration` behind the DEM's clock: exchange() catches up
    return exchange(s);
}

ExchangeReport FluidCoupling::refresh_loads(dem::DemSystem& s) {
    map_balls(s);
    eps_new_ = eps_;  // the fluid's void fraction stays that of the last exchange
    return loads_and_exchange_fields(s);
}

ExchangeReport FluidCoupling::loads_and_exchange_fields(dem::DemSystem& s) {
    const Timer timer(times_.loads);
    const dem::Particles& p = s.balls;
    const std::size_t n = p.size();
    const std::size_t cells = grid_.cell_count();
    const cfd::FluidSettings& fs = fluid_.settings();
    const double rho_f = fs.fluid.density, mu = fs.fluid.viscosity;
    const Formulation form = drag_formulation(fs.formulation);
    const Vec3 g = s.settings.gravity;

    // Cell fields of the fluid now: interstitial velocity and grad p_d at the cell centres.
    std::vector<double> ux(cells), uy(cells), uz(cells), gx(cells), gy(cells), gz(cells);
    for (int k = 0; k < grid_.cells[2]; ++k)
        for (int j = 0; j < grid_.cells[1]; ++j)
            for (int i = 0; i < grid_.cells[0]; ++i) {
                const std::size_t c = grid_.cell_index(i, j, k);
                const Vec3 u = fluid_.cell_velocity(i, j, k), gp = fluid_.pressure_gradient(i, j, k);
                ux[c] = u.x, uy[c] = u.y, uz[c] = u.z;
                gx[c] = gp.x, gy[c] = gp.y, gz[c] = gp.z;
            }
    // ... at the balls, with the exchange's weights (the interpolation that balances the momentum).
    std::vector<double> bux, buy, buz, bgx, bgy, bgz, beps;
    {
        const std::span<const double> fields[] = {ux, uy, uz, gx, gy, gz, eps_};
        std::vector<double>* const out[] = {&bux, &buy, &buz, &bgx, &bgy, &bgz, &beps};
        cells_to_particles(weights_, fields, out);
    }

    dem::ExternalLoads loads;
    loads.reset(n);
    const bool pressure_force = form == Formulation::model_a;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (std::size_t b = 0; b < n; ++b) {
        const double d = 2 * p.radius[b];
        const double volume = sphere_volume_of_diameter(d);
        const Vec3 u{bux[b], buy[b], buz[b]};
        const Vec3 slip = u - p.velocity(b);
        const double eps = std::clamp(beps[b], settings_.void_fraction_min, 1.0);
        loads.beta[b] = drag_coefficient(settings_.drag, form, d, eps, norm(slip), rho_f, mu);
        loads.ux[b] = u.x, loads.uy[b] = u.y, loads.uz[b] = u.z;
        const Vec3 fp = pressure_force ? pressure_gradient_force(volume, {bgx[b], bgy[b], bgz[b]}) : Vec3{};
        const Vec3 f = fp + buoyancy_force(rho_f, volume, g);
        loads.fx[b] = f.x, loads.fy[b] = f.y, loads.fz[b] = f.z;
    }

    // Resultants over the balls (fixed block sums: thread-independent).
    struct Sums {
        Vec3 drag, pressure, buoyancy;
        Sums& operator+=(const Sums& o) {
            drag += o.drag, pressure += o.pressure, buoyancy += o.buoyancy;
            return *this;
        }
    };
    const Sums sums = deterministic_sum<Sums>(n, [&](std::size_t b) {
        const double d = 2 * p.radius[b];
        const double volume = sphere_volume_of_diameter(d);
        const Vec3 fp = pressure_force ? pressure_gradient_force(volume, {bgx[b], bgy[b], bgz[b]}) : Vec3{};
        return Sums{loads.drag(b, p.velocity(b)), fp, buoyancy_force(rho_f, volume, g)};
    });

    // K_sl, K_sl U_s for the next advance.
    exchange_fields_ = momentum_exchange(grid_, weights_, loads.beta, p.vx, p.vy, p.vz);

    s.set_external_loads(std::move(loads));

    ExchangeReport r;
    r.lost_volume = floor_.lost_volume;
    r.floored_cells = floor_.floored_cells;
    r.min_void_fraction = eps_.empty() ? 1.0 : *std::min_element(eps_.begin(), eps_.end());
    r.drag = sums.drag, r.pressure_gradient = sums.pressure, r.buoyancy = sums.buoyancy;
    r.fluid.step = fluid_.step_count();
    r.fluid.time = fluid_.time();
    return r;
}

CellVector FluidCoupling::particle_force_density(const dem::DemSystem& s) {
    const dem::Particles& p = s.balls;
    const std::size_t n = p.size();
    if (weights_.particle_count() != n) {  // a resumed run before its first exchange
        weights_ = build_cell_weights(grid_, p.x, p.y, p.z, p.radius);
    }
    std::vector<double> fx(n, 0.0), fy(n, 0.0), fz(n, 0.0);
    if (s.external.active())
        for (std::size_t b = 0; b < n; ++b) {
            const Vec3 f = s.external.drag(b, p.velocity(b)) + Vec3{s.external.fx[b], s.external.fy[b], s.external.fz[b]};
            fx[b] = f.x, fy[b] = f.y, fz[b] = f.z;
        }
    CellVector d = reaction_force_density(grid_, weights_, fx, fy, fz);
    for (std::vector<double>* v : {&d.x, &d.y, &d.z})
        for (double& q : *v) q = -q;  // reaction_force_density gives the fluid's side: minus the balls'
    return d;
}

std::vector<double> FluidCoupling::save_state() const {
    std::vector<double> s{kStateTag, kStateVersion, static_cast<double>(eps_.size()), time_offset_};
    s.insert(s.end(), eps_.begin(), eps_.end());
    for (const std::vector<double>* v :
         {&exchange_fields_.ksl, &exchange_fields_.ksl_us_x, &exchange_fields_.ksl_us_y, &exchange_fields_.ksl_us_z}) {
        s.push_back(static_cast<double>(v->size()));
        s.insert(s.end(), v->begin(), v->end());
    }
    const std::vector<double> f = fluid_.save_state();
    s.push_back(static_cast<double>(f.size()));
    s.insert(s.end(), f.begin(), f.end());
    return s;
}

void FluidCoupling::restore_state(const std::vector<double>& state) {
    std::size_t at = 0;
    auto take = [&]() {
        if (at >= state.size()) throw std::invalid_argument("coupling state ends early");
        return state[at++];
    };
    auto take_vector = [&](std::size_t count) {
        if (state.size() - at < count) throw std::invalid_argument("coupling state ends early");
        std::vector<double> v(state.begin() + static_cast<std::ptrdiff_t>(at),
                              state.begin() + static_cast<std::ptrdiff_t>(at + count));
        at += count;
        return v;
    };
    if (take() != kStateTag || take() != kStateVersion) throw std::invalid_argument("not a coupling state");
    const auto cells = static_cast<std::size_t>(take());
    if (cells != grid_.cell_count()) throw std::invalid_argument("coupling state of another grid");
    time_offset_ = take();
    eps_ = take_vector(cells);
    for (std::vector<double>* v :
         {&exchange_fields_.ksl, &exchange_fields_.ksl_us_x, &exchange_fields_.ksl_us_y, &exchange_fields_.ksl_us_z}) {
        const auto count = static_cast<std::size_t>(take());
        if (count != 0 && count != cells) throw std::invalid_argument("coupling state of another grid");
        *v = take_vector(count);
    }
    const auto fluid_size = static_cast<std::size_t>(take());
    fluid_.restore_state(take_vector(fluid_size));
    if (at != state.size()) throw std::invalid_argument("coupling state with trailing values");
    eps_new_ = eps_;
}

}  // namespace topple::coupling
