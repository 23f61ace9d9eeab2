#pragma once
// The fluid of the unresolved CFD-DEM: volume-averaged incompressible Navier-Stokes on a uniform
// staggered grid (PHYSICS.md 6). Cfd depends on core only: the coupling (coupling/) computes the void
// fraction and the momentum exchange from the particles and hands them over as per-cell arrays.
//
// Fields (PHYSICS.md 6): void fraction eps and dynamic pressure p_d at cell centres; the interstitial
// velocity u on the faces (MAC grid): u_x on the x-faces, u_y on the y-faces, u_z on the z-faces. The
// superficial velocity (the volume flux per unit area) is eps_f u, with eps_f the mean of the two cells.
//
// Equations, per unit fluid density (PHYSICS.md 6.1; laminar):
//   d(eps u)/dt + div(eps u u) - div(eps tau) = -eps grad p_d / rho_f  (model A; model B: -grad p_d / rho_f)
//                                              + (K_sl U_s - K_sl u + f) / rho_f
//   d eps/dt + div(eps u) = 0,     tau = nu (grad u + grad u^T)
// with K_sl [kg m^-3 s^-1] the exchange coefficient and K_sl U_s its explicit part, both per cell from
// the coupling, and f an optional explicit force per unit volume. There is no gravity here: p_d =
// p - rho_f g.x (PHYSICS.md 6.2, option ii; DESIGN.md "Physics conventions"), so nothing in the state
// depends on g, and total_pressure() adds rho_f g.(x - x_ref) back analytically for the g of the moment.
//
// One step (projection, PHYSICS.md 6.3), from t to t + dt:
//   1. predictor  (eps u)* = [ (eps u)^n + dt (-div(eps u u) + div(eps tau) + (K_sl U_s + f)/rho_f) ] / a,
//      a = 1 + dt K_sl / (rho_f eps^{n+1}): the drag -K_sl u^{n+1} is implicit, so a step is stable however
//      large dt K_sl / (rho_f eps) is;
//   2. pressure   div( beta grad p_d ) = div (eps u)* + (eps^{n+1} - eps^n) / dt,
//      beta = dt eps^{n+1} / (rho_f a) (model A) or dt / (rho_f a) (model B);
//   3. correction (eps u)^{n+1} = (eps u)* - beta grad p_d, so that the discrete continuity holds with
//      the void fractions of both ends of the step.
// Advection and viscosity are explicit (forward Euler): see stable_time_step() for the limits.
//
// Use (the coupling, per exchange interval; DESIGN.md "Coupling algorithm"):
//   FluidSolver fluid(grid, settings);             // at rest, eps = 1
//   fluid.set_void_fraction(eps0);                 // once, from the particles
//   ...
//   fluid.set_next_void_fraction(eps_next);        // eps at the end of the step
//   StepReport r = fluid.step(dt, exchange);       // K_sl, K_sl U_s (and sources) per cell
//   if (r.status != StepStatus::ok) { checkpoint fluid.save_state(), stop }
//   fluid.cell_velocity(i, j, k), fluid.pressure_gradient(i, j, k)  -> forces on the particles
#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "topple/core/vec3.h"
#include "topple/cfd/boundary.h"
#include "topple/cfd/field.h"
#include "topple/cfd/grid.h"
#include "topple/cfd/pressure_solver.h"

