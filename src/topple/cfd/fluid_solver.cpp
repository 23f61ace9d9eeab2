#include "topple/cfd/fluid_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "topple/core/parallel.h"

namespace topple::cfd {

namespace {

constexpr double kStateTag = 7460.0;  // first value of a saved state ("TP"-ish, any fixed number)
constexpr double kStateVersion = 1.0;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
/// The predictor's faces are worth threads from a few hundred on (momentum_rate: ~0.2 us a face, against
/// a few us to start a parallel loop); the lighter loops keep kParallelMin. Measured on the coupled
/// benchmark's 18 x 4 x 24 cells (docs/BENCHMARKS.md).
constexpr std::size_t kPredictorParallelMin = 512;


/// Calls f(i, j, k) for every (i, j, k) of an extent n, k outermost; parallel over k (each call must
/// write only its own element) when the extent holds more than `parallel_min` elements.
template <typename F>
void for_each_index(const Index3& n, F&& f, std::size_t parallel_min = kParallelMin) {
    const std::size_t count = static_cast<std::size_t>(n[0]) * n[1] * n[2];
#pragma omp parallel for schedule(static) if (count > parallel_min)
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) f(i, j, k);
}

/// Calls fn(f) for each face f of the faces normal to axis a that lie on the box's side `side` (0: the minus
/// side), in a fixed serial order (the sums over them are thread-independent).
template <class F>
void for_each_boundary_face(const GridGeometry& grid, int a, int side, F&& fn) {
    const Index3 nf = grid.face_cells(a);
    const int p = (a + 1) % 3, q = (a + 2) % 3;
    for (int s = 0; s < nf[q]; ++s)
        for (int r = 0; r < nf[p]; ++r) {
            Index3 f{};
            f[a] = side == 0 ? 0 : grid.cells[a];
            f[p] = r;
            f[q] = s;
            fn(f);
        }
}

}  // namespace

double TimeStepLimits::smallest() const { return std::min({advection, diffusion, central}); }

FluidSolver::FluidSolver(const GridGeometry& grid, const FluidSettings& settings)
    : grid_(grid), settings_(settings), pressure_solver_(std::make_unique<ConjugateGradient>(settings.pressure_preconditioner)) {
    for (int a = 0; a < 3; ++a) {
        if (grid.cells[a] < 1) throw std::invalid_argument("fluid grid: every direction needs at least one cell");
        if (!(grid.spacing[a] > 0)) throw std::invalid_argument("fluid grid: cell spacing must be positive");
    }
    if (!(settings.fluid.density > 0) || !(settings.fluid.viscosity > 0))
        throw std::invalid_argument("fluid: density and viscosity must be positive");
    if (!(settings.upwind_fraction >= 0 && settings.upwind_fraction <= 1))
        throw std::invalid_argument("fluid: upwind_fraction must lie in [0, 1]");
    if (!(settings.pressure_tolerance > 0) || settings.pressure_max_iterations < 1)
        throw std::invalid_argument("fluid: the pressure tolerance and iteration limit must be positive");
    for (int a = 0; a < 3; ++a) {
        velocity_[a] = PaddedField(grid.face_cells(a));
        new_velocity_[a] = PaddedField(grid.face_cells(a));
        flux_star_[a] = PaddedField(grid.face_cells(a));
        beta_[a] = PaddedField(grid.face_cells(a));
        k_face_[a] = PaddedField(grid.face_cells(a));
        kus_face_[a] = PaddedField(grid.face_cells(a));
        system_.weight[a].assign(grid.face_count(a), 0.0);
    }
    system_.grid = grid;
    system_.diagonal.assign(grid.cell_count(), 0.0);
    system_.singular = true;
    for (const FaceBoundary& b : settings.faces)
        if (fixes_pressure(b.kind)) system_.singular = false;
    pressure_.assign(grid.cell_count(), 0.0);
    eps_ = PaddedField(grid.cells);
    set_void_fraction(std::vector<double>(grid.cell_count(), 1.0));
}

void FluidSolver::set_pressure_solver(std::unique_ptr<PressureSolver> solver) { pressure_solver_ = std::move(solver); }

// ---------------------------------------------------------------- input

