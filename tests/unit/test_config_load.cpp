// load_case and resolved_toml: values and defaults, round trip, --set overrides, every kind of error
// (with its file:line and key), the particle CSV, and a fuzz test that nothing but InputError escapes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

// GCC 12 reports a false -Wmaybe-uninitialized inside libstdc++'s <regex> at -O1 (the asan preset).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <regex>
#pragma GCC diagnostic pop

#include "topple/config/load_case.h"
#include "topple/config/particle_csv.h"
#include "topple/core/error.h"
#include "topple/core/rng.h"

namespace fs = std::filesystem;
using topple::Case;
using topple::InputError;
using topple::load_case;

namespace {

const fs::path data_dir = fs::path(TOPPLE_SOURCE_DIR) / "tests/unit/data/config";

std::string read_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

void write_text(const fs::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::binary);
    out << text;
}

/// A fresh folder for one test, holding a copy of the good case's CSV.
fs::path fresh_dir(const std::string& name) {
    const fs::path dir = fs::path(testing::TempDir()) / ("topple_config_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    fs::copy_file(data_dir / "good_particles.csv", dir / "good_particles.csv");
    return dir;
}

std::string good_text() { return read_text(data_dir / "good_case.toml"); }

/// Replaces the first occurrence of from in text (which must be there) by to.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << "fixture lacks: " << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return text;
}

/// The 1-based line of the first occurrence of needle in text.
int line_of(const std::string& text, const std::string& needle) {
    const auto at = text.find(needle);
    EXPECT_NE(at, std::string::npos) << needle;
    return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

/// Loads text as dir/name and returns the InputError it must throw.
InputError load_error(const fs::path& dir, const std::string& name, const std::string& text,
                      const std::vector<std::string>& overrides = {}) {
    const fs::path file = dir / name;
    write_text(file, text);
    try {
        load_case(file.string(), overrides);
    } catch (const InputError& e) {
        return e;
    }
    ADD_FAILURE() << "no InputError for " << name << ":\n" << text;
    return InputError("", 0, "", "");
}

void expect_vec3(const topple::Vec3& a, const topple::Vec3& b, const std::string& what) {
    EXPECT_EQ(a.x, b.x) << what;
    EXPECT_EQ(a.y, b.y) << what;
    EXPECT_EQ(a.z, b.z) << what;
}

/// Field by field, bitwise: the round trip must give exactly the same case. Case::file and stem name the
/// file read, and particles.file is written as its resolved path: those are compared by file_resolved (the
/// calibration's case paths likewise). Case::includes is not compared: the resolved text stands alone.
void expect_same_case(const Case& a, const Case& b) {
    EXPECT_EQ(a.run.name, b.run.name);
    EXPECT_EQ(a.run.steps, b.run.steps);
    EXPECT_EQ(a.run.seed, b.run.seed);
    EXPECT_EQ(a.run.threads, b.run.threads);
    expect_vec3(a.domain.min, b.domain.min, "domain.min");
    expect_vec3(a.domain.max, b.domain.max, "domain.max");
    ASSERT_EQ(a.materials.size(), b.materials.size());
    for (std::size_t i = 0; i < a.materials.size(); ++i) {
        EXPECT_EQ(a.materials[i].name, b.materials[i].name);
        EXPECT_EQ(a.materials[i].density, b.materials[i].density);
    }
    const auto &p = a.particles, &q = b.particles;
    EXPECT_EQ(p.source, q.source);
    EXPECT_EQ(p.file_resolved, q.file_resolved);
    EXPECT_EQ(p.material, q.material);
    EXPECT_EQ(p.method, q.method);
    EXPECT_EQ(p.count, q.count);
    EXPECT_EQ(p.porosity, q.porosity);
    EXPECT_EQ(p.radius_min, q.radius_min);
    EXPECT_EQ(p.radius_max, q.radius_max);
    expect_vec3(p.region_min, q.region_min, "region_min");
    expect_vec3(p.region_max, q.region_max, "region_max");
    ASSERT_EQ(p.initial.size(), q.initial.size());
    for (std::size_t i = 0; i < p.initial.size(); ++i) {
        EXPECT_EQ(p.initial[i].id, q.initial[i].id);
        expect_vec3(p.initial[i].x, q.initial[i].x, "x");
        expect_vec3(p.initial[i].v, q.initial[i].v, "v");
        expect_vec3(p.initial[i].w, q.initial[i].w, "w");
        EXPECT_EQ(p.initial[i].radius, q.initial[i].radius);
        EXPECT_EQ(p.initial[i].density, q.initial[i].density);
        EXPECT_EQ(p.initial[i].fixed, q.initial[i].fixed);
    }
    const auto &c = a.contact, &d = b.contact;
    EXPECT_EQ(c.model, d.model);
    EXPECT_EQ(c.stiffness, d.stiffness);
    EXPECT_EQ(c.kn, d.kn);
    EXPECT_EQ(c.ks, d.ks);
    EXPECT_EQ(c.emod, d.emod);
    EXPECT_EQ(c.kratio, d.kratio);
    EXPECT_EQ(c.friction, d.friction);
    EXPECT_EQ(c.damping_mode, d.damping_mode);
    EXPECT_EQ(c.damping_normal, d.damping_normal);
    EXPECT_EQ(c.damping_shear, d.damping_shear);
    EXPECT_EQ(c.dashpot_tension, d.dashpot_tension);
    EXPECT_EQ(c.rolling_friction, d.rolling_friction);
    ASSERT_EQ(a.fixed.size(), b.fixed.size());
    for (std::size_t i = 0; i < a.fixed.size(); ++i) {
        expect_vec3(a.fixed[i].min, b.fixed[i].min, "fixed min");
        expect_vec3(a.fixed[i].max, b.fixed[i].max, "fixed max");
    }
    EXPECT_EQ(a.repose.enabled, b.repose.enabled);
    EXPECT_EQ(a.repose.bin_width, b.repose.bin_width);
    EXPECT_EQ(a.repose.fit_low, b.repose.fit_low);
    EXPECT_EQ(a.repose.fit_high, b.repose.fit_high);
    EXPECT_EQ(a.repose.sectors, b.repose.sectors);
    ASSERT_EQ(a.walls.size(), b.walls.size());
    for (std::size_t i = 0; i < a.walls.size(); ++i) {
        const auto &v = a.walls[i], &w = b.walls[i];
        EXPECT_EQ(v.name, w.name);
        EXPECT_EQ(v.type, w.type);
        expect_vec3(v.point, w.point, "wall point");
        expect_vec3(v.normal, w.normal, "wall normal");
        expect_vec3(v.min, w.min, "wall min");
        expect_vec3(v.max, w.max, "wall max");
        expect_vec3(v.velocity, w.velocity, "wall velocity");
        EXPECT_EQ(v.friction, w.friction);
        EXPECT_EQ(v.rolling_friction, w.rolling_friction);
        EXPECT_EQ(v.servo_stress, w.servo_stress);
        EXPECT_EQ(v.servo_area, w.servo_area);
        EXPECT_EQ(v.servo_gain, w.servo_gain);
        EXPECT_EQ(v.servo_max_speed, w.servo_max_speed);
    }
    EXPECT_EQ(a.dem.timestep_auto, b.dem.timestep_auto);
    EXPECT_EQ(a.dem.timestep, b.dem.timestep);
    EXPECT_EQ(a.dem.safety_factor, b.dem.safety_factor);
    EXPECT_EQ(a.dem.local_damping, b.dem.local_damping);
    expect_vec3(a.dem.gravity, b.dem.gravity, "gravity");
    EXPECT_EQ(a.dem.skin, b.dem.skin);
    EXPECT_EQ(a.dem.max_overlap, b.dem.max_overlap);
    EXPECT_EQ(a.output.series_every, b.output.series_every);
    EXPECT_EQ(a.output.snapshot_every, b.output.snapshot_every);
    EXPECT_EQ(a.output.checkpoint_every, b.output.checkpoint_every);
    EXPECT_EQ(a.output.progress_seconds, b.output.progress_seconds);
    EXPECT_EQ(a.output.plots, b.output.plots);
    const auto &e = a.bonds, &f = b.bonds;
    EXPECT_EQ(e.enabled, f.enabled);
    EXPECT_EQ(e.gap_ratio, f.gap_ratio);
    EXPECT_EQ(e.radius_multiplier, f.radius_multiplier);
    EXPECT_EQ(e.emod, f.emod);
    EXPECT_EQ(e.kratio, f.kratio);
    EXPECT_EQ(e.tensile_strength, f.tensile_strength);
    EXPECT_EQ(e.tensile_strength_sd, f.tensile_strength_sd);
    EXPECT_EQ(e.cohesion, f.cohesion);
    EXPECT_EQ(e.cohesion_sd, f.cohesion_sd);
    EXPECT_EQ(e.friction_angle, f.friction_angle);
    EXPECT_EQ(e.moment_contribution, f.moment_contribution);
    ASSERT_EQ(a.joints.size(), b.joints.size());
    for (std::size_t i = 0; i < a.joints.size(); ++i) {
        const auto &j = a.joints[i], &k = b.joints[i];
        EXPECT_EQ(j.name, k.name);
        EXPECT_EQ(j.dip, k.dip) << j.name;
        EXPECT_EQ(j.dip_direction, k.dip_direction) << j.name;
        EXPECT_EQ(j.spacing, k.spacing);
        EXPECT_EQ(j.offset, k.offset);
        EXPECT_EQ(j.kn, k.kn);
        EXPECT_EQ(j.ks, k.ks);
        EXPECT_EQ(j.friction_angle, k.friction_angle) << j.name;
        EXPECT_EQ(j.dilation_angle, k.dilation_angle) << j.name;
        EXPECT_EQ(j.radius_multiplier, k.radius_multiplier);
        EXPECT_EQ(j.bonded, k.bonded);
        EXPECT_EQ(j.tensile_strength, k.tensile_strength);
        EXPECT_EQ(j.cohesion, k.cohesion);
        EXPECT_EQ(j.bonded_friction_angle, k.bonded_friction_angle) << j.name;
    }
    EXPECT_EQ(a.lab.test, b.lab.test);
    EXPECT_EQ(a.lab.shape, b.lab.shape);
    EXPECT_EQ(a.lab.width, b.lab.width);
    EXPECT_EQ(a.lab.height, b.lab.height);
    EXPECT_EQ(a.lab.platen_velocity, b.lab.platen_velocity);
    EXPECT_EQ(a.lab.stop_fraction, b.lab.stop_fraction);
    EXPECT_EQ(a.lab.max_strain, b.lab.max_strain);
    EXPECT_EQ(a.lab.grip_length, b.lab.grip_length);
    EXPECT_EQ(a.lab.normal_stresses, b.lab.normal_stresses);
    EXPECT_EQ(a.lab.shear_travel, b.lab.shear_travel);
    EXPECT_EQ(a.lab.depth, b.lab.depth);
    EXPECT_EQ(a.lab.platen_friction, b.lab.platen_friction);
    const auto &g = a.calibration, &h = b.calibration;
    EXPECT_EQ(g.enabled, h.enabled);
    EXPECT_EQ(g.ucs_case_resolved, h.ucs_case_resolved);
    EXPECT_EQ(g.brazilian_case_resolved, h.brazilian_case_resolved);
    EXPECT_EQ(g.young_modulus, h.young_modulus);
    EXPECT_EQ(g.poisson_ratio, h.poisson_ratio);
    EXPECT_EQ(g.ucs, h.ucs);
    EXPECT_EQ(g.tensile_strength, h.tensile_strength);
    EXPECT_EQ(g.tolerance, h.tolerance);
    EXPECT_EQ(g.max_iterations, h.max_iterations);
    EXPECT_EQ(g.ucs_specimens, h.ucs_specimens);
    EXPECT_EQ(g.brazilian_specimens, h.brazilian_specimens);
    EXPECT_EQ(g.tension_case_resolved, h.tension_case_resolved);
    EXPECT_EQ(g.tension_specimens, h.tension_specimens);
    EXPECT_EQ(g.target, h.target);
    EXPECT_EQ(g.direct_shear_case_resolved, h.direct_shear_case_resolved);
    EXPECT_EQ(g.joint_friction_angle_deg, h.joint_friction_angle_deg);
    EXPECT_EQ(g.joint_cohesion, h.joint_cohesion);
    EXPECT_EQ(g.direct_shear_specimens, h.direct_shear_specimens);
}

/// A case with generated particles, deformability stiffness and every optional key left out.
const char* minimal_generate_case = R"([run]
steps = 10

[domain]
min = [-1, -1, 0]
max = [1, 1, 3]

[materials.sand]
density = 2650

[particles]
source = "generate"
material = "sand"
radius_min = 0.01
radius_max = 0.02
region_min = [-0.5, -0.5, 0]
region_max = [0.5, 0.5, 1]
count = 500

[contact]
emod = 1e8
kratio = 2
)";

}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// Good cases

