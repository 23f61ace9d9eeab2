#pragma once
// Laboratory tests of the bonded rock as scenarios (PHYSICS.md 10e; Potyondy & Cundall 2004; ISRM
// suggested methods): a UCS prism or cylinder (H/W given by the case) and a Brazilian disc, cut from a
// radius-expansion packing of the case's size distribution, bonded, and loaded between two platens (Coulomb
// friction lab.platen_friction: frictionless ones let the layer of balls on them be wedged apart, so that the
// specimen fails from its ends) that move toward each other at a constant speed; and a direct tension prism or cylinder whose end
// layers (grip_length each) are held as grips and pulled apart at that speed. The monitor samples the stress-strain curve,
// stops the test after the peak, and derives E, nu, UCS or the tensile strength from the curve.
#include <string>
#include <vector>

#include "topple/config/case.h"
#include "topple/dem/dem_system.h"
#include "topple/scenario/build_system.h"

namespace topple::scenario {

/// The geometry the measurements need, fixed when the specimen is made (and kept in the checkpoint).
struct LabGeometry {
    double platen_gap = 0;       ///< H0 (UCS) or D0 (Brazilian): platen separation at the start; tension: the free length between the grips [m]
    double area = 0;             ///< UCS, tension: loaded cross-section [m^2]
    double diameter = 0;         ///< Brazilian: D [m]
    double thickness = 0;        ///< Brazilian: t [m]
    double axis_x = 0, axis_y = 0;  ///< UCS: the specimen's axis (lateral strain is radial from it) [m]
    long long relax_steps = 0;   ///< steps of the relaxation before loading
    long long cracks_before_loading = 0;  ///< bonds that broke in that relaxation (not counted in the test)
};

/// The two platens of a lab test (walls "platen.bottom" and "platen.top", normals +z and -z,
/// the friction lab.platen_friction, none in the tension test; the case's contact law otherwise), through the
/// given points.
std::vector<dem::Wall> lab_platens(const Case& c, Vec3 bottom_point, Vec3 top_point);

/// The geometric stage of a lab test (and of a slope's block): the specimen's box packed by radius expansion
/// (frictionless, with a reference contact law, overlaps reduced), independent of the micro parameters.
/// Deterministic: the same case gives the same packing, so a calibration packs once and every round (and every
/// later run of the lab case) starts from the same balls. With a `cache_dir` (`--packing-cache DIR`) the balls
/// are read from DIR/<hash of packing_identity>.packing when it holds them, else packed and written there
/// (io/packing_file.h) with the mass and inertia the packing gave them, so a run gives the same bits with or
/// without the cache (the slope's density scale sums the packed masses). A file of an older format is packed
/// again and written over.
dem::DemSystem pack_lab_box(const Case& c, PackingReport& packing, const std::string& cache_dir = {});

/// The text of every input that decides pack_lab_box's balls: run.seed, [particles] (the box included),
/// [[materials]], [dem] and [[fixed]] as resolved TOML, with the algorithm's version. Two cases of the same
/// identity pack the same balls (a UCS prism and a direct tension prism of one seed and box do).
std::string packing_identity(const Case& c);

/// Makes the specimen of a lab case from its packed box: cuts the shape, replaces the mould by the two
/// platens (walls "platen.bottom" and "platen.top", normal along z), installs the bonds with the case's
/// micro parameters, relaxes it with the platens at rest, then sets the platen velocities. Returns a
/// system at step 0.
dem::DemSystem build_lab_specimen(const Case& c, const dem::DemSystem& packed, LabGeometry& geometry,
                                  std::size_t& bonds);

/// One sample of the curve. Stresses compression positive [Pa]; strains: axial shortening positive,
/// lateral extension positive [-]. In the tension test the other way round: tension, axial extension and
/// lateral contraction positive (the curve rises to the tensile strength).
struct LabSample {
    long long step = 0;
    double time = 0;
    double axial_strain = 0, lateral_strain = 0, stress = 0;
    long long cracks_tension = 0, cracks_shear = 0;
    /// UCS: the strains of the gauge, the balls of the middle half of the height, as an extensometer reads
    /// them (least squares of their displacements: the axial slope against height, the radial strain about the
    /// axis); the same signs as axial_strain and lateral_strain. 0 in the other tests.
    double gauge_axial_strain = 0, gauge_lateral_strain = 0;
};

/// What the curve gives (PHYSICS.md 10e). UCS: E = secant modulus at 50 % of the peak, nu = lateral over
/// axial strain at the same point, both from the gauge's strains (the middle half of the height, as an
/// extensometer: the platens' strains hold the layers on them too), ucs = peak stress. Brazilian:
/// tensile_strength = 2 F_max/(pi D t). Tension: tensile_strength = F_max / A, E and nu as the UCS test's, in
/// tension, from the free balls' strains.
struct LabResult {
    double peak_stress = 0;      ///< UCS: peak axial stress; Brazilian: 2 F_max/(pi D t) [Pa]
    double peak_strain = 0;
    double young_modulus = 0, poisson_ratio = 0;
    /// UCS: the same secants from the platens' strains (their gap and the balls' mean radial strain; 0 in the
    /// other tests).
    double young_modulus_platens = 0, poisson_ratio_platens = 0;
    bool peak_passed = false;    ///< the stress fell below stop_fraction of the peak after it
    long long peak_step = 0;     ///< the step of the peak's sample
};

/// Where a UCS prism cracks before its peak (issue 10: a prism that fails from its ends measures its platens):
/// the cracks up to peak_step and the share of them within an eighth of the height of either end (those two
/// zones hold a quarter of the volume). The ends are the platens' positions at the start.
struct EndZoneCracks {
    long long before_peak = 0, near_ends = 0;
    double fraction = 0;  ///< near_ends / before_peak (0 without cracks)
};
EndZoneCracks end_zone_cracks(const std::vector<dem::Crack>& cracks, long long peak_step, double z_bottom, double z_top);

class LabMonitor {
public:
    LabMonitor(const LabSection& lab, const LabGeometry& g) : lab_(lab), geometry_(g) {}
    /// Samples the system now; returns the sample (also kept).
    const LabSample& sample(const dem::DemSystem& sys);
    /// Puts back samples read from a run's stress_strain.csv (resume).
    void restore(std::vector<LabSample> samples) { samples_ = std::move(samples); }
    /// True once the stress has fallen below stop_fraction of the peak after it, or the axial strain
    /// reached max_strain.
    bool finished() const;
    LabResult result() const;
    /// The secant Young's modulus and Poisson's ratio from the first sample to where the rising curve
    /// first reaches `stress` (interpolated between the samples around it; not after the peak). result()
    /// takes them at half the peak. {0, 0} if the curve never gets there.
    struct Secant {
        double young_modulus = 0, poisson_ratio = 0;
    };
    /// `gauge`: from the gauge's strains instead of the platens' (UCS).
    Secant secant_at(double stress, bool gauge = false) const;
    const std::vector<LabSample>& samples() const { return samples_; }