namespace {
void copy_void_fraction(const GridGeometry& g, const std::vector<double>& eps, PaddedField& f) {
    if (eps.size() != g.cell_count())
        throw std::invalid_argument("fluid: void fraction array has " + std::to_string(eps.size()) +
                                    " values for " + std::to_string(g.cell_count()) + " cells");
    for (int k = 0; k < g.cells[2]; ++k)
        for (int j = 0; j < g.cells[1]; ++j)
            for (int i = 0; i < g.cells[0]; ++i) {
                const double e = eps[g.cell_index(i, j, k)];
                if (!(e > 0 && e <= 1))
                    throw std::invalid_argument("fluid: void fraction " + std::to_string(e) + " in cell (" +
                                                std::to_string(i) + ", " + std::to_string(j) + ", " +
                                                std::to_string(k) + ") is outside (0, 1]");
                f(i, j, k) = e;
            }
    fill_zero_gradient_ghosts(f);
}
}  // namespace

void FluidSolver::set_void_fraction(const std::vector<double>& eps) {
    copy_void_fraction(grid_, eps, eps_);
    eps_next_ = eps_;
    apply_fixed_normal_velocity(velocity_, time_);
}

void FluidSolver::set_next_void_fraction(const std::vector<double>& eps_next) {
    copy_void_fraction(grid_, eps_next, eps_next_);
}

void FluidSolver::set_velocity(const std::function<double(int, Vec3)>& velocity) {
    for (int a = 0; a < 3; ++a) {
        const Index3 n = grid_.face_cells(a);
        for (int k = 0; k < n[2]; ++k)
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i) velocity_[a](i, j, k) = velocity(a, grid_.face_centre(a, i, j, k));
    }
    apply_fixed_normal_velocity(velocity_, time_);
}

// ---------------------------------------------------------------- boundary helpers

double FluidSolver::face_void_fraction(const PaddedField& eps, int a, const Index3& n) const {
    // Mean of the two cells beside the face; on the box's sides the ghost repeats the cell inside
    // (zero normal gradient of eps, PHYSICS.md 6.4), so a boundary face has its cell's eps.
    return 0.5 * (eps(shifted(n, a, -1)) + eps(n));
}

bool FluidSolver::solved_face(int a, int index_along_a) const {
    return index_along_a > 0 && index_along_a < grid_.cells[a];
}

void FluidSolver::apply_fixed_normal_velocity(std::array<PaddedField, 3>& u, double t) const {
    for (int a = 0; a < 3; ++a) {
        for (int side = 0; side < 2; ++side) {
            const FaceBoundary& b = settings_.faces[face_number(a, side)];
            if (!fixes_normal_velocity(b.kind)) continue;
            const double inflow = b.kind == BoundaryKind::velocity_inlet ? inlet_velocity(b, t) : 0.0;
            const double sign = side == 0 ? 1.0 : -1.0;  // into the box
            for_each_boundary_face(grid_, a, side, [&](const Index3& f) {
                // superficial inflow -> interstitial velocity with the face's (the cell's) eps
                u[a](f) = inflow == 0 ? 0.0 : sign * inflow / face_void_fraction(eps_next_, a, f);
            });
        }
    }
}

void FluidSolver::fill_velocity_ghosts() {
    for (int a = 0; a < 3; ++a) fill_tangential_ghosts(velocity_[a], a, settings_.faces);
}

// ---------------------------------------------------------------- the explicit terms

