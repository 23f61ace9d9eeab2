#include "topple/scenario/run.h"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <new>
#include <numbers>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "topple/config/load_case.h"
#include "topple/core/error.h"
#include "topple/core/log.h"
#include "topple/core/parallel.h"
#include "topple/core/progress.h"
#include "topple/core/signals.h"
#include "topple/io/atomic_file.h"
#include "topple/io/checkpoint.h"
#include "topple/io/particles_csv.h"
#include "topple/io/vtk.h"
#include "topple/scenario/build_system.h"
#include "topple/scenario/direct_shear.h"
#include "topple/scenario/ergun.h"
#include "topple/scenario/failure_surface.h"
#include "topple/scenario/fluid_setup.h"
#include "topple/scenario/gravity_protocol.h"
#include "topple/scenario/heap.h"
#include "topple/scenario/lab_test.h"
#include "topple/scenario/slope.h"

#ifndef TOPPLE_SOURCE_DIR
#define TOPPLE_SOURCE_DIR "."
#endif

namespace topple::scenario {
namespace fs = std::filesystem;
namespace {

/// A slope run's own state (scenario/slope.h, gravity_protocol.h): the protocol, the set-up's report and
/// the crack count at the start of the stage; kept in the checkpoint as bytes (all plain numbers).
struct SlopeRunState {
    GravityProtocolState protocol;
    SlopeReport report;
    long long stage_start_cracks = 0;
};

struct SlopeRun {
    SlopeGeometry geometry;
    std::vector<SlopeGauge> gauges;  ///< gauges[0] is A, gauges[1] is B
    GravityProtocol protocol;
    SlopeReport report;
    long long stage_start_cracks = 0;
    SlopeRun(const Case& c, const dem::Particles& balls)
        : geometry(slope_geometry(c)),
          gauges(slope_gauges(geometry, balls,
                              c.slope.gauge_radius > 0 ? c.slope.gauge_radius : 2 * c.particles.radius_max)),
          protocol(c.gravity_increase, c.gravity_increase.early_stop_crest_fraction * geometry.height()) {}
};

struct RunContext {
    Case c;
    std::string case_toml;
    std::string dir;
    dem::DemSystem sys;
    io::RunCounters counters;
    Log log;
    int threads = 1;
    bool quiet = false;
    io::PvdIndex pvd, crack_pvd;
    std::optional<LabMonitor> lab;  ///< a lab test's stress-strain monitor
    std::optional<SlopeRun> slope;  ///< a slope's protocol and gauges
    std::optional<coupling::FluidCoupling> fluid;  ///< the fluid and its exchange with the balls ([fluid])
    coupling::ExchangeReport fluid_report;          ///< the last exchange
    long long fluid_exchanges = 0;                  ///< exchanges of this process (outputs only)
    long long fluid_steps = 0;                      ///< fluid steps of this process (outputs only)
    std::vector<ErgunPoint> ergun;                  ///< an Ergun test's points so far
    ErgunBed ergun_bed;
    /// The step of the checkpoint on disk (-1: none yet): a diverged run's last good state.
    long long checkpoint_step = -1;
    std::optional<DirectShearSpecimen> shear;   ///< a direct shear test's specimen, before any test
    std::vector<DirectShearTest> shear_tests;   ///< its tests so far
};

/// What a failed fluid step ran into, for the log.
const char* fluid_failure(cfd::StepStatus status) {
    return status == cfd::StepStatus::pressure_not_converged ? "the pressure solve did not converge"
                                                             : "a value is not finite";
}

/// The fluid coupling's state as checkpoint values (empty without a fluid).
std::vector<double> fluid_state(const RunContext& r) { return r.fluid ? r.fluid->save_state() : std::vector<double>{}; }

/// The scenario's own state as checkpoint bytes (empty unless a slope).
std::string scenario_state(const RunContext& r) {
    if (!r.slope) return {};
    SlopeRunState st;
    st.protocol = r.slope->protocol.state();
    st.report = r.slope->report;
    st.stage_start_cracks = r.slope->stage_start_cracks;
    return std::string(reinterpret_cast<const char*>(&st), sizeof st);
}

LabGeometry lab_geometry(const io::RunCounters& k) {
    LabGeometry g;
    g.platen_gap = k.lab_platen_gap, g.area = k.lab_area, g.diameter = k.lab_diameter;
    g.thickness = k.lab_thickness, g.axis_x = k.lab_axis_x, g.axis_y = k.lab_axis_y;
    return g;
}

using dem::count_cracks;
using dem::CrackCounts;

std::string checkpoint_path(const std::string& dir) { return dir + "/checkpoint/checkpoint.bin"; }

// series.csv: one row every output.series_every steps. Only simulation quantities (no wall-clock
// figures), so that a resumed run writes the same bytes as an uninterrupted one.
/// The fluid's columns of series.csv, from the state only (so that a resumed run writes the same rows): the
/// fluid's clock and step count, the smallest void fraction of the last exchange, the fluid's force on the balls
/// (drag + pressure gradient + buoyancy) and its drag part, the flow rate out through the top of the box and the
/// mean dynamic pressure drop between fluid.pressure_planes (the box's bottom and top by default).
const char* const kFluidSeriesColumns =
    ",fluid_time,fluid_steps,min_void_fraction,fluid_force_x,fluid_force_y,fluid_force_z,drag_x,drag_y,drag_z,"
    "flow_rate_top,pressure_drop_z";

/// Whether a face lets water in (a velocity inlet with a velocity): the fluid then has a flow to develop.
bool has_inflow(const FluidSection& f) {
    return std::any_of(f.boundary.begin(), f.boundary.end(), [](const FluidBoundarySpec& b) {
        return b.type == FluidBoundaryType::velocity_inlet && b.velocity != 0;
    });
}

/// The fluid's force on all the balls now, from the state only (the loads held since the last exchange and
/// the balls' present velocities): the total (drag + pressure gradient + buoyancy), the drag beta (u - v), and
/// the buoyancy -rho_f V g with the present g; the pressure-gradient part is the rest.
struct FluidResultants {
    Vec3 total, drag, buoyancy;
    FluidResultants& operator+=(const FluidResultants& o) {
        total += o.total, drag += o.drag, buoyancy += o.buoyancy;
        return *this;
    }
};

FluidResultants fluid_resultants(const dem::DemSystem& s, double rho_f) {
    const dem::ExternalLoads& ext = s.external;
    if (!ext.active()) return {};
    return deterministic_sum<FluidResultants>(s.balls.size(), [&](std::size_t b) {
        const Vec3 drag = ext.drag(b, s.balls.velocity(b));
        const double d = 2 * s.balls.radius[b];
        return FluidResultants{drag + Vec3{ext.fx[b], ext.fy[b], ext.fz[b]}, drag,
                               coupling::buoyancy_force(rho_f, coupling::sphere_volume_of_diameter(d), s.settings.gravity)};
    });
}

std::string fluid_series(const RunContext& r) {
    const coupling::FluidCoupling& f = *r.fluid;
    const FluidResultants sum = fluid_resultants(r.sys, r.c.fluid.density);
    const std::vector<double>& eps = f.void_fraction();
    const double min_eps = eps.empty() ? 1.0 : *std::min_element(eps.begin(), eps.end());
    const cfd::GridGeometry& g = f.grid();
    const double drop = f.fluid().mean_pressure(2, r.c.fluid.pressure_plane_low) -
                        f.fluid().mean_pressure(2, r.c.fluid.pressure_plane_high);
    return fmt::format(",{:.12g},{},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}",
                       f.fluid().time(), f.fluid().step_count(), min_eps, sum.total.x, sum.total.y, sum.total.z,
                       sum.drag.x, sum.drag.y, sum.drag.z, f.fluid().flow_rate(2, g.cells[2]), drop);
}

std::string series_header(const RunContext& r) {
    const dem::DemSystem& s = r.sys;
    std::string h =
        "step,time,dt,gravity_x,gravity_y,gravity_z,e_kinetic,e_kinetic_rotation,e_strain,e_body_work,e_wall_work,"
        "e_local_damping,e_slip,e_dashpot,e_residual,unbalanced_ratio,contacts,contacts_per_particle,wall_contacts,"
        "rebuilds,e_bond_strain,e_joint_strain,e_breakage,e_dilation,bonds,joint_contacts,cracks_tension,cracks_shear,"
        "cracks_matrix,cracks_joint,e_rolling,e_fluid_work";
    for (const dem::Wall& w : s.walls) h += fmt::format(",wall.{0}.fx,wall.{0}.fy,wall.{0}.fz", w.name);
    if (r.fluid) h += kFluidSeriesColumns;
    return h + "\n";
}

std::string series_row(const RunContext& rc) {
    const dem::DemSystem& s = rc.sys;
    const dem::EnergyReport e = s.energy();
    const std::size_t contacts = s.active_contacts();
    const double n = static_cast<double>(std::max<std::size_t>(1, s.balls.size()));
    std::string r = fmt::format("{},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}", s.step_index, s.time, s.dt,
                                s.settings.gravity.x, s.settings.gravity.y, s.settings.gravity.z);
    r += fmt::format(",{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}", e.kinetic_translation,
                     e.kinetic_rotation, e.strain, e.body_work, e.wall_work, e.local_damping, e.slip, e.dashpot,
                     e.residual);
    r += fmt::format(",{:.12g},{},{:.12g},{},{}", s.unbalanced_force_ratio(), contacts, 2.0 * contacts / n,
                     s.active_wall_contacts(), s.rebuilds);
    const CrackCounts k = count_cracks(s.cracks);
    r += fmt::format(",{:.12g},{:.12g},{:.12g},{:.12g},{},{},{},{},{},{},{:.12g}", e.bond_strain, e.joint_strain,
                     e.breakage, e.dilation, s.bonds.size(), s.active_joints(), k.tension, k.shear, k.matrix, k.joint,
                     e.rolling);
    r += fmt::format(",{:.12g}", e.fluid_work);
    for (const dem::Wall& w : s.walls) r += fmt::format(",{:.12g},{:.12g},{:.12g}", w.force.x, w.force.y, w.force.z);
    if (rc.fluid) r += fluid_series(rc);
    return r + "\n";
}

void append(const std::string& path, const std::string& text);

/// A series row of the present state, for loops without RunServices (the Ergun test).
void write_series_row_now(const RunContext& r) { append(r.dir + "/series.csv", series_row(r)); }

void append(const std::string& path, const std::string& text) {
    std::FILE* f = std::fopen(path.c_str(), "a");
    if (!f) throw std::runtime_error("cannot append to " + path);
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
}

bool has_bonds_or_joints(const RunContext& r) { return r.c.bonds.enabled || !r.c.joints.empty(); }

void write_snapshot(RunContext& r) {
    fs::create_directories(r.dir + "/snapshots");
    const std::string name = fmt::format("snapshots/particles_{:09}.vtp", r.sys.step_index);
    io::write_particles_vtp(r.dir + "/" + name, r.sys);
    r.pvd.add(r.sys.time, name);
    r.pvd.write(r.dir + "/particles.pvd");
    if (r.fluid) {
        // The fluid's cells beside the balls, as part 1 of the same time in particles.pvd.
        coupling::FluidCoupling& f = *r.fluid;
        const cfd::GridGeometry& g = f.grid();
        io::CellGrid grid{g.origin, g.spacing, g.cells};
        const std::size_t n = g.cell_count();
        const auto u = f.fluid().cell_velocity_field();
        std::vector<double> velocity(3 * n), gradient(3 * n), force(3 * n), total_pressure(n);
        const coupling::CellVector fd = f.particle_force_density(r.sys);
        for (int k = 0; k < g.cells[2]; ++k)
            for (int j = 0; j < g.cells[1]; ++j)
                for (int i = 0; i < g.cells[0]; ++i) {
                    const std::size_t c = g.cell_index(i, j, k);
                    const Vec3 gp = f.fluid().pressure_gradient(i, j, k);
                    for (int a = 0; a < 3; ++a) {
                        velocity[3 * c + a] = u[a][c];
                        gradient[3 * c + a] = gp[a];
                        force[3 * c + a] = fd.x.empty() ? 0.0 : (a == 0 ? fd.x[c] : a == 1 ? fd.y[c] : fd.z[c]);
                    }
                    // Total pressure with the water surface at the top of the fluid box.
                    total_pressure[c] = f.fluid().total_pressure(i, j, k, r.sys.settings.gravity, g.upper());
                }
        const std::string name = fmt::format("snapshots/fluid_{:09}.vti", r.sys.step_index);
        io::write_cells_vti(r.dir + "/" + name, grid,
                            {{"velocity", 3, velocity},
                             {"dynamic_pressure", 1, f.fluid().dynamic_pressure()},
                             {"pressure", 1, total_pressure},
                             {"pressure_gradient", 3, gradient},
                             {"void_fraction", 1, f.void_fraction()},
                             {"particle_force_density", 3, force}},
                            r.sys.time, r.sys.step_index);
        r.pvd.add(r.sys.time, name, 1);
        r.pvd.write(r.dir + "/particles.pvd");
    }
    if (has_bonds_or_joints(r)) {
        // The cracks so far, beside each particle snapshot (cracks.pvd opens them as a time series).
        const std::string cracks = fmt::format("snapshots/cracks_{:09}.vtp", r.sys.step_index);
        io::write_cracks_vtp(r.dir + "/" + cracks, r.sys);
        r.crack_pvd.add(r.sys.time, cracks);
        r.crack_pvd.write(r.dir + "/cracks.pvd");
    }
}

/// The checkpoint of `state` with the scenario's state `scenario` as it was at that state.
void write_checkpoint(RunContext& r, const dem::DemSystem& state, const std::string& scenario,
                      const std::vector<double>& fluid) {
    fs::create_directories(r.dir + "/checkpoint");
    io::write_checkpoint(checkpoint_path(r.dir), r.case_toml, r.counters, scenario, state, fluid);
    r.checkpoint_step = state.step_index;
    // cracks.csv follows the checkpoint: a resumed run rewrites it from the state, identically.
    if (has_bonds_or_joints(r)) io::write_cracks_csv(r.dir + "/cracks.csv", state.cracks);
}

void write_plots(RunContext& r) {
    if (!r.c.output.plots) return;
    const std::string script = std::string(TOPPLE_SOURCE_DIR) + "/tools/plot/plot_run.py";
    if (!fs::exists(script)) {
        r.log.info("plots skipped: {} not found", script);
        return;
    }
    // Debian's interpreter first: it is the one scripts/install_deps.sh gives matplotlib to.
    const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string cmd = fmt::format("'{}' '{}' '{}' >> '{}/log.txt' 2>&1", python, script, r.dir, r.dir);
    if (std::system(cmd.c_str()) != 0) r.log.info("plots: the plot script reported a problem (see log.txt)");
}

// Resident memory of the process now, from /proc/self/status (VmRSS) [bytes]; 0 where unavailable.
double resident_bytes() {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("VmRSS:", 0) == 0) return 1024.0 * std::strtod(line.c_str() + 6, nullptr);
    return 0;
}

void write_summary(RunContext& r, double wall_seconds, long long steps_run, double rss_stepping) {
    const dem::DemSystem& s = r.sys;
    const dem::EnergyReport e = s.energy();
    const double n = static_cast<double>(s.balls.size());
    const double stored_in = e.body_work + e.wall_work + e.dilation + e.fluid_work + s.energy_ledger.initial;
    nlohmann::ordered_json j;
    j["case"] = r.c.stem;
    j["particles"] = s.balls.size();
    j["steps"] = s.step_index;
    j["steps_this_session"] = steps_run;
    j["time"] = s.time;
    j["timestep"] = s.dt;
    j["wall_seconds"] = wall_seconds;
    j["particle_steps_per_second"] = wall_seconds > 0 ? n * static_cast<double>(steps_run) / wall_seconds : 0.0;
    j["threads"] = r.threads;
    // Memory: the DEM state's arrays (balls, contacts, indices, buffers), and the whole process's
    // resident set at the end of the stepping loop (libraries, the last-good copy kept for a
    // diverging run, output buffers included).
    j["memory_bytes_per_particle"] = n > 0 ? static_cast<double>(s.memory_bytes()) / n : 0.0;
    j["process_rss_bytes_per_particle"] = n > 0 ? rss_stepping / n : 0.0;
    j["contacts"] = s.active_contacts();
    j["contacts_per_particle"] = n > 0 ? 2.0 * static_cast<double>(s.active_contacts()) / n : 0.0;
    j["wall_contacts"] = s.active_wall_contacts();
    j["verlet_pairs"] = s.contacts.size();
    j["neighbor_rebuilds"] = s.rebuilds;
    j["unbalanced_ratio"] = s.unbalanced_force_ratio();
    const CrackCounts k = count_cracks(s.cracks);
    j["bonds_installed"] = r.counters.bonds_installed;
    j["bonds"] = s.bonds.size();
    j["cracks_tension"] = k.tension;
    j["cracks_shear"] = k.shear;
    j["cracks_matrix"] = k.matrix;
    j["cracks_joint"] = k.joint;
    if (r.lab) {
        const LabResult lr = r.lab->result();
        const LabSection& lab = r.c.lab;
        if (lab.test == LabTest::ucs) {
            // E and nu from the gauge (the middle half of the height: an extensometer's strains), also under their
            // _gauge names, and the platens' beside them.
            j["young_modulus"] = j["young_modulus_gauge"] = lr.young_modulus;
            j["poisson_ratio"] = j["poisson_ratio_gauge"] = lr.poisson_ratio;
            j["young_modulus_platens"] = lr.young_modulus_platens;
            j["poisson_ratio_platens"] = lr.poisson_ratio_platens;
            j["moduli_from"] = "gauge";
            j["ucs"] = lr.peak_stress;
            // The cracks before the peak near the ends (the platens' start positions: they move at a constant
            // speed from time 0 of the test).
            const dem::Wall &bottom = s.walls[0], &top = s.walls[1];
            const EndZoneCracks ez = end_zone_cracks(s.cracks, lr.peak_step, bottom.point.z - bottom.velocity.z * s.time,
                                                     top.point.z - top.velocity.z * s.time);
            j["cracks_before_peak"] = ez.before_peak;
            j["end_zone_crack_fraction"] = ez.fraction;  // within H/8 of either platen, of those before the peak
        } else if (lab.test == LabTest::tension) {
            j["tensile_strength"] = lr.peak_stress;  // direct: F_max / A
            j["young_modulus"] = lr.young_modulus;   // in tension, secant at half the peak
            j["poisson_ratio"] = lr.poisson_ratio;
        } else {
            j["tensile_strength"] = lr.peak_stress;  // Brazilian: 2 F_max / (pi D t)
        }
        j["peak_axial_strain"] = lr.peak_strain;
        j["peak_passed"] = lr.peak_passed;
        j["specimen"] = {{"test", lab_test_name(lab.test)},
                         {"shape", lab.test == LabTest::brazilian              ? "disc"
                                   : lab.shape == SpecimenShape::cylinder ? "cylinder"
                                                                          : "prism"},
                         {"width", lab.width},
                         {"height", lab.height},
                         {"platen_gap", r.counters.lab_platen_gap},
                         {"platen_velocity", lab.platen_velocity}};
        if (lab.is_prism()) j["specimen"]["depth"] = lab.depth;
    }
    if (r.shear && r.shear_tests.size() >= 2) {
        // The joint's Mohr-Coulomb envelopes (issue 10): the peaks against the normal stress at the peak, and the
        // residual stresses (the last quarter of the travel); stiffness per area, means over the tests.
        std::vector<double> peak_sigma, peak_tau, res_sigma, res_tau;
        double ks = 0, kn = 0;
        int ks_count = 0;
        nlohmann::json tests = nlohmann::json::array();
        for (const DirectShearTest& t : r.shear_tests) {
            peak_sigma.push_back(t.normal_stress_at_peak), peak_tau.push_back(t.peak_shear_stress);
            res_sigma.push_back(t.residual_normal_stress), res_tau.push_back(t.residual_shear_stress);
            if (t.shear_stiffness > 0) ks += t.shear_stiffness, ++ks_count;  // 0: the curve never rose to half its peak
            kn += t.normal_stiffness / static_cast<double>(r.shear_tests.size());
            tests.push_back({{"normal_stress_target", t.normal_stress_target},
                             {"peak_shear_stress", t.peak_shear_stress},
                             {"normal_stress_at_peak", t.normal_stress_at_peak},
                             {"shear_displacement_at_peak", t.shear_displacement_at_peak},
                             {"residual_shear_stress", t.residual_shear_stress},
                             {"residual_normal_stress", t.residual_normal_stress},
                             {"shear_stiffness", t.shear_stiffness},
                             {"normal_stiffness", t.normal_stiffness},
                             {"joint_cracks", t.joint_cracks},
                             {"matrix_cracks", t.matrix_cracks},
                             {"normal_steps", t.normal_steps},
                             {"shear_steps", t.shear_steps}});
        }
        const MohrCoulombFit peak = fit_mohr_coulomb(peak_sigma, peak_tau);
        const MohrCoulombFit residual = fit_mohr_coulomb(res_sigma, res_tau);
        const JointSetSpec& joint = r.c.joints.front();
        j["joint_friction_angle"] = peak.friction_angle * 180 / std::numbers::pi;
        j["joint_cohesion"] = peak.cohesion;
        j["joint_fit_r2"] = peak.r2;
        j["joint_residual_friction_angle"] = residual.friction_angle * 180 / std::numbers::pi;
        j["joint_residual_cohesion"] = residual.cohesion;
        j["joint_shear_stiffness"] = ks_count > 0 ? ks / ks_count : 0.0;
        j["joint_normal_stiffness"] = kn;
        j["joint_bonded_area_fraction"] = r.shear->joint_bonded_area_fraction;
        j["joint_micro"] = {{"cohesion", joint.cohesion},
                            {"tensile_strength", joint.tensile_strength},
                            {"friction_angle", joint.friction_angle * 180 / std::numbers::pi},
                            {"bonded_friction_angle", joint.bonded_friction_angle * 180 / std::numbers::pi},
                            {"kn", joint.kn},
                            {"ks", joint.ks}};
        j["direct_shear_tests"] = tests;
        j["specimen"] = {{"test", "direct_shear"}, {"width", r.c.lab.width}, {"depth", r.c.lab.depth}, {"height", r.c.lab.height},
                         {"joint_z", r.shear->plane_z}, {"area", r.shear->area},
                         {"grip_length", r.c.lab.grip_length}, {"platen_velocity", r.c.lab.platen_velocity},
                         {"shear_travel", r.c.lab.shear_travel}};
    }
    j["energy"] = {{"kinetic", e.kinetic_translation}, {"kinetic_rotation", e.kinetic_rotation},
                   {"strain", e.strain},     {"bond_strain", e.bond_strain},
                   {"joint_strain", e.joint_strain}, {"body_work", e.body_work},
                   {"wall_work", e.wall_work}, {"local_damping", e.local_damping},
                   {"slip", e.slip},         {"dashpot", e.dashpot},
                   {"breakage", e.breakage}, {"dilation", e.dilation},
                   {"rolling", e.rolling},       {"fluid_work", e.fluid_work},
                   {"residual", e.residual},
                   {"residual_relative", std::fabs(stored_in) > 0 ? e.residual / std::fabs(stored_in) : 0.0}};
    if (r.slope) {
        const SlopeRun& sl = *r.slope;
        const GravityProtocolState& ps = sl.protocol.state();
        const SlopeGeometry& g = sl.geometry;
        const double collapse = sl.protocol.collapse_g();
        auto number_or_null = [](bool ok, double v) { return ok ? nlohmann::ordered_json(v) : nlohmann::ordered_json(); };
        j["collapse_g"] = number_or_null(collapse > 0, collapse);
        j["collapse_rule"] = sl.protocol.running() ? "run_steps" : GravityProtocol::end_name(sl.protocol.end());
        const double moved = sl.protocol.displacement_collapse_g();
        j["displacement_collapse_g"] = number_or_null(moved > 0, moved);
        // Was the last stage held back by cracks (the paper's sign of collapse), or had it no new crack?
        j["stage_cracking"] = ps.restarts > 0 && !sl.protocol.stage_complete();
        j["g_final"] = ps.g;
        j["stages"] = ps.stage;
        j["loading_cycles"] = ps.cycles;
        j["first_crack_stage"] = number_or_null(ps.stage_first_crack > 0, static_cast<double>(ps.stage_first_crack));
        const GravityIncreaseSection& gi = r.c.gravity_increase;
        j["first_crack_g"] = number_or_null(ps.stage_first_crack > 0,
                                            gi.g_start + static_cast<double>(ps.stage_first_crack - 1) * gi.g_step);
        j["displacement_A"] = gauge_displacement(sl.gauges[0], s.balls);
        j["displacement_B"] = gauge_displacement(sl.gauges[1], s.balls);
        nlohmann::ordered_json gauges = nlohmann::ordered_json::object();
        for (const SlopeGauge& gauge : sl.gauges)
            gauges[gauge.name] = {{"x", gauge.x}, {"z", gauge.z}, {"balls", gauge.balls.size()},
                                  {"displacement", gauge_displacement(gauge, s.balls)}};
        j["gauges"] = gauges;
        // The failure surface and mode of the columns of the first joint set (scenario/failure_surface.h),
        // with one row per column in failure_columns.csv.
        if (!s.settings.joints.empty()) {
            const dem::JointSet& set = s.settings.joints.front().planes;
            ColumnGeometry cg;
            cg.x_back = g.x_back, cg.x_crest = g.x_crest, cg.x_toe = g.x_toe;
            cg.z_base = g.z_base, cg.z_top = g.z_top;
            cg.dip_deg = set.dip * 180 / std::numbers::pi;
            cg.joint_spacing = set.spacing;
            const FailureSurface f = measure_failure_surface({s.balls, intact_bond_pairs(s.bonds), cg}, {});
            j["failure_surface_angle_deg"] = number_or_null(f.ok, f.angle_deg);
            j["failure_mode"] = failure_mode_name(f.mode);
            j["failure_surface"] = {{"ok", f.ok},
                                    {"reason", f.reason},
                                    {"angle_deg", number_or_null(f.ok, f.angle_deg)},
                                    {"robust_angle_deg", number_or_null(f.ok, f.robust_angle_deg)},
                                    {"rise_deg", number_or_null(f.ok, f.rise_deg)},
                                    {"r_squared", number_or_null(f.ok, f.r_squared)},
                                    {"z_at_toe", number_or_null(f.ok, f.z_at_toe)},
                                    {"ends_on", f.ends_on},
                                    {"columns_total", f.columns_total},
                                    {"columns_toppled", f.columns_toppled},
                                    {"columns_used", f.columns_used},
                                    {"columns_flexural", f.columns_flexural},
                                    {"columns_block", f.columns_block},
                                    {"columns_block_flexure", f.columns_block_flexure},
                                    {"toppled_displacement", f.toppled_displacement},
                                    {"columns_with_basal_point", f.columns_with_basal_point},
                                    {"rotation_threshold_deg", f.rotation_threshold_deg},
                                    {"angle_all_toppled_deg", f.angle_all_toppled_deg}};
            // The basal fracture drawn by the rock's cracks of the collapse stage, as the seed measured it.
            const CrackBandFit band =
                collapse > 0 ? fit_crack_band(s.cracks, cg, collapse * gi.g0) : CrackBandFit{false, "no collapse"};
            j["crack_band_angle_deg"] = number_or_null(band.ok, band.angle_deg);
            j["crack_band"] = {{"ok", band.ok},
                               {"reason", band.reason},
                               {"angle_deg", number_or_null(band.ok, band.angle_deg)},
                               {"robust_angle_deg", number_or_null(band.ok, band.robust_angle_deg)},
                               {"r_squared", number_or_null(band.ok, band.r_squared)},
                               {"z_at_toe", number_or_null(band.ok, band.z_at_toe)},
                               {"cracks_used", band.cracks_used}};
            std::string csv =
                "slab,balls,toppled,mode,segments_above_root,debris_balls,mean_displacement,root_displacement,"
                "basal_sites,basal_x,basal_z,basal_length_ratio,basal_residual_ratio,basal_rotation_deg,on_surface\n";
            for (const ColumnFailure& col : f.columns)
                csv += fmt::format("{},{},{},{},{},{},{:.9g},{:.9g},{},{:.9g},{:.9g},{:.6g},{:.6g},{:.6g},{}\n", col.slab,
                                   col.balls, col.toppled ? 1 : 0, failure_mode_name(col.mode), col.segments_above_root,
                                   col.debris_balls, col.mean_displacement, col.root_displacement, col.basal_sites,
                                   col.basal_x, col.basal_z, col.basal_length_ratio, col.basal_residual_ratio,
                                   col.basal_rotation_deg, col.on_surface ? 1 : 0);
            io::write_file_atomic(r.dir + "/failure_columns.csv", csv);
        } else {
            j["failure_surface_angle_deg"] = nullptr;
            j["failure_mode"] = "none";
        }
        // The damaged zone (seed 4.3: "the position of the damaged area becomes higher with the decreasing
        // joint dip"): where the rock itself broke (matrix cracks; the joints' bonds break all over), its
        // height above the toe as the median and the 10th and 90th percentiles, and how far behind the crest
        // edge it reaches.
        {
            std::vector<double> heights, behind;
            for (const dem::Crack& c : s.cracks)
                if (c.site == dem::CrackSite::matrix) {
                    heights.push_back(c.z - g.z_base);
                    behind.push_back(g.x_crest - c.x);
                }
            auto percentile = [](std::vector<double> v, double q) {
                if (v.empty()) return nlohmann::ordered_json();
                std::sort(v.begin(), v.end());
                const double at = q * static_cast<double>(v.size() - 1);
                const std::size_t i = static_cast<std::size_t>(at);
                const double f = at - static_cast<double>(i);
                return nlohmann::ordered_json(i + 1 < v.size() ? v[i] + f * (v[i + 1] - v[i]) : v[i]);
            };
            const nlohmann::ordered_json median = percentile(heights, 0.5);
            j["damaged_zone"] = {{"matrix_cracks", heights.size()},
                                 {"height_p10", percentile(heights, 0.1)},
                                 {"height_median", median},
                                 {"height_p90", percentile(heights, 0.9)},
                                 {"height_median_over_H", median.is_null() ? nlohmann::ordered_json()
                                                                           : nlohmann::ordered_json(median.get<double>() / g.height())},
                                 {"behind_crest_p90", percentile(behind, 0.9)}};
        }
        const SlopeReport& rep = sl.report;
        j["ball_density"] = rep.ball_density;
        j["bulk_density"] = rep.bulk_density;
        j["bulk_unit_weight"] = rep.bulk_density * gi.g0 * 1e-3;  // kN/m3 at 1 g (Table 2: 23.8)
        j["joint_bonded_area_fraction"] = rep.joint_bonded_area_fraction;
        if (r.fluid) {
            // Submerged (seed 3.2): the buoyancy acts on the balls' volume alone (PHYSICS.md 10d.6 asks the
            // rock's gamma - gamma_w, 13.99 kN/m3: met when the balls are as dense as the rock).
            j["solid_fraction"] = rep.solid_fraction;
            j["submerged_unit_weight"] = (rep.bulk_density - r.c.fluid.density * rep.solid_fraction) * gi.g0 * 1e-3;
            double inlet = 0;  // the fastest inlet's superficial velocity [m/s] (the study's flow speed)
            for (const FluidBoundarySpec& b : r.c.fluid.boundary)
                if (b.type == FluidBoundaryType::velocity_inlet) inlet = std::max(inlet, std::fabs(b.velocity));
            j["flow"] = {{"inflow", has_inflow(r.c.fluid)},
                         {"inlet_velocity", inlet},
                         {"developed_time", rep.flow_time},
                         {"developed_steps", rep.flow_steps},
                         {"steady", rep.flow_steady},
                         {"velocity_change_rate", rep.flow_change_rate},
                         {"steady_tolerance", r.c.slope.flow_steady_tolerance},
                         {"stages_start_from_it", true}};
        }
        j["slope"] = {{"height", g.height()},
                      {"face_angle_deg", g.face_angle * 180 / std::numbers::pi},
                      {"x_crest", g.x_crest},
                      {"x_toe", g.x_toe},
                      {"x_front", g.x_front},
                      {"z_base", g.z_base},
                      {"z_top", g.z_top},
                      {"thickness", g.thickness},
                      {"balls", rep.balls},
                      {"fixed_balls", rep.fixed_balls},
                      {"bonds_installed", rep.bonds},
                      {"equilibrium_cycles", rep.equilibrium_cycles},
                      {"equilibrium_ratio", rep.equilibrium_ratio},
                      {"equilibrium_cracks", rep.equilibrium_cracks}};
    }
    if (r.c.repose.enabled) {
        // The angle of repose of the heap as it is now (scenario/heap.h), and its surface profile beside it.
        HeapFitSettings hs;
        hs.bin_width = r.c.repose.bin_width, hs.fit_low = r.c.repose.fit_low, hs.fit_high = r.c.repose.fit_high;
        hs.sectors = r.c.repose.sectors;
        const HeapFit h = fit_heap_surface(s.balls, hs);
        auto number = [](double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(); };
        j["repose_angle_deg"] = h.ok ? number(h.angle_deg) : nlohmann::ordered_json();
        nlohmann::ordered_json sectors = nlohmann::ordered_json::array();
        for (double a : h.sector_angle_deg) sectors.push_back(number(a));
        j["repose"] = {{"ok", h.ok},
                       {"reason", h.reason},
                       {"angle_deg", number(h.angle_deg)},
                       {"robust_angle_deg", number(h.robust_angle_deg)},
                       {"sector_sd_deg", number(h.angle_sd_deg)},
                       {"r_squared", number(h.r_squared)},
                       {"height", h.height},
                       {"base_z", h.base_z},
                       {"centre", {h.centre_x, h.centre_y}},
                       {"toe_radius", number(h.toe_radius)},
                       {"bin_width", h.bin_width},
                       {"bins_used", h.bins_used},
                       {"balls_on_heap", h.balls_on_heap},
                       {"fit_band", {r.c.repose.fit_low, r.c.repose.fit_high}},
                       {"sector_angle_deg", sectors}};
        std::string profile = "rho,surface_height\n";
        for (const auto& [rho, height] : h.profile) profile += fmt::format("{:.9g},{:.9g}\n", rho, height);
        io::write_file_atomic(r.dir + "/heap_profile.csv", profile);
    }
    if (r.counters.packing_porosity >= 0) {
        j["packing_porosity"] = r.counters.packing_porosity;
        j["packing_coordination"] = r.counters.packing_coordination;
    }
    nlohmann::ordered_json walls = nlohmann::ordered_json::object();
    for (const dem::Wall& w : s.walls) walls[w.name] = {w.force.x, w.force.y, w.force.z};
    j["wall_forces"] = walls;
    const dem::PhaseTimes& t = s.phase_times;
    j["phase_seconds"] = {{"kick_drift", t.kick_drift}, {"rebuild", t.rebuild}, {"pack", t.pack},
                          {"ball_contacts", t.ball_contacts}, {"wall_contacts", t.wall_contacts},
                          {"gather_kick", t.gather_kick}, {"checks", t.checks}};
    if (r.fluid) {
        // The fluid's phases apart from the DEM's (issue 12: fluid + coupling under 10 % of a run).
        const coupling::CouplingTimes& ft = r.fluid->times();
        j["phase_seconds"]["coupling_map"] = ft.map;
        j["phase_seconds"]["fluid"] = ft.fluid;
        j["phase_seconds"]["coupling_loads"] = ft.loads;
        const coupling::FluidCoupling& f = *r.fluid;
        const cfd::GridGeometry& g = f.grid();
        const coupling::ExchangeReport& rep = r.fluid_report;
        const std::vector<double>& eps = f.void_fraction();
        j["fluid"] = {{"cells", {g.cells[0], g.cells[1], g.cells[2]}},
                      {"cell_size", {g.spacing.x, g.spacing.y, g.spacing.z}},
                      {"coupling_interval", r.c.fluid.coupling_interval},
                      {"fluid_time", f.fluid().time()},
                      {"fluid_steps", f.fluid().step_count()},
                      {"exchanges_this_session", r.fluid_exchanges},
                      {"min_void_fraction", eps.empty() ? 1.0 : *std::min_element(eps.begin(), eps.end())},
                      {"lost_volume", rep.lost_volume},
                      {"last_courant", rep.fluid.courant},
                      {"last_pressure_iterations", rep.fluid.pressure_iterations},
                      {"drag", {rep.drag.x, rep.drag.y, rep.drag.z}},
                      {"pressure_gradient_force", {rep.pressure_gradient.x, rep.pressure_gradient.y, rep.pressure_gradient.z}},
                      {"buoyancy", {rep.buoyancy.x, rep.buoyancy.y, rep.buoyancy.z}},
                      {"fluid_work", e.fluid_work}};
    }
    if (r.c.ergun.enabled) {
        nlohmann::ordered_json points = nlohmann::ordered_json::array();
        double worst = 0;
        for (const ErgunPoint& p : r.ergun) {
            points.push_back({{"superficial_velocity", p.superficial_velocity}, {"pressure_drop", p.pressure_drop},
                              {"ergun_pressure_drop", p.ergun_pressure_drop}, {"ratio", p.ratio},
                              {"ergun_columns_pressure_drop", p.ergun_columns_pressure_drop},
                              {"ratio_columns", p.ratio_columns},
                              {"law_columns_pressure_drop", p.law_columns_pressure_drop}, {"ratio_law", p.ratio_law},
                              {"reynolds", p.reynolds}, {"steady", p.steady}, {"fluid_time", p.fluid_time}});
            worst = std::max(worst, std::fabs(p.ratio - 1));
        }
        j["ergun"] = {{"bed_porosity", r.ergun_bed.porosity}, {"sauter_diameter", r.ergun_bed.sauter_diameter},
                      {"length", r.ergun_bed.length}, {"planes", {r.c.ergun.plane_low, r.c.ergun.plane_high}},
                      {"drag", drag_law_name(r.c.fluid.drag)},
                      {"max_relative_deviation", worst}, {"points", points}};
    }
    double weight = 0;
    for (std::size_t b = 0; b < s.balls.size(); ++b) weight += s.balls.mass[b] * norm(s.settings.gravity);
    j["weight"] = weight;
    io::write_file_atomic(r.dir + "/summary.json", j.dump(2) + "\n");
}

// stages.csv (a slope): one row per stage of the gravity-increase protocol, written when the stage ends
// (finished, or the run's end in it). Simulation quantities only, so that a resumed run writes the same bytes.
/// A submerged slope's stage columns (issue 14): the fluid's work on the balls since step 0 and the fluid's
/// force on the slope at the stage's end (fluid_resultants): total, drag and buoyancy, x and z.
const char* const kFluidStageColumns =
    ",e_fluid_work,fluid_force_x,fluid_force_z,drag_x,drag_z,buoyancy_z,pressure_force_x,pressure_force_z";

std::string stages_header(const SlopeRun& slope, bool fluid) {
    std::string h =
        "g,cycles,stage,restarts,status,step,time,cracks_tension,cracks_shear,cracks_matrix,cracks_joint,cracks,"
        "cracks_in_stage,e_kinetic,e_strain,e_bond_strain,e_joint_strain,e_slip,e_local_damping,e_breakage,"
        "e_body_work,e_residual";
    for (const SlopeGauge& g : slope.gauges) h += ",disp_" + g.name;
    if (fluid) h += kFluidStageColumns;
    return h + "\n";
}

std::string stages_row(const dem::DemSystem& s, const SlopeRun& slope, const GravityProtocolState& stage,
                       const char* status, const FluidSection& fluid) {
    const dem::EnergyReport e = s.energy();
    const CrackCounts k = count_cracks(s.cracks);
    const long long cracks = static_cast<long long>(s.cracks.size());
    std::string r = fmt::format("{:.12g},{},{},{},{},{},{:.12g},{},{},{},{},{},{}", stage.g, stage.stage_cycles,
                                stage.stage, stage.restarts, status, s.step_index, s.time, k.tension, k.shear,
                                k.matrix, k.joint, cracks, cracks - slope.stage_start_cracks);
    r += fmt::format(",{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}",
                     e.kinetic_translation + e.kinetic_rotation, e.strain, e.bond_strain, e.joint_strain, e.slip,
                     e.local_damping, e.breakage, e.body_work, e.residual);
    for (const SlopeGauge& g : slope.gauges) r += fmt::format(",{:.12g}", gauge_displacement(g, s.balls));
    if (fluid.enabled) {
        const FluidResultants f = fluid_resultants(s, fluid.density);
        const Vec3 pressure = f.total - f.drag - f.buoyancy;
        r += fmt::format(",{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}", e.fluid_work,
                         f.total.x, f.total.z, f.drag.x, f.drag.z, f.buoyancy.z, pressure.x, pressure.z);
    }
    return r + "\n";
}

/// The services every scenario's time loop uses, whatever the scenario: stop signals, the divergence
/// path with the last good state, series.csv, snapshots, periodic checkpoints and the progress line, and
/// at the end the final outputs. A loop reads: stop_requested, step, (its own work), after_step.
///
/// A diverged run's last good state is the last checkpoint on disk: the loop's start (written here
/// unless the run resumed from it) or the last periodic one (`output.checkpoint_every`). No copy of the
/// state is kept in memory for it: that copy was as large as the state (issue 13, docs/BENCHMARKS.md
/// "Memory").
class RunServices {
public:
    RunServices(RunContext& r, long long last)
        : r_(r), first_(r.sys.step_index), last_(last),
          progress_(first_, last, r.sys.balls.size(), r.quiet ? 1e30 : r.c.output.progress_seconds),
          t0_(std::chrono::steady_clock::now()) {
        if (r_.checkpoint_step != r_.sys.step_index) write_checkpoint(r_, r_.sys, scenario_state(r_), fluid_state(r_));
        install_stop_handlers();
    }