TEST(ConfigLoad, GoodCaseValuesAndDefaults) {
    const fs::path dir = fresh_dir("good");
    write_text(dir / "good.toml", good_text());
    const Case c = load_case((dir / "good.toml").string());
    EXPECT_EQ(c.file, (dir / "good.toml").string());
    EXPECT_EQ(c.stem, "good");
    EXPECT_EQ(c.run.name, "good_case");
    EXPECT_EQ(c.run.steps, 2000);
    EXPECT_EQ(c.run.seed, 7u);
    EXPECT_EQ(c.run.threads, 0);
    expect_vec3(c.domain.max, {0.1, 0.1, 0.2}, "domain.max");
    ASSERT_EQ(c.materials.size(), 2u);
    EXPECT_EQ(c.materials[0].name, "glass");  // sorted by name
    EXPECT_EQ(c.materials[0].density, 2500.0);
    EXPECT_EQ(c.materials[1].name, "steel");
    EXPECT_EQ(c.materials[1].density, 7850.0);  // an integer where a float is expected

    EXPECT_EQ(c.particles.source, topple::ParticleSource::csv);
    EXPECT_EQ(c.particles.file, "good_particles.csv");
    EXPECT_EQ(c.particles.file_resolved, fs::absolute(dir / "good_particles.csv").lexically_normal().string());
    ASSERT_EQ(c.particles.initial.size(), 5u);
    for (std::size_t i = 0; i < 5; ++i) {
        EXPECT_EQ(c.particles.initial[i].id, static_cast<long long>(i));  // no id column: row index
        EXPECT_EQ(c.particles.initial[i].density, 2500.0);                // no density column: material's
    }
    EXPECT_EQ(c.particles.initial[1].radius, 0.006);
    EXPECT_EQ(c.particles.initial[1].v.z, -0.1);
    EXPECT_EQ(c.particles.initial[4].x.z, 0.08);

    EXPECT_EQ(c.contact.model, "linear");
    EXPECT_EQ(c.contact.stiffness, topple::StiffnessMode::direct);
    EXPECT_EQ(c.contact.kn, 1e5);
    EXPECT_EQ(c.contact.ks, 5e4);
    EXPECT_EQ(c.contact.friction, 0.5);
    EXPECT_EQ(c.contact.damping_mode, topple::DampingMode::critical);
    EXPECT_EQ(c.contact.damping_normal, 0.2);
    EXPECT_EQ(c.contact.damping_shear, 0.1);
    EXPECT_TRUE(c.contact.dashpot_tension);

    ASSERT_EQ(c.walls.size(), 2u);
    EXPECT_EQ(c.walls[0].name, "floor");
    EXPECT_EQ(c.walls[0].type, topple::WallType::plane);
    expect_vec3(c.walls[0].normal, {0, 0, 1}, "normalised");
    expect_vec3(c.walls[0].velocity, {0, 0, 0}, "default velocity");
    EXPECT_EQ(c.walls[0].friction, -1.0);  // as contact.friction
    EXPECT_EQ(c.walls[1].type, topple::WallType::box);
    EXPECT_EQ(c.walls[1].friction, 0.0);

    EXPECT_FALSE(c.dem.timestep_auto);
    EXPECT_EQ(c.dem.timestep, 1e-5);
    EXPECT_EQ(c.dem.safety_factor, 0.8);
    EXPECT_EQ(c.dem.local_damping, 0.0);
    EXPECT_EQ(c.dem.skin, 0.0);
    EXPECT_EQ(c.dem.max_overlap, 0.5);
    EXPECT_EQ(c.output.series_every, 50);
    EXPECT_EQ(c.output.snapshot_every, 0);
    EXPECT_EQ(c.output.checkpoint_every, 0);
    EXPECT_EQ(c.output.progress_seconds, 10.0);
    EXPECT_TRUE(c.output.plots);
}

TEST(ConfigLoad, MinimalGenerateCaseDefaults) {
    const fs::path dir = fresh_dir("minimal");
    write_text(dir / "pile-1.toml", minimal_generate_case);
    const Case c = load_case((dir / "pile-1.toml").string());
    EXPECT_EQ(c.run.name, "pile-1");  // the file's stem
    EXPECT_EQ(c.run.seed, 1u);
    EXPECT_EQ(c.particles.source, topple::ParticleSource::generate);
    EXPECT_EQ(c.particles.method, topple::PackingMethod::deposition);
    EXPECT_EQ(c.particles.count, 500);
    EXPECT_TRUE(c.particles.initial.empty());  // the packing code generates them
    EXPECT_EQ(c.contact.stiffness, topple::StiffnessMode::deformability);
    EXPECT_EQ(c.contact.emod, 1e8);
    EXPECT_EQ(c.contact.kratio, 2.0);
    EXPECT_EQ(c.contact.friction, 0.0);
    EXPECT_EQ(c.contact.damping_mode, topple::DampingMode::none);
    EXPECT_TRUE(c.walls.empty());
    EXPECT_TRUE(c.dem.timestep_auto);
    expect_vec3(c.dem.gravity, {0, 0, -9.81}, "default gravity");
    EXPECT_EQ(c.output.series_every, 100);
}

TEST(ConfigLoad, ParticleCsvWithAllColumnsInAnyOrder) {
    const fs::path dir = fresh_dir("csv_all");
    write_text(dir / "p.csv",
               "wz, radius,id,x,y,z,density,vx,vy,vz,wx,wy\r\n"
               "1,0.01,17,0.5,0.5,0.5,3000,1,2,3,4,5\r\n"
               "\r\n"
               "0,0.02,3,0.2,0.3,+0.4,2000,0,0,0,0,0\r\n");
    topple::DomainSection domain{{0, 0, 0}, {1, 1, 1}};
    const auto balls = topple::load_particle_csv((dir / "p.csv").string(), 999, domain);
    ASSERT_EQ(balls.size(), 2u);
    EXPECT_EQ(balls[0].id, 17);
    EXPECT_EQ(balls[0].radius, 0.01);
    EXPECT_EQ(balls[0].density, 3000.0);
    expect_vec3(balls[0].v, {1, 2, 3}, "v");
    expect_vec3(balls[0].w, {4, 5, 1}, "w");
    EXPECT_EQ(balls[1].id, 3);
    EXPECT_EQ(balls[1].x.z, 0.4);
}

TEST(ConfigLoad, LargeCsvOfTheRepositoryLoads) {
    const fs::path dir = fresh_dir("large");
    const std::string text = R"([run]
steps = 1
[domain]
min = [0, 0, 0]
max = [0.24, 0.06, 0.3]
[materials.glass]
density = 2380
[particles]
source = "csv"
material = "glass"
file = ")" + (fs::path(TOPPLE_SOURCE_DIR) / "cases/data/settled_bed.csv").string() +
                             R"("
[contact]
kn = 1e5
ks = 1e5
)";
    write_text(dir / "bed.toml", text);
    const Case c = load_case((dir / "bed.toml").string());
    EXPECT_EQ(c.particles.initial.size(), 25555u);
    EXPECT_EQ(c.particles.initial[0].id, 1);
}

// ---------------------------------------------------------------------------------------------------------------
// Round trip

TEST(ConfigLoad, ResolvedTomlRoundTrip) {
    const fs::path dir = fresh_dir("roundtrip");
    write_text(dir / "good.toml", good_text());
    const Case a = load_case((dir / "good.toml").string());
    const std::string text = resolved_toml(a);
    // Saved elsewhere (as a run saves it below runs/): the CSV path must still resolve.
    fs::create_directories(dir / "runs/good_case");
    write_text(dir / "runs/good_case/case.resolved.toml", text);
    const Case b = load_case((dir / "runs/good_case/case.resolved.toml").string());
    expect_same_case(a, b);
    // From the resolved text on, the text itself is stable (the first line names the file read).
    const std::string again = resolved_toml(b);
    write_text(dir / "again.toml", again);
    const std::string third = resolved_toml(load_case((dir / "again.toml").string()));
    EXPECT_EQ(third.substr(third.find('\n')), again.substr(again.find('\n')));
    EXPECT_NE(text.find("safety_factor = 0.8"), std::string::npos) << text;  // defaults written out
    EXPECT_EQ(text.find("0.02,0.02"), std::string::npos) << "no particle list in the resolved case";
}

TEST(ConfigLoad, ServoWallResolvesAndRoundTrips) {
    // A plane wall under servo control (dem/walls.h): its keys load, default and round-trip; the resolved text
    // gives it no velocity (the servo's own).
    const fs::path dir = fresh_dir("servo_wall");
    const std::string lid = "\n[[walls]]\nname = \"lid\"\ntype = \"plane\"\npoint = [0.0, 0.0, 0.09]\n"
                            "normal = [0.0, 0.0, -1.0]\nservo_stress = 2.5e3\nservo_area = 0.01\nservo_max_speed = 0.2\n";
    write_text(dir / "servo.toml", good_text() + lid);
    const Case a = load_case((dir / "servo.toml").string());
    const topple::WallSpec& w = a.walls.back();
    EXPECT_EQ(w.name, "lid");
    EXPECT_EQ(w.servo_stress, 2.5e3);
    EXPECT_EQ(w.servo_area, 0.01);
    EXPECT_EQ(w.servo_gain, 0.5);  // the default
    EXPECT_EQ(w.servo_max_speed, 0.2);
    const std::string text = resolved_toml(a);
    write_text(dir / "servo.resolved.toml", text);
    expect_same_case(a, load_case((dir / "servo.resolved.toml").string()));
    const std::string lid_text = text.substr(text.find("name = \"lid\""));
    EXPECT_EQ(lid_text.substr(0, lid_text.find("[[")).find("velocity"), std::string::npos) << lid_text;
}

TEST(ConfigLoad, ResolvedTomlRoundTripOfGeneratedCases) {
    const fs::path dir = fresh_dir("roundtrip_gen");
    const std::string radius_expansion =
        replaced(minimal_generate_case, "count = 500", "method = \"radius_expansion\"\nporosity = 0.35");
    const std::vector<std::pair<std::string, std::vector<std::string>>> variants = {
        {minimal_generate_case, {}},
        {radius_expansion, {}},
        {minimal_generate_case,
         {"contact.damping_mode=\"gamma\"", "contact.damping_normal=12.5", "contact.dashpot_tension=false",
          "dem.skin=0.0011", "dem.local_damping=0.7", "dem.gravity=[0.1, -2e-3, -1.0e1]", "run.threads=3",
          "dem.timestep=1.2345678901234567e-5"}},
        {std::string(minimal_generate_case) +
             "\n[[fixed]]\nmin = [-1, -1, 0]\nmax = [1, 1, 0.05]\n\n[repose]\nbin_width = 4e-3\nsectors = 6\n",
         {"contact.rolling_friction=0.15"}},
    };
    for (const auto& [text, sets] : variants) {
        write_text(dir / "gen.toml", text);
        const Case a = load_case((dir / "gen.toml").string(), sets);
        write_text(dir / "gen.resolved.toml", resolved_toml(a));
        const Case b = load_case((dir / "gen.resolved.toml").string());
        expect_same_case(a, b);
    }
}