double FluidSolver::momentum_rate(int a, const Index3& n) const {
    // -div(eps u u_a) + div(eps tau)_a at the a-face n (between cells n - e_a and n) [m s^-2], in
    // conservative form: fluxes at the cell centres beside the face (d = a) and at the edges of its
    // control volume (d != a). The mass flux of each is the mean of the superficial face fluxes eps_f u_f
    // around it; the transported u_a is the mean of the two values beside it (central), or the upwind one.
    // tau = nu (grad u + grad u^T) (PHYSICS.md 6.1, CFDEM's divVoidfractionTau): the normal stress lives at
    // cell centres with the cell's eps, the shear stress on edges with the mean eps of the four cells
    // around the edge (ghost cells included, so a wall's edge has the eps of the cells beside it).
    const PaddedField& ua = velocity_[a];
    const double nu = settings_.fluid.kinematic_viscosity();
    const double w_up = settings_.upwind_fraction;
    const bool hybrid = settings_.hybrid_advection;
    const double ha = grid_.spacing[a];
    // The transported value at a flux point: the central mean blended with the upwind value, by the
    // fraction w (hybrid: raised with the cell Peclet number of the transporting velocity u_t).
    auto transported = [&](double q, double u_t, double h, double below, double above) {
        double w = w_up;
        if (hybrid) {
            const double pe = std::fabs(u_t) * h / nu;
            if (pe > 2) w = std::max(w, 1.0 - 2.0 / pe);
        }
        const double upwind = q >= 0 ? below : above;
        return (1.0 - w) * 0.5 * (below + above) + w * upwind;
    };
    double advection = 0, viscous = 0;
    for (int d = 0; d < 3; ++d) {
        const double h = grid_.spacing[d];
        if (d == a) {
            auto flux = [&](const Index3& c) {  // at the centre of cell c (its faces c and c + e_a)
                const Index3 c1 = shifted(c, a, 1);
                const double q = 0.5 * (face_void_fraction(eps_, a, c) * ua(c) + face_void_fraction(eps_, a, c1) * ua(c1));
                return q * transported(q, 0.5 * (ua(c) + ua(c1)), h, ua(c), ua(c1));
            };
            auto stress = [&](const Index3& c) { return eps_(c) * 2.0 * nu * (ua(shifted(c, a, 1)) - ua(c)) / h; };
            const Index3 left = shifted(n, a, -1);
            advection += (flux(n) - flux(left)) / h;
            viscous += (stress(n) - stress(left)) / h;
        } else {
            const PaddedField& ud = velocity_[d];
            // the edge between the a-faces m - e_d and m; its d-faces are m and m - e_a
            auto flux = [&](const Index3& m) {
                const Index3 md = shifted(m, d, -1), ma = shifted(m, a, -1);
                const double q = 0.5 * (face_void_fraction(eps_, d, m) * ud(m) + face_void_fraction(eps_, d, ma) * ud(ma));
                return q * transported(q, 0.5 * (ud(m) + ud(ma)), h, ua(md), ua(m));
            };
            auto stress = [&](const Index3& m) {
                const Index3 md = shifted(m, d, -1), ma = shifted(m, a, -1), mad = shifted(ma, d, -1);
                const double e = 0.25 * (eps_(m) + eps_(ma) + eps_(md) + eps_(mad));
                return e * nu * ((ua(m) - ua(md)) / h + (ud(m) - ud(ma)) / ha);
            };
            const Index3 upper = shifted(n, d, 1);
            advection += (flux(upper) - flux(n)) / h;
            viscous += (stress(upper) - stress(n)) / h;
        }
    }
    return viscous - advection;
}

void FluidSolver::set_face_boundary(int face, const FaceBoundary& boundary) {
    if (face < 0 || face > 5) throw std::invalid_argument("fluid: a face number is 0 to 5");
    FaceBoundary& b = settings_.faces[static_cast<std::size_t>(face)];
    if (boundary.kind != b.kind) throw std::invalid_argument("fluid: set_face_boundary keeps the face's kind");
    b = boundary;
}

// ---------------------------------------------------------------- one step