    static std::string csv_header();
    static std::string csv_row(const LabSample& s);
    /// Reads rows with step <= last_step from a stress_strain.csv.
    static std::vector<LabSample> read_csv(const std::string& path, long long last_step);

private:
    /// The sample with the highest stress (the first of equals; 0 when there are none).
    std::size_t peak_index() const;
    /// The tension test's stress and strains (lab_test.cpp).
    void sample_tension(const dem::DemSystem& sys, LabSample& x) const;
    /// The UCS gauge's strains (lab_test.cpp).
    void sample_gauge(const dem::DemSystem& sys, LabSample& x) const;
    LabSection lab_;
    LabGeometry geometry_;
    std::vector<LabSample> samples_;
};

/// A lab test without a run directory (tests, quick studies): builds the specimen from `packed`, loads it
/// until the monitor says it is finished (sampling every output.series_every steps) and returns the
/// result; `monitor_out`, if given, receives the monitor (its samples: the curve).
LabResult run_lab_test(const Case& c, const dem::DemSystem& packed, LabMonitor* monitor_out = nullptr);

/// Specimen k of a lab case: the case with run.seed + k (its packing, and so its balls, differ).
Case specimen_case(const Case& c, int k);

/// The means of E, nu and the peak over `count` specimens of `c` (specimen_case 0 .. count - 1, each
/// packed by pack_lab_box): what `topple calibrate` compares with its targets.
LabResult mean_lab_result(const Case& c, int count);

/// Steps a lab test needs at most: until the platens have closed by max_strain of their gap.
long long lab_step_limit(const LabSection& lab, const LabGeometry& g, double dt);

}  // namespace topple::scenario