TEST(ConfigLoad, RoundTripKeepsAnAwkwardNormalBitwise) {
    const fs::path dir = fresh_dir("normal");
    const std::string text = replaced(good_text(), "normal = [0, 0, 2]", "normal = [0.3, -0.7, 0.11]");
    write_text(dir / "good.toml", text);
    const Case a = load_case((dir / "good.toml").string());
    EXPECT_NEAR(topple::norm(a.walls[0].normal), 1.0, 1e-15);
    write_text(dir / "again.toml", resolved_toml(a));
    expect_same_case(a, load_case((dir / "again.toml").string()));
}

// ---------------------------------------------------------------------------------------------------------------
// Overrides

TEST(ConfigLoad, OverridesSetValues) {
    const fs::path dir = fresh_dir("overrides");
    write_text(dir / "good.toml", good_text());
    const Case c = load_case(
        (dir / "good.toml").string(),
        {"dem.timestep=2e-5", "run.name=\"x\"", "dem.gravity=[0,0,-5]", "output.plots = false", "walls[1].friction=0.3",
         "dem.safety_factor=0.5", "run.name=plain_text", "materials.glass.density=2600", "output.progress_seconds=1"});
    EXPECT_EQ(c.dem.timestep, 2e-5);
    EXPECT_EQ(c.run.name, "plain_text");  // not TOML: taken as a string; the later override wins
    expect_vec3(c.dem.gravity, {0, 0, -5}, "gravity");
    EXPECT_FALSE(c.output.plots);
    EXPECT_EQ(c.walls[1].friction, 0.3);
    EXPECT_EQ(c.dem.safety_factor, 0.5);
    EXPECT_EQ(c.particles.initial[0].density, 2600.0);
    EXPECT_EQ(c.output.progress_seconds, 1.0);
}

TEST(ConfigLoad, OverrideErrorsNameSet) {
    const fs::path dir = fresh_dir("override_errors");
    const std::string text = good_text();
    struct Bad {
        std::string set, key, message;
    };
    const std::vector<Bad> bad = {
        {"dem.timestpe=1e-5", "dem.timestpe", "unknown key \\(did you mean 'timestep'\\?\\)"},
        {"dme.timestep=1e-5", "dme", "unknown key \\(did you mean 'dem'\\?\\)"},
        {"dem.timestep=-1", "dem.timestep", "value -1 is out of range: allowed > 0 s"},
        {"run.steps=1.5", "run.steps", "expected an integer, found float 1.5"},
        {"walls[5].friction=0.1", "walls[5].friction", "'walls' has 2 elements: index 5 does not exist"},
        {"run.steps.x=1", "run.steps.x", "'run.steps' is not a table"},
        {"walls.1.friction=0.1", "walls.1.friction", "'walls' is an array of tables: index it, e.g. walls\\[1\\]\\.friction"},
        {"walls.friction=0.1", "walls.friction", "'walls' is an array of tables: index it, e.g. walls\\[0\\]\\.friction"},
        {"dem..timestep=1", "dem..timestep", "malformed key path"},
        {"dem.timestep", "", "is not of the form key.path=value"},
    };
    for (const Bad& b : bad) {
        SCOPED_TRACE(b.set);
        const InputError e = load_error(dir, "good.toml", text, {b.set});
        EXPECT_EQ(e.file(), "--set") << b.set << ": " << e.what();
        EXPECT_EQ(e.line(), 0) << b.set;
        EXPECT_EQ(e.key(), b.key) << b.set << ": " << e.what();
        EXPECT_TRUE(std::regex_search(e.what(), std::regex(b.message))) << b.set << ": " << e.what();
    }
    // Not TOML and not a valid string either (bytes that are not UTF-8): still an InputError at --set.
    const InputError e = load_error(dir, "good.toml", text, {"run.name=\xff\xfe"});
    EXPECT_EQ(e.file(), "--set") << e.what();
}

// ---------------------------------------------------------------------------------------------------------------
// Errors in the case file: each names the file, the line of the offending key (or of its table) and the key.

TEST(ConfigLoad, ErrorsNameFileLineAndKey) {
    const fs::path dir = fresh_dir("errors");
    const std::string good = good_text();
    struct Bad {
        std::string from, to;  ///< one edit of the good case
        std::string line_of;   ///< text on the line the error must name ("" = no line)
        std::string key, message;
    };
    const std::vector<Bad> bad = {
        // malformed TOML
        {"steps = 2000", "steps = 2000 2000", "steps = 2000 2000", "", "malformed TOML"},
        {"[dem]", "[dem", "[dem", "", "malformed TOML"},
        {"seed = 7", "seed = 7\nseed = 8", "seed = 8", "", "malformed TOML"},
        // unknown keys, with did-you-mean when close
        {"seed = 7", "sede = 7", "sede = 7", "run.sede", "unknown key \\(did you mean 'seed'\\?\\); allowed here:"},
        {"[output]", "[outptu]", "[outptu]", "outptu", "unknown key \\(did you mean 'output'\\?\\)"},
        {"friction = 0.5", "frobnicate = 0.5", "frobnicate", "contact.frobnicate", "unknown key; allowed here"},
        {"damping_shear = 0.1", "damping_shear = 0.1\nextra = 1", "extra = 1", "contact.extra", "unknown key"},
        {"friction = 0.0", "friction = 0.0\nnormal = [0, 0, 1]", "normal = [0, 0, 1]\n", "walls[1].normal",
         "not used with type = \"box\""},
        // wrong types
        {"steps = 2000", "steps = 1.5", "steps = 1.5", "run.steps", "expected an integer, found float 1.5"},
        {"steps = 2000", "steps = \"many\"", "steps =", "run.steps", "expected an integer, found string \"many\""},
        {"density = 2500.0", "density = \"heavy\"", "density = \"heavy\"", "materials.glass.density",
         "expected a float \\(an integer is accepted\\), found string"},
        {"gravity = [0, 0, -9.81]", "gravity = [0, -9.81]", "gravity =", "dem.gravity",
         "expected an array of 3 numbers \\[x, y, z\\], found array of 2 values"},
        {"gravity = [0, 0, -9.81]", "gravity = [0, \"down\", -9.81]", "gravity =", "dem.gravity",
         "component y: expected a number"},
        {"series_every = 50", "series_every = true", "series_every", "output.series_every", "expected an integer"},
        {"[output]", "[output]\nplots = 1", "plots = 1", "output.plots", "expected a boolean"},
        {"[run]\nname = \"good_case\"\nsteps = 2000\nseed = 7\n", "run = 3\n", "run = 3", "run",
         "expected a table, found integer 3"},
        {"steps = 2000", "steps = 2000\nname2 = nan", "name2", "run.name2", "unknown key"},
        {"gravity = [0, 0, -9.81]", "gravity = [0, 0, nan]", "gravity =", "dem.gravity", "not a finite number"},
        // missing required keys
        {"steps = 2000\n", "", "[run]", "run.steps", "required key is missing"},
        {"[domain]\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.2]\n", "", "", "domain", "required key is missing"},
        {"source = \"csv\"\n", "", "[particles]", "particles.source", "required key is missing"},
        {"kn = 1.0e5\nks = 5.0e4\n", "", "[contact]", "contact.kn", "give the stiffness as kn and ks"},
        {"name = \"floor\"\n", "", "[[walls]]", "walls[0].name", "required key is missing"},
        // ranges
        {"steps = 2000", "steps = -1", "steps = -1", "run.steps", "value -1 is out of range: allowed >= 0"},
        {"seed = 7", "seed = -7", "seed = -7", "run.seed", "out of range: allowed >= 0"},
        {"density = 7850", "density = 0", "density = 0", "materials.steel.density", "allowed > 0 kg/m3"},
        {"friction = 0.5", "friction = -0.5", "friction = -0.5", "contact.friction", "allowed >= 0"},
        {"damping_normal = 0.2", "damping_normal = 1.0", "damping_normal", "contact.damping_normal",
         "allowed \\[0, 1\\) \\(ratio of critical damping\\)"},
        {"series_every = 50", "series_every = 0", "series_every", "output.series_every", "allowed >= 1"},
        {"[dem]", "[dem]\nsafety_factor = 1.5", "safety_factor", "dem.safety_factor", "allowed \\(0, 1\\]"},
        {"[dem]", "[dem]\nlocal_damping = 1", "local_damping", "dem.local_damping", "allowed \\[0, 1\\)"},
        {"[dem]", "[dem]\nmax_overlap = 0", "max_overlap", "dem.max_overlap", "allowed \\(0, 1\\]"},
        {"[dem]", "[dem]\nskin = 0.006", "skin", "dem.skin", "allowed \\[0, 0.0056\\) m \\(must be below the mean"},
        {"[output]", "[output]\nprogress_seconds = 0", "progress_seconds", "output.progress_seconds", "allowed > 0 s"},
        {"friction = 0.0", "friction = -1.0", "friction = -1.0", "walls[1].friction", "allowed >= 0"},
        // choices and names
        {"damping_mode = \"critical\"", "damping_mode = \"critcal\"", "damping_mode", "contact.damping_mode",
         "value \"critcal\" is not allowed \\(did you mean 'critical'\\?\\): allowed \"none\", \"critical\", "
         "\"gamma\""},
        {"[contact]", "[contact]\nmodel = \"hertz\"", "model =", "contact.model", "allowed \"linear\""},
        {"type = \"plane\"", "type = \"sphere\"", "type = \"sphere\"", "walls[0].type", "not allowed"},
        {"name = \"good_case\"", "name = \"a/b\"", "name = \"a/b\"", "run.name", "only A-Z a-z 0-9 _ . -"},
        {"name = \"good_case\"", "name = \"..\"", "name = \"..\"", "run.name", "not . or .."},
        {"[materials.steel]", "[materials.\"stain less\"]", "[materials.", "materials.\"stain less\"",
         "a material name uses only"},
        {"material = \"glass\"", "material = \"glas\"", "material = \"glas\"", "particles.material",
         "names no material \\(did you mean 'glass'\\?\\); materials defined: glass, steel"},
        {"[materials.steel]\ndensity = 7850\n\n[materials.glass]\ndensity = 2500.0\n", "[materials]\n", "[materials]",
         "materials", "at least one material is required"},
        {"timestep = 1e-5", "timestep = \"fast\"", "\"fast\"", "dem.timestep", "give \"auto\" or a float > 0 s"},
        // consistency
        {"max = [0.1, 0.1, 0.2]", "max = [0.1, 0.1, -0.2]", "max = [0.1, 0.1, -0.2]", "domain.max",
         "must exceed min \\[0, 0, 0\\] in every component \\(z: -0.2 <= 0\\)"},
        {"max = [0.1, 0.1, 0.2]\nfriction", "max = [0.1, -1, 0.2]\nfriction", "max = [0.1, -1, 0.2]", "walls[1].max",
         "must exceed min"},
        {"normal = [0, 0, 2]", "normal = [0, 0, 0]", "normal = [0, 0, 0]", "walls[0].normal", "zero length"},
        {"name = \"box\"", "name = \"floor\"", "name = \"floor\"\ntype = \"box\"", "walls[1].name",
         "value \"floor\" is used by walls\\[0\\] too"},
        {"kn = 1.0e5", "kn = 1.0e5\nemod = 1e9", "emod = 1e9", "contact.emod", "not both: found kn and emod"},
        {"ks = 5.0e4\n", "", "[contact]", "contact.ks", "direct stiffness needs both kn and ks"},
        {"kn = 1.0e5\nks = 5.0e4", "emod = 1e9", "[contact]", "contact.kratio", "needs both emod and kratio"},
        {"damping_mode = \"critical\"", "damping_mode = \"none\"", "damping_normal", "contact.damping_normal",
         "not used with damping_mode = \"none\""},
        {"timestep = 1e-5", "timestep = 1e-3", "timestep = 1e-3", "dem.timestep",
         "value 0.001 is out of range: allowed \\(0, 9.34\\d*e-05\\] s \\(stability limit "
         "sqrt\\(m_min/\\(kn\\+ks\\)\\)"},
        {"timestep = 1e-5", "timestep = 0", "timestep = 0", "dem.timestep", "allowed > 0 s"},
        {"source = \"csv\"", "source = \"csv\"\ncount = 5", "count = 5", "particles.count",
         "not used with source = \"csv\""},
        {"file = \"good_particles.csv\"", "file = \"missing.csv\"", "file = \"missing.csv\"", "particles.file",
         "cannot open the particle CSV file .*missing.csv: no such file"},
    };
    for (const Bad& b : bad) {
        const std::string text = replaced(good, b.from, b.to);
        const InputError e = load_error(dir, "case.toml", text);
        const std::string what = e.what();
        EXPECT_EQ(e.file(), (dir / "case.toml").string()) << what;
        EXPECT_EQ(e.line(), b.line_of.empty() ? 0 : line_of(text, b.line_of)) << what;
        EXPECT_EQ(e.key(), b.key) << what;
        EXPECT_TRUE(std::regex_search(what, std::regex(b.message))) << "expected /" << b.message << "/ in:\n" << what;
        // The message shows file:line first, as an editor or terminal can jump to it.
        const std::string where = e.line() > 0 ? e.file() + ":" + std::to_string(e.line()) + ": " : e.file() + ": ";
        EXPECT_EQ(what.rfind(where, 0), 0u) << what;
    }
}

