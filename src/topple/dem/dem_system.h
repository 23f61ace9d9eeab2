#pragma once
// The DEM state and one explicit time step (PHYSICS.md 1-2, 5): the balls, the walls, the contact
// tables, the energy ledger, and the order of the phases of a step, in plain view in step().
// Copyable: a scenario keeps a copy of the last good state to checkpoint it if a step goes wrong.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "topple/core/vec3.h"
#include "topple/dem/contact_table.h"
#include "topple/dem/crack.h"
#include "topple/dem/models/linear.h"
#include "topple/dem/neighbor_grid.h"
#include "topple/dem/particles.h"
#include "topple/dem/walls.h"

namespace topple::dem {

/// One set of smooth-joint planes and the law of its contacts (PHYSICS.md 4).
struct JointSetModel {
    JointSet planes;
    SmoothJointModel law;
};

struct DemSettings {
    LinearModel contact;                ///< model of every ball-ball contact
    ParallelBondModel bond;             ///< model of the parallel bonds (strengths per bond: BondTable)
    std::vector<JointSetModel> joints;  ///< a contact across a plane of set s uses joints[s].law
    bool timestep_auto = true;
    double timestep = 0;                ///< fixed timestep [s] (when not auto)
    double safety_factor = 0.8;         ///< auto: dt = f_s min_b sqrt(m_b / k_b) (PHYSICS.md 1.4)
    double local_damping = 0;           ///< PFC local damping alpha (PHYSICS.md 1.3)
    Vec3 gravity{0, 0, -9.81};
    double skin = 0;                    ///< Verlet skin [m]
    double max_overlap = 0.5;           ///< stop when an overlap exceeds this fraction of the smaller radius
    Vec3 domain_min, domain_max;        ///< a ball whose centre leaves it stops the run
};

/// Energy integrals since step 0 (PHYSICS.md 5). Positive = stored in, or done on, the balls.
struct EnergyLedger {
    double body_work = 0;               ///< work of gravity, sum m g.dx
    double wall_work = 0;               ///< work of the walls (and of fixed balls driven at a velocity) on the balls
    double local_damping = 0;           ///< dissipated by local damping (>= 0)
    double slip = 0;                    ///< dissipated by friction (>= 0)
    double dashpot = 0;                 ///< dissipated by dashpots
    double breakage = 0;                ///< strain energy released by bond and joint breakages (>= 0)
    double dilation = 0;                ///< work of joint normal forces over dilation openings (a source)
    double rolling = 0;                 ///< dissipated at the rolling-resistance limit (>= 0)
    double fluid_work = 0;              ///< work of the external loads (the fluid's forces) on the balls
    double initial = 0;                 ///< kinetic + strain energy at step 0
};

struct EnergyReport {
    double kinetic_translation = 0, kinetic_rotation = 0;
    double strain = 0;                  ///< linear springs (ball-ball and ball-wall), rolling springs included
    double bond_strain = 0, joint_strain = 0;
    double body_work = 0, wall_work = 0, local_damping = 0, slip = 0, dashpot = 0, breakage = 0, dilation = 0;
    double rolling = 0;                 ///< dissipated by rolling resistance
    double fluid_work = 0;              ///< work of the external loads (fluid forces) on the balls
    /// stored + dissipated - (initial + work in): 0 for an exact balance [J]
    double residual = 0;
};

/// The per-ball data the contact loops read, packed in 96 bytes and refreshed before every force
/// evaluation: a row fetches both of its balls, and one or two cache lines per ball cost less than
/// eleven separate arrays. `balls` stays the one store of the state; this is derived from it.
struct alignas(32) BallKinematics {
    double x, y, z, r, vx, vy, vz, m, wx, wy, wz, pad;
};

/// Rows of the contact and bond tables are sorted by ball i, so ball j is anywhere in the array: the
/// gathers ask for its kinematics (both cache lines) this many rows ahead, so that the misses overlap
/// (docs/BENCHMARKS.md: x1.05 granular, x1.10 bonded with the bond columns, x1.02 in the bond gather; 16 rows
/// instead of 8 took 4 % off a granular step, 2026-12-25).
inline constexpr std::size_t kPrefetchRows = 16;
inline void prefetch_kinematics(const BallKinematics* ball) {
    const char* bytes = reinterpret_cast<const char*>(ball);
    __builtin_prefetch(bytes), __builtin_prefetch(bytes + 64);
}

/// Wall-clock seconds spent in each phase of the step (for benchmarks and profiles; never in outputs
/// that are compared between runs).
struct PhaseTimes {
    double kick_drift = 0, rebuild = 0, pack = 0, ball_contacts = 0, wall_contacts = 0, gather_kick = 0, checks = 0;
};

/// How bonds are installed (PHYSICS.md 3.5): between every pair with gap < gap_ratio min(R1, R2) that no
/// joint plane separates, each with strengths drawn from normal distributions (truncated at zero), seeded
/// by (seed, the two ball ids): the draw does not depend on the order of the balls.
struct BondInstallation {
    bool parallel_bonds = true;         ///< false: only the joint contacts (a jointed granular assembly)
    double gap_ratio = 0.1;
    double tensile_strength = 0, tensile_strength_sd = 0;  ///< [Pa]
    double cohesion = 0, cohesion_sd = 0;                  ///< [Pa]
    uint64_t seed = 1;
};

/// Loads on the balls from outside the contact model, held constant between two fluid exchanges
/// (PHYSICS.md 7, 9; DESIGN.md "Coupling algorithm"): an explicit force and moment per ball (the pressure
/// gradient and buoyancy forces), and a drag f_d = beta (u - v) with the drag coefficient beta and the fluid
/// velocity u frozen at the exchange but v the ball's current velocity, so that the drag is re-evaluated at
/// every step. The drag is applied semi-implicitly in both half kicks, v <- (v + h (F + beta u)/m) /
/// (1 + h beta/m), which relaxes v towards u + F/beta without overshoot however large beta h/m is: it puts
/// no limit on the timestep (the auto timestep stays that of the springs). Local damping acts on the
/// explicit force as on gravity, not on the drag (a dissipation already). Indexed by ball, like
/// Particles; every array empty when there is no fluid (nothing to pay then).
struct ExternalLoads {
    SoaVector<double> fx, fy, fz;       ///< explicit force [N]
    SoaVector<double> tx, ty, tz;       ///< explicit moment [N m]
    SoaVector<double> beta;             ///< drag coefficient [kg/s] (>= 0)
    SoaVector<double> ux, uy, uz;       ///< fluid velocity at the ball [m/s]

