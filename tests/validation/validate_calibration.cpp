// `topple calibrate` recovers known micro parameters (default tests; the full-size calibration against the
// seed's Table 3 is validate_calibration_long).
// Reference: the targets are the macro values that the model itself gives with a known set of micro
// parameters (cases/rock_dry.toml) on the same specimens, so a ratio UCS/sigma_t the model can reach by
// construction; the calibration starts far from that set (moduli x1.6, stiffness ratios x0.7, bond strengths
// x1.4) and must meet all four targets within its 3 % tolerance and land near the known parameters
// (Potyondy & Cundall 2004, section 3: E is set by the moduli at fixed stiffness ratios, nu by the stiffness
// ratios, the strengths by the bond strengths). The specimens are the small ones of validate_lab_tests
// (30 x 30 x 60 mm prisms, 40 x 20 mm discs), two UCS and three Brazilian per round, so that the test
// checks the means over several specimens, as the calibration computes them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "topple/config/load_case.h"
#include "topple/scenario/calibrate.h"
#include "topple/scenario/lab_test.h"

namespace topple::scenario {
namespace {

namespace fs = std::filesystem;
const std::string kCases = std::string(TOPPLE_SOURCE_DIR) + "/cases/";

constexpr int kUcsSpecimens = 2, kBrazilianSpecimens = 3;

/// A small lab case: the committed one, with the small specimen's size and rate and the given micro
/// parameters (the includer's keys win over the included case's).
void write_lab(const fs::path& file, const char* test, const std::string& micro) {
    const std::string t = test;
    std::ofstream(file) << "include = [\"" << kCases << test << ".toml\"]\n[lab]\n"
                        << (t == "ucs"         ? "width = 0.03\nheight = 0.06\nplaten_velocity = 0.012\n"
                            : t == "tension" ? "width = 0.03\nheight = 0.06\ngrip_length = 0.006\nplaten_velocity = 0.003\n"
                                             : "width = 0.04\nheight = 0.02\nplaten_velocity = 0.016\n")
                        << micro;
}

std::string micro_text(double emod, double kratio, double tensile, double cohesion) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "[contact]\nemod = %.17g\nkratio = %.17g\n[bonds]\nemod = %.17g\nkratio = %.17g\n"
                  "tensile_strength = %.17g\ncohesion = %.17g\n",
                  emod, kratio, emod, kratio, tensile, cohesion);
    return buf;
}

/// Means over `count` specimens (seeds run.seed, +1, ...), as the calibration takes them.
LabResult mean_of(const fs::path& file, int count) { return mean_lab_result(load_case(file.string()), count); }

/// Writes DIR/calibrate.toml (the UCS case DIR/ucs.toml and the tensile case DIR/TEST.toml, TEST "brazilian" or
/// "tension", against the targets u and sigma_t) and runs it into DIR/run; returns its exit code.
int calibrate_to(const fs::path& dir, const char* name, const char* test, const LabResult& u, double sigma_t,
                 int tensile_specimens) {
    const std::string t = test, kind = t == "tension" ? "tension" : "brazilian";
    std::ofstream(dir / "calibrate.toml") << "[run]\nname = \"" << name << "\"\n[calibration]\nucs_case = \"ucs.toml\"\n"
                                          << kind << "_case = \"" << t << ".toml\"\n"
                                          << "young_modulus = " << u.young_modulus << "\npoisson_ratio = "
                                          << u.poisson_ratio << "\nucs = " << u.peak_stress
                                          << "\ntensile_strength = " << sigma_t
                                          << "\ntolerance = 0.03\nmax_iterations = 10\nucs_specimens = "
                                          << kUcsSpecimens << "\n" << kind << "_specimens = " << tensile_specimens
                                          << "\n";
    RunOptions o;
    o.executable = TOPPLE_BINARY;  // the specimens run as child processes of topple, not of this test
    o.out_dir = (dir / "run").string();
    o.force = true;
    o.quiet = true;
    return calibrate_case(load_case((dir / "calibrate.toml").string()), o);
}

/// The lab case with the fragment the calibration in DIR/run wrote (calibrated.toml is a fragment: a lab case
/// that includes it after the committed case reads it back).
Case found_rock(const fs::path& dir) {
    std::ofstream(dir / "found.toml") << "include = [\"" << kCases << "ucs.toml\", \"" << (dir / "run/calibrated.toml").string()
                                      << "\"]\n";
    return load_case((dir / "found.toml").string());
}