StepReport FluidSolver::step(double dt, const ExchangeFields& ex) {
    if (!(dt > 0)) throw std::invalid_argument("fluid step: dt must be positive");
    const std::size_t ncell = grid_.cell_count();
    auto check = [&](const std::vector<double>& v, const char* name) {
        if (!v.empty() && v.size() != ncell)
            throw std::invalid_argument(std::string("fluid step: exchange array ") + name + " has the wrong size");
    };
    check(ex.k_sl, "k_sl");
    check(ex.k_sl_us_x, "k_sl_us_x");
    check(ex.k_sl_us_y, "k_sl_us_y");
    check(ex.k_sl_us_z, "k_sl_us_z");
    check(ex.source_x, "source_x");
    check(ex.source_y, "source_y");
    check(ex.source_z, "source_z");

    const double rho = settings_.fluid.density;
    const double t_new = time_ + dt;
    const bool model_a = settings_.formulation == Formulation::model_a;
    const std::array<const std::vector<double>*, 3> kus{&ex.k_sl_us_x, &ex.k_sl_us_y, &ex.k_sl_us_z};
    const std::array<const std::vector<double>*, 3> src{&ex.source_x, &ex.source_y, &ex.source_z};
    StepReport report;
    report.step = step_ + 1;
    report.time = t_new;

    fill_velocity_ghosts();

    // A per-cell input v at an a-face: eps_f^power times the mean over the two cells of v / eps^power
    // (eps^{n+1}; power 0: the plain mean). On the box's sides: the one cell inside.
    auto at_face = [&](const std::vector<double>& v, int a, const Index3& n, int power) {
        if (v.empty()) return 0.0;
        const bool has_left = n[a] > 0, has_right = n[a] < grid_.cells[a];
        const Index3 l = shifted(n, a, -1);
        if (!(has_left && has_right)) {
            const Index3 c = has_left ? l : n;
            return v[grid_.cell_index(c[0], c[1], c[2])];
        }
        const double vl = v[grid_.cell_index(l[0], l[1], l[2])], vr = v[grid_.cell_index(n[0], n[1], n[2])];
        if (power == 0) return 0.5 * (vl + vr);
        const double el = eps_next_(l), er = eps_next_(n), ef = 0.5 * (el + er);
        return power == 1 ? ef * 0.5 * (vl / el + vr / er) : ef * ef * 0.5 * (vl / (el * el) + vr / (er * er));
    };
    // The exchange at a face between a bed cell and a clear one. In a steady 1-D flow through a bed the
    // superficial velocity is the same on both sides, and model A's balance eps dp/dz = -K (q/eps - U_s)
    // gives dp/dz = -(K/eps^2) q + (K U_s)/eps in each half of the face's control volume (model B:
    // -(K/eps) q + K U_s). The face coefficients below make the face's pressure step the sum of its two
    // halves: K_f = eps_f^2 mean(K/eps^2), (K U_s)_f = eps_f mean(K U_s/eps) (model B: eps_f mean(K/eps) and
    // mean(K U_s)). A plain mean of K would lose 6% of the pressure drop of a 10-cell bed at its two faces
    // (validate_cfd_darcy). In a region of uniform eps all three are the plain mean.
    const int k_power = model_a ? 2 : 1, kus_power = model_a ? 1 : 0;

    // 1. predictor (eps u)* on the faces inside, and the pressure coefficient beta on every face the
    //    projection corrects (inside and on pressure outlets)
    for (int a = 0; a < 3; ++a) {
        PaddedField& qs = flux_star_[a];
        PaddedField& beta = beta_[a];
        const PaddedField& u = velocity_[a];
        for_each_index(grid_.face_cells(a), [&](int i, int j, int k) {
            const Index3 n{i, j, k};
            const double eps_new = face_void_fraction(eps_next_, a, n);
            const double k_f = at_face(ex.k_sl, a, n, k_power);
            const double implicit = 1.0 + dt * k_f / (rho * eps_new);  // a of PHYSICS.md 6.3
            const bool inside = solved_face(a, n[a]);
            const bool outlet = !inside && settings_.faces[face_number(a, n[a] == 0 ? 0 : 1)].kind ==
                                               BoundaryKind::pressure_outlet;
            beta(n) = inside || outlet ? dt * (model_a ? eps_new : 1.0) / (rho * implicit) : 0.0;
            k_face_[a](n) = inside ? k_f : 0.0;
            kus_face_[a](n) = inside ? at_face(*kus[a], a, n, kus_power) : 0.0;
            if (inside) {
                const double explicit_force = kus_face_[a](n) + at_face(*src[a], a, n, 0);  // [N m^-3]
                qs(n) = (face_void_fraction(eps_, a, n) * u(n) + dt * (momentum_rate(a, n) + explicit_force / rho)) /
                        implicit;
            }
        }, kPredictorParallelMin);
    }
    // boundary faces: the condition's normal velocity, or the zero-gradient value from the face inside
    apply_fixed_normal_velocity(new_velocity_, t_new);
    for (int a = 0; a < 3; ++a) {
        for (int side = 0; side < 2; ++side) {
            const BoundaryKind kind = settings_.faces[face_number(a, side)].kind;
            for_each_boundary_face(grid_, a, side, [&](const Index3& f) {
                const double eps_f = face_void_fraction(eps_next_, a, f);
                if (!fixes_normal_velocity(kind)) {
                    const Index3 nb = shifted(f, a, side == 0 ? 1 : -1);
                    new_velocity_[a](f) = solved_face(a, nb[a])
                                              ? flux_star_[a](nb) / face_void_fraction(eps_next_, a, nb)
                                              : velocity_[a](f);
                }
                flux_star_[a](f) = eps_f * new_velocity_[a](f);
            });
        }
    }

    // With no pressure fixed anywhere the pressure equation is solvable only if the box's net outflow
    // balances the change of fluid volume inside. Wall, slip and inlet faces fix their flux; the flux
    // extrapolated onto zero_gradient faces need not balance them, so it is shifted by the same flux per
    // unit area on all of them until it does (a mass-conserving outflow). Serial sums: thread-independent.
    if (system_.singular) {
        double imbalance = 0, open_area = 0;  // outflow + d/dt of the fluid volume [m^3/s]; zero_gradient area
        for (int k = 0; k < grid_.cells[2]; ++k)
            for (int j = 0; j < grid_.cells[1]; ++j)
                for (int i = 0; i < grid_.cells[0]; ++i)
                    imbalance += (eps_next_(i, j, k) - eps_(i, j, k)) / dt * grid_.cell_volume();
        for (int a = 0; a < 3; ++a) {
            const double area = grid_.cell_volume() / grid_.spacing[a];
            for (int side = 0; side < 2; ++side) {
                const bool open = settings_.faces[face_number(a, side)].kind == BoundaryKind::zero_gradient;
                for_each_boundary_face(grid_, a, side, [&](const Index3& f) {
                    imbalance += (side == 0 ? -1.0 : 1.0) * flux_star_[a](f) * area;
                    if (open) open_area += area;
                });
            }
        }
        if (open_area > 0) {
            const double shift = -imbalance / open_area;  // outward superficial velocity added
            for (int a = 0; a < 3; ++a)
                for (int side = 0; side < 2; ++side) {
                    if (settings_.faces[face_number(a, side)].kind != BoundaryKind::zero_gradient) continue;
                    for_each_boundary_face(grid_, a, side, [&](const Index3& f) {
                        flux_star_[a](f) += side == 0 ? -shift : shift;
                        new_velocity_[a](f) = flux_star_[a](f) / face_void_fraction(eps_next_, a, f);
                    });
                }
        }
    }

    // 2. the pressure equation A p = b (pressure_solver.h), A = -div(beta grad), b = -(div (eps u)* +
    //    d eps/dt) + the outlets' fixed pressures
    rhs_.assign(ncell, 0.0);
    scale_.assign(ncell, 0.0);
    for (int a = 0; a < 3; ++a) {
        const double h2 = grid_.spacing[a] * grid_.spacing[a];
        for_each_index(grid_.face_cells(a), [&](int i, int j, int k) {
            system_.weight[a][grid_.face_index(a, i, j, k)] = solved_face(a, Index3{i, j, k}[a]) ? beta_[a](i, j, k) / h2 : 0.0;
        });
    }
    for_each_index(grid_.cells, [&](int i, int j, int k) {
        const Index3 c{i, j, k};
        const std::size_t ci = grid_.cell_index(i, j, k);
        const double deps_dt = (eps_next_(c) - eps_(c)) / dt;
        double divergence = deps_dt, gross = std::fabs(deps_dt), diagonal = 0, fixed = 0, fixed_gross = 0;
        for (int a = 0; a < 3; ++a) {
            const double h = grid_.spacing[a];
            const Index3 up = shifted(c, a, 1);
            divergence += (flux_star_[a](up) - flux_star_[a](c)) / h;
            gross += (std::fabs(flux_star_[a](up)) + std::fabs(flux_star_[a](c))) / h;
            for (int side = 0; side < 2; ++side) {
                const Index3 f = side == 0 ? c : up;
                if (solved_face(a, f[a])) {
                    diagonal += beta_[a](f) / (h * h);
                } else if (fixes_pressure(settings_.faces[face_number(a, side)].kind)) {
                    // Dirichlet p_b on the face, half a cell from the centre
                    const double w = 2.0 * beta_[a](f) / (h * h);
                    const double pb = settings_.faces[face_number(a, side)].pressure;
                    diagonal += w;
                    fixed += w * pb;
                    fixed_gross += w * std::fabs(pb);
                }
            }
        }
        system_.diagonal[ci] = diagonal;
        rhs_[ci] = fixed - divergence;
        scale_[ci] = gross + fixed_gross;
    });
    const double scale =
        std::sqrt(deterministic_sum<double>(ncell, [&](std::size_t c) { return scale_[c] * scale_[c]; }));
    new_pressure_ = pressure_;
    const PressureSolveResult solve = pressure_solver_->solve(system_, rhs_, new_pressure_, scale,
                                                              settings_.pressure_tolerance,
                                                              settings_.pressure_max_iterations);
    report.pressure_iterations = solve.iterations;
    report.pressure_residual = solve.relative_residual;
    if (!solve.converged) {
        report.status = StepStatus::pressure_not_converged;
        report.worst_cell = solve.worst_cell;
        last_report_ = report;
        return report;
    }

    // 3. correction (eps u)^{n+1} = (eps u)* - beta grad p_d, then u = (eps u) / eps_f^{n+1}
    for (int a = 0; a < 3; ++a) {
        const double h = grid_.spacing[a];
        const int na = grid_.cells[a];
        for_each_index(grid_.face_cells(a), [&](int i, int j, int k) {
            const Index3 f{i, j, k};
            if (beta_[a](f) == 0.0 && !solved_face(a, f[a])) return;  // fixed or zero-gradient face: done
            const Index3 l = shifted(f, a, -1);
            double gradient;
            if (f[a] == 0) {  // pressure outlet on the minus side
                gradient = (new_pressure_[grid_.cell_index(i, j, k)] - settings_.faces[face_number(a, 0)].pressure) / (0.5 * h);
            } else if (f[a] == na) {
                gradient = (settings_.faces[face_number(a, 1)].pressure - new_pressure_[grid_.cell_index(l[0], l[1], l[2])]) / (0.5 * h);
            } else {
                gradient = (new_pressure_[grid_.cell_index(i, j, k)] - new_pressure_[grid_.cell_index(l[0], l[1], l[2])]) / h;
            }
            new_velocity_[a](f) = (flux_star_[a](f) - beta_[a](f) * gradient) / face_void_fraction(eps_next_, a, f);
        });
    }

    // checks and measures of the new field (max is exact, so the order of the cells does not matter)
    double change = 0, largest = 0, courant = 0, continuity = 0;
    bool finite = true;
    std::size_t first_bad = 0;
    for (int k = 0; k < grid_.cells[2] && finite; ++k)
        for (int j = 0; j < grid_.cells[1] && finite; ++j)
            for (int i = 0; i < grid_.cells[0]; ++i) {
                const Index3 c{i, j, k};
                const std::size_t ci = grid_.cell_index(i, j, k);
                double co = 0, div = (eps_next_(c) - eps_(c)) / dt;
                bool ok = std::isfinite(new_pressure_[ci]);
                for (int a = 0; a < 3; ++a) {
                    const Index3 up = shifted(c, a, 1);
                    const double u0 = new_velocity_[a](c), u1 = new_velocity_[a](up);
                    ok = ok && std::isfinite(u0) && std::isfinite(u1);
                    co += std::max(std::fabs(u0), std::fabs(u1)) / grid_.spacing[a];
                    largest = std::max({largest, std::fabs(u0), std::fabs(u1)});
                    change = std::max({change, std::fabs(u0 - velocity_[a](c)), std::fabs(u1 - velocity_[a](up))});
                    div += (face_void_fraction(eps_next_, a, up) * u1 - face_void_fraction(eps_next_, a, c) * u0) /
                           grid_.spacing[a];
                }
                if (!ok) {
                    finite = false;
                    first_bad = ci;
                    break;
                }
                courant = std::max(courant, co * dt);
                continuity = std::max(continuity, std::fabs(div));
            }
    if (!finite) {
        report.status = StepStatus::not_finite;
        report.worst_cell = first_bad;
        last_report_ = report;
        return report;
    }
    report.courant = courant;
    report.velocity_change_rate = largest > 0 ? change / (dt * largest) : 0.0;
    report.continuity_residual = continuity;

    // the exchange's force on the fluid (for the coupling's momentum balance)
    for (int a = 0; a < 3; ++a) {
        const Index3 nf = grid_.face_cells(a);
        exchange_force_[a] = grid_.cell_volume() * deterministic_sum<double>(grid_.face_count(a), [&](std::size_t m) {
            const int i = static_cast<int>(m % nf[0]), j = static_cast<int>((m / nf[0]) % nf[1]),
                      k = static_cast<int>(m / (static_cast<std::size_t>(nf[0]) * nf[1]));
            return kus_face_[a](i, j, k) - k_face_[a](i, j, k) * new_velocity_[a](i, j, k);
        });
    }

    // commit
    std::swap(velocity_, new_velocity_);
    std::swap(pressure_, new_pressure_);
    eps_ = eps_next_;
    time_ = t_new;
    step_ = report.step;
    last_report_ = report;
    return report;
}