    bool active() const { return !beta.empty(); }
    /// n balls, every load zero.
    void reset(std::size_t n);
    /// The drag on ball b at velocity v (PHYSICS.md 7): beta (u - v).
    Vec3 drag(std::size_t b, Vec3 v) const { return beta[b] * (Vec3{ux[b], uy[b], uz[b]} - v); }
    /// Every column, in one fixed order (checkpoint, permutation).
    std::vector<SoaVector<double>*> columns() { return {&fx, &fy, &fz, &tx, &ty, &tz, &beta, &ux, &uy, &uz}; }
    std::vector<const SoaVector<double>*> columns() const {
        return {&fx, &fy, &fz, &tx, &ty, &tz, &beta, &ux, &uy, &uz};
    }
};

/// What went wrong in the last step, if anything; the index of the first offending ball.
enum class StepFault { none, not_finite, left_domain, overlap };

struct DemSystem {
    DemSettings settings;
    Particles balls;
    std::vector<Wall> walls;
    ContactTable contacts;
    WallContactTable wall_contacts;
    BondTable bonds;
    JointTable joints;
    /// Every crack since step 0, in order (part of the state: a checkpoint keeps it).
    std::vector<Crack> cracks;
    EnergyLedger energy_ledger;
    /// Fluid loads per ball (empty without a fluid); change them through set_external_loads.
    ExternalLoads external;
    long long step_index = 0;
    double time = 0;
    double dt = 0;
    // neighbour-list state: positions at the last rebuild, wall travel since then
    SoaVector<double> ref_x, ref_y, ref_z;
    std::vector<double> wall_travel;
    long long rebuilds = 0;
    double radius_bound = 0;            ///< the cell grid is sized for radii up to max(this, largest radius)
    /// Per ball: the sum of the force and moment of its rows as i, from the last force evaluation (with
    /// the rows' j sides in contacts.second_force, part of the state a checkpoint keeps).
    SoaVector<SideForce> first_side;
    /// Wall-clock seconds per phase of the step (benchmarks and profiles only; never in compared outputs).
    PhaseTimes phase_times;

