#pragma once
// The direct shear test of one rock joint (issue 10; ISRM suggested method for the shear strength of rock
// discontinuities; the smooth-joint calibrations of Mas Ivars et al. 2011 and Bahaaddini et al. 2013): a prism
// of the bonded rock, packed as the lab specimens are, with one smooth joint through its mid-height (the case's
// single [[joints]] set, its plane made horizontal). Its bottom layer (grip_length) is held fixed; its top layer,
// the upper grip, moves as a rigid platen: first down until the joint carries the normal stress, then along x at
// lab.platen_velocity while a servo on its vertical velocity holds that stress (a constant normal load). One test
// per normal stress, each from the same packing. The peak shear stresses against the normal stresses give the
// joint's Mohr-Coulomb cohesion and friction angle; the stresses at the end of the travel, its residual ones.
#include <functional>
#include <string>
#include <vector>

#include "topple/config/case.h"
#include "topple/dem/dem_system.h"

namespace topple::scenario {

/// One sample of a test's curve. Stresses on the joint's nominal area (the prism's section), compression and
/// the upper half's push along +x positive [Pa].
struct DirectShearSample {
    long long step = 0;                ///< from the start of the shear
    double shear_displacement = 0;     ///< the upper grip's travel along x [m]
    double normal_displacement = 0;    ///< the upper grip's rise since the shear started (dilation positive) [m]
    double shear_stress = 0, normal_stress = 0;
    long long joint_cracks = 0, matrix_cracks = 0;  ///< since the start of the test (the normal loading's too)
};

/// What one test gives.
struct DirectShearTest {
    double normal_stress_target = 0;
    double peak_shear_stress = 0, normal_stress_at_peak = 0, shear_displacement_at_peak = 0;
    /// Means over the last quarter of the travel: the joint sliding after its bonds broke.
    double residual_shear_stress = 0, residual_normal_stress = 0;
    /// Secant tau / u at half the peak [Pa/m]: the specimen's, i.e. the joint's in series with the two halves' shear.
    double shear_stiffness = 0;
    /// Secant sigma_n / (the upper grip's approach) at the end of the normal loading [Pa/m]: the specimen's.
    double normal_stiffness = 0;
    long long normal_steps = 0, shear_steps = 0;
    long long joint_cracks = 0, matrix_cracks = 0;
    std::vector<DirectShearSample> samples;
};

/// A least-squares line tau = c + sigma tan(phi) through (normal, shear) pairs.
struct MohrCoulombFit {
    double friction_angle = 0;  ///< phi [rad]
    double cohesion = 0;        ///< c [Pa]
    double r2 = 0;              ///< the coefficient of determination (1 for 2 points)
};
/// Needs at least two distinct normal stresses; throws std::invalid_argument otherwise.
MohrCoulombFit fit_mohr_coulomb(const std::vector<double>& normal, const std::vector<double>& shear);

/// The specimen, ready to load: at rest, bonded, its joint installed, the grips fixed.
struct DirectShearSpecimen {
    dem::DemSystem sys;
    double plane_z = 0;                  ///< the joint plane's height [m]
    double area = 0;                     ///< the joint's nominal area, the prism's section [m^2]
    std::size_t bonds = 0;
    long long relax_steps = 0;
    /// The bonded joint rows' contact area over the plane's area: the macro cohesion a plane of these rows
    /// would have if every row broke at once is this times the micro cohesion.
    double joint_bonded_area_fraction = 0;
    long long upper_grip = 0, lower_grip = 0;  ///< balls held in each grip
};

/// The specimen of a direct shear case from its packed box (pack_lab_box): every ball of the box, the joint
/// (joints[0] as a horizontal plane through the box's mid-height), the grips (the balls whose centres lie within
/// grip_length of the bottom or top), the bonds, then a relaxation at rest.
DirectShearSpecimen build_direct_shear_specimen(const Case& c, const dem::DemSystem& packed);

/// One test at `normal_stress` on a copy of the specimen: the normal loading (the upper grip down at
/// platen_velocity, then the servo until the stress holds within 1 %), then the shear over lab.shear_travel,
/// sampled every `sample_every` steps. `stop` is asked between steps (a signal); true ends the test early.
/// `end_state`, if given, receives the specimen as the test left it.
DirectShearTest run_direct_shear(const Case& c, DirectShearSpecimen specimen, double normal_stress,
                                 long long sample_every, const std::function<bool()>& stop = {},
                                 dem::DemSystem* end_state = nullptr);

/// direct_shear.csv: one row per sample of every test (the test's index and target first).
std::string direct_shear_csv_header();
std::string direct_shear_csv_rows(int test, const DirectShearTest& t);

}  // namespace topple::scenario
