// The direct shear test of one smooth joint (issue 10; scenario/direct_shear.h) on a small prism of
// cases/direct_shear.toml. References: the smooth-joint law (Mas Ivars et al. 2011, IJRMMS 48:219; PHYSICS.md 4):
// every joint row slides in the plane's own frame whatever the balls' geometry, so a planar joint whose rows all
// slide resists exactly sigma_n tan(phi_j) (its macro friction angle is the micro one, with no cohesion); a
// bonded row holds c A + F_n tan(phi_b) before it breaks, so a plane's peak lies between its sliding resistance and
// that of every row at its strength at once, sigma_n tan(phi_b) + c (bonded rows' area / plane's area). And the least-squares line of the Mohr-Coulomb fit, against a line by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "topple/config/load_case.h"
#include "topple/scenario/direct_shear.h"
#include "topple/scenario/lab_test.h"

namespace topple::scenario {
namespace {

const std::string kCases = std::string(TOPPLE_SOURCE_DIR) + "/cases/";

// A 40 x 40 x 30 mm prism (about 600 balls) of cases/direct_shear.toml: its joint, grips of 6 mm, the case's
// speed and travel, two normal stresses.
Case small_shear(std::vector<std::string> more = {}) {
    more.insert(more.begin(), {"lab.width=0.04", "lab.height=0.03", "lab.grip_length=0.006",
                               "lab.normal_stresses=[50e3, 150e3]"});
    return load_case(kCases + "direct_shear.toml", more);
}

const dem::DemSystem& packing() {
    static const dem::DemSystem packed = [] {
        PackingReport r;
        return pack_lab_box(small_shear(), r);
    }();
    return packed;
}

std::vector<DirectShearTest> run_all(const Case& c) {
    const DirectShearSpecimen specimen = build_direct_shear_specimen(c, packing());
    std::vector<DirectShearTest> tests;
    for (double sigma : c.lab.normal_stresses) tests.push_back(run_direct_shear(c, specimen, sigma, 20));
    return tests;
}

TEST(MohrCoulomb, FitRecoversALineAndRefusesOneStress) {
    const double phi = 30 * std::numbers::pi / 180, c = 12e3;
    std::vector<double> sigma{20e3, 60e3, 150e3}, tau;
    for (double s : sigma) tau.push_back(c + s * std::tan(phi));
    const MohrCoulombFit f = fit_mohr_coulomb(sigma, tau);
    EXPECT_NEAR(f.friction_angle, phi, 1e-12);
    EXPECT_NEAR(f.cohesion, c, 1e-6);
    EXPECT_NEAR(f.r2, 1.0, 1e-12);
    EXPECT_THROW(fit_mohr_coulomb({50e3, 50e3}, {30e3, 31e3}), std::invalid_argument);
}

// A joint whose bonds have no strength slides from the start: the plane's friction is the rows' 26 degrees and
// its cohesion nothing, at both normal stresses, and the servo holds the normal stress while it slides.
TEST(DirectShear, AJointWithoutStrengthSlidesAtItsMicroFrictionAngle) {
    const Case c = small_shear({"joints[0].cohesion=0", "joints[0].tensile_strength=0", "joints[0].bonded_friction_angle=26"});
    const std::vector<DirectShearTest> tests = run_all(c);
    std::vector<double> sigma, tau;
    for (const DirectShearTest& t : tests) {
        std::printf("sigma %.4g Pa: peak %.5g Pa, residual %.5g under %.5g Pa\n", t.normal_stress_target,
                    t.peak_shear_stress, t.residual_shear_stress, t.residual_normal_stress);
        EXPECT_NEAR(t.residual_normal_stress, t.normal_stress_target, 0.01 * t.normal_stress_target);
        sigma.push_back(t.residual_normal_stress), tau.push_back(t.residual_shear_stress);
    }
    const MohrCoulombFit f = fit_mohr_coulomb(sigma, tau);
    EXPECT_NEAR(f.friction_angle * 180 / std::numbers::pi, 26.0, 0.3);
    EXPECT_NEAR(f.cohesion, 0.0, 500.0);  // under 1 % of the larger shear stress
}

// The bonded joint (the case's calibrated 21 kPa and 36.2 degrees): each peak between the plane's sliding
// resistance and every bonded row at its strength at once, and after the bonds broke it slides at 26 degrees.
TEST(DirectShear, ABondedJointPeaksBetweenSlidingAndEveryBondAtOnce) {
    const Case c = small_shear();
    const DirectShearSpecimen specimen = build_direct_shear_specimen(c, packing());
    const double tan_phi = std::tan(c.joints[0].friction_angle), tan_phi_b = std::tan(c.joints[0].bonded_friction_angle),
                 c_plane = c.joints[0].cohesion * specimen.joint_bonded_area_fraction;
    std::vector<double> sigma, tau;
    for (double target : c.lab.normal_stresses) {
        const DirectShearTest t = run_direct_shear(c, specimen, target, 20);
        const double s = t.normal_stress_at_peak;
        std::printf("sigma %.4g Pa: peak %.5g Pa (sliding %.5g, every bond %.5g), residual %.5g; %lld joint cracks\n",
                    target, t.peak_shear_stress, s * tan_phi, s * tan_phi_b + c_plane, t.residual_shear_stress,
                    t.joint_cracks);
        EXPECT_GT(t.peak_shear_stress, s * tan_phi);
        EXPECT_LE(t.peak_shear_stress, s * tan_phi_b + c_plane);
        EXPECT_GT(t.joint_cracks, 0);
        sigma.push_back(t.residual_normal_stress), tau.push_back(t.residual_shear_stress);
    }
    EXPECT_NEAR(fit_mohr_coulomb(sigma, tau).friction_angle * 180 / std::numbers::pi, 26.0, 0.3);
}

}  // namespace
}  // namespace topple::scenario