// ---------------------------------------------------------------- time step, steady state

TimeStepLimits FluidSolver::time_step_limits(double target_courant) const {
    TimeStepLimits lim;
    const double nu = settings_.fluid.kinematic_viscosity();
    double rate = 0, speed2 = 0;
    for (int k = 0; k < grid_.cells[2]; ++k)
        for (int j = 0; j < grid_.cells[1]; ++j)
            for (int i = 0; i < grid_.cells[0]; ++i) {
                const Index3 c{i, j, k};
                double r = 0, s2 = 0;
                for (int a = 0; a < 3; ++a) {
                    const double u = std::max(std::fabs(velocity_[a](c)), std::fabs(velocity_[a](shifted(c, a, 1))));
                    r += u / grid_.spacing[a];
                    s2 += u * u;
                }
                rate = std::max(rate, r);
                speed2 = std::max(speed2, s2);
            }
    // A velocity inlet brings its full speed into its cells whatever the fluid is doing now: at rest at the
    // start, or during the inlet's ramp, the cells alone would allow one step across the whole ramp.
    for (std::size_t f = 0; f < settings_.faces.size(); ++f) {
        const FaceBoundary& face = settings_.faces[f];
        if (face.kind == BoundaryKind::velocity_inlet) rate = std::max(rate, std::fabs(face.velocity) / grid_.spacing[f / 2]);
    }
    double inv_h2 = 0;
    for (int a = 0; a < 3; ++a) inv_h2 += 1.0 / (grid_.spacing[a] * grid_.spacing[a]);
    lim.advection = rate > 0 ? target_courant / rate : kInfinity;
    lim.diffusion = 1.0 / (2.0 * nu * inv_h2);
    // Hybrid advection needs no central limit: where Pe <= 2 it is implied by the diffusion limit, elsewhere
    // the added diffusion |u| h / 2 keeps the step stable at the Courant limit.
    lim.central = settings_.upwind_fraction < 1 && !settings_.hybrid_advection && speed2 > 0 ? 2.0 * nu / speed2
                                                                                             : kInfinity;
    return lim;
}