TEST(ConfigLoad, DeformabilityStabilityLimitUsesTheSmallestBall) {
    const fs::path dir = fresh_dir("deform_limit");
    // r = 0.01, rho = 2650: m = 4/3 pi r^3 rho; kn = pi r E / 2, ks = kn / 2.
    const double pi = std::numbers::pi;
    const double r = 0.01, m = 4.0 / 3.0 * pi * r * r * r * 2650, kn = pi * r * 1e8 / 2;
    const double limit = std::sqrt(m / (kn + kn / 2));
    auto with_timestep = [](double dt) {
        char line[64];
        std::snprintf(line, sizeof line, "[dem]\ntimestep = %.17g\n", dt);
        return std::string(minimal_generate_case) + line;
    };
    const std::string text = with_timestep(limit * 1.01);
    const InputError e = load_error(dir, "gen.toml", text);
    EXPECT_EQ(e.key(), "dem.timestep");
    char expected[64];
    std::snprintf(expected, sizeof expected, "(0, %.6g] s", limit);
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what() << " / " << expected;
    write_text(dir / "ok.toml", with_timestep(limit * 0.99));
    EXPECT_NO_THROW(load_case((dir / "ok.toml").string()));
}

TEST(ConfigLoad, GenerateErrors) {
    const fs::path dir = fresh_dir("generate_errors");
    const std::string good = minimal_generate_case;
    struct Bad {
        std::string from, to, key, message;
    };
    const std::vector<Bad> bad = {
        {"radius_min = 0.01", "radius_min = -0.01", "particles.radius_min",
         "value -0.01 is out of range: allowed > 0 m"},
        {"radius_max = 0.02", "radius_max = 0.005", "particles.radius_max",
         "allowed >= 0.01 m \\(must be >= radius_min"},
        {"region_min = [-0.5, -0.5, 0]", "region_min = [-0.5, -1.5, 0]", "particles.region_min",
         "outside the domain .* in y"},
        {"region_max = [0.5, 0.5, 1]", "region_max = [0.5, 0.5, 4]", "particles.region_max", "outside the domain"},
        {"region_max = [0.5, 0.5, 1]", "region_max = [0.5, 0.5, 0.03]", "particles.region_max",
         "wider than 2\\*radius_max = 0.04 m .* in z it spans 0.03 m"},
        {"count = 500", "count = 0", "particles.count", "allowed >= 1"},
        {"count = 500\n", "", "particles.count", "required key is missing"},
        {"count = 500", "count = 500\nporosity = 0.3", "particles.porosity", "not used with source = \"generate\""},
        {"count = 500", "method = \"radius_expansion\"\nporosity = 0.1", "particles.porosity",
         "allowed \\[0.2, 0.95\\]"},
        {"count = 500", "method = \"radius_expansion\"\ncount = 3", "particles.count",
         "not used with source = \"generate\" and method = \"radius_expansion\""},
        {"count = 500", "method = \"random\"", "particles.method", "allowed \"deposition\", \"radius_expansion\""},
        {"count = 500", "file = \"x.csv\"", "particles.file", "not used with source = \"generate\""},
        {"kratio = 2", "kratio = 0", "contact.kratio", "allowed > 0 \\(kn/ks\\)"},
        {"emod = 1e8", "emod = -1e8", "contact.emod", "allowed > 0 Pa"},
    };
    for (const Bad& b : bad) {
        const std::string text = replaced(good, b.from, b.to);
        const InputError e = load_error(dir, "gen.toml", text);
        EXPECT_EQ(e.key(), b.key) << e.what();
        EXPECT_GT(e.line(), 0) << e.what();
        EXPECT_TRUE(std::regex_search(e.what(), std::regex(b.message))) << "expected /" << b.message << "/ in:\n"
                                                                        << e.what();
    }
}

TEST(ConfigLoad, MissingAndUnreadableCaseFiles) {
    const fs::path dir = fresh_dir("missing_case");
    try {
        load_case((dir / "nope.toml").string());
        FAIL();
    } catch (const InputError& e) {
        EXPECT_EQ(e.file(), (dir / "nope.toml").string());
        EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos) << e.what();
    }
    EXPECT_THROW(load_case(dir.string()), InputError);  // a folder
    const InputError e = load_error(dir, "deep.toml", "a = " + std::string(100000, '[') + "\n");
    EXPECT_EQ(e.line(), 1);
    EXPECT_NE(std::string(e.what()).find("nested deeper"), std::string::npos) << e.what();
    const InputError empty = load_error(dir, "empty.toml", "");
    EXPECT_EQ(empty.key(), "run");
    EXPECT_EQ(empty.line(), 0);
}

// ---------------------------------------------------------------------------------------------------------------
// The particle CSV: each error names the CSV file, its 1-based line (the header is line 1) and the column.

TEST(ConfigLoad, CsvErrors) {
    const fs::path dir = fresh_dir("csv_errors");
    struct Bad {
        std::string csv;
        int line;
        std::string message;
    };
    const std::vector<Bad> bad = {
        {"", 1, "empty file: expected a header line naming at least x,y,z,radius"},
        {"\n\n", 1, "empty file"},
        {"x,y,z\n0.02,0.02,0.02\n", 1, "header: required column 'radius' missing"},
        {"x,y,z,radius,colour\n", 1, "header: column 'colour' is unknown"},
        {"x,y,z,raduis\n", 1, "column 'raduis' is unknown \\(did you mean 'radius'\\?\\)"},
        {"x,y,z,radius,x\n", 1, "column 'x' appears twice"},
        {"x,y,z,radius\n", 1, "a header but no particle rows"},
        {"x,y,z,radius\n0.02,0.02,0.02,0.005\n0.05,0.02,0.005\n", 3, "3 fields but the header has 4 columns"},
        {"x,y,z,radius\n0.02,0.02,0.02,0.005,1\n", 2, "5 fields but the header has 4 columns"},
        {"x,y,z,radius\n0.02,0.02,abc,0.005\n", 2, "column 'z': 'abc' is not a number"},
        {"x,y,z,radius\n0.02,0.02,,0.005\n", 2, "column 'z': '' is not a number"},
        {"x,y,z,radius\n0.02,0.02,0.02,0.005x\n", 2, "column 'radius': '0.005x' is not a number"},
        {"x,y,z,radius\n0.02,nan,0.02,0.005\n", 2, "column 'y': value nan is not a finite number"},
        {"x,y,z,radius,vx\n0.02,0.02,0.02,0.005,-inf\n", 2, "column 'vx': value -inf is not a finite number"},
        {"x,y,z,radius\n0.02,0.02,0.02,1e999\n", 2, "column 'radius': value 1e999 is not a finite number"},
        {"x,y,z,radius\n0.02,0.02,0.02,0.005\n0.02,0.02,0.02,-0.005\n", 3,
         "column 'radius' \\(particle id 1\\): value -0.005 is out of range: allowed > 0 m"},
        {"x,y,z,radius\n0.02,0.02,0.02,0\n", 2, "column 'radius' \\(particle id 0\\): value 0 is out of range"},
        {"x,y,z,radius,density\n0.02,0.02,0.02,0.005,0\n", 2, "column 'density' \\(particle id 0\\): value 0"},
        {"id,x,y,z,radius\n4,0.02,0.02,0.02,0.005\n5,0.05,0.02,0.02,0.005\n4,0.08,0.02,0.02,0.005\n", 4,
         "column 'id': id 4 is used twice \\(first on line 2\\)"},
        {"id,x,y,z,radius\n1.5,0.02,0.02,0.02,0.005\n", 2, "column 'id': '1.5' is not an integer"},
        {"id,x,y,z,radius\n-3,0.02,0.02,0.02,0.005\n", 2, "column 'id': value -3 is out of range"},
        {"id,x,y,z,radius\n9,0.02,0.02,0.02,0.005\n8,0.02,0.02,0.5,0.005\n", 3,
         "particle id 8: centre \\[0.02, 0.02, 0.5\\] is outside the domain \\(min \\[0, 0, 0\\], max \\[0.1, 0.1, "
         "0.2\\]\\)"},
    };
    const std::string text = good_text();
    for (const Bad& b : bad) {
        write_text(dir / "good_particles.csv", b.csv);
        const InputError e = load_error(dir, "case.toml", text);
        const std::string csv = fs::absolute(dir / "good_particles.csv").lexically_normal().string();
        EXPECT_EQ(e.file(), csv) << e.what();
        EXPECT_EQ(e.line(), b.line) << e.what();
        EXPECT_TRUE(std::regex_search(e.what(), std::regex(b.message))) << "expected /" << b.message << "/ in:\n"
                                                                        << e.what();
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Bonds, joints, lab tests, calibration and include

namespace {

constexpr double deg = std::numbers::pi / 180.0;

/// [bonds] with only its required keys.
const char* bonds_required = R"(
[bonds]
emod = 2e8
tensile_strength = 1e6
cohesion = 3e6
)";

/// A UCS lab case with every optional key left out.
const char* minimal_lab_case = R"([run]
seed = 9

[lab]
test = "ucs"
width = 0.02
height = 0.04
platen_velocity = 0.05

[materials.rock]
density = 2650

[particles]
source = "generate"
material = "rock"
radius_min = 0.0008
radius_max = 0.0012

[contact]
emod = 1e8
kratio = 2.5

[bonds]
emod = 1e8
tensile_strength = 1e6
cohesion = 2e6
)";

/// A calibration case naming the two lab cases written beside it by write_lab_pair.
const char* minimal_calibration_case = R"([run]
seed = 4

[calibration]
ucs_case = "labs/ucs.toml"
brazilian_case = "labs/brazilian.toml"
young_modulus = 2.4e9
poisson_ratio = 0.16
ucs = 5.6e6
tensile_strength = 1.4e6
)";

void write_lab_pair(const fs::path& dir) {
    fs::create_directories(dir / "labs");
    write_text(dir / "labs/ucs.toml", minimal_lab_case);
    write_text(dir / "labs/brazilian.toml", replaced(minimal_lab_case, "test = \"ucs\"", "test = \"brazilian\""));
    write_text(dir / "labs/tension.toml", replaced(minimal_lab_case, "test = \"ucs\"", "test = \"tension\""));
}

}  // namespace

