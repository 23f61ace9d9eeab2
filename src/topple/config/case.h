#pragma once
// The typed form of a case file (docs/CASES.md documents every key). The TOML stays in config/:
// the physics reads only these structs. All values SI.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "topple/core/vec3.h"

namespace topple {

/// One ball's initial state, from a CSV file or from the generator.
struct ParticleInit {
    long long id = 0;
    Vec3 x, v, w;
    double radius = 0;
    double density = 0;
    bool fixed = false;         ///< does not move (CSV column `fixed`, or inside a [[fixed]] box)
};

enum class DampingMode { none, critical, gamma };  // dashpot given as ratio of critical, or gamma*m_eff
enum class StiffnessMode { direct, deformability };  // kn, ks given, or emod, kratio (PFC "deform")
enum class ParticleSource { csv, generate };
enum class PackingMethod { deposition, radius_expansion };
enum class WallType { plane, box };

struct RunSection {
    std::string name;           ///< run directory name below runs/ (default: the case file's stem)
    long long steps = 0;        ///< number of DEM steps of the run
    uint64_t seed = 1;          ///< seed of every random draw of the case
    int threads = 0;            ///< OpenMP threads; 0 = as many as cores
};

struct DomainSection {
    Vec3 min, max;              ///< a ball whose centre leaves this box stops the run [m]
};

struct Material {
    std::string name;
    double density = 0;         ///< [kg/m3]
};

struct ParticlesSection {
    ParticleSource source = ParticleSource::generate;
    std::string file;           ///< CSV path as written in the case (relative to the case file)
    std::string file_resolved;  ///< the same, resolved
    std::string material;       ///< name of a [materials.*] entry; gives density where the CSV has none
    PackingMethod method = PackingMethod::deposition;
    long long count = 0;        ///< deposition: number of balls
    double porosity = 0.4;      ///< radius_expansion: target porosity of the region [-]
    double radius_min = 0, radius_max = 0;  ///< uniform radius distribution [m]
    Vec3 region_min, region_max;            ///< where the balls are generated [m]
    std::vector<ParticleInit> initial;      ///< the balls (loaded CSV rows, or generated positions)
};

struct ContactSection {
    std::string model = "linear";
    StiffnessMode stiffness = StiffnessMode::direct;
    double kn = 0, ks = 0;            ///< direct: normal and shear stiffness [N/m]
    double emod = 0, kratio = 0;      ///< deformability: effective modulus E* [Pa], kn/ks [-]
    double friction = 0;              ///< Coulomb coefficient mu [-]
    DampingMode damping_mode = DampingMode::none;
    double damping_normal = 0;        ///< critical: ratio beta_n [-]; gamma: gamma_n [1/s]
    double damping_shear = 0;         ///< critical: ratio beta_s [-]; gamma: gamma_s [1/s]
    bool dashpot_tension = true;      ///< may the normal dashpot pull (PFC dp_mode 0) or is F_n >= 0
    double rolling_friction = 0;      ///< rolling resistance mu_r (PFC rrlinear rr_fric) [-], [0, 1]; 0 = none
};

struct WallSpec {
    std::string name;
    WallType type = WallType::plane;
    Vec3 point, normal;               ///< plane: a point and the normal pointing into the particles' side
    Vec3 min, max;                    ///< box: the six inner faces of this box
    Vec3 velocity;                    ///< prescribed translation velocity [m/s]
    double friction = -1;             ///< Coulomb coefficient; < 0 means "as [contact].friction"
    double rolling_friction = -1;     ///< rolling resistance mu_r; < 0 means "as [contact].rolling_friction"
    /// A plane wall under servo control (dem/walls.h WallServo): servo_area > 0 turns it on; its velocity then
    /// follows the target normal stress (velocity is refused with it).
    double servo_stress = 0;          ///< target compressive normal stress [Pa]
    double servo_area = 0;            ///< the area the stress acts on [m^2]; 0 = no servo
    double servo_gain = 0.5;          ///< fraction of the force error closed per step
    double servo_max_speed = 0;       ///< [m/s]; 0 = no limit
};

struct DemSection {
    bool timestep_auto = true;
    double timestep = 0;              ///< fixed timestep [s] when not auto
    double safety_factor = 0.8;       ///< auto timestep = safety_factor * min_b sqrt(m_b / k_b)
    double local_damping = 0.0;       ///< PFC local damping coefficient alpha [-]
    Vec3 gravity{0, 0, -9.81};        ///< [m/s2]
    double skin = 0;                  ///< Verlet skin [m]; 0 = 0.1 * mean radius
    double max_overlap = 0.5;         ///< stop when overlap exceeds this fraction of the smaller radius
};

struct OutputSection {
    long long series_every = 100;     ///< steps between rows of series.csv
    long long snapshot_every = 0;     ///< steps between .vtp snapshots (0 = first and last only)
    long long checkpoint_every = 0;   ///< steps between checkpoints (0 = at the end only)
    double progress_seconds = 10;     ///< seconds between progress lines when not on a terminal
    bool plots = true;                ///< write plots/ at the end
};

/// Linear parallel bonds (PHYSICS.md 3; PFC linearpbond), installed once before step 0 between every
/// pair of balls whose gap is below gap_ratio * min(R1, R2) and that no joint plane separates.
struct BondsSection {
    bool enabled = false;             ///< true when the case has a [bonds] table
    double gap_ratio = 0.1;           ///< install when gap < gap_ratio * min(R1, R2) [-], >= 0
    double radius_multiplier = 1.0;   ///< lambda-bar (pb_rmul) [-], > 0
    double emod = 0;                  ///< bond modulus E-bar* (pb_emod) [Pa], > 0
    double kratio = 1.0;              ///< kn-bar/ks-bar (pb_kratio) [-], > 0
    double tensile_strength = 0;      ///< mean sigma-bar_c (pb_ten) [Pa], > 0
    double tensile_strength_sd = 0;   ///< standard deviation of sigma-bar_c over the bonds [Pa], >= 0
    double cohesion = 0;              ///< mean c-bar (pb_coh) [Pa], > 0
    double cohesion_sd = 0;           ///< standard deviation of c-bar [Pa], >= 0
    double friction_angle = 0;        ///< phi-bar (pb_fa) [rad]; the case gives degrees, [0, 90)
    double moment_contribution = 1.0; ///< beta-bar (pb_mcf) [-], [0, 1]
};

/// One set of parallel smooth-joint planes (PHYSICS.md 4; Mas Ivars et al. 2011). Every contact whose
/// balls lie on opposite sides of a plane of the set uses the smooth-joint law with the set's normal.
struct JointSetSpec {
    std::string name;
    double dip = 0;                   ///< [rad]; the case gives degrees, [0, 180]
    double dip_direction = 0;         ///< [rad]; the case gives degrees, [0, 360)
    double spacing = 0;               ///< normal distance between planes [m]; 0 = a single plane
    double offset = 0;                ///< the plane k = 0 is n_j . x = offset [m]
    double kn = 0, ks = 0;            ///< joint normal and shear stiffness [Pa/m], > 0
    double friction_angle = 0;        ///< phi_j of the unbonded joint [rad] (degrees in the case)
    double dilation_angle = 0;        ///< psi [rad] (degrees in the case), [0, 90)
    double radius_multiplier = 1.0;   ///< A = pi (lambda min(R1, R2))^2 [-], > 0
    bool bonded = false;              ///< joints start bonded (cohesion / tensile strength apply)
    double tensile_strength = 0;      ///< sigma_c of the bonded joint [Pa], >= 0
    double cohesion = 0;              ///< c of the bonded joint [Pa], >= 0
    double bonded_friction_angle = 0; ///< phi_b of the bonded joint [rad] (degrees in the case)
};

enum class LabTest { none, ucs, brazilian, tension, direct_shear };
/// "ucs", "brazilian", "tension", "direct_shear" (and "none").
inline const char* lab_test_name(LabTest t) {
    return t == LabTest::ucs           ? "ucs"
           : t == LabTest::brazilian    ? "brazilian"
           : t == LabTest::tension      ? "tension"
           : t == LabTest::direct_shear ? "direct_shear"
                                        : "none";
}
enum class SpecimenShape { prism, cylinder };

/// A laboratory test as the scenario (PHYSICS.md 10e): the specimen is packed in its own box, bonded,
/// cut to shape, and loaded between two frictionless platens driven at a constant velocity (UCS,
/// Brazilian), or pulled apart by its two end layers, held as grips (direct tension).
struct LabSection {
    LabTest test = LabTest::none;     ///< none when the case has no [lab] table
    SpecimenShape shape = SpecimenShape::prism;  ///< UCS and tension; the Brazilian specimen is a disc
    double width = 0;                 ///< UCS, tension: prism side or cylinder diameter; Brazilian: disc diameter D [m]
    double height = 0;                ///< UCS, tension: specimen height H; Brazilian: disc thickness t [m]
    double grip_length = 0;           ///< tension, direct shear: the end layers held as grips, each this long [m]
    double platen_velocity = 0;       ///< speed of each platen toward the specimen (tension: of each grip away from it;
                                      ///< direct shear: of the upper grip along x, and its approach) [m/s], > 0
    /// Direct shear (scenario/direct_shear.h): the normal stresses held on the joint, one test each [Pa], and
    /// the shear travel of each test [m].
    std::vector<double> normal_stresses;
    double shear_travel = 0;
    /// A prism's size in y (UCS, tension; direct shear: across the shear) [m]; the width by default (a square
    /// section). A slab as thin as the slope's (its wall gap, 2-3 balls) is packed as the slope's block is, between
    /// walls that close (the mould). A cylinder or a disc has none (it equals the width there).
    double depth = 0;
    /// UCS and Brazilian: the platens' Coulomb friction coefficient with the balls. Frictionless platens let the
    /// layer of balls on them spread freely: the layer above wedges it apart and its bonds break in tension long
    /// before the body's (docs/VALIDATION.md "The platens' friction"); steel on rock is about 0.2.
    double platen_friction = 0.2;
    double stop_fraction = 0.7;       ///< stop after the peak once the stress is below this fraction of it
    double max_strain = 0.05;         ///< stop at this axial (platen) strain at the latest [-]

