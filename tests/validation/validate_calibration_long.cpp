// The calibrated rock against its macro targets (label "long": `make test-long`).
// References: the seed's Table 3 actual values (UCS 5.6 MPa, tensile strength 1.4 MPa, Poisson's ratio
// 0.16, Young's modulus 2.4 GPa) for the dry rock, and the same times the softening coefficient 0.49 for
// the submerged rock (seed section 3.2). The issue asks for all four within 3 %, each on its own.
// The calibration itself is checked in the default tests by validate_calibration (recovery of known
// parameters).
//  1. cases/ucs.toml and cases/tension.toml (and their *_soft twins), with the committed fragments
//     cases/rock_dry.toml / rock_soft.toml, give the targets within 3 %: anyone can rerun a line of the
//     table.
//  2. `topple calibrate` reaches the targets from the seed's own micro parameters (Table 4 for the dry
//     rock), i.e. the algorithm works, not only its stored answer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "topple/config/load_case.h"
#include "topple/scenario/calibrate.h"
#include "topple/scenario/lab_test.h"

namespace topple::scenario {
namespace {

const std::string kCases = std::string(TOPPLE_SOURCE_DIR) + "/cases/";

/// The mean of `count` specimens of a lab case (what `topple calibrate` compares with the targets, with
/// its default 5 UCS and 3 direct tension specimens).
LabResult lab(const std::string& file, int count) { return mean_lab_result(load_case(kCases + file), count); }

void expect_within(const char* what, double obtained, double target, double tol) {
    std::printf("%-18s target %.5g obtained %.5g difference %+.2f %%\n", what, target, obtained,
                100 * (obtained - target) / target);
    EXPECT_LE(std::fabs(obtained - target) / target, tol) << what;
}

// E, nu, UCS and sigma_t each within 3 % (means of 5 UCS prisms of 100 x 100 x 200 mm and 3 direct tension
// prisms of the same size, as the calibration takes them; the prism's size: docs/VALIDATION.md "Specimen size";
// why the direct pull: "Calibration").
void check_rock(const std::string& suffix, double factor) {
    const LabResult u = lab("ucs" + suffix + ".toml", 5);
    const LabResult b = lab("tension" + suffix + ".toml", 3);
    expect_within("Young's modulus", u.young_modulus, factor * 2.4e9, 0.03);
    expect_within("Poisson's ratio", u.poisson_ratio, factor * 0.16, 0.03);
    expect_within("UCS", u.peak_stress, factor * 5.6e6, 0.03);
    expect_within("tensile strength", b.peak_stress, factor * 1.4e6, 0.03);
}

TEST(CalibratedRock, DryCasesMeetTableThree) { check_rock("", 1.0); }

TEST(CalibratedRock, SoftenedCasesMeetTableThreeTimesTheSofteningCoefficient) { check_rock("_soft", 0.49); }

TEST(CalibratedRock, CalibrationFromTheSeedsTableFourConverges) {
    // A calibration case whose lab cases include the seed's Table 4 parameters instead of the
    // calibrated fragment.
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "topple_calibration_long";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "table4.toml") << "[contact]\nemod = 1.2e9\nkratio = 1.4\nfriction = 0.2\n"
                                          "[bonds]\nemod = 1.2e9\nkratio = 1.4\ntensile_strength = 1.4e6\n"
                                          "cohesion = 1.8e6\nfriction_angle = 10.0\n";
    for (const char* t : {"ucs", "tension"}) {
        std::ifstream in(kCases + t + ".toml");
        std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const std::string from = "include = [\"rock_dry.toml\"]";
        text.replace(text.find(from), from.size(), "include = [\"table4.toml\"]");
        std::ofstream(dir / (std::string(t) + ".toml")) << text;
    }
    std::ofstream(dir / "calibrate.toml") << "[run]\nname = \"calibrate_long\"\n[calibration]\nucs_case = \"ucs.toml\"\n"
                                             "tension_case = \"tension.toml\"\nyoung_modulus = 2.4e9\n"
                                             "poisson_ratio = 0.16\nucs = 5.6e6\ntensile_strength = 1.4e6\n"
                                             "max_iterations = 20\n";
    const Case c = load_case((dir / "calibrate.toml").string());
    RunOptions o;
    o.executable = TOPPLE_BINARY;  // the specimens run as child processes of topple, not of this test
    o.out_dir = (dir / "run").string();
    o.force = true;
    // Exit 0: all four met within the calibration's tolerance (3 %).
    const int rc = calibrate_case(c, o);
    EXPECT_EQ(rc, 0);
    std::ifstream table(dir / "run" / "calibration.csv");
    std::string line;
    std::getline(table, line);  // header
    int rows = 0;
    while (std::getline(table, line)) {
        // macro_parameter,target,obtained,difference_percent,specimens,scatter_percent
        std::stringstream fields(line);
        std::string field;
        for (int i = 0; i < 4; ++i) std::getline(fields, field, ',');
        std::printf("%s\n", line.c_str());
        EXPECT_LE(std::fabs(std::stod(field)), 3.0) << line;
        ++rows;
    }
    EXPECT_EQ(rows, 4);
}

}  // namespace
}  // namespace topple::scenario
