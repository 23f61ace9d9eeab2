// `topple calibrate` on a joint (calibration.direct_shear_case) recovers the macro friction angle and cohesion
// that a known set of the joint's micro parameters gives. Reference: as validate_calibration for the rock, the
// targets are what the model itself gives on the same specimen with known micro values (cohesion 30 kPa, bonded
// friction angle 34 degrees), so they are reachable by construction; the calibration starts from the slope's
// values (15 kPa, 26 degrees: about half the macro cohesion and 3 degrees below the macro friction) and must meet
// both within its 3 % tolerance. The specimen is validate_direct_shear's small prism (40 x 40 x 30 mm of
// cases/direct_shear.toml, about 600 balls, normal stresses 50 and 150 kPa). The micro tensile strength keeps its
// ratio to the micro cohesion (calibrate.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "topple/config/load_case.h"
#include "topple/scenario/calibrate.h"
#include "topple/scenario/direct_shear.h"
#include "topple/scenario/lab_test.h"

namespace topple::scenario {
namespace {

namespace fs = std::filesystem;
const std::string kCases = std::string(TOPPLE_SOURCE_DIR) + "/cases/";

/// The small direct shear case with the given joint strength; the whole [[joints]] table is written, as an
/// included array of tables is replaced whole.
void write_shear(const fs::path& file, double cohesion, double bonded_friction_deg) {
    std::ofstream(file) << "include = [\"" << kCases << "direct_shear.toml\"]\n"
                        << "[lab]\nwidth = 0.04\nheight = 0.03\ngrip_length = 0.006\nnormal_stresses = [50e3, 150e3]\n"
                        << "[[joints]]\nname = \"joint\"\ndip = 0.0\ndip_direction = 0.0\nkn = 2.4e11\nks = 1.0e11\n"
                        << "friction_angle = 26.0\nbonded = true\ncohesion = " << cohesion
                        << "\ntensile_strength = " << cohesion << "\nbonded_friction_angle = " << bonded_friction_deg
                        << "\n";
}

/// The peaks' Mohr-Coulomb fit of one run of the case (its seed's packing).
MohrCoulombFit measure(const fs::path& file) {
    const Case c = load_case(file.string());
    PackingReport r;
    const DirectShearSpecimen specimen = build_direct_shear_specimen(c, pack_lab_box(c, r));
    std::vector<double> sigma, tau;
    for (double s : c.lab.normal_stresses) {
        const DirectShearTest t = run_direct_shear(c, specimen, s, 20);
        sigma.push_back(t.normal_stress_at_peak), tau.push_back(t.peak_shear_stress);
    }
    return fit_mohr_coulomb(sigma, tau);
}

TEST(JointCalibration, RecoversTheMacroValuesOfKnownMicroParameters) {
    const fs::path dir = fs::temp_directory_path() / "topple_joint_calibration_recovery";
    fs::remove_all(dir);
    fs::create_directories(dir);
    write_shear(dir / "known.toml", 30e3, 34.0);
    const MohrCoulombFit known = measure(dir / "known.toml");
    const double phi_deg = known.friction_angle * 180 / std::numbers::pi;
    std::printf("targets: friction angle %.4f degrees, cohesion %.5g Pa\n", phi_deg, known.cohesion);
    ASSERT_GT(known.cohesion, 0);

    // The start (its macro values are the calibration's round 1 in rounds.csv).
    write_shear(dir / "shear.toml", 15e3, 26.0);
    std::ofstream(dir / "calibrate.toml") << "[run]\nname = \"joint_recovery\"\n[calibration]\n"
                                          << "direct_shear_case = \"shear.toml\"\njoint_friction_angle = " << phi_deg
                                          << "\njoint_cohesion = " << known.cohesion
                                          << "\ntolerance = 0.03\nmax_iterations = 10\n";
    RunOptions o;
    o.executable = TOPPLE_BINARY;  // the specimens run as child processes of topple, not of this test
    o.out_dir = (dir / "run").string();
    o.force = true;
    o.quiet = true;
    ASSERT_EQ(calibrate_case(load_case((dir / "calibrate.toml").string()), o), 0)
        << "not calibrated: see " << o.out_dir << "/log.txt";

    // calibration.csv: the two rows, each within the tolerance.
    std::ifstream table(dir / "run/calibration.csv");
    std::string line;
    std::getline(table, line);
    EXPECT_EQ(line, "macro_parameter,target,obtained,difference_percent,specimens,scatter_percent");
    int rows = 0;
    while (std::getline(table, line)) {
        std::printf("%s\n", line.c_str());
        std::stringstream fields(line);
        std::string f[6];
        for (std::string& x : f) std::getline(fields, x, ',');
        EXPECT_LE(std::fabs(std::stod(f[3])), 3.0) << line;
        EXPECT_EQ(std::stoi(f[4]), 1) << line;
        ++rows;
    }
    EXPECT_EQ(rows, 2);

    // calibrated.toml holds a [[joints]] table: a direct shear case that includes it after the small case reads
    // the found joint.
    std::ofstream(dir / "found.toml") << "include = [\"shear.toml\", \"" << (dir / "run/calibrated.toml").string()
                                      << "\"]\n";
    const Case found = load_case((dir / "found.toml").string());
    ASSERT_EQ(found.joints.size(), 1u);
    const JointSetSpec& j = found.joints.front();
    std::printf("found: cohesion %.5g Pa, tensile strength %.5g Pa, bonded friction angle %.4f degrees\n", j.cohesion,
                j.tensile_strength, j.bonded_friction_angle * 180 / std::numbers::pi);
    EXPECT_EQ(j.tensile_strength, j.cohesion) << "the tensile strength keeps its ratio to the cohesion (here 1)";
    EXPECT_TRUE(j.bonded);
    EXPECT_NEAR(j.friction_angle * 180 / std::numbers::pi, 26.0, 1e-12) << "the sliding friction is not calibrated";
    // The fragment holds, to the bit, the micro values of the round that met the targets (its last row in
    // rounds.csv, written with 17 digits): that round ran the same packing with them, so a direct shear run of
    // found.toml gives that round's macro values again (the runs are deterministic: tests/determinism).
    std::ifstream rounds(dir / "run/rounds.csv");
    std::string last;
    while (std::getline(rounds, line))
        if (!line.empty()) last = line;
    std::stringstream fields(last);
    std::string f[6];
    for (std::string& x : f) std::getline(fields, x, ',');
    std::printf("the last round: %s\n", last.c_str());
    EXPECT_EQ(j.cohesion, std::stod(f[1]));
    EXPECT_EQ(j.tensile_strength, std::stod(f[2]));
    EXPECT_NEAR(j.bonded_friction_angle * 180 / std::numbers::pi, std::stod(f[3]), 1e-12 * std::stod(f[3]));
    EXPECT_NEAR(std::stod(f[4]), phi_deg, 0.03 * phi_deg);
    EXPECT_NEAR(std::stod(f[5]), known.cohesion, 0.03 * known.cohesion);
}

}  // namespace
}  // namespace topple::scenario