    /// A prism (UCS, tension or direct shear with shape prism): the specimen that has a depth.
    bool is_prism() const { return test != LabTest::none && test != LabTest::brazilian && shape == SpecimenShape::prism; }
};

/// `topple calibrate`: macro targets, the lab cases that measure them, and the search settings.
struct CalibrationSection {
    bool enabled = false;
    /// What is calibrated: the bonded rock (a UCS and a Brazilian case, four macro targets) or one joint set
    /// (a direct shear case, the joint's macro friction angle and cohesion).
    enum class Target { rock, joint } target = Target::rock;
    std::string ucs_case, brazilian_case;            ///< as written (relative to this case file)
    std::string ucs_case_resolved, brazilian_case_resolved;
    double young_modulus = 0;         ///< target E [Pa]
    double poisson_ratio = 0;         ///< target nu [-]
    double ucs = 0;                   ///< target UCS [Pa]
    double tensile_strength = 0;      ///< target Brazilian tensile strength [Pa]
    std::string direct_shear_case, direct_shear_case_resolved;   ///< the joint's lab case, as written and resolved
    double joint_friction_angle_deg = 0;  ///< target macro friction angle of the joint [degrees]
    double joint_cohesion = 0;            ///< target macro cohesion of the joint [Pa]
    int direct_shear_specimens = 1;       ///< packings (seeds run.seed, +1, ...) per round; their means compared
    double tolerance = 0.03;          ///< relative, every target
    int max_iterations = 12;          ///< rounds of lab tests
    /// Specimens per test and round: packings of the lab case's seed, seed + 1, ...; each round compares
    /// their means with the targets (ISRM suggested methods: at least five UCS and ten Brazilian specimens).
    int ucs_specimens = 5;
    int brazilian_specimens = 10;
    /// The tensile strength from a direct tension case instead of the Brazilian one (exactly one of the two is
    /// given): its mean over tension_specimens prisms is what the target tensile_strength is compared with.
    std::string tension_case, tension_case_resolved;
    int tension_specimens = 3;
    bool direct_tension() const { return !tension_case.empty(); }
};

/// A box of fixed balls: the balls whose centres lie in it at step 0, after any packing, do not move
/// (zero velocity and spin, no integration; their contact forces are still computed and reported).
struct FixedRegion {
    Vec3 min, max;                    ///< [m]
};

/// The angle of repose of a heap, fitted to its free surface at the end of the run (scenario/heap.h).
struct ReposeSection {
    bool enabled = false;             ///< true when the case has a [repose] table
    double bin_width = 0;             ///< radial bin width [m]; 0 = twice the mean ball diameter
    double fit_low = 0.2, fit_high = 0.8;  ///< the fitted band of the surface, fractions of the heap height
    int sectors = 8;                  ///< azimuthal sectors, fitted one by one for the spread
};

/// The dry centrifuge slope (seed section 3.1, Figure 4; scenario/slope.h): a jointed anti-dip rock slope in
/// the x-z plane, face toward +x, between two smooth side walls `thickness` apart (pseudo-3D, as the paper).
/// The loader makes the particle region and the domain from it; the builder packs the block, carves the
/// profile, fixes the base, bonds the rock and installs the joints, and brings it to rest at 1 g.
enum class SlopeBase { bonded, rigid };
struct SlopeSection {
    bool enabled = false;             ///< true when the case has a [slope] table
    double height = 0.33;             ///< H, crest above toe [m] (Table 2)
    double face_angle = 0;            ///< [rad]; the case gives degrees (Table 2: 61)
    double crest_length = 0;          ///< crest behind the crest edge, to the back wall [m]
    double toe_apron = 0;             ///< base in front of the toe, to the front wall [m]
    double base_thickness = 0;        ///< rock under the toe's level [m]
    SlopeBase base = SlopeBase::bonded;  ///< bonded: a fixed bottom layer only; rigid: the whole base fixed
    double fixed_thickness = 0;       ///< bonded base: balls with centres this close to the floor are fixed [m]
    double thickness = 0;             ///< out-of-plane gap between the two smooth side walls [m]
    double bulk_density = 0;          ///< > 0: ball density scaled so the assembly's bulk density is this [kg/m3]
    bool joints_through_toe = true;   ///< a joint set's offset is measured from the toe (a plane through it)
    double gauge_radius = 0;          ///< a gauge is the mean of the balls this close to its point in x-z [m]
    double equilibrium_ratio = 1e-4;  ///< the 1 g equilibrium: unbalanced-force ratio below this [-]
    long long equilibrium_cycles = 200000;  ///< at most this many cycles for it
    /// Submerged ([fluid]): before the loading, the fluid runs around the frozen balls until its velocity
    /// changes by less than this per second (FluidSolver::is_steady) [1/s] ...
    double flow_steady_tolerance = 1e-2;
    double flow_max_time = 10;        ///< ... or for at most this fluid time [s]
};

/// The gravity-increase protocol (seed 3.1.3, DESIGN.md; scenario/gravity_protocol.h).
struct GravityIncreaseSection {
    double g0 = 9.81;                 ///< one g [m/s2]
    double g_start = 1;               ///< the first stage's level [g]
    double g_step = 1;                ///< the rise after a stage without a crack [g]
    double g_max = 1000;              ///< no stage above this level: the run ends without collapse [g]
    long long stage_cycles = 5000;    ///< crack-free cycles that finish a stage
    long long cycle_cap = 2000000;    ///< total cycles of the loading: the level then is the collapse load
    bool early_stop = false;          ///< end once the collapse is unambiguous (below)
    long long early_stop_cycles = 100000;   ///< ... a stage cracking for this many cycles without finishing
    double early_stop_crest_fraction = 0.05;  ///< ... and the crest (gauge A) moved this fraction of H
};

/// [fluid]: the volume-averaged incompressible fluid on a uniform grid, coupled both ways to the balls
/// (issue 12; PHYSICS.md 6-9, DESIGN.md "Coupling algorithm"). The solver works with the dynamic pressure
/// p_d = p - rho_f g.x (DESIGN.md), so gravity never enters the fluid's keys.
enum class FluidFormulation { model_a, model_b };  ///< PHYSICS.md 6.1: -eps grad p (A) or -grad p (B)
enum class DragLaw { di_felice, gidaspow, koch_hill, beetstra };  ///< PHYSICS.md 7.1-7.2
/// The case file's name of a drag law ("di_felice", "gidaspow", "koch_hill", "beetstra").
inline const char* drag_law_name(DragLaw law) {
    static const char* const names[] = {"di_felice", "gidaspow", "koch_hill", "beetstra"};
    return names[static_cast<int>(law)];
}
/// The momentum advection: hybrid (central where the cell Peclet number is <= 2, blended towards upwind above:
/// cfd::FluidSettings::hybrid_advection), central, or first-order upwind.
enum class FluidAdvection { hybrid, central, upwind };
/// A face of the fluid box (PHYSICS.md 6.4). velocity: the superficial velocity through the face, positive into
/// the box, reached linearly over ramp_time; pressure: the outlet's dynamic pressure.
enum class FluidBoundaryType { wall, slip, velocity_inlet, pressure_outlet, zero_gradient };
struct FluidBoundarySpec {
    FluidBoundaryType type = FluidBoundaryType::wall;
    double velocity = 0;              ///< velocity_inlet: superficial velocity into the box [m/s]
    double ramp_time = 0;             ///< velocity_inlet: time to reach it from 0 [s]
    double pressure = 0;              ///< pressure_outlet: p_d there [Pa]
};
/// The faces in this order: x_min, x_max, y_min, y_max, z_min, z_max.
inline constexpr const char* kFluidFaceNames[6] = {"x_min", "x_max", "y_min", "y_max", "z_min", "z_max"};
struct FluidSection {
    bool enabled = false;             ///< true when the case has a [fluid] table
    double density = 1000;            ///< rho_f [kg/m3]
    double viscosity = 1e-3;          ///< mu [Pa s] (water; Table 5's "1e-6" is nu in m2/s, DESIGN.md)
    FluidFormulation formulation = FluidFormulation::model_a;
    DragLaw drag = DragLaw::di_felice;
    FluidAdvection advection = FluidAdvection::hybrid;
    Vec3 min, max;                    ///< the fluid box [m] (default: the domain)
    std::array<long long, 3> cells{1, 1, 1};  ///< nx, ny, nz
    long long coupling_interval = 100;  ///< DEM steps per exchange (PHYSICS.md 9)
    double max_courant = 0.5;         ///< fluid steps per exchange: enough for |u| dt / dx <= this
    double void_fraction_min = 0.1;   ///< floor on the void fraction (PHYSICS.md 8)
    /// series.csv's pressure_drop_z: the mean p_d at z = pressure_planes[0] minus at [1] [m] (default: the box's
    /// bottom and top, each read at its nearest cell layer or the outlet's fixed pressure)
    double pressure_plane_low = 0, pressure_plane_high = 0;
    double pressure_tolerance = 1e-8; ///< the pressure solve's relative residual
    long long pressure_max_iterations = 2000;
    bool pressure_jacobi = false;     ///< pressure_preconditioner = "jacobi" (default "incomplete_cholesky", MIC(0))
    std::array<FluidBoundarySpec, 6> boundary{};  ///< per face (kFluidFaceNames)
};

/// [ergun]: the Ergun test of the coupling (issue 12; seed 2.6 and Table 1, PHYSICS.md 10a): the balls, all fixed,
/// under a flow entering through the fluid box's z_min face (a velocity inlet) at each superficial velocity in
/// turn until the fluid is steady; the pressure drop between two planes z = planes[0], planes[1] beside the Ergun
/// equation with the bed's measured porosity between them.
struct ErgunSection {
    bool enabled = false;             ///< true when the case has an [ergun] table
    std::vector<double> velocities;   ///< superficial velocities [m/s], in the order run
    double plane_low = 0, plane_high = 0;  ///< the pressure planes z [m]
    double steady_tolerance = 1e-3;   ///< steady when the fluid's velocity changes by less than this per second [1/s]
    double max_time = 10;             ///< at most this much fluid time per velocity [s]
};

/// A case after parsing, defaults and validation: everything a run needs, nothing of TOML.
struct Case {
    std::string file;                 ///< the case file as given
    std::string stem;                 ///< its name without folder and extension
    RunSection run;
    DomainSection domain;
    std::vector<Material> materials;
    ParticlesSection particles;
    ContactSection contact;
    std::vector<WallSpec> walls;
    std::vector<FixedRegion> fixed;
    ReposeSection repose;
    BondsSection bonds;
    std::vector<JointSetSpec> joints;
    DemSection dem;
    OutputSection output;
    LabSection lab;
    CalibrationSection calibration;
    SlopeSection slope;
    GravityIncreaseSection gravity_increase;
    FluidSection fluid;
    ErgunSection ergun;
    std::vector<std::string> includes;  ///< fragments merged in, resolved paths, in order
    std::vector<std::string> warnings;  ///< what the check found doubtful but allowed ("file:line: key: ...")
};

/// A sweep file (`topple sweep`, docs/CASES.md "Sweeps"): a case and the values of keys to vary, crossed or
/// zipped, each point run with `seeds` packing seeds (run.seed, run.seed + 1, ...).
struct SweepSpec {
    std::string file;                 ///< the sweep file as given
    std::string stem;                 ///< its name without folder and extension (the default output folder)
    std::string case_file;            ///< as written; case_resolved: against the sweep file's folder
    std::string case_resolved;
    int seeds = 1;                    ///< packing seeds per point
    bool zip = false;                 ///< zip: the k-th values of all keys together; else every combination
    int threads = 0;                  ///< threads per point; 0 = the cores shared among the jobs
    std::vector<std::string> keys;    ///< key paths as --set takes them ("joints[0].spacing")
    std::vector<std::vector<std::string>> values;  ///< per key, each value as TOML text
};

/// One run of a sweep: its overrides (--set "key=value"), its seed offset and its label values.
struct SweepPoint {
    int index = 0;                    ///< 0 .. points - 1: --point K
    int group = 0;                    ///< the combination of values (points differing only by seed share it)
    int seed_offset = 0;
    std::vector<std::string> values;  ///< per key, as TOML text
    std::vector<std::string> overrides;  ///< "key=value" per key, then "run.seed=..."
};

}  // namespace topple