TEST(Calibration, RecoversKnownMicroParametersFromTheirMacroValues) {
    const fs::path dir = fs::temp_directory_path() / "topple_calibration_recovery";
    fs::remove_all(dir);
    fs::create_directories(dir / "known");
    const Case rock = load_case(kCases + "ucs.toml");
    const double emod = rock.bonds.emod, kratio = rock.bonds.kratio, tensile = rock.bonds.tensile_strength,
                 cohesion = rock.bonds.cohesion;

    // The targets: what the known parameters give.
    write_lab(dir / "known/ucs.toml", "ucs", micro_text(emod, kratio, tensile, cohesion));
    write_lab(dir / "known/brazilian.toml", "brazilian", micro_text(emod, kratio, tensile, cohesion));
    const LabResult u = mean_of(dir / "known/ucs.toml", kUcsSpecimens);
    const LabResult b = mean_of(dir / "known/brazilian.toml", kBrazilianSpecimens);
    std::printf("targets: E %.5g Pa, nu %.5g, UCS %.5g Pa, sigma_t %.5g Pa\n", u.young_modulus, u.poisson_ratio,
                u.peak_stress, b.peak_stress);

    // The calibration, from a start far from them.
    const std::string start = micro_text(1.6 * emod, 0.7 * kratio, 1.4 * tensile, 1.4 * cohesion);
    write_lab(dir / "ucs.toml", "ucs", start);
    write_lab(dir / "brazilian.toml", "brazilian", start);
    ASSERT_EQ(calibrate_to(dir, "recovery", "brazilian", u, b.peak_stress, kBrazilianSpecimens), 0)
        << "not calibrated: see " << (dir / "run/log.txt").string();

    // calibration.csv: four rows in the Table 3 form, each within the tolerance, over the specimens asked.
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
        EXPECT_EQ(std::stoi(f[4]), f[0].rfind("tensile", 0) == 0 ? kBrazilianSpecimens : kUcsSpecimens) << line;
        ++rows;
    }
    EXPECT_EQ(rows, 4);
    for (int s = 0; s < kBrazilianSpecimens; ++s) {
        char name[64];
        std::snprintf(name, sizeof name, "run/round_01/brazilian_seed%02llu",
                      static_cast<unsigned long long>(specimen_case(rock, s).run.seed));
        EXPECT_TRUE(fs::exists(dir / name / "summary.json")) << name;
    }

    // The parameters found, against the known ones. The macro targets are met within 3 %, and E ~ E*,
    // nu ~ kappa^0.6 and the strengths ~ the bond strengths (measured slopes), so each parameter is
    // recovered to about the tolerance over its slope.
    const Case found = found_rock(dir);
    std::printf("found / known: E* %.4f, kappa %.4f, tensile %.4f, cohesion %.4f\n", found.bonds.emod / emod,
                found.bonds.kratio / kratio, found.bonds.tensile_strength / tensile, found.bonds.cohesion / cohesion);
    EXPECT_NEAR(found.bonds.emod / emod, 1.0, 0.06);
    EXPECT_NEAR(found.bonds.kratio / kratio, 1.0, 0.10);
    EXPECT_NEAR(found.bonds.tensile_strength / tensile, 1.0, 0.06);
    EXPECT_NEAR(found.bonds.cohesion / found.bonds.tensile_strength, cohesion / tensile, 1e-12 * cohesion / tensile)
        << "the two bond strengths are scaled together";
}

// Against the direct pull the calibration also drives the ratio UCS / sigma_t, by the bond cohesion alone
// (calibrate.h: the prism's UCS follows the cohesion, the pull's sigma_t does not). Reference as above: the
// targets are what known parameters give (here with the cohesion over the tensile strength 1.6 times the
// committed rock's); the start is off in all four, the ratio of the two bond strengths included (x 0.7), and
// the calibration must meet the four targets and find that ratio again.
TEST(Calibration, RecoversTheBondStrengthsRatioAgainstTheDirectPull) {
    const fs::path dir = fs::temp_directory_path() / "topple_calibration_recovery_tension";
    fs::remove_all(dir);
    fs::create_directories(dir / "known");
    const Case rock = load_case(kCases + "ucs.toml");
    const double emod = rock.bonds.emod, kratio = rock.bonds.kratio, tensile = rock.bonds.tensile_strength,
                 cohesion = 1.6 * rock.bonds.cohesion;
    constexpr int kTensionSpecimens = 2;

    write_lab(dir / "known/ucs.toml", "ucs", micro_text(emod, kratio, tensile, cohesion));
    write_lab(dir / "known/tension.toml", "tension", micro_text(emod, kratio, tensile, cohesion));
    const LabResult u = mean_of(dir / "known/ucs.toml", kUcsSpecimens);
    const LabResult t = mean_of(dir / "known/tension.toml", kTensionSpecimens);
    std::printf("targets: E %.5g Pa, nu %.5g, UCS %.5g Pa, sigma_t (direct) %.5g Pa, ratio %.4g\n", u.young_modulus,
                u.poisson_ratio, u.peak_stress, t.peak_stress, u.peak_stress / t.peak_stress);

    const std::string start = micro_text(1.3 * emod, 0.8 * kratio, 1.2 * tensile, 1.2 * 0.7 * cohesion);
    write_lab(dir / "ucs.toml", "ucs", start);
    write_lab(dir / "tension.toml", "tension", start);
    ASSERT_EQ(calibrate_to(dir, "recovery_tension", "tension", u, t.peak_stress, kTensionSpecimens), 0)
        << "not calibrated: see " << (dir / "run/log.txt").string();
    const Case found = found_rock(dir);
    const double ratio_found = found.bonds.cohesion / found.bonds.tensile_strength, ratio_known = cohesion / tensile;
    std::printf("found / known: E* %.4f, kappa %.4f, tensile %.4f, cohesion / tensile %.4f\n", found.bonds.emod / emod,
                found.bonds.kratio / kratio, found.bonds.tensile_strength / tensile, ratio_found / ratio_known);
    // Each within about the tolerance over its slope (E ~ E*, sigma_t ~ sigma-bar_c, UCS/sigma_t ~ ratio^0.67).
    EXPECT_NEAR(found.bonds.emod / emod, 1.0, 0.06);
    EXPECT_NEAR(found.bonds.kratio / kratio, 1.0, 0.10);
    EXPECT_NEAR(found.bonds.tensile_strength / tensile, 1.0, 0.06);
    EXPECT_NEAR(ratio_found / ratio_known, 1.0, 0.10);
}

}  // namespace
}  // namespace topple::scenario