TEST(ConfigLoad, BondsAndJointsDefaultsAndRadians) {
    const fs::path dir = fresh_dir("bonds_joints");
    const std::string text = std::string(minimal_generate_case) + bonds_required + R"(
[[joints]]
name = "bedding"
dip = 60
kn = 1e10
ks = 5e9
friction_angle = 30

[[joints]]
name = "cross"
dip = 90.0
dip_direction = 270
spacing = 0.05
offset = -0.01
kn = 2e10
ks = 1e10
friction_angle = 35
dilation_angle = 5
radius_multiplier = 0.5
bonded = true
tensile_strength = 1e5
)";
    write_text(dir / "bj.toml", text);
    const Case c = load_case((dir / "bj.toml").string());
    const auto& b = c.bonds;
    EXPECT_TRUE(b.enabled);
    EXPECT_EQ(b.gap_ratio, 0.1);
    EXPECT_EQ(b.radius_multiplier, 1.0);
    EXPECT_EQ(b.emod, 2e8);
    EXPECT_EQ(b.kratio, 1.0);
    EXPECT_EQ(b.tensile_strength, 1e6);
    EXPECT_EQ(b.tensile_strength_sd, 0.0);
    EXPECT_EQ(b.cohesion, 3e6);
    EXPECT_EQ(b.cohesion_sd, 0.0);
    EXPECT_EQ(b.friction_angle, 0.0);
    EXPECT_EQ(b.moment_contribution, 1.0);

    ASSERT_EQ(c.joints.size(), 2u);
    const auto& j = c.joints[0];
    EXPECT_EQ(j.name, "bedding");
    EXPECT_EQ(j.dip, 60 * deg);
    EXPECT_EQ(j.dip_direction, 0.0);
    EXPECT_EQ(j.spacing, 0.0);
    EXPECT_EQ(j.offset, 0.0);
    EXPECT_EQ(j.kn, 1e10);
    EXPECT_EQ(j.ks, 5e9);
    EXPECT_EQ(j.friction_angle, 30 * deg);
    EXPECT_EQ(j.dilation_angle, 0.0);
    EXPECT_EQ(j.radius_multiplier, 1.0);
    EXPECT_FALSE(j.bonded);
    EXPECT_EQ(j.tensile_strength, 0.0);
    EXPECT_EQ(j.cohesion, 0.0);
    EXPECT_EQ(j.bonded_friction_angle, j.friction_angle);
    const auto& k = c.joints[1];
    EXPECT_EQ(k.dip, 90 * deg);
    EXPECT_NEAR(k.dip, std::numbers::pi / 2, 1e-15);
    EXPECT_EQ(k.dip_direction, 270 * deg);
    EXPECT_EQ(k.spacing, 0.05);
    EXPECT_EQ(k.offset, -0.01);
    EXPECT_EQ(k.dilation_angle, 5 * deg);
    EXPECT_EQ(k.radius_multiplier, 0.5);
    EXPECT_TRUE(k.bonded);
    EXPECT_EQ(k.tensile_strength, 1e5);
    EXPECT_EQ(k.cohesion, 0.0);
    EXPECT_EQ(k.bonded_friction_angle, 35 * deg);  // as friction_angle
    EXPECT_FALSE(c.calibration.enabled);
    EXPECT_EQ(c.lab.test, topple::LabTest::none);

    write_text(dir / "more.toml", text);
    const Case d =
        load_case((dir / "more.toml").string(), {"bonds.friction_angle=45", "joints[1].bonded_friction_angle=12.5",
                                                 "bonds.gap_ratio=0", "bonds.moment_contribution=0"});
    EXPECT_EQ(d.bonds.friction_angle, 45 * deg);
    EXPECT_NEAR(std::tan(d.bonds.friction_angle), 1.0, 1e-15);
    EXPECT_EQ(d.joints[1].bonded_friction_angle, 12.5 * deg);
    EXPECT_EQ(d.bonds.gap_ratio, 0.0);
    EXPECT_EQ(d.bonds.moment_contribution, 0.0);
}

TEST(ConfigLoad, BondsTightenTheFixedTimestepLimit) {
    const fs::path dir = fresh_dir("bond_limit");
    // Ball r = 0.01, rho = 2650; contact kn = pi r E / 2 with E = 1e8, ks = kn / 2; the bond adds
    // pi r^2 (E_b / (2 r)) (1 + 1/kratio_b) = pi r E_b / 2 * 2 with E_b = 2e8, kratio_b = 1.
    const double pi = std::numbers::pi;
    const double r = 0.01, m = 4.0 / 3.0 * pi * r * r * r * 2650, kn = pi * r * 1e8 / 2;
    const double kb = pi * r * r * (2e8 / (2 * r)) * 2;
    const double without = std::sqrt(m / (kn + kn / 2)), with = std::sqrt(m / (kn + kn / 2 + kb));
    const double dt = 0.5 * (without + with);
    char line[64];
    std::snprintf(line, sizeof line, "[dem]\ntimestep = %.17g\n", dt);
    write_text(dir / "plain.toml", std::string(minimal_generate_case) + line);
    EXPECT_NO_THROW(load_case((dir / "plain.toml").string()));
    const InputError e = load_error(dir, "bonded.toml", std::string(minimal_generate_case) + line + bonds_required);
    EXPECT_EQ(e.key(), "dem.timestep");
    EXPECT_NE(std::string(e.what()).find("bonds add"), std::string::npos) << e.what();
}

TEST(ConfigLoad, LabCaseFillsRegionAndDomain) {
    const fs::path dir = fresh_dir("lab");
    write_text(dir / "ucs.toml", minimal_lab_case);
    const Case c = load_case((dir / "ucs.toml").string());
    EXPECT_EQ(c.lab.test, topple::LabTest::ucs);
    EXPECT_EQ(c.lab.shape, topple::SpecimenShape::prism);
    EXPECT_EQ(c.lab.width, 0.02);
    EXPECT_EQ(c.lab.height, 0.04);
    EXPECT_EQ(c.lab.platen_velocity, 0.05);
    EXPECT_EQ(c.lab.stop_fraction, 0.7);
    EXPECT_EQ(c.lab.max_strain, 0.05);
    EXPECT_EQ(c.lab.platen_friction, 0.2);  // steel on rock (docs/VALIDATION.md "The platens' friction")
    EXPECT_EQ(load_case((dir / "ucs.toml").string(), {"lab.platen_friction=0"}).lab.platen_friction, 0.0);
    EXPECT_EQ(c.run.steps, 0);  // until the stop criterion
    EXPECT_EQ(c.particles.source, topple::ParticleSource::generate);
    EXPECT_EQ(c.particles.method, topple::PackingMethod::radius_expansion);  // the lab default
    EXPECT_EQ(c.particles.porosity, 0.4);
    expect_vec3(c.particles.region_min, {0, 0, 0}, "ucs region_min");
    expect_vec3(c.particles.region_max, {0.02, 0.02, 0.04}, "ucs region_max");
    expect_vec3(c.domain.min, {-0.04, -0.04, -0.04}, "ucs domain.min");
    expect_vec3(c.domain.max, {0.02 + 0.04, 0.02 + 0.04, 0.04 + 0.04}, "ucs domain.max");
    EXPECT_TRUE(c.walls.empty());
    EXPECT_TRUE(c.bonds.enabled);

    const std::string brazilian = replaced(minimal_lab_case, "test = \"ucs\"", "test = \"brazilian\"");
    write_text(dir / "br.toml", replaced(brazilian, "height = 0.04", "height = 0.01"));
    const Case b = load_case((dir / "br.toml").string(), {"run.steps=5000"});
    EXPECT_EQ(b.lab.test, topple::LabTest::brazilian);
    EXPECT_EQ(b.run.steps, 5000);  // a cap
    expect_vec3(b.particles.region_max, {0.02, 0.01, 0.02}, "disc: diameter in x-z, thickness in y");
    expect_vec3(b.domain.min, {-0.02, -0.02, -0.02}, "brazilian domain.min");
    expect_vec3(b.domain.max, {0.04, 0.03, 0.04}, "brazilian domain.max");

    write_text(dir / "cyl.toml", replaced(minimal_lab_case, "test = \"ucs\"", "test = \"ucs\"\nshape = \"cylinder\""));
    EXPECT_EQ(load_case((dir / "cyl.toml").string()).lab.shape, topple::SpecimenShape::cylinder);
}

TEST(ConfigLoad, ResolvedTomlRoundTripWithBondsJointsAndLab) {
    const fs::path dir = fresh_dir("roundtrip_lab");
    // Awkward angles too: the degrees written must map back to the very same radians.
    const std::string text = std::string(minimal_lab_case) + R"(gap_ratio = 0.05
radius_multiplier = 1.3
kratio = 2.5
tensile_strength_sd = 1e5
cohesion_sd = 2e5
friction_angle = 33.333333333333336
moment_contribution = 0.7

[[joints]]
name = "bedding"
dip = 80.1
dip_direction = 359.99
spacing = 0.0071
offset = 0.001
kn = 1e10
ks = 5e9
friction_angle = 0.30000000000000004
dilation_angle = 2.7
bonded = true
tensile_strength = 1e5
cohesion = 2e5
bonded_friction_angle = 41.123456789

[[joints]]
name = "cross"
dip = 7
kn = 1e10
ks = 5e9
friction_angle = 25
)";
    const std::vector<std::vector<std::string>> variants = {
        {},
        {"lab.shape=\"cylinder\"", "run.steps=100", "lab.stop_fraction=0.5", "lab.max_strain=0.5", "lab.platen_friction=0.35"},
        {"lab.test=\"brazilian\"", "lab.height=0.01", "particles.porosity=0.37", "dem.timestep=1e-7"},
    };
    for (const auto& sets : variants) {
        write_text(dir / "lab.toml", text);
        const Case a = load_case((dir / "lab.toml").string(), sets);
        const std::string resolved = resolved_toml(a);
        for (const char* absent : {"[domain]", "[[walls]]", "region_min", "region_max", "include"}) {
            EXPECT_EQ(resolved.find(std::string("\n") + absent), std::string::npos) << absent << " in:\n" << resolved;
        }
        write_text(dir / "lab.resolved.toml", resolved);
        const Case b = load_case((dir / "lab.resolved.toml").string());
        expect_same_case(a, b);
        expect_vec3(a.domain.min, b.domain.min, "filled domain");
        // And the text is stable from there on.
        EXPECT_EQ(resolved_toml(b).substr(resolved_toml(b).find('\n')), resolved.substr(resolved.find('\n')));
    }
    write_text(dir / "lab.toml", text);
    EXPECT_NE(resolved_toml(load_case((dir / "lab.toml").string())).find("dip = 80.1\n"), std::string::npos)
        << "angles written in short degrees";
}

// A slab (issue 10): lab.depth makes a UCS or tension prism thinner in y than it is wide, as the slope's block is
// between its side walls, and round-trips; the default is the square section; a cylinder and a disc refuse it.
TEST(ConfigLoad, PrismDepthMakesASlabAndRoundTrips) {
    const fs::path dir = fresh_dir("slab");
    write_text(dir / "ucs.toml", minimal_lab_case);
    const Case square = load_case((dir / "ucs.toml").string());
    EXPECT_EQ(square.lab.depth, square.lab.width);
    EXPECT_EQ(square.particles.region_max.y, square.lab.width);
    for (const char* test : {"\"ucs\"", "\"tension\""}) {
        const Case slab = load_case((dir / "ucs.toml").string(),
                                    {std::string("lab.test=") + test, "lab.depth=" + std::to_string(0.3 * square.lab.width)});
        EXPECT_EQ(slab.particles.region_max.y, slab.lab.depth) << test;
        EXPECT_EQ(slab.particles.region_max.x, slab.lab.width) << test;
        write_text(dir / "slab.resolved.toml", resolved_toml(slab));
        const Case back = load_case((dir / "slab.resolved.toml").string());
        expect_same_case(slab, back);
        EXPECT_EQ(back.lab.depth, slab.lab.depth) << test;
    }
    for (const char* round : {"lab.shape=\"cylinder\"", "lab.test=\"brazilian\""}) {
        try {
            load_case((dir / "ucs.toml").string(), {round, "lab.depth=0.001"});
            ADD_FAILURE() << round << " accepted a depth";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("applies only to a prism"), std::string::npos) << e.what();
        }
    }
}