    Progress& progress() { return progress_; }

    /// A stop signal: checkpoints the run as it is and returns the exit code; nothing otherwise.
    std::optional<int> stop_requested_now() {
        const int sig = stop_requested();
        if (sig == 0) return std::nullopt;
        write_checkpoint(r_, r_.sys, scenario_state(r_), fluid_state(r_));
        progress_.finish(r_.sys.step_index);
        r_.log.info("stopped by signal {} at step {}; checkpoint written. Continue with: topple resume {}", sig,
                    r_.sys.step_index, r_.dir);
        return kExitInterrupted;
    }

    /// One DEM step. A divergence checkpoints the last good state (with the scenario's state of then) and
    /// returns the exit code.
    std::optional<int> step() {
        try {
            r_.sys.step();
        } catch (const RunError& e) {
            progress_.finish(r_.sys.step_index);
            r_.log.info("error: the run diverged at step {} (ball id {}): {}", e.step(), e.particle_id(), e.what());
            r_.log.info("the last good state is the last checkpoint, of step {} ({}; one every "
                        "output.checkpoint_every = {} steps), kept for inspection; `topple resume {}` would replay "
                        "the same physics: change the case (a smaller dem.timestep, stiffer contacts, walls) and "
                        "start a new run",
                        r_.checkpoint_step, checkpoint_path(r_.dir), r_.counters.checkpoint_every, r_.dir);
            return kExitDiverged;
        }
        if (r_.fluid && r_.fluid->due(r_.sys.step_index)) return exchange();
        return std::nullopt;
    }