namespace topple::cfd {

struct FluidProperties {
    double density = 1000;    ///< rho_f [kg/m^3]
    double viscosity = 1e-3;  ///< dynamic viscosity mu [Pa s] (water: 1e-3; DESIGN.md on Table 5)
    [[nodiscard]] double kinematic_viscosity() const { return viscosity / density; }
};

/// PHYSICS.md 6.1. Model A (pressure shared by the phases) is the default and the recommendation.
enum class Formulation { model_a, model_b };

struct FluidSettings {
    FluidProperties fluid;
    Formulation formulation = Formulation::model_a;
    /// x-, x+, y-, y+, z-, z+ (index face_number(axis, side)); walls by default.
    BoxBoundaries faces{};
    /// Advection: 0 = central (second order, the default), 1 = first-order upwind, between: a blend of the
    /// two fluxes. Central is the right default here: the grids are coarse (a few particle diameters) but
    /// the flow in a porous bed is slow, with cell Reynolds numbers near or below 2, where central
    /// differences do not oscillate and upwinding would add a numerical viscosity larger than the real
    /// one. The blend is there for faster flows outside the bed.
    double upwind_fraction = 0;
    /// Hybrid differencing (Spalding 1972; Patankar 1980, 5.2-5.3): per face, the upwind fraction rises to
    /// max(upwind_fraction, 1 - 2/Pe) with the cell Peclet number Pe = |u| h / nu of the transporting
    /// velocity. Central (second order) where Pe <= 2, where it needs no help; where Pe > 2 the numerical
    /// diffusion it adds is what keeps forward Euler stable at a Courant number below 1, instead of the
    /// central limit dt <= 2 nu / |u|^2 (for water at 1 m/s: 2 microseconds). The runs' default (the case
    /// key fluid.advection); off here so that the verification tests see the plain central scheme.
    bool hybrid_advection = false;
    double pressure_tolerance = 1e-10;  ///< relative, see PressureSolver::solve
    int pressure_max_iterations = 2000;
    Preconditioner pressure_preconditioner = Preconditioner::incomplete_cholesky;  ///< of the conjugate gradients
};

/// What the coupling gives the fluid for one step, per cell (grid.cell_index order). An empty vector
/// means zero everywhere.
struct ExchangeFields {
    std::vector<double> k_sl;                          ///< K_sl [kg m^-3 s^-1] (implicit part)
    std::vector<double> k_sl_us_x, k_sl_us_y, k_sl_us_z;  ///< K_sl U_s [N m^-3] (explicit part)
    std::vector<double> source_x, source_y, source_z;  ///< explicit force per unit (cell) volume [N m^-3]
};

enum class StepStatus { ok, pressure_not_converged, not_finite };

/// What one step did. A step that is not `ok` leaves the solver's state as it was before the step (time,
/// step counter, fields), so the caller can write a checkpoint of the last good state and stop.
struct StepReport {
    StepStatus status = StepStatus::ok;
    long long step = 0;       ///< the step's number (1 for the first step)
    double time = 0;          ///< time at the end of the step [s]
    int pressure_iterations = 0;
    double pressure_residual = 0;  ///< relative, as PressureSolveResult
    std::size_t worst_cell = 0;    ///< pressure_not_converged: the cell of the largest residual;
                                   ///< not_finite: the first cell with a non-finite value
    double courant = 0;            ///< max over cells of dt (|u_x|/dx + |u_y|/dy + |u_z|/dz), this step
    /// max |u^{n+1} - u^n| / (dt max |u^{n+1}|) [1/s]: the steady-state measure (is_steady)
    double velocity_change_rate = 0;
    /// max over cells of |div(eps u)^{n+1} + (eps^{n+1} - eps^n)/dt| [1/s]: what the projection left
    double continuity_residual = 0;
};

/// The stable time steps of the explicit part, for the current velocity (stable_time_step).
struct TimeStepLimits {
    double advection = 0;  ///< target Courant / max(|u_x|/dx + |u_y|/dy + |u_z|/dz)
    double diffusion = 0;  ///< 1 / (2 nu (1/dx^2 + 1/dy^2 + 1/dz^2))
    /// Forward Euler with central advection needs dt <= 2 nu / |u|^2 as well (the cell Reynolds number
    /// limit of an explicit central scheme); infinite with pure upwinding.
    double central = 0;
    [[nodiscard]] double smallest() const;
};

class FluidSolver {
public:
    /// Fluid at rest, eps = 1, p_d = 0, t = 0. Throws std::invalid_argument for a grid with no cells, a
    /// non-positive spacing or property, or an upwind fraction outside [0, 1].
    FluidSolver(const GridGeometry& grid, const FluidSettings& settings);
    /// Another pressure solver (a multigrid later); the default is ConjugateGradient (MIC(0)).
    void set_pressure_solver(std::unique_ptr<PressureSolver> solver);

    // ---- input ----
    /// The void fraction now and for the coming step (no time derivative): set-up, or a fixed bed.
    void set_void_fraction(const std::vector<double>& eps);
    /// The void fraction at the end of the coming step; the step's d eps/dt is (next - current)/dt, and
    /// after the step next becomes current. Kept for the steps after unless set again.
    void set_next_void_fraction(const std::vector<double>& eps_next);
    /// Sets the interstitial velocity of every face to velocity(axis, face centre) (faces with a fixed
    /// normal velocity are reset from their condition). For initial fields and manufactured solutions.
    void set_velocity(const std::function<double(int axis, Vec3 x)>& velocity);

    /// Changes the condition of one face (face_number(axis, side)) from the next step on, keeping its kind: an
    /// inlet's velocity between the points of a sweep (the Ergun test). Throws std::invalid_argument for
    /// another kind (the pressure system's structure follows the kinds).
    void set_face_boundary(int face, const FaceBoundary& boundary);

    /// Advances by dt. Never throws for a failed solve: the report says so and the state is unchanged.
    StepReport step(double dt, const ExchangeFields& exchange = {});

    // ---- time step and steady state ----
    [[nodiscard]] TimeStepLimits time_step_limits(double target_courant) const;
    /// The largest dt for the target Courant number that also keeps the explicit viscous and central
    /// terms stable (TimeStepLimits::smallest).
    [[nodiscard]] double stable_time_step(double target_courant) const { return time_step_limits(target_courant).smallest(); }
    /// Whether the last step changed the velocity by less than tolerance per unit time, relative
    /// (StepReport::velocity_change_rate < tolerance [1/s]). False before the first step.
    [[nodiscard]] bool is_steady(double tolerance) const;
    [[nodiscard]] const StepReport& last_report() const { return last_report_; }