// A direct shear case (issue 10): its keys resolve and load back bitwise, its defaults are filled, and the keys of
// the other tests are refused in it (and its own in them).
TEST(ConfigLoad, DirectShearCaseResolvesAndRoundTrips) {
    const fs::path dir = fresh_dir("direct_shear");
    std::string text = minimal_lab_case;
    text.replace(text.find("test = \"ucs\""), 12, "test = \"direct_shear\"\nnormal_stresses = [2.5e4, 1e5, 3.3333333333333336e5]\n"
                                                  "shear_travel = 2e-5");
    text += "\n[[joints]]\nname = \"joint\"\ndip = 0\nkn = 1e11\nks = 4e10\nfriction_angle = 26\nbonded = true\ncohesion = 1.5e4\n";
    write_text(dir / "shear.toml", text);
    const Case a = load_case((dir / "shear.toml").string());
    EXPECT_EQ(a.lab.test, topple::LabTest::direct_shear);
    EXPECT_EQ(a.lab.normal_stresses, (std::vector<double>{2.5e4, 1e5, 3.3333333333333336e5}));
    EXPECT_EQ(a.lab.grip_length, 0.2 * a.lab.height);  // the default
    EXPECT_EQ(a.lab.depth, a.lab.width);                // the default: a square joint
    EXPECT_EQ(a.particles.region_max.y, a.lab.width);
    write_text(dir / "shear.resolved.toml", resolved_toml(a));
    expect_same_case(a, load_case((dir / "shear.resolved.toml").string()));
    // A slab: depth sets the box's y size (and the joint's area with it), and round-trips.
    const Case slab = load_case((dir / "shear.toml").string(), {"lab.depth=" + std::to_string(0.25 * a.lab.width)});
    EXPECT_EQ(slab.particles.region_max.y, slab.lab.depth);
    EXPECT_EQ(slab.particles.region_max.x, slab.lab.width);
    write_text(dir / "slab.resolved.toml", resolved_toml(slab));
    const Case slab_back = load_case((dir / "slab.resolved.toml").string());
    expect_same_case(slab, slab_back);
    EXPECT_EQ(slab_back.lab.depth, slab.lab.depth);
    for (const char* other : {"lab.stop_fraction=0.5", "lab.shape=\"prism\""}) {
        try {
            load_case((dir / "shear.toml").string(), {other});
            ADD_FAILURE() << other << " was accepted";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("not applicable to test = \"direct_shear\""), std::string::npos) << e.what();
        }
    }
    try {
        load_case((dir / "shear.toml").string(), {"lab.test=\"ucs\""});
        ADD_FAILURE() << "normal_stresses accepted in a UCS test";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("applies only to test = \"direct_shear\""), std::string::npos) << e.what();
    }
}

TEST(ConfigLoad, JointCalibrationCaseResolvesAndRoundTrips) {
    // cases/calibrate_joint.toml: the joint's targets and the direct shear case, nothing of the rock's.
    const std::string file = std::string(TOPPLE_SOURCE_DIR) + "/cases/calibrate_joint.toml";
    const Case a = load_case(file, {"calibration.direct_shear_specimens=3"});
    EXPECT_TRUE(a.calibration.enabled);
    EXPECT_EQ(a.calibration.target, topple::CalibrationSection::Target::joint);
    EXPECT_EQ(a.calibration.direct_shear_case, "direct_shear.toml");
    EXPECT_EQ(a.calibration.direct_shear_case_resolved,
              (fs::path(TOPPLE_SOURCE_DIR) / "cases/direct_shear.toml").lexically_normal().string());
    EXPECT_EQ(a.calibration.joint_friction_angle_deg, 26.0);
    EXPECT_EQ(a.calibration.joint_cohesion, 15.0e3);
    EXPECT_EQ(a.calibration.tolerance, 0.05);
    EXPECT_EQ(a.calibration.direct_shear_specimens, 3);
    EXPECT_TRUE(a.calibration.ucs_case.empty());
    const fs::path dir = fresh_dir("joint_calibration");
    write_text(dir / "case.resolved.toml", resolved_toml(a));
    const Case b = load_case((dir / "case.resolved.toml").string());
    expect_same_case(a, b);
}

TEST(ConfigLoad, CalibrationCase) {
    const fs::path dir = fresh_dir("calibration");
    write_lab_pair(dir);
    write_text(dir / "cal.toml", minimal_calibration_case);
    const Case c = load_case((dir / "cal.toml").string());
    EXPECT_TRUE(c.calibration.enabled);
    EXPECT_EQ(c.run.name, "cal");
    EXPECT_EQ(c.run.seed, 4u);
    EXPECT_EQ(c.calibration.ucs_case, "labs/ucs.toml");
    EXPECT_EQ(c.calibration.ucs_case_resolved, fs::absolute(dir / "labs/ucs.toml").lexically_normal().string());
    EXPECT_EQ(c.calibration.brazilian_case_resolved,
              fs::absolute(dir / "labs/brazilian.toml").lexically_normal().string());
    EXPECT_EQ(c.calibration.young_modulus, 2.4e9);
    EXPECT_EQ(c.calibration.poisson_ratio, 0.16);
    EXPECT_EQ(c.calibration.ucs, 5.6e6);
    EXPECT_EQ(c.calibration.tensile_strength, 1.4e6);
    EXPECT_EQ(c.calibration.tolerance, 0.03);
    EXPECT_EQ(c.calibration.max_iterations, 12);
    EXPECT_EQ(c.calibration.ucs_specimens, 5);
    EXPECT_EQ(c.calibration.brazilian_specimens, 10);
    EXPECT_EQ(c.lab.test, topple::LabTest::none);
    EXPECT_FALSE(c.bonds.enabled);

    // Round trip from another folder: the lab cases are referred to by their absolute paths.
    const Case a =
        load_case((dir / "cal.toml").string(), {"calibration.tolerance=0.5", "calibration.max_iterations=100",
                                                "calibration.ucs_specimens=2", "calibration.brazilian_specimens=50"});
    fs::create_directories(dir / "runs/cal");
    write_text(dir / "runs/cal/case.resolved.toml", resolved_toml(a));
    const Case b = load_case((dir / "runs/cal/case.resolved.toml").string());
    expect_same_case(a, b);
    EXPECT_EQ(b.calibration.max_iterations, 100);
    EXPECT_EQ(b.calibration.ucs_specimens, 2);
    EXPECT_EQ(b.calibration.brazilian_specimens, 50);

    struct Bad {
        std::vector<std::string> sets;
        std::string key, message;
    };
    const std::vector<Bad> bad = {
        {{"run.steps=10"}, "run.steps", "not applicable in a calibration case"},
        {{"contact.kn=1"},
         "contact",
         "not applicable in a calibration case: it holds only \\[run\\] and \\[calibration\\]"},
        {{"calibration.poisson_ratio=0"}, "calibration.poisson_ratio", "allowed \\(0, 0.5\\)"},
        {{"calibration.tolerance=0.6"}, "calibration.tolerance", "allowed \\(0, 0.5\\]"},
        {{"calibration.max_iterations=0"}, "calibration.max_iterations", "allowed \\[1, 100\\]"},
        {{"calibration.ucs_specimens=0"}, "calibration.ucs_specimens", "allowed \\[1, 50\\]"},
        {{"calibration.brazilian_specimens=51"}, "calibration.brazilian_specimens", "allowed \\[1, 50\\]"},
        {{"calibration.ucs=-1"}, "calibration.ucs", "allowed > 0 Pa"},
        {{"calibration.brazilian_case=\"labs\""}, "calibration.brazilian_case", "labs: not a file"},
        {{"calibration.ucs_cas=\"x\""}, "calibration.ucs_cas", "unknown key \\(did you mean 'ucs_case'\\?\\)"},
    };
    for (const Bad& x : bad) {
        const InputError e = load_error(dir, "cal.toml", minimal_calibration_case, x.sets);
        EXPECT_EQ(e.key(), x.key) << e.what();
        EXPECT_TRUE(std::regex_search(e.what(), std::regex(x.message))) << "expected /" << x.message << "/ in:\n"
                                                                        << e.what();
    }
    const std::string missing = replaced(minimal_calibration_case, "young_modulus = 2.4e9\n", "");
    const InputError e = load_error(dir, "cal.toml", missing);
    EXPECT_EQ(e.key(), "calibration.young_modulus");
    EXPECT_EQ(e.line(), line_of(missing, "[calibration]"));

    // The tensile strength from a direct tension case instead of the Brazilian one: 3 prisms by default, and the
    // round trip keeps it.
    const std::string direct = replaced(minimal_calibration_case, "brazilian_case = \"labs/brazilian.toml\"",
                                        "tension_case = \"labs/tension.toml\"");
    write_text(dir / "cal_tension.toml", direct);
    const Case t = load_case((dir / "cal_tension.toml").string(), {"calibration.tension_specimens=4"});
    EXPECT_TRUE(t.calibration.direct_tension());
    EXPECT_EQ(t.calibration.tension_case_resolved, fs::absolute(dir / "labs/tension.toml").lexically_normal().string());
    EXPECT_EQ(t.calibration.tension_specimens, 4);
    EXPECT_EQ(load_case((dir / "cal_tension.toml").string()).calibration.tension_specimens, 3);
    write_text(dir / "runs/cal/case_tension.resolved.toml", resolved_toml(t));
    expect_same_case(t, load_case((dir / "runs/cal/case_tension.resolved.toml").string()));
    const InputError both = load_error(dir, "cal_tension.toml", direct, {"calibration.brazilian_specimens=10"});
    EXPECT_EQ(both.key(), "calibration.brazilian_specimens") << both.what();
}