bool FluidSolver::is_steady(double tolerance) const {
    return step_ > 0 && last_report_.status == StepStatus::ok && last_report_.velocity_change_rate < tolerance;
}

// ---------------------------------------------------------------- state

std::vector<double> FluidSolver::save_state() const {
    std::vector<double> s{kStateTag, kStateVersion, double(grid_.cells[0]), double(grid_.cells[1]),
                          double(grid_.cells[2]), double(step_), time_};
    for (int a = 0; a < 3; ++a) {
        const Index3 n = grid_.face_cells(a);
        for (int k = 0; k < n[2]; ++k)
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i) s.push_back(velocity_[a](i, j, k));
    }
    s.insert(s.end(), pressure_.begin(), pressure_.end());
    for (const PaddedField* e : {&eps_, &eps_next_})
        for (int k = 0; k < grid_.cells[2]; ++k)
            for (int j = 0; j < grid_.cells[1]; ++j)
                for (int i = 0; i < grid_.cells[0]; ++i) s.push_back((*e)(i, j, k));
    return s;
}

void FluidSolver::restore_state(const std::vector<double>& s) {
    std::size_t expected = 7 + 3 * grid_.cell_count();
    for (int a = 0; a < 3; ++a) expected += grid_.face_count(a);
    if (s.size() != expected || s[0] != kStateTag || s[1] != kStateVersion || s[2] != grid_.cells[0] ||
        s[3] != grid_.cells[1] || s[4] != grid_.cells[2])
        throw std::invalid_argument("fluid: the saved state does not belong to this grid or format");
    std::size_t at = 5;
    step_ = static_cast<long long>(s[at++]);
    time_ = s[at++];
    for (int a = 0; a < 3; ++a) {
        const Index3 n = grid_.face_cells(a);
        for (int k = 0; k < n[2]; ++k)
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i) velocity_[a](i, j, k) = s[at++];
    }
    for (double& p : pressure_) p = s[at++];
    for (PaddedField* e : {&eps_, &eps_next_}) {
        for (int k = 0; k < grid_.cells[2]; ++k)
            for (int j = 0; j < grid_.cells[1]; ++j)
                for (int i = 0; i < grid_.cells[0]; ++i) (*e)(i, j, k) = s[at++];
        fill_zero_gradient_ghosts(*e);
    }
    last_report_ = StepReport{};
    exchange_force_ = {};
}