    /// Builds the neighbour lists and evaluates the forces at t = 0 (no motion). Call once after
    /// setting balls and walls, or after restoring a checkpoint (restored = true keeps the ledger and
    /// the contact history as loaded).
    void initialize(bool restored = false);
    /// One step: half kick + drift, walls move, rebuild if needed, forces, half kick. Throws
    /// RunError when a ball's state is not finite, leaves the domain, or overlaps too much.
    void step();
    /// The automatic timestep f_s min_b sqrt(m_b/k_tran,b), sqrt(I_b/k_rot,b) over the Verlet pairs.
    double estimate_timestep() const;
    /// Energies now (kinetic and strain computed from the state) and the ledger's integrals.
    EnergyReport energy() const;
    /// Mean unbalanced force over the balls / mean contact force over the active contacts.
    double unbalanced_force_ratio() const;
    /// Number of touching ball-ball pairs and ball-wall pairs.
    std::size_t active_contacts() const;
    std::size_t active_wall_contacts() const;
    /// Bytes held by the state's arrays (capacity, not size): balls, contact tables, gather indices,
    /// neighbour-list state and the derived per-step buffers.
    std::size_t memory_bytes() const;
    /// Rebuilds the Verlet lists now (also used by packing when radii change). With joint sets, a pair
    /// that is new to both tables goes to the joint table when a plane separates the balls.
    void rebuild_neighbors();
    /// Installs parallel bonds and activates the joint contacts within the gap (PHYSICS.md 3.5, 4.4),
    /// then re-evaluates the forces at the current state (no motion). Returns the number of bonds.
    std::size_t install_bonds(const BondInstallation& spec);
    /// Touching joint rows.
    std::size_t active_joints() const;
    /// Reorders the balls along a space-filling curve (only while there is no contact table).
    void sort_spatially();
    /// Changes gravity from the next step on (a centrifuge's g ramp, PHYSICS.md 1.1). The stored total
    /// forces that the next half kick uses hold m g and the local damping of that total (PHYSICS.md 1.2-1.3):
    /// they are summed again from the last evaluation's rows with the new g, so that the kick and the body
    /// work of the drift use the same g and the ledger stays closed (PHYSICS.md 5).
    void set_gravity(Vec3 g);
    /// Replaces the external loads (a fluid exchange, PHYSICS.md 9) from the next step on. As with
    /// set_gravity, the stored totals that the next half kick uses are summed again with the new explicit
    /// force, so that kick, drift and ledger see one load. An empty `loads` removes them.
    void set_external_loads(ExternalLoads loads);
    /// The total force on ball b as the kicks apply it: the stored force (contacts, gravity, explicit external
    /// force, local damping) plus the drag at the ball's present velocity.
    Vec3 total_force(std::size_t b) const;
    /// Makes the present state step 0 at rest: velocities and spins zero, x0 = x, the clock, the step index,
    /// the cracks, each wall's work and the energy ledger reset, and the forces re-evaluated without
    /// motion (the ledger's initial energy is then the strain of the present state). The contact tables
    /// and their history stay; the walls keep their velocities.
    void restart_at_rest();
    /// Steps, checking the unbalanced-force ratio every `check_every` steps, until it is below
    /// `unbalanced_ratio_target` or `max_steps` have been taken (rounded up to whole checks). Returns the
    /// number of steps taken.
    /// `each_check`, if given, is called before each check: a set-up passes one that throws on a stop signal
    /// (core/signals.h), so that a long relaxation can be interrupted.
    long long relax(double unbalanced_ratio_target, long long max_steps, long long check_every = 100,
                    const std::function<void()>& each_check = {});