TEST(ConfigLoad, NewSectionErrorsNameFileLineAndKey) {
    const fs::path dir = fresh_dir("new_errors");
    const std::string joint = R"(
[[joints]]
name = "j"
dip = 60
kn = 1e10
ks = 5e9
friction_angle = 30
)";
    const std::string plain = std::string(minimal_generate_case) + bonds_required + joint;
    struct Bad {
        std::string base, from, to, line_of, key, message;
    };
    const std::string lab = minimal_lab_case;
    const std::vector<Bad> bad = {
        {plain, "emod = 2e8", "emod = 0", "emod = 0", "bonds.emod", "allowed > 0 Pa"},
        {plain, "cohesion = 3e6\n", "", "[bonds]", "bonds.cohesion", "required key is missing"},
        {plain, "emod = 2e8", "emod = 2e8\ngap_ratio = 1.5", "gap_ratio", "bonds.gap_ratio", "allowed \\[0, 1\\]"},
        {plain, "emod = 2e8", "emod = 2e8\nradius_multiplier = 0", "radius_multiplier", "bonds.radius_multiplier",
         "allowed \\(0, 2\\]"},
        {plain, "emod = 2e8", "emod = 2e8\ncohesion_sd = -1", "cohesion_sd", "bonds.cohesion_sd", "allowed >= 0 Pa"},
        {plain, "emod = 2e8", "emod = 2e8\nfriction_angle = 90", "friction_angle = 90", "bonds.friction_angle",
         "value 90 is out of range: allowed \\[0, 90\\) degrees"},
        {plain, "emod = 2e8", "emod = 2e8\nfriction_angel = 9", "friction_angel", "bonds.friction_angel",
         "unknown key \\(did you mean 'friction_angle'\\?\\)"},
        {plain, "dip = 60", "dip = -1", "dip = -1", "joints[0].dip", "allowed \\[0, 180\\] degrees"},
        {plain, "dip = 60", "dip = 60\ndip_direction = 360", "dip_direction", "joints[0].dip_direction",
         "allowed \\[0, 360\\) degrees"},
        {plain, "dip = 60", "dip = 60\nspacing = -0.1", "spacing", "joints[0].spacing", "allowed >= 0 m"},
        {plain, "ks = 5e9", "ks = 0", "ks = 0", "joints[0].ks", "allowed > 0 Pa/m"},
        {plain, "friction_angle = 30\n", "", "[[joints]]", "joints[0].friction_angle", "required key is missing"},
        {plain, "dip = 60", "dip = 60\ndilation_angle = 95", "dilation_angle", "joints[0].dilation_angle",
         "allowed \\[0, 90\\) degrees"},
        {plain, "dip = 60", "dip = 60\nbonded = 1", "bonded = 1", "joints[0].bonded", "expected a boolean"},
        {plain, "dip = 60", "dip = 60\ntensile_strength = 1e5", "tensile_strength = 1e5", "joints[0].tensile_strength",
         "applies only when bonded = true"},
        {plain, "dip = 60", "dip = 60\nbonded_friction_angle = 20", "bonded_friction_angle",
         "joints[0].bonded_friction_angle", "applies only when bonded = true"},
        {plain, "dip = 60", "dip = 60\nbonded = true\ncohesion = -5", "cohesion = -5", "joints[0].cohesion",
         "allowed >= 0 Pa"},
        {plain, "name = \"j\"", "name = \"\"", "name = \"\"", "joints[0].name", "the name is empty"},
        {plain, "[[joints]]", "[joints]", "[joints]", "joints", "expected an array of tables \\[\\[joints\\]\\]"},
        {lab, "test = \"ucs\"", "test = \"ucs\"\nshape = \"disc\"", "shape", "lab.shape",
         "allowed \"prism\", \"cylinder\""},
        {lab, "width = 0.02", "width = 0", "width = 0", "lab.width", "allowed > 0 m"},
        {lab, "width = 0.02", "width = 0.002", "width = 0.002", "lab.width",
         "allowed > 0.0024 m \\(the specimen must be wider than 2 \\* particles.radius_max\\)"},
        {lab, "platen_velocity = 0.05", "platen_velocity = 11", "platen_velocity", "lab.platen_velocity",
         "allowed \\(0, 10\\] m/s"},
        {lab, "platen_velocity = 0.05\n", "", "[lab]", "lab.platen_velocity", "required key is missing"},
        {lab, "width = 0.02", "width = 0.02\nstop_fraction = 1", "stop_fraction", "lab.stop_fraction",
         "allowed \\(0, 1\\)"},
        {lab, "width = 0.02", "width = 0.02\nmax_strain = 0.6", "max_strain", "lab.max_strain", "allowed \\(0, 0.5\\]"},
        {lab, "[lab]", "[domain]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n\n[lab]", "[domain]", "domain",
         "set by the lab test: the specimen box is made from \\[lab\\] width/height"},
        {lab, "radius_min", "region_max = [1, 1, 1]\nradius_min", "region_max", "particles.region_max",
         "set by the lab test"},
        {lab, "source = \"generate\"", "source = \"csv\"", "source = \"csv\"", "particles.source",
         "not allowed in a lab case"},
        {lab, "radius_min", "count = 10\nradius_min", "count = 10", "particles.count",
         "not used with source = \"generate\" and method = \"radius_expansion\""},
        {lab, "seed = 9", "seed = 9\nsteps = -1", "steps = -1", "run.steps", "allowed >= 0"},
    };
    for (const Bad& b : bad) {
        const std::string text = replaced(b.base, b.from, b.to);
        const InputError e = load_error(dir, "case.toml", text);
        const std::string what = e.what();
        EXPECT_EQ(e.file(), (dir / "case.toml").string()) << what;
        EXPECT_EQ(e.line(), line_of(text, b.line_of)) << what;
        EXPECT_EQ(e.key(), b.key) << what;
        EXPECT_TRUE(std::regex_search(what, std::regex(b.message))) << "expected /" << b.message << "/ in:\n" << what;
    }
    // A lab case without [bonds]: the file, no line (the key is missing from the whole file).
    const std::string unbonded = replaced(lab, "[bonds]\nemod = 1e8\ntensile_strength = 1e6\ncohesion = 2e6\n", "");
    const InputError e = load_error(dir, "case.toml", unbonded);
    EXPECT_EQ(e.key(), "bonds");
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("a lab test bonds its specimen"), std::string::npos) << e.what();
}

TEST(ConfigLoad, IncludeMergesFragmentsInOrder) {
    const fs::path dir = fresh_dir("include");
    fs::create_directories(dir / "frag/deeper");
    // base: the lowest priority, included by a.toml (relative to a.toml's folder).
    write_text(dir / "frag/deeper/base.toml", R"([run]
steps = 1
seed = 11
threads = 1

[materials.sand]
density = 1000

[dem]
local_damping = 0.1
)");
    write_text(dir / "frag/a.toml", R"(include = ["deeper/base.toml"]
[run]
steps = 2
seed = 22

[materials.clay]
density = 1800

[contact]
emod = 1e8
kratio = 2

[[walls]]
name = "w1"
type = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]

[[walls]]
name = "w2"
type = "plane"
point = [0, 0, 3]
normal = [0, 0, -1]
)");
    write_text(dir / "frag/b.toml", R"([run]
steps = 3

[materials.sand]
density = 2650

[contact]
friction = 0.4
)");
    const std::string text = R"(include = ["frag/a.toml", "frag/b.toml"]

[run]
name = "merged"
steps = 4

[domain]
min = [-1, -1, 0]
max = [1, 1, 3]

[particles]
source = "generate"
material = "sand"
radius_min = 0.01
radius_max = 0.02
region_min = [-0.5, -0.5, 0]
region_max = [0.5, 0.5, 1]
count = 500

[[walls]]
name = "only"
type = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
)";
    write_text(dir / "case.toml", text);
    const Case c = load_case((dir / "case.toml").string());
    EXPECT_EQ(c.run.name, "merged");
    EXPECT_EQ(c.run.steps, 4);    // the case overrides every fragment
    EXPECT_EQ(c.run.seed, 22u);   // a.toml overrides base.toml
    EXPECT_EQ(c.run.threads, 1);  // from base.toml, given nowhere else
    ASSERT_EQ(c.materials.size(), 2u);
    EXPECT_EQ(c.materials[0].name, "clay");
    EXPECT_EQ(c.materials[1].name, "sand");
    EXPECT_EQ(c.materials[1].density, 2650.0);  // b.toml (later) overrides base.toml (through a.toml)
    EXPECT_EQ(c.contact.emod, 1e8);             // tables deep-merged: emod from a, friction from b
    EXPECT_EQ(c.contact.friction, 0.4);
    EXPECT_EQ(c.dem.local_damping, 0.1);
    ASSERT_EQ(c.walls.size(), 1u);  // an array of tables is replaced whole
    EXPECT_EQ(c.walls[0].name, "only");
    const std::vector<std::string> expected = {fs::absolute(dir / "frag/deeper/base.toml").lexically_normal().string(),
                                               fs::absolute(dir / "frag/a.toml").lexically_normal().string(),
                                               fs::absolute(dir / "frag/b.toml").lexically_normal().string()};
    EXPECT_EQ(c.includes, expected);

    // Without its own walls the case takes a.toml's two; --set applies after the merge.
    const std::string no_walls = text.substr(0, text.find("[[walls]]"));
    write_text(dir / "case2.toml", no_walls);
    const Case d = load_case((dir / "case2.toml").string(), {"walls[1].friction=0.2", "run.seed=5"});
    ASSERT_EQ(d.walls.size(), 2u);
    EXPECT_EQ(d.walls[1].friction, 0.2);
    EXPECT_EQ(d.run.seed, 5u);

    // The resolved text stands alone: no include key, and it loads to the same case without the fragments.
    const std::string resolved = resolved_toml(c);
    EXPECT_EQ(resolved.find("\ninclude"), std::string::npos) << resolved;
    write_text(dir / "alone.toml", resolved);
    fs::remove_all(dir / "frag");
    const Case e = load_case((dir / "alone.toml").string());
    expect_same_case(c, e);
    EXPECT_TRUE(e.includes.empty());
}

TEST(ConfigLoad, IncludeErrorsNameTheRightFile) {
    const fs::path dir = fresh_dir("include_errors");
    fs::create_directories(dir / "f");
    const std::string head = "# a case\ninclude = [\"f/frag.toml\"]\n";
    const std::string text = head + minimal_generate_case;
    const std::string frag_file = fs::absolute(dir / "f/frag.toml").lexically_normal().string();

    // A bad value and an unknown key in the fragment: the fragment's file and line.
    const std::string bad_value = "# fragment\n[dem]\nsafety_factor = 2\n";
    write_text(dir / "f/frag.toml", bad_value);
    InputError e = load_error(dir, "case.toml", text);
    EXPECT_EQ(e.file(), frag_file) << e.what();
    EXPECT_EQ(e.line(), 3) << e.what();
    EXPECT_EQ(e.key(), "dem.safety_factor") << e.what();
    EXPECT_EQ(std::string(e.what()).rfind(frag_file + ":3: ", 0), 0u) << e.what();

    write_text(dir / "f/frag.toml", "[dem]\n\nskn = 0\n");
    e = load_error(dir, "case.toml", text);
    EXPECT_EQ(e.file(), frag_file) << e.what();
    EXPECT_EQ(e.line(), 3) << e.what();
    EXPECT_EQ(e.key(), "dem.skn");

    // A value of the case that the fragment does not touch is still reported in the case.
    write_text(dir / "f/frag.toml", "[dem]\nskin = 0\n");
    const std::string bad_case = replaced(text, "count = 500", "count = 0");
    e = load_error(dir, "case.toml", bad_case);
    EXPECT_EQ(e.file(), (dir / "case.toml").string()) << e.what();
    EXPECT_EQ(e.line(), line_of(bad_case, "count = 0"));

    // Malformed TOML in the fragment.
    write_text(dir / "f/frag.toml", "[dem]\nskin = = 0\n");
    e = load_error(dir, "case.toml", text);
    EXPECT_EQ(e.file(), frag_file) << e.what();
    EXPECT_EQ(e.line(), 2) << e.what();

    // A missing fragment: the including file, the line of its include key, the fragment's path.
    fs::remove(dir / "f/frag.toml");
    e = load_error(dir, "case.toml", text);
    EXPECT_EQ(e.file(), (dir / "case.toml").string()) << e.what();
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.key(), "include");
    EXPECT_NE(std::string(e.what()).find("\"f/frag.toml\" (" + frag_file + "): no such file"), std::string::npos)
        << e.what();

    // A cycle: frag includes other, which includes frag. Reported where the cycle closes (in other.toml).
    write_text(dir / "f/frag.toml", "include = [\"other.toml\"]\n");
    write_text(dir / "f/other.toml", "# other\n\ninclude = [\"frag.toml\"]\n");
    e = load_error(dir, "case.toml", text);
    EXPECT_EQ(e.file(), fs::absolute(dir / "f/other.toml").lexically_normal().string()) << e.what();
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key(), "include");
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("include cycle .*frag.toml -> .*other.toml -> .*frag.toml")))
        << e.what();
    // Including the case itself is a cycle too.
    write_text(dir / "f/frag.toml", "include = [\"../case.toml\"]\n");
    e = load_error(dir, "case.toml", text);
    EXPECT_EQ(e.key(), "include");
    EXPECT_NE(std::string(e.what()).find("include cycle"), std::string::npos) << e.what();
    // The same fragment twice, not nested, is no cycle.
    write_text(dir / "f/frag.toml", "[dem]\nskin = 0\n");
    write_text(dir / "twice.toml",
               "include = [\"f/frag.toml\", \"f/frag.toml\"]\n" + std::string(minimal_generate_case));
    EXPECT_EQ(load_case((dir / "twice.toml").string()).includes.size(), 2u);

    // Not an array of strings; --set cannot include.
    for (const char* wrong : {"include = \"f/frag.toml\"\n", "include = [1]\n", "include = [\"\"]\n"}) {
        e = load_error(dir, "case.toml", std::string(wrong) + minimal_generate_case);
        EXPECT_EQ(e.key(), "include") << e.what();
        EXPECT_EQ(e.line(), 1) << e.what();
    }
    e = load_error(dir, "case.toml", minimal_generate_case, {"include=[\"f/frag.toml\"]"});
    EXPECT_EQ(e.file(), "--set");
    EXPECT_EQ(e.key(), "include");
}