    /// A fluid exchange (PHYSICS.md 9). A fluid step that fails (the pressure solve does not converge, or
    /// a value is not finite) stops the run like a divergence: the last good state is checkpointed.
    std::optional<int> exchange() {
        coupling::ExchangeReport rep = r_.fluid->exchange(r_.sys);
        ++r_.fluid_exchanges;
        r_.fluid_steps += rep.fluid_steps;
        if (rep.fluid.status == cfd::StepStatus::ok) {
            r_.fluid_report = rep;
            return std::nullopt;
        }
        progress_.finish(r_.sys.step_index);
        const cfd::GridGeometry& g = r_.fluid->grid();
        const std::size_t c = rep.fluid.worst_cell;
        const int ci = static_cast<int>(c % g.cells[0]), cj = static_cast<int>(c / g.cells[0] % g.cells[1]),
                  ck = static_cast<int>(c / (static_cast<std::size_t>(g.cells[0]) * g.cells[1]));
        r_.log.info("error: the fluid failed at DEM step {} (fluid step {}, t = {:.6g} s): {} in cell ({}, {}, {}) "
                    "after {} pressure iterations (relative residual {:.3g}, tolerance {:.3g}); Courant number {:.3g}",
                    r_.sys.step_index, rep.fluid.step, rep.fluid.time,
                    fluid_failure(rep.fluid.status),
                    ci, cj, ck, rep.fluid.pressure_iterations, rep.fluid.pressure_residual,
                    r_.c.fluid.pressure_tolerance, rep.fluid.courant);
        r_.log.info("the last good state is the last checkpoint, of step {} ({}): change the case "
                    "(fluid.max_courant, fluid.pressure_max_iterations, fluid.coupling_interval) and start a new run",
                    r_.checkpoint_step, checkpoint_path(r_.dir));
        return kExitDiverged;
    }