// ---------------------------------------------------------------- outputs

std::vector<double> FluidSolver::void_fraction() const {
    std::vector<double> e(grid_.cell_count());
    for (int k = 0; k < grid_.cells[2]; ++k)
        for (int j = 0; j < grid_.cells[1]; ++j)
            for (int i = 0; i < grid_.cells[0]; ++i) e[grid_.cell_index(i, j, k)] = eps_(i, j, k);
    return e;
}

Vec3 FluidSolver::cell_velocity(int i, int j, int k) const {
    const Index3 c{i, j, k};
    Vec3 u;
    for (int a = 0; a < 3; ++a) u[a] = 0.5 * (velocity_[a](c) + velocity_[a](shifted(c, a, 1)));
    return u;
}

std::array<std::vector<double>, 3> FluidSolver::cell_velocity_field() const {
    std::array<std::vector<double>, 3> f;
    for (auto& v : f) v.resize(grid_.cell_count());
    for (int k = 0; k < grid_.cells[2]; ++k)
        for (int j = 0; j < grid_.cells[1]; ++j)
            for (int i = 0; i < grid_.cells[0]; ++i) {
                const Vec3 u = cell_velocity(i, j, k);
                const std::size_t c = grid_.cell_index(i, j, k);
                f[0][c] = u.x;
                f[1][c] = u.y;
                f[2][c] = u.z;
            }
    return f;
}