    /// The servo walls' velocities from the last forces (walls.h WallServo); nothing without one. Called at the
    /// end of every force evaluation; by hand after turning a servo on, for the next step.
    void update_servo_walls();

private:
    // The phases of a force evaluation, in this order (each a plain loop over rows or balls).
    void compute_forces(bool kick);
    struct Dissipation {
        double slip = 0, dashpot = 0, breakage = 0, dilation = 0, rolling = 0;  ///< [J]
        bool overlap_fault = false;
        bool bond_broke = false;
        Dissipation& operator+=(const Dissipation& o) {
            slip += o.slip, dashpot += o.dashpot, breakage += o.breakage, dilation += o.dilation;
            rolling += o.rolling;
            overlap_fault = overlap_fault || o.overlap_fault;
            bond_broke = bond_broke || o.bond_broke;
            return *this;
        }
    };
    void pack_kinematics();
    Dissipation ball_contact_forces();  ///< per ball-ball row; energies of the step, overlap fault
    Dissipation wall_contact_forces();  ///< per ball-wall row; same
    /// The bonds and joint rows whose ball i is in [b0, b1): adds their i sides to first_side, writes their
    /// j sides, records breakages in `out` (dem_bonds.cpp). The tangents of the friction angles (the bond's
    /// tan(phi_b); each joint set's, by set) are taken once per force evaluation, not once per ball chunk.
    void bond_forces(std::size_t b0, std::size_t b1, double tan_friction, Dissipation& sum, std::vector<Crack>& out);
    void joint_forces(std::size_t b0, std::size_t b1, const SmoothJointTangents* tangents, Dissipation& sum,
                      std::vector<Crack>& out);
    /// Classifies the Verlet pairs into linear and joint rows and merges both tables.
    void merge_with_joints(const SoaVector<uint32_t>& pi, const SoaVector<uint32_t>& pj);
    /// Stores every ball's slab of every joint set from the present centres (Particles::joint_slab).
    void assign_joint_slabs();
    /// The first joint set (in the case's order) whose slab differs between balls a and b, or -1.
    int joint_set_between(uint32_t a, uint32_t b) const;
    /// The ledger starts afresh from the present state: its initial energy is the kinetic and strain
    /// energy now (PHYSICS.md 5).
    void restart_energy_ledger();
    void gather_and_kick(bool kick);  ///< per ball: sum rows, gravity, local damping, second half kick
    /// A rebuild is due: a wall or a ball (its largest squared displacement since the last rebuild given) has
    /// moved more than half the skin.
    bool needs_rebuild(double max_displacement2) const;
    void check_faults();
    NeighborGrid grid_;
    SoaVector<BallKinematics> kinematics_;
    bool kinematics_packed_ = false;  ///< step() packed kinematics_ for the next force evaluation
    bool outside_domain_ = false;     ///< step()'s first pass found a ball outside the domain
    std::vector<uint8_t> bond_keep_;  ///< per bond: 0 when it broke in this evaluation
    bool evaluating_kick_ = false;    ///< compute_forces of a step (cracks and energies count) or a re-evaluation

    double max_radius_ = 0;
    StepFault fault_ = StepFault::none;
};

}  // namespace topple::dem