    /// True when the step just taken gets a series row (every output.series_every steps, and the last).
    bool series_due() const {
        const long long k = r_.sys.step_index;
        return k % r_.c.output.series_every == 0 || k == last_;
    }

    /// The series row of the present step, once.
    void write_series_row() {
        if (series_step_ == r_.sys.step_index) return;
        append(r_.dir + "/series.csv", series_row(r_));
        series_step_ = r_.sys.step_index;
    }

    /// After a step and the scenario's own work on it: the series row when due, a snapshot, a periodic
    /// checkpoint, the progress line.
    void after_step() {
        const long long k = r_.sys.step_index;
        if (series_due()) write_series_row();
        const OutputSection& out = r_.c.output;
        if (out.snapshot_every > 0 && k % out.snapshot_every == 0 && k != last_) write_snapshot(r_);
        const long long ckpt_every = r_.counters.checkpoint_every;
        if (ckpt_every > 0 && k % ckpt_every == 0 && k != last_)
            write_checkpoint(r_, r_.sys, scenario_state(r_), fluid_state(r_));
        if (!r_.quiet) progress_.update(k);
    }

    /// The loop's end: the last step's series row if it has none, the final snapshot, particles.csv, the
    /// checkpoint, summary.json, the plots.
    int finish() {
        dem::DemSystem& s = r_.sys;
        write_series_row();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
        const double rss = resident_bytes();
        if (!r_.quiet) progress_.finish(s.step_index);
        write_snapshot(r_);
        io::write_particles_csv(r_.dir + "/particles.csv", s.balls);
        write_checkpoint(r_, s, scenario_state(r_), fluid_state(r_));
        write_summary(r_, wall, s.step_index - first_, rss);
        const double rate = wall > 0 ? static_cast<double>(s.balls.size()) *
                                           static_cast<double>(s.step_index - first_) / wall * 1e-6
                                     : 0.0;
        r_.log.info("done: {} steps of {} balls in {:.2f} s ({:.3g} M particle-steps/s, {} threads); results in {}",
                    s.step_index - first_, s.balls.size(), wall, rate, r_.threads, r_.dir);
        write_plots(r_);
        return kExitOk;
    }

private:
    RunContext& r_;
    long long first_, last_;
    long long series_step_ = first_;  ///< the step of the last series row (the start's is in the file)
    Progress progress_;
    std::chrono::steady_clock::time_point t0_;
};

// A plain run: counters.steps_total steps.
int plain_loop(RunContext& r) {
    RunServices services(r, r.counters.steps_total);
    while (r.sys.step_index < r.counters.steps_total) {
        if (auto stop = services.stop_requested_now()) return *stop;
        if (auto diverged = services.step()) return *diverged;
        services.after_step();
    }
    return services.finish();
}

// A lab test: the platens close until the monitor sees the specimen fail (or the strain limit); the
// stress-strain curve is sampled with the series.
int lab_loop(RunContext& r) {
    dem::DemSystem& s = r.sys;
    RunServices services(r, r.counters.steps_total);
    while (s.step_index < r.counters.steps_total) {
        if (auto stop = services.stop_requested_now()) return *stop;
        if (auto diverged = services.step()) return *diverged;
        if (services.series_due()) {
            services.write_series_row();
            append(r.dir + "/stress_strain.csv", LabMonitor::csv_row(r.lab->sample(s)));
            if (r.lab->finished()) {
                r.log.info("lab test finished at step {}: {}", s.step_index,
                           r.lab->samples().back().axial_strain >= r.c.lab.max_strain
                               ? "the axial strain reached lab.max_strain"
                               : "the stress fell below lab.stop_fraction of its peak");
                break;
            }
        }
        services.after_step();
    }
    return services.finish();
}

// A slope: the gravity-increase protocol (scenario/gravity_protocol.h) decides after every cycle whether
// the stage goes on, gravity rises, or the run ends; each finished stage is a row of stages.csv.
int slope_loop(RunContext& r) {
    dem::DemSystem& s = r.sys;
    SlopeRun& slope = *r.slope;
    const double g0 = r.c.gravity_increase.g0;
    const std::string stages = r.dir + "/stages.csv";
    RunServices services(r, r.counters.steps_total);
    const SlopeGauge& crest = slope.gauges.front();
    // A resumed run that had ended already only writes its summary again.
    const bool loading = slope.protocol.running() && s.step_index < r.counters.steps_total;
    while (slope.protocol.running() && s.step_index < r.counters.steps_total) {
        if (auto stop = services.stop_requested_now()) return *stop;
        if (auto diverged = services.step()) return *diverged;
        const GravityProtocolState before = slope.protocol.state();
        const ProtocolEvent event =
            slope.protocol.after_cycle(static_cast<long long>(s.cracks.size()), gauge_displacement(crest, s.balls));
        if (event == ProtocolEvent::stage_finished) {
            GravityProtocolState finished = before;
            finished.stage_cycles += 1;  // the cycle just taken completed it
            append(stages, stages_row(s, slope, finished, "finished", r.c.fluid));
            // The balls at the end of the last finished stage: the slope just before the collapse, for the
            // pictures (overwritten stage by stage; a resumed run rewrites it identically).
            io::write_particles_csv(r.dir + "/stage_last.csv", s.balls);
            slope.stage_start_cracks = static_cast<long long>(s.cracks.size());
            s.set_gravity({0, 0, -slope.protocol.g() * g0});
            // The buoyancy -rho_f V g scales with the new g at once (DESIGN.md: the centrifuge scales the water too).
            if (r.fluid) r.fluid_report = r.fluid->refresh_loads(s);
        }
        if (event == ProtocolEvent::stage_finished || s.step_index % 1000 == 0)
            services.progress().set_note(fmt::format("g {:.4g}, stage {} ({} cycles), {} cracks, crest {:.3g} mm",
                                                     slope.protocol.g(), slope.protocol.state().stage,
                                                     slope.protocol.state().stage_cycles, s.cracks.size(),
                                                     1e3 * gauge_displacement(crest, s.balls)));
        if (event == ProtocolEvent::ended) break;  // finish() writes this step's outputs
        services.after_step();
    }
    // The last stage's row: how the run ended in it.
    const char* status = slope.protocol.running() ? "run_steps" : GravityProtocol::end_name(slope.protocol.end());
    if (loading) append(stages, stages_row(s, slope, slope.protocol.state(), status, r.c.fluid));
    const double collapse = slope.protocol.collapse_g();
    if (collapse > 0) {
        const bool cracking = slope.protocol.state().restarts > 0 && !slope.protocol.stage_complete();
        r.log.info("slope: collapse load {:.4g} g ({}{}), after {} cycles; {} cracks", collapse, status,
                   cracking ? ", the stage held back by cracks" : ", but the last stage had no new crack",
                   slope.protocol.state().cycles, s.cracks.size());
    } else {
        r.log.info("slope: no collapse ({}), at {:.4g} g after {} cycles; {} cracks", status, slope.protocol.g(),
                   slope.protocol.state().cycles, s.cracks.size());
    }
    return services.finish();
}

// The Ergun test: the balls are fixed and the DEM does not step; the fluid runs to a steady state at each
// superficial velocity in turn, starting from the last one's (scenario/ergun.h). Short (minutes): it has no
// periodic checkpoints, and a stopped test is run again from the start.
int ergun_loop(RunContext& r) {
    dem::DemSystem& s = r.sys;
    coupling::FluidCoupling& f = *r.fluid;
    const ErgunSection& e = r.c.ergun;
    const FluidSection& fs = r.c.fluid;
    const auto t0 = std::chrono::steady_clock::now();
    r.ergun_bed = measure_ergun_bed(s.balls, f.grid(), e.plane_low, e.plane_high);
    r.log.info("ergun: bed porosity {:.4f} between z = {:.5g} and {:.5g} m (over the fluid box's section), Sauter "
               "diameter {:.4g} mm; {} velocities, {} drag",
               r.ergun_bed.porosity, e.plane_low, e.plane_high, 1e3 * r.ergun_bed.sauter_diameter, e.velocities.size(),
               drag_law_name(fs.drag));
    const std::string csv = r.dir + "/ergun.csv";
    io::write_file_atomic(csv, "superficial_velocity,pressure_drop,ergun_pressure_drop,ratio,bed_porosity,reynolds,"
                               "ergun_columns_pressure_drop,ratio_columns,law_columns_pressure_drop,ratio_law,fluid_time,fluid_steps,"
                               "steady\n");
    install_stop_handlers();
    for (double u : e.velocities) {
        cfd::FaceBoundary inlet = f.fluid().settings().faces[4];
        inlet.velocity = u;
        f.fluid().set_face_boundary(4, inlet);
        const double start = f.fluid().time();
        const long long first = f.fluid().step_count();
        ErgunPoint p;
        p.superficial_velocity = u;
        while (true) {
            if (const int sig = stop_requested()) {
                r.log.info("stopped by signal {} at U = {:.4g} m/s; an Ergun test has no checkpoint: run it again", sig, u);
                return kExitInterrupted;
            }
            const coupling::ExchangeReport rep = f.advance_fixed(s, f.fluid().stable_time_step(fs.max_courant));
            ++r.fluid_exchanges;
            r.fluid_steps += rep.fluid_steps;
            if (rep.fluid.status != cfd::StepStatus::ok) {
                r.log.info("error: the fluid failed at U = {:.4g} m/s, fluid step {} (t = {:.6g} s): {} (cell {}, {} "
                           "pressure iterations, relative residual {:.3g})",
                           u, rep.fluid.step, rep.fluid.time,
                           fluid_failure(rep.fluid.status),
                           rep.fluid.worst_cell, rep.fluid.pressure_iterations, rep.fluid.pressure_residual);
                return kExitDiverged;
            }
            r.fluid_report = rep;
            const long long steps = f.fluid().step_count() - first;
            p.steady = steps >= 10 && f.fluid().is_steady(e.steady_tolerance);
            if (p.steady || f.fluid().time() - start >= e.max_time) break;
        }
        p.fluid_time = f.fluid().time() - start;
        p.fluid_steps = f.fluid().step_count() - first;
        p.pressure_drop = f.fluid().mean_pressure(2, e.plane_low) - f.fluid().mean_pressure(2, e.plane_high);
        p.ergun_pressure_drop = ergun_pressure_drop(r.ergun_bed, u, fs.density, fs.viscosity);
        p.ratio = p.pressure_drop / p.ergun_pressure_drop;
        p.ergun_columns_pressure_drop = ergun_columns_pressure_drop(f.grid(), f.void_fraction(), e.plane_low, e.plane_high,
                                                                    r.ergun_bed.sauter_diameter, u, fs.density,
                                                                    fs.viscosity);
        p.ratio_columns = p.pressure_drop / p.ergun_columns_pressure_drop;
        p.law_columns_pressure_drop = law_columns_pressure_drop(
            f.grid(), f.void_fraction(), e.plane_low, e.plane_high, r.ergun_bed.sauter_diameter, u, fs.density,
            fs.viscosity, f.settings().drag,
            fs.formulation == FluidFormulation::model_b ? coupling::Formulation::model_b : coupling::Formulation::model_a);
        p.ratio_law = p.pressure_drop / p.law_columns_pressure_drop;
        p.bed_porosity = r.ergun_bed.porosity;
        p.reynolds = fs.density * u * r.ergun_bed.sauter_diameter / fs.viscosity;
        r.ergun.push_back(p);
        append(csv, fmt::format("{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},"
                                "{},{}\n",
                                u, p.pressure_drop, p.ergun_pressure_drop, p.ratio, p.bed_porosity, p.reynolds,
                                p.ergun_columns_pressure_drop, p.ratio_columns, p.law_columns_pressure_drop, p.ratio_law,
                                p.fluid_time, p.fluid_steps, p.steady ? 1 : 0));
        r.log.info("ergun: U = {:.4g} m/s (Re {:.3g}): pressure drop {:.5g} Pa; Ergun {:.5g} Pa (ratio {:.4f}), Ergun "
                   "per cell column {:.5g} Pa (ratio {:.4f}), the drag law per cell column {:.5g} Pa (ratio {:.4f}); "
                   "{} after {:.3g} s of fluid time ({} steps)",
                   u, p.reynolds, p.pressure_drop, p.ergun_pressure_drop, p.ratio, p.ergun_columns_pressure_drop,
                   p.ratio_columns, p.law_columns_pressure_drop, p.ratio_law, p.steady ? "steady" : "NOT steady", p.fluid_time, p.fluid_steps);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    write_series_row_now(r);
    write_snapshot(r);
    io::write_particles_csv(r.dir + "/particles.csv", s.balls);
    write_summary(r, wall, 0, resident_bytes());
    r.log.info("done: the Ergun test in {:.2f} s ({} fluid steps); results in {}", wall, r.fluid_steps, r.dir);
    write_plots(r);
    return kExitOk;
}

// The direct shear test (scenario/direct_shear.h): one test per normal stress, each on a copy of the same
// specimen, then the Mohr-Coulomb fits. Short (minutes): like the Ergun test it has no checkpoints, and a
// stopped test is run again from the start.
int direct_shear_loop(RunContext& r) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string csv = r.dir + "/direct_shear.csv";
    io::write_file_atomic(csv, direct_shear_csv_header());
    install_stop_handlers();
    long long steps = 0;
    for (double sigma : r.c.lab.normal_stresses) {
        DirectShearTest t;
        try {
            t = run_direct_shear(r.c, *r.shear, sigma, r.c.output.series_every, [] { return stop_requested() != 0; },
                                 &r.sys);
        } catch (const RunError& e) {
            r.log.info("error: the direct shear test at {:.4g} Pa diverged at its step {} (ball id {}): {}", sigma,
                       e.step(), e.particle_id(), e.what());
            return kExitDiverged;
        } catch (const std::runtime_error& e) {
            r.log.info("error: {}", e.what());
            return kExitDiverged;
        }
        if (const int sig = stop_requested()) {
            r.log.info("stopped by signal {} in the test at {:.4g} Pa; a direct shear test has no checkpoint: run it "
                       "again", sig, sigma);
            return kExitInterrupted;
        }
        append(csv, direct_shear_csv_rows(static_cast<int>(r.shear_tests.size()), t));
        steps += t.normal_steps + t.shear_steps;
        r.log.info("direct shear at {:.4g} Pa: peak {:.5g} Pa at {:.4g} mm (normal stress then {:.5g} Pa), residual {:.5g} "
                   "Pa under {:.5g} Pa; stiffness per area: shear {:.4g} Pa/m, normal {:.4g} Pa/m; {} joint and {} "
                   "matrix cracks; {} + {} steps",
                   sigma, t.peak_shear_stress, 1e3 * t.shear_displacement_at_peak, t.normal_stress_at_peak,
                   t.residual_shear_stress, t.residual_normal_stress, t.shear_stiffness, t.normal_stiffness,
                   t.joint_cracks, t.matrix_cracks, t.normal_steps, t.shear_steps);
        r.shear_tests.push_back(std::move(t));
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    write_series_row_now(r);
    write_snapshot(r);
    io::write_particles_csv(r.dir + "/particles.csv", r.sys.balls);
    write_summary(r, wall, steps, resident_bytes());
    r.log.info("done: {} direct shear tests in {:.2f} s ({} steps); results in {}", r.shear_tests.size(), wall, steps,
               r.dir);
    write_plots(r);
    return kExitOk;
}

/// A submerged slope under a flow (seed 4.1): before the loading, the flow develops around the slope at
/// g_start with the balls frozen (the DEM does not step: FluidCoupling::advance_fixed), until the velocity
/// changes by less than slope.flow_steady_tolerance per second or for slope.flow_max_time; the loading's
/// stages then start from that flow, its loads on the balls. Still water has nothing to develop. Returns a
/// nonzero exit code if the fluid failed (before step 0: nothing to checkpoint).
int develop_flow(RunContext& r) {
    SlopeReport& rep = r.slope->report;
    if (!has_inflow(r.c.fluid)) return 0;
    coupling::FluidCoupling& f = *r.fluid;
    const auto t0 = std::chrono::steady_clock::now();
    const double start = f.fluid().time();
    const long long first = f.fluid().step_count();
    rep.flow_steady = false;
    while (f.fluid().time() - start < r.c.slope.flow_max_time) {
        throw_if_stop_requested("the flow's development around the frozen slope");
        const coupling::ExchangeReport ex = f.advance_fixed(r.sys, f.fluid().stable_time_step(r.c.fluid.max_courant));
        ++r.fluid_exchanges;
        r.fluid_steps += ex.fluid_steps;
        if (ex.fluid.status != cfd::StepStatus::ok) {
            r.log.info("error: the flow around the slope failed to develop at fluid step {} (t = {:.6g} s): {} (cell {}, "
                       "{} pressure iterations, relative residual {:.3g})",
                       ex.fluid.step, ex.fluid.time,
                       fluid_failure(ex.fluid.status),
                       ex.fluid.worst_cell, ex.fluid.pressure_iterations, ex.fluid.pressure_residual);
            return kExitDiverged;
        }
        r.fluid_report = ex;
        rep.flow_change_rate = ex.fluid.velocity_change_rate;
        if (f.fluid().step_count() - first >= 10 && f.fluid().is_steady(r.c.slope.flow_steady_tolerance)) {
            rep.flow_steady = true;
            break;
        }
    }
    rep.flow_time = f.fluid().time() - start;
    rep.flow_steps = f.fluid().step_count() - first;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const FluidResultants sum = fluid_resultants(r.sys, r.c.fluid.density);
    r.log.info("flow: developed around the frozen slope at {:.4g} g for {:.4g} s of fluid time ({} steps, {:.3g} s "
               "wall): {} (velocity change {:.3g} /s, tolerance {:.3g} /s); drag on the slope ({:.4g}, {:.4g}) N, "
               "fluid force ({:.4g}, {:.4g}) N; the stages start from this flow",
               r.c.gravity_increase.g_start, rep.flow_time, rep.flow_steps, wall,
               rep.flow_steady ? "steady" : "NOT steady at slope.flow_max_time", rep.flow_change_rate,
               r.c.slope.flow_steady_tolerance, sum.drag.x, sum.drag.z, sum.total.x, sum.total.z);
    return 0;
}

int step_loop(RunContext& r) {
    if (r.c.ergun.enabled) return ergun_loop(r);
    if (r.shear) return direct_shear_loop(r);
    if (r.slope) return slope_loop(r);
    if (r.lab) return lab_loop(r);
    return plain_loop(r);
}

/// Keeps the header and the rows of a CSV whose step (column `step_column`) is at most `last_step`; a
/// torn last line (no newline: a kill) is dropped. `header` is written when the file has none.
void keep_rows_up_to(const std::string& path, long long last_step, int step_column, const std::string& header) {
    std::ifstream in(path);
    std::string line, kept;
    bool first = true;
    while (std::getline(in, line)) {
        if (in.eof()) break;  // a last line without its newline was torn by a kill
        if (first) {
            kept += line + "\n";
            first = false;
            continue;
        }
        const char* field = line.c_str();
        for (int c = 0; c < step_column && field != nullptr; ++c) {
            field = std::strchr(field, ',');
            if (field != nullptr) ++field;
        }
        if (field != nullptr && std::strtoll(field, nullptr, 10) <= last_step) kept += line + "\n";
    }
    io::write_file_atomic(path, kept.empty() ? header : kept);
}

int choose_threads(int requested, const Case& c) {
    int t = requested > 0 ? requested : (c.run.threads > 0 ? c.run.threads : omp_get_num_procs());
    omp_set_num_threads(t);
    return t;
}

/// A stop signal during the set-up: before step 0 there is no state worth a checkpoint, so the run is to be
/// started again (a sweep or a batch starts it afresh, as a point that has no checkpoint).
int stopped_in_setup(RunContext& r, const StopRequested& e) {
    r.log.info("{}, before step 0: nothing to resume; run the case again", e.what());
    return kExitInterrupted;
}

int set_up_and_run(RunContext& r, const RunOptions& options);

}  // namespace

int run_case(Case c, const RunOptions& options) {
    RunContext r;
    r.c = std::move(c);
    if (options.steps) r.c.run.steps = *options.steps;
    if (options.checkpoint_every) r.c.output.checkpoint_every = *options.checkpoint_every;
    r.dir = options.out_dir.empty() ? "runs/" + r.c.run.name : options.out_dir;
    r.quiet = options.quiet;
    if (fs::exists(r.dir) && !fs::is_empty(r.dir)) {
        if (!options.force) {
            std::fprintf(stderr,
                         "error: run directory %s exists and is not empty; use --force to overwrite it, or --out "
                         "to choose another\n",
                         r.dir.c_str());
            return kExitInputError;
        }
        for (const auto& entry : fs::directory_iterator(r.dir)) fs::remove_all(entry.path());
    }
    fs::create_directories(r.dir);
    r.log.open(r.dir + "/log.txt");
    // What goes wrong from here on is said in log.txt too, where whoever looks at the run will look.
    try {
        return set_up_and_run(r, options);
    } catch (const std::bad_alloc&) {
        r.log.info("error: out of memory (std::bad_alloc) at step {}: the case's balls, contacts and fluid cells "
                   "need more memory than this process can have",
                   r.sys.step_index);
        return 1;
    } catch (const std::exception& e) {
        r.log.info("error: {}", e.what());
        return 1;
    }
}

namespace {

/// run_case after its directory and log are open: the set-up (packing, bonding, the specimen or the slope,
/// the fluid), then the scenario's time loop.
int set_up_and_run(RunContext& r, const RunOptions& options) {
    r.threads = choose_threads(options.threads, r.c);
    r.case_toml = resolved_toml(r.c);
    io::write_file_atomic(r.dir + "/case.resolved.toml", r.case_toml);
    r.log.info("topple run {} -> {} ({} threads)", r.c.file, r.dir, r.threads);
    for (const std::string& w : r.c.warnings) r.log.info("{}", w);  // before the set-up, which can take minutes
    // A stop signal from here on ends the run cleanly: during the set-up (before step 0) with nothing to
    // resume, in the time loop with a checkpoint.
    install_stop_handlers();

    PackingReport packing;
    LabGeometry geometry;
    std::size_t bonds = 0;
    try {
        if (r.c.slope.enabled) {
            SlopeReport report;
            r.sys = build_slope(r.c, report, options.packing_cache);
            packing = report.packing;
            bonds = report.bonds;
            r.slope.emplace(r.c, r.sys.balls);
            r.slope->report = report;
        } else if (r.c.lab.test == LabTest::direct_shear) {
            // One specimen, copied for each normal stress (scenario/direct_shear.h).
            r.shear = build_direct_shear_specimen(r.c, pack_lab_box(r.c, packing, options.packing_cache));
            r.sys = r.shear->sys;
            bonds = r.shear->bonds;
        } else if (r.c.lab.test != LabTest::none) {
            r.sys = build_lab_specimen(r.c, pack_lab_box(r.c, packing, options.packing_cache), geometry, bonds);
        } else {
            r.sys = build_system(r.c, packing);
            bonds = install_bonds(r.c, r.sys);
            // The Ergun bed is held fixed (seed 2.6: a packed bed the flow does not move).
            if (r.c.ergun.enabled)
                for (std::size_t b = 0; b < r.sys.balls.size(); ++b) r.sys.balls.fix(b);
        }
    } catch (const InputError& e) {
        r.log.info("error: {}", e.what());
        return kExitInputError;
    } catch (const StopRequested& e) {
        return stopped_in_setup(r, e);
    } catch (const RunError& e) {
        // Packing, bonding and specimen preparation come before step 0: nothing to checkpoint yet.
        r.log.info("error: the preparation stage (packing, bonding, specimen) diverged at its step {} (ball id {}): {}",
                   e.step(), e.particle_id(), e.what());
        return kExitDiverged;
    }
    // The balls live in the system now; the case keeps only its settings.
    std::vector<ParticleInit>().swap(r.c.particles.initial);
    r.counters.steps_total = r.c.run.steps;
    r.counters.bonds_installed = static_cast<long long>(bonds);
    if (has_bonds_or_joints(r))
        r.log.info("bonding: {} parallel bonds, {} joint rows ({} active)", bonds, r.sys.joints.size(),
                   std::count(r.sys.joints.active.begin(), r.sys.joints.active.end(), uint8_t{1}));
    if (r.shear) {
        r.log.info("direct shear specimen: {} balls ({} in the lower grip, {} in the upper), the joint at z = {:.5g} m "
                   "over {:.5g} m2, its bonded rows' area {:.4f} of the plane's (so a macro cohesion of at most {:.4g} "
                   "Pa for the micro {:.4g} Pa); relaxed {} steps; {} normal stresses, shear at {:.4g} m/s over {:.4g} m",
                   r.sys.balls.size(), r.shear->lower_grip, r.shear->upper_grip, r.shear->plane_z, r.shear->area,
                   r.shear->joint_bonded_area_fraction, r.shear->joint_bonded_area_fraction * r.c.joints[0].cohesion,
                   r.c.joints[0].cohesion, r.shear->relax_steps, r.c.lab.normal_stresses.size(),
                   r.c.lab.platen_velocity, r.c.lab.shear_travel);
    } else if (r.c.lab.test != LabTest::none) {
        r.counters.lab_platen_gap = geometry.platen_gap, r.counters.lab_area = geometry.area;
        r.counters.lab_diameter = geometry.diameter, r.counters.lab_thickness = geometry.thickness;
        r.counters.lab_axis_x = geometry.axis_x, r.counters.lab_axis_y = geometry.axis_y;
        const long long limit = lab_step_limit(r.c.lab, geometry, r.sys.dt);
        r.counters.steps_total = r.c.run.steps > 0 ? std::min(r.c.run.steps, limit) : limit;
        r.lab.emplace(r.c.lab, geometry);
        const LabSample& start = r.lab->sample(r.sys);
        r.log.info("lab specimen: {} balls, platen gap {:.5g} m, relaxed {} steps before loading ({} bonds broke "
                   "then), platen stress at the start {:.4g} Pa; loading at {:.4g} m/s per platen, at most {} steps",
                   r.sys.balls.size(), geometry.platen_gap, geometry.relax_steps, geometry.cracks_before_loading,
                   start.stress, r.c.lab.platen_velocity, r.counters.steps_total);
        io::write_file_atomic(r.dir + "/stress_strain.csv", LabMonitor::csv_header() + LabMonitor::csv_row(start));
    }
    if (r.slope) {
        const SlopeReport& rep = r.slope->report;
        const GravityIncreaseSection& gi = r.c.gravity_increase;
        r.counters.steps_total = r.c.run.steps > 0 ? std::min(r.c.run.steps, gi.cycle_cap) : gi.cycle_cap;
        r.log.info("slope: {} balls ({} fixed), ball density {:.5g} kg/m3, bulk density {:.5g} kg/m3 ({:.4g} kN/m3); "
                   "at rest at {:.4g} g after {} cycles (unbalanced ratio {:.3g}, {} bonds broke then); gauges: {}",
                   rep.balls, rep.fixed_balls, rep.ball_density, rep.bulk_density, rep.bulk_density * gi.g0 * 1e-3,
                   gi.g_start, rep.equilibrium_cycles, rep.equilibrium_ratio, rep.equilibrium_cracks,
                   [&] {
                       std::string names;
                       for (const SlopeGauge& g : r.slope->gauges)
                           names += fmt::format("{}{} ({} balls)", names.empty() ? "" : ", ", g.name, g.balls.size());
                       return names;
                   }());
        if (!r.c.joints.empty())
            r.log.info("slope: joints[0]: bonded contact area {:.4f} of the joint planes' area, so the planes' macro "
                       "cohesion and tension are at most {:.4g} and {:.4g} Pa (micro {:.4g} and {:.4g} Pa)",
                       rep.joint_bonded_area_fraction, rep.joint_bonded_area_fraction * r.c.joints[0].cohesion,
                       rep.joint_bonded_area_fraction * r.c.joints[0].tensile_strength, r.c.joints[0].cohesion,
                       r.c.joints[0].tensile_strength);
        io::write_file_atomic(r.dir + "/stages.csv", stages_header(*r.slope, r.c.fluid.enabled));
    }
    if (r.c.fluid.enabled) {
        r.fluid.emplace(fluid_grid(r.c.fluid), fluid_settings(r.c.fluid), coupling_settings(r.c.fluid));
        r.fluid_report = r.fluid->initialize(r.sys);
        const cfd::GridGeometry& g = r.fluid->grid();
        r.log.info("fluid: {} x {} x {} cells of {:.4g} x {:.4g} x {:.4g} m, exchange every {} steps; void fraction "
                   "{:.4g} to 1 ({} cells at the floor {:.3g})",
                   g.cells[0], g.cells[1], g.cells[2], g.spacing.x, g.spacing.y, g.spacing.z,
                   r.c.fluid.coupling_interval, r.fluid_report.min_void_fraction, r.fluid_report.floored_cells,
                   r.c.fluid.void_fraction_min);
    }
    if (r.slope && r.fluid) {
        try {
            if (const int failed = develop_flow(r)) return failed;
        } catch (const StopRequested& e) {
            return stopped_in_setup(r, e);
        }
    }
    r.counters.checkpoint_every = r.c.ergun.enabled || r.shear ? 0 : r.c.output.checkpoint_every;
    r.counters.packing_porosity = packing.porosity;
    r.counters.packing_coordination = packing.coordination;
    if (packing.porosity >= 0)
        r.log.info("packing: porosity {:.4f}, coordination {:.3f} after {} steps", packing.porosity,
                   packing.coordination, packing.steps);
    r.log.info("{} balls, {} walls, timestep {:.4g} s{}, {} steps", r.sys.balls.size(), r.sys.walls.size(), r.sys.dt,
               r.c.dem.timestep_auto ? " (auto)" : "", r.counters.steps_total);
    io::write_file_atomic(r.dir + "/series.csv", series_header(r) + series_row(r));
    write_snapshot(r);
    return step_loop(r);
}

}  // namespace

void restore_under_case(const Case& c, dem::DemSystem& s) {
    const Vec3 gravity = s.settings.gravity;
    s.settings = make_settings(c);
    s.settings.gravity = gravity;
    std::vector<dem::Wall> walls = c.lab.test != LabTest::none ? lab_platens(c, {}, {})
                                   : c.slope.enabled          ? slope_walls(c)
                                                              : make_walls(c);
    if (walls.size() != s.walls.size())
        throw std::invalid_argument(fmt::format("the checkpoint has {} walls, its case {}", s.walls.size(), walls.size()));
    for (std::size_t w = 0; w < walls.size(); ++w) {
        walls[w].point = s.walls[w].point, walls[w].velocity = s.walls[w].velocity;
        walls[w].force = s.walls[w].force, walls[w].work = s.walls[w].work;
    }
    s.walls = std::move(walls);
    for (uint16_t set : s.joints.set)
        if (set >= s.settings.joints.size())
            throw std::invalid_argument(fmt::format("the checkpoint has joint rows of set {}; its case has {} joint sets",
                                                    set, s.settings.joints.size()));
    s.initialize(/*restored=*/true);
}

int resume_run(const std::string& run_dir, int threads, bool quiet) {
    RunContext r;
    r.dir = run_dir;
    r.quiet = quiet;
    io::Checkpoint ck;
    try {
        ck = io::read_checkpoint(checkpoint_path(run_dir));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: cannot resume %s: %s\n", run_dir.c_str(), e.what());
        // A run stopped in its set-up wrote no checkpoint: say how to start it again (stopped_in_setup).
        if (!fs::exists(checkpoint_path(run_dir)) && fs::exists(run_dir + "/case.resolved.toml"))
            std::fprintf(stderr,
                         "  %s has no checkpoint (a run stopped before step 0 writes none; its log.txt says so): run "
                         "its case again, e.g. topple run %s/case.resolved.toml --out %s --force\n",
                         run_dir.c_str(), run_dir.c_str(), run_dir.c_str());
        return kExitInputError;
    }
    // The case as the run resolved it, from the checkpoint itself (the original file may have changed).
    const std::string case_path = run_dir + "/checkpoint/case.resume.toml";
    io::write_file_atomic(case_path, ck.case_toml);
    try {
        r.c = load_case(case_path, {}, CaseUse::resume);
    } catch (const InputError& e) {
        std::fprintf(stderr, "error: the case stored in the checkpoint does not load: %s\n", e.what());
        return kExitInputError;
    }
    // The case's name is that of the file the run was started from, which the resolved text's first line
    // names (`# Topple case "cases/x.toml", resolved: ...`): the summary and the plots keep it.
    if (const std::size_t q0 = ck.case_toml.find('"'); q0 != std::string::npos && q0 < ck.case_toml.find('\n')) {
        const std::size_t q1 = ck.case_toml.find('"', q0 + 1);
        if (q1 != std::string::npos) {
            r.c.file = ck.case_toml.substr(q0 + 1, q1 - q0 - 1);
            r.c.stem = fs::path(r.c.file).stem().string();
        }
    }
    r.case_toml = ck.case_toml;
    r.counters = ck.counters;
    r.log.open(run_dir + "/log.txt");
    r.threads = choose_threads(threads, r.c);

    // Settings and walls from the case; the state from the checkpoint.
    dem::DemSystem& s = r.sys;
    s = std::move(ck.system);
    r.checkpoint_step = s.step_index;
    try {
        restore_under_case(r.c, s);
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return kExitInputError;
    }
    r.log.info("topple resume {} at step {} of {} ({} threads)", run_dir, s.step_index, r.counters.steps_total,
               r.threads);

    // Outputs after the checkpoint are dropped: the resumed run writes them again, identically.
    if (r.c.fluid.enabled) {
        r.fluid.emplace(fluid_grid(r.c.fluid), fluid_settings(r.c.fluid), coupling_settings(r.c.fluid));
        try {
            r.fluid->restore_state(ck.fluid_state);
        } catch (const std::invalid_argument& e) {
            std::fprintf(stderr, "error: the checkpoint holds no fluid state of this case: %s\n", e.what());
            return kExitInputError;
        }
    }
    keep_rows_up_to(run_dir + "/series.csv", s.step_index, 0, series_header(r));
    r.pvd = io::PvdIndex::read(run_dir + "/particles.pvd");
    r.pvd.truncate_after(s.time);
    r.crack_pvd = io::PvdIndex::read(run_dir + "/cracks.pvd");
    r.crack_pvd.truncate_after(s.time);
    if (r.c.slope.enabled) {
        if (ck.scenario_state.size() != sizeof(SlopeRunState)) {
            std::fprintf(stderr, "error: the checkpoint holds no slope state of this topple (%zu bytes, expected %zu)\n",
                         ck.scenario_state.size(), sizeof(SlopeRunState));
            return kExitInputError;
        }
        SlopeRunState st;
        std::memcpy(&st, ck.scenario_state.data(), sizeof st);
        r.slope.emplace(r.c, s.balls);
        r.slope->protocol.restore(st.protocol);
        r.slope->report = st.report;
        r.slope->stage_start_cracks = st.stage_start_cracks;
        keep_rows_up_to(run_dir + "/stages.csv", s.step_index, 5, stages_header(*r.slope, r.c.fluid.enabled));
    }
    if (r.c.lab.test != LabTest::none) {
        r.lab.emplace(r.c.lab, lab_geometry(r.counters));
        const std::string curve = run_dir + "/stress_strain.csv";
        std::vector<LabSample> rows = LabMonitor::read_csv(curve, s.step_index);
        std::string text = LabMonitor::csv_header();
        for (const LabSample& x : rows) text += LabMonitor::csv_row(x);
        io::write_file_atomic(curve, text);
        r.lab->restore(std::move(rows));
    }
    return step_loop(r);
}

}  // namespace topple::scenario