Vec3 FluidSolver::pressure_gradient(int i, int j, int k) const {
    const Index3 c{i, j, k};
    const double pc = pressure_[grid_.cell_index(i, j, k)];
    Vec3 g;
    for (int a = 0; a < 3; ++a) {
        const double h = grid_.spacing[a];
        // a point on each side: the neighbour cell, else the outlet's fixed value on the face, else the cell
        double xl = 0, pl = pc, xr = 0, pr = pc;
        if (c[a] > 0) {
            const Index3 l = shifted(c, a, -1);
            xl = -h;
            pl = pressure_[grid_.cell_index(l[0], l[1], l[2])];
        } else if (fixes_pressure(settings_.faces[face_number(a, 0)].kind)) {
            xl = -0.5 * h;
            pl = settings_.faces[face_number(a, 0)].pressure;
        }
        if (c[a] < grid_.cells[a] - 1) {
            const Index3 r = shifted(c, a, 1);
            xr = h;
            pr = pressure_[grid_.cell_index(r[0], r[1], r[2])];
        } else if (fixes_pressure(settings_.faces[face_number(a, 1)].kind)) {
            xr = 0.5 * h;
            pr = settings_.faces[face_number(a, 1)].pressure;
        }
        g[a] = xr > xl ? (pr - pl) / (xr - xl) : 0.0;
    }
    return g;
}

double FluidSolver::total_pressure(int i, int j, int k, Vec3 gravity, Vec3 reference) const {
    const double rho = settings_.fluid.density;
    return pressure_[grid_.cell_index(i, j, k)] + rho * dot(gravity, grid_.cell_centre(i, j, k) - reference);
}

double FluidSolver::total_pressure_at(Vec3 x, Vec3 gravity, Vec3 reference) const {
    Index3 c{};
    for (int a = 0; a < 3; ++a)
        c[a] = std::clamp(static_cast<int>(std::floor((x[a] - grid_.origin[a]) / grid_.spacing[a])), 0, grid_.cells[a] - 1);
    const double rho = settings_.fluid.density;
    return pressure_[grid_.cell_index(c[0], c[1], c[2])] + rho * dot(gravity, x - reference);
}

double FluidSolver::flow_rate(int axis, int layer) const {
    const int p = (axis + 1) % 3, q = (axis + 2) % 3;
    const int np = grid_.cells[p], nq = grid_.cells[q];
    const double area = grid_.spacing[p] * grid_.spacing[q];
    const std::size_t n = static_cast<std::size_t>(np) * nq;
    return area * deterministic_sum<double>(n, [&](std::size_t m) {
               Index3 f{};
               f[axis] = layer;
               f[p] = static_cast<int>(m % np);
               f[q] = static_cast<int>(m / np);
               return face_void_fraction(eps_, axis, f) * velocity_[axis](f);
           });
}

double FluidSolver::layer_mean_pressure(int axis, int layer) const {
    const int p = (axis + 1) % 3, q = (axis + 2) % 3;
    const int np = grid_.cells[p], nq = grid_.cells[q];
    const std::size_t n = static_cast<std::size_t>(np) * nq;
    return deterministic_sum<double>(n, [&](std::size_t m) {
               Index3 c{};
               c[axis] = layer;
               c[p] = static_cast<int>(m % np);
               c[q] = static_cast<int>(m / np);
               return pressure_[grid_.cell_index(c[0], c[1], c[2])];
           }) /
           static_cast<double>(n);
}

double FluidSolver::mean_pressure(int axis, double coordinate) const {
    const int n = grid_.cells[axis];
    const double s = (coordinate - grid_.origin[axis]) / grid_.spacing[axis] - 0.5;  // in cell-centre units
    if (s < 0) {
        const double p0 = layer_mean_pressure(axis, 0);
        const FaceBoundary& b = settings_.faces[face_number(axis, 0)];
        if (!fixes_pressure(b.kind)) return p0;
        const double f = std::min(1.0, -s / 0.5);  // 0 at the centre, 1 on the face
        return p0 + f * (b.pressure - p0);
    }
    if (s > n - 1) {
        const double pn = layer_mean_pressure(axis, n - 1);
        const FaceBoundary& b = settings_.faces[face_number(axis, 1)];
        if (!fixes_pressure(b.kind)) return pn;
        const double f = std::min(1.0, (s - (n - 1)) / 0.5);
        return pn + f * (b.pressure - pn);
    }
    const int i0 = std::min(static_cast<int>(std::floor(s)), std::max(0, n - 2));
    const double f = s - i0;
    const double p0 = layer_mean_pressure(axis, i0);
    if (n == 1) return p0;
    return p0 + f * (layer_mean_pressure(axis, i0 + 1) - p0);
}

}  // namespace topple::cfd