    // ---- state ----
    [[nodiscard]] const GridGeometry& grid() const { return grid_; }
    [[nodiscard]] const FluidSettings& settings() const { return settings_; }
    [[nodiscard]] double time() const { return time_; }
    [[nodiscard]] long long step_count() const { return step_; }
    /// Interstitial velocity component `axis` on its face (i, j, k) (grid.face_cells(axis) faces).
    [[nodiscard]] double face_velocity(int axis, int i, int j, int k) const { return velocity_[axis](i, j, k); }
    /// The complete state (fields, step counter, time) as a flat buffer: restore_state of it continues the
    /// run bitwise as if it had not stopped.
    [[nodiscard]] std::vector<double> save_state() const;
    /// Throws std::invalid_argument when the buffer is not a state of this grid.
    void restore_state(const std::vector<double>& state);

    // ---- outputs (cell-centred, grid.cell_index order) ----
    [[nodiscard]] const std::vector<double>& dynamic_pressure() const { return pressure_; }
    /// Void fraction now (the end of the last step).
    [[nodiscard]] std::vector<double> void_fraction() const;
    /// Interstitial velocity at the centre of cell (i, j, k): the mean of its two faces per component.
    [[nodiscard]] Vec3 cell_velocity(int i, int j, int k) const;
    /// cell_velocity of every cell as three arrays (x, y, z), for the VTK writer.
    [[nodiscard]] std::array<std::vector<double>, 3> cell_velocity_field() const;
    /// grad p_d at the centre of cell (i, j, k) [Pa/m]: central differences inside; at a boundary the
    /// one-sided difference with the cell inside (a face with zero normal pressure gradient), or the
    /// difference through the fixed face value at half a cell (a pressure outlet); 0 along an axis with a
    /// single cell between two faces of zero gradient. Exact for a linear pressure.
    [[nodiscard]] Vec3 pressure_gradient(int i, int j, int k) const;
    /// Total pressure p = p_d + rho_f g.(x - reference) at the centre of cell (i, j, k) [Pa], with the
    /// hydrostatic part exact for the g given; `reference` is where p = p_d (the water surface).
    [[nodiscard]] double total_pressure(int i, int j, int k, Vec3 gravity, Vec3 reference) const;
    /// The same at any point x of the box: p_d of the cell holding x plus the exact hydrostatic part at x.
    [[nodiscard]] double total_pressure_at(Vec3 x, Vec3 gravity, Vec3 reference) const;
    /// Volume flow rate through the plane of faces `layer` (0 .. cells[axis]) normal to axis, positive
    /// along +axis: sum of eps_f u_f times the face area [m^3/s].
    [[nodiscard]] double flow_rate(int axis, int layer) const;
    /// The force of the momentum exchange on the fluid in the last step [N]: the sum over the faces the
    /// momentum equation solves of V_cell ((K_sl U_s)_f - K_f u_f^{n+1}), with the face coefficients the
    /// step used (step(), "The exchange at a face"). For the coupling's momentum balance; the faces on the
    /// box's sides carry no momentum equation, so the exchange in the outer half of a boundary cell is
    /// not applied to the fluid. Zero before the first step.
    [[nodiscard]] Vec3 exchange_force() const { return exchange_force_; }
    /// Mean p_d over the plane x_axis = coordinate [Pa]: the layer means linearly interpolated between
    /// cell centres; within half a cell of the box's side, to the fixed pressure of an outlet there, else
    /// held at the first layer. (Ergun pressure drop: the difference of two planes in the bed.)
    [[nodiscard]] double mean_pressure(int axis, double coordinate) const;

private:
    void fill_velocity_ghosts();
    void apply_fixed_normal_velocity(std::array<PaddedField, 3>& u, double t) const;
    [[nodiscard]] double momentum_rate(int a, const Index3& n) const;
    [[nodiscard]] double face_void_fraction(const PaddedField& eps, int a, const Index3& n) const;
    [[nodiscard]] bool solved_face(int a, int index_along_a) const;
    [[nodiscard]] double layer_mean_pressure(int axis, int layer) const;

    GridGeometry grid_;
    FluidSettings settings_;
    std::unique_ptr<PressureSolver> pressure_solver_;

    // state
    std::array<PaddedField, 3> velocity_;  ///< interstitial u on the faces normal to each axis
    std::vector<double> pressure_;         ///< p_d per cell
    PaddedField eps_, eps_next_;           ///< void fraction now / at the end of the coming step
    double time_ = 0;
    long long step_ = 0;

    // work arrays of a step
    std::array<PaddedField, 3> flux_star_, beta_, new_velocity_;
    std::array<PaddedField, 3> k_face_, kus_face_;  ///< the step's exchange coefficients on the faces
    Vec3 exchange_force_{};
    PressureSystem system_;
    std::vector<double> rhs_, scale_, new_pressure_;
    StepReport last_report_;
};

}  // namespace topple::cfd
