#pragma once
// The two-way exchange of the unresolved CFD-DEM (PHYSICS.md 9; DESIGN.md "Coupling algorithm"): every
// `interval` DEM steps the balls are mapped to the fluid's cells, the fluid catches up with the DEM's
// clock, and the balls get new fluid loads, held until the next exchange.
//
// One exchange at the DEM's time t (the previous one was at t0):
//   1. weights w_ic and void fraction eps(t) from the balls (void_fraction.h: exact sphere-cell overlap);
//   2. the fluid advances from t0 to t in sub-steps of at most the stable dt for max_courant, with eps
//      ramped linearly from eps(t0) to eps(t) (CFDEM's voidfractionPrev/Next) and the momentum exchange
//      K_sl, K_sl U_s of the exchange at t0 (the drag -K_sl u implicit in the fluid);
//   3. from the fluid at t, with the same weights: u_i, grad p_d,i and eps_i at each ball; beta_i from the
//      drag law at |u_i - v_i|; the explicit loads f_p = -V grad p_d (model A) and the buoyancy
//      -rho_f V g (DESIGN.md: p_d, so buoyancy once, explicitly) and the drag (beta_i, u_i) go to the DEM,
//      which applies beta_i (u_i - v) semi-implicitly with the ball's current v at every step
//      (dem::ExternalLoads);
//   4. K_sl, K_sl U_s from beta_i and v_i(t) with the same weights, for the fluid's next advance.
// So the fluid and the balls exchange forces computed from one eps, one u and one set of weights (PHYSICS.md
// 9, "Order within a step"), and the momentum the balls gain at an exchange is what the fluid loses.
//
// Model B (PHYSICS.md 6.1) divides beta by eps (drag.h) and puts no pressure-gradient force on the balls, as
// CFDEM, whose gradPForce refuses model B; the buoyancy stays on the DEM side.
#include <cstddef>
#include <vector>

#include "topple/cfd/fluid_solver.h"
#include "topple/cfd/grid.h"
#include "topple/coupling/drag.h"
#include "topple/coupling/void_fraction.h"
#include "topple/dem/dem_system.h"

namespace topple::coupling {

struct CouplingSettings {
    DragLaw drag = DragLaw::di_felice;
    long long interval = 100;         ///< DEM steps per exchange
    double max_courant = 0.5;         ///< fluid sub-steps: |u| dt / dx at most this (and the viscous limit)
    double void_fraction_min = 0.1;   ///< floor on eps (PHYSICS.md 8)
};

/// What one exchange did and what the fluid does to the balls now.
struct ExchangeReport {
    cfd::StepReport fluid;            ///< the last fluid sub-step (status ok when there was none)
    int fluid_steps = 0;              ///< sub-steps of this exchange
    double lost_volume = 0;           ///< particle volume the void-fraction floor removed [m^3]
    std::size_t floored_cells = 0;
    double min_void_fraction = 1;     ///< smallest eps over the cells
    /// Resultants over the balls at the exchange: drag beta (u - v), pressure-gradient force, buoyancy [N].
    Vec3 drag{}, pressure_gradient{}, buoyancy{};
};

/// Wall-clock seconds of the exchanges by phase (benchmarks and summary.json's phase_seconds only; never in
/// compared outputs): mapping the balls to the cells (weights, void fraction), the fluid's steps, and the loads
/// and exchange fields.
struct CouplingTimes {
    double map = 0, fluid = 0, loads = 0;
};

/// The loads of balls at rest in still water: the buoyancy -rho_f V g on each, nothing else (DESIGN.md: with
/// the dynamic pressure, the exact fluid force on a ball at rest in still water). What a submerged set-up
/// brings to rest under before the fluid runs.
dem::ExternalLoads still_water_loads(const dem::Particles& balls, double rho_f, Vec3 g);

class FluidCoupling {
public:
    FluidCoupling(const cfd::GridGeometry& grid, const cfd::FluidSettings& fluid, const CouplingSettings& settings);

    /// At step 0 (the DEM initialised): eps from the balls becomes the fluid's void fraction (no time
    /// derivative), the fluid clock is set to the DEM's, and the balls get their first loads.
    ExchangeReport initialize(dem::DemSystem& s);
    /// One exchange at the DEM's present state (steps 1-4 above). A fluid sub-step that fails leaves the
    /// fluid as it was and returns its report (status not ok); the balls' loads are then not changed.
    ExchangeReport exchange(dem::DemSystem& s);
    /// A bed of fixed balls, where the DEM has nothing to integrate (the Ergun test): the fluid advances by
    /// `duration` with the balls where they are, then the loads and K_sl are exchanged again; the DEM's clock
    /// does not move.
    ExchangeReport advance_fixed(dem::DemSystem& s, double duration);
    /// The loads from the fluid as it is now, for the DEM's present state (step 3 only): after a change of
    /// gravity (the buoyancy is -rho_f V g with the new g), or to refresh the loads without advancing.
    ExchangeReport refresh_loads(dem::DemSystem& s);
    /// Whether the DEM's step `step_index` is an exchange step.
    [[nodiscard]] bool due(long long step_index) const { return step_index % settings_.interval == 0; }

    [[nodiscard]] const cfd::FluidSolver& fluid() const { return fluid_; }
    cfd::FluidSolver& fluid() { return fluid_; }
    [[nodiscard]] const CouplingSettings& settings() const { return settings_; }
    [[nodiscard]] const CouplingTimes& times() const { return times_; }
    [[nodiscard]] const cfd::GridGeometry& grid() const { return grid_; }
    /// K_sl and K_sl U_s of the last exchange per cell (what the fluid's next advance uses).
    [[nodiscard]] const MomentumExchange& exchange_fields() const { return exchange_fields_; }
    /// The same as the fluid step takes them (cfd::ExchangeFields, no other sources).
    [[nodiscard]] cfd::ExchangeFields fluid_exchange_fields() const;
    /// Void fraction of the last exchange per cell.
    [[nodiscard]] const std::vector<double>& void_fraction() const { return eps_; }
    /// The fluid's force on the balls per unit volume of each cell [N/m^3]: the explicit loads and the drag at
    /// the balls' present velocities, spread with the last exchange's weights (an output, for the snapshots:
    /// computed when asked, not at every exchange).
    [[nodiscard]] CellVector particle_force_density(const dem::DemSystem& s);

    /// The coupling's whole state (the fluid's, eps and K_sl of the last exchange) as one flat buffer:
    /// restore_state continues bitwise. Throws std::invalid_argument for a buffer of another grid.
    [[nodiscard]] std::vector<double> save_state() const;
    void restore_state(const std::vector<double>& state);

private:
    /// Steps 1 and 3-4 at the DEM's present state; advance_to (step 2) comes between 1 and 3.
    void map_balls(const dem::DemSystem& s);
    ExchangeReport loads_and_exchange_fields(dem::DemSystem& s);
    cfd::StepReport advance_to(double t, int& steps);

    cfd::GridGeometry grid_;
    CouplingSettings settings_;
    cfd::FluidSolver fluid_;
    // of the last exchange
    CellWeights weights_;
    std::vector<double> eps_, eps_new_;
    VoidFractionField floor_;
    MomentumExchange exchange_fields_;
    double time_offset_ = 0;          ///< DEM time minus fluid time (the fluid's clock starts at 0)
    CouplingTimes times_;
};

}  // namespace topple::coupling