// ---------------------------------------------------------------------------------------------------------------
// Fuzz: random edits of the good case must give a Case or an InputError, never anything else.

namespace {

/// One seeded random edit of text.
std::string mutate(const std::string& text, uint64_t seed) {
    uint64_t counter = 0;
    auto draw = [&](std::size_t n) {
        return n == 0 ? 0 : static_cast<std::size_t>(topple::uniform01(seed, 77, counter++) * static_cast<double>(n));
    };
    static const std::string interesting = "[]{}=\"'#,.\n\\ -+_eE0123456789aztrufls";
    std::string s = text;
    const int edits = 1 + static_cast<int>(draw(4));
    for (int k = 0; k < edits; ++k) {
        const std::size_t at = draw(s.size() + 1);
        switch (draw(8)) {
            case 0:  // delete a run of characters
                s.erase(std::min(at, s.size()), 1 + draw(8));
                break;
            case 1: {  // duplicate a run
                const std::string piece = s.substr(std::min(at, s.size()), 1 + draw(20));
                s.insert(std::min(at, s.size()), piece);
                break;
            }
            case 2:  // replace a character by one TOML cares about
                if (at < s.size()) s[at] = interesting[draw(interesting.size())];
                break;
            case 3:  // truncate
                s.resize(std::min(at, s.size()));
                break;
            case 4: {  // insert random bytes
                std::string bytes;
                for (std::size_t i = 0, n = 1 + draw(6); i < n; ++i) bytes += static_cast<char>(draw(256));
                s.insert(std::min(at, s.size()), bytes);
                break;
            }
            case 5: {  // swap two lines
                std::vector<std::string> lines;
                std::stringstream in(s);
                for (std::string line; std::getline(in, line);) lines.push_back(line);
                if (lines.size() > 1) std::swap(lines[draw(lines.size())], lines[draw(lines.size())]);
                s.clear();
                for (const auto& line : lines) s += line + "\n";
                break;
            }
            case 6: {  // change a number: sign, size or kind
                static const char* const numbers[] = {"-1",  "0",           "1e300", "-0.0", "nan", "inf",
                                                      "1.5", "99999999999", "\"x\"", "true", "[]",  "{}"};
                const auto digit = s.find_first_of("0123456789", std::min(at, s.size()));
                if (digit != std::string::npos) s.replace(digit, 1, numbers[draw(12)]);
                break;
            }
            default:  // insert an interesting character
                s.insert(std::min(at, s.size()), 1, interesting[draw(interesting.size())]);
        }
    }
    return s;
}

}  // namespace

TEST(ConfigLoad, FuzzedCasesGiveACaseOrAnInputError) {
    const fs::path dir = fresh_dir("fuzz");
    const std::string good = good_text();
    const std::vector<std::string> sets_pool = {
        "dem.timestep=\"auto\"", "walls[0].friction=0.2", "run.steps=5", "x.y=", "dem.gravity=[1,2", "=3",
        "walls[9].name=\"q\""};
    int loaded = 0, refused = 0;
    for (uint64_t seed = 1; seed <= 800; ++seed) {
        const std::string text = mutate(good, seed);
        write_text(dir / "fuzz.toml", text);
        std::vector<std::string> sets;
        if (seed % 5 == 0) sets.push_back(sets_pool[seed / 5 % sets_pool.size()]);
        if (seed % 7 == 0) sets.push_back(mutate(sets_pool[seed / 7 % sets_pool.size()], seed));
        try {
            const Case c = load_case((dir / "fuzz.toml").string(), sets);
            write_text(dir / "fuzz.resolved.toml", resolved_toml(c));
            expect_same_case(c, load_case((dir / "fuzz.resolved.toml").string()));  // any accepted case round-trips
            ++loaded;
        } catch (const InputError& e) {
            EXPECT_FALSE(std::string(e.what()).empty());
            ++refused;
        } catch (const std::exception& e) {
            ADD_FAILURE() << "seed " << seed << ": " << typeid(e).name() << " escaped: " << e.what() << "\n" << text;
        } catch (...) {
            ADD_FAILURE() << "seed " << seed << ": a non-std exception escaped\n" << text;
        }
    }
    EXPECT_GT(loaded, 20);  // the edits leave some cases valid, so both paths are exercised
    EXPECT_GT(refused, 200);
}

// Fixed balls and rolling resistance keys (issue 15): the CSV column `fixed` and the values read.
TEST(ConfigLoad, FixedColumnRollingFrictionAndRepose) {
    const fs::path dir = fresh_dir("fixed");
    write_text(dir / "balls.csv", "id,x,y,z,radius,fixed\n0,0.02,0.02,0.02,0.005,1\n1,0.05,0.02,0.02,0.006,0\n");
    const std::string text =
        replaced(good_text(), "friction = 0.5\ndamping_mode", "friction = 0.5\nrolling_friction = 0.05\ndamping_mode");
    write_text(dir / "case.toml", text);
    const Case c = load_case((dir / "case.toml").string(), {"particles.file=\"balls.csv\""});
    ASSERT_EQ(c.particles.initial.size(), 2u);
    EXPECT_TRUE(c.particles.initial[0].fixed);
    EXPECT_FALSE(c.particles.initial[1].fixed);
    EXPECT_EQ(c.contact.rolling_friction, 0.05);
    EXPECT_FALSE(c.repose.enabled);
    for (const topple::WallSpec& w : c.walls) {
        EXPECT_EQ(w.rolling_friction, -1.0);  // as [contact]
    }
}

// A slope case (issue 11): the block and domain come from [slope], gravity from [gravity_increase], the
// resolved text loads to the same case, and the check warns (without refusing) when the joint set is not
// anti-dip or cannot topple by interlayer slip (Goodman & Bray 1976: dip >= 90 - face angle + phi_j).
TEST(ConfigLoad, SlopeCaseResolvesAndWarns) {
    const std::string path = (fs::path(TOPPLE_SOURCE_DIR) / "tests/determinism/slope_small.toml").string();
    const Case c = load_case(path);
    EXPECT_TRUE(c.slope.enabled);
    EXPECT_TRUE(c.warnings.empty());
    EXPECT_DOUBLE_EQ(c.dem.gravity.z, -9.81 * c.gravity_increase.g_start);
    EXPECT_EQ(c.gravity_increase.stage_cycles, 1000);
    EXPECT_NEAR(c.particles.region_max.z, 0.10, 1e-15);  // base 0.02 + height 0.08
    EXPECT_DOUBLE_EQ(c.particles.region_min.x, 0.0);
    EXPECT_LT(c.domain.min.z, 0.0);

    const fs::path dir = fresh_dir("slope");
    write_text(dir / "resolved.toml", resolved_toml(c));
    const Case again = load_case((dir / "resolved.toml").string());
    auto body = [](const std::string& text) { return text.substr(text.find('\n')); };  // the first line names the file
    EXPECT_EQ(body(resolved_toml(again)), body(resolved_toml(c)));

    // 90 - 61 + 26 = 55: a dip of 50 cannot topple by slip; a set dipping toward +x is not anti-dip.
    const Case shallow = load_case(path, {"joints[0].dip=50.0"});
    ASSERT_EQ(shallow.warnings.size(), 1u);
    EXPECT_NE(shallow.warnings[0].find("joints[0].dip"), std::string::npos) << shallow.warnings[0];
    EXPECT_NE(shallow.warnings[0].find("Goodman & Bray"), std::string::npos) << shallow.warnings[0];
    const Case wrong_way = load_case(path, {"joints[0].dip_direction=90.0"});
    ASSERT_EQ(wrong_way.warnings.size(), 1u);
    EXPECT_NE(wrong_way.warnings[0].find("is anti-dip"), std::string::npos) << wrong_way.warnings[0];
}

TEST(ConfigLoad, FluidAndErgunCaseResolvesAndRoundTrips) {
    // cases/ergun.toml: [fluid] with two face tables and [ergun]; the resolved text loads back to the same case.
    const std::string path = (fs::path(TOPPLE_SOURCE_DIR) / "cases/ergun.toml").string();
    const Case c = load_case(path);
    ASSERT_TRUE(c.fluid.enabled);
    ASSERT_TRUE(c.ergun.enabled);
    EXPECT_EQ(c.fluid.cells[0], 8);
    EXPECT_EQ(c.fluid.cells[2], 30);
    EXPECT_DOUBLE_EQ(c.fluid.viscosity, 1.5e-3);
    EXPECT_EQ(c.fluid.drag, topple::DragLaw::di_felice);
    EXPECT_EQ(c.fluid.advection, topple::FluidAdvection::hybrid);
    EXPECT_EQ(c.fluid.boundary[4].type, topple::FluidBoundaryType::velocity_inlet);
    EXPECT_EQ(c.fluid.boundary[5].type, topple::FluidBoundaryType::pressure_outlet);
    EXPECT_EQ(c.fluid.boundary[0].type, topple::FluidBoundaryType::wall);
    EXPECT_DOUBLE_EQ(c.fluid.pressure_plane_low, 0.0);  // default: the box's bottom and top
    EXPECT_DOUBLE_EQ(c.fluid.pressure_plane_high, 0.1);
    EXPECT_EQ(c.ergun.velocities.size(), 6u);
    EXPECT_DOUBLE_EQ(c.ergun.plane_high, 0.03166666666666667);
    const fs::path dir = fresh_dir("fluid");
    write_text(dir / "resolved.toml", resolved_toml(c));
    // The resolved case names the particle CSV by its resolved path, so it loads from anywhere.
    const Case again = load_case((dir / "resolved.toml").string());
    auto body = [](const std::string& text) {  // without the comments (they say how the case named its CSV)
        std::string out, line;
        std::istringstream in(text);
        while (std::getline(in, line))
            if (line.empty() || line[0] != '#') out += line + "\n";
        return out;
    };
    EXPECT_EQ(body(resolved_toml(again)), body(resolved_toml(c)));
    const Case drag = load_case(path, {"fluid.drag=\"koch_hill\"", "fluid.pressure_planes=[0.02, 0.04]"});
    EXPECT_EQ(drag.fluid.drag, topple::DragLaw::koch_hill);
    EXPECT_DOUBLE_EQ(drag.fluid.pressure_plane_low, 0.02);

    // Cells of 3.3-4 mm hold balls of at most 1.1 mm across: no warning. 32 cells of 1 mm across x (the
    // CSV's largest ball is 1.1 mm across; PHYSICS.md 8: the averaging needs cells of several diameters)
    // warn at fluid.cells, once, for x alone.
    EXPECT_TRUE(c.warnings.empty());
    const Case fine = load_case(path, {"fluid.cells=[32, 8, 30]"});
    ASSERT_EQ(fine.warnings.size(), 1u);
    EXPECT_NE(fine.warnings[0].find("fluid.cells"), std::string::npos) << fine.warnings[0];
    EXPECT_NE(fine.warnings[0].find("across x, less than one ball diameter"), std::string::npos) << fine.warnings[0];
}
