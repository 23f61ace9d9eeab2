// Lab tests of the bonded rock (PHYSICS.md 10e), quick variants on small specimens cut from one packing.
// References: dimensional analysis of the quasi-static bonded-particle model (Potyondy & Cundall 2004,
// IJRMMS 41:1329, section 3: the macro modulus scales with the micro moduli at fixed stiffness ratios and
// does not depend on the strengths; the tensile strength scales with the bond strengths), the quasi-static requirement of PHYSICS.md 10e (halving the
// platen rate changes the peak by under 2 %), and PC2004's observation that the cracks of a UCS test of
// a bonded-particle rock are mostly tensile (section 3.3). The direct tension test against the closed form of
// a simple cubic lattice of bonded balls (below).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "topple/config/load_case.h"
#include "topple/scenario/lab_test.h"

namespace topple::scenario {
namespace {

const std::string kCases = std::string(TOPPLE_SOURCE_DIR) + "/cases/";

// A 30 x 30 x 60 mm prism (about 650 balls) of cases/ucs.toml, and a 40 x 20 mm disc of
// cases/brazilian.toml: small enough for the default tests, large enough for a crack pattern. The platens
// move at the strain rate of the full-size cases (0.04 m/s on the 200 mm prism and on the 100 mm disc: 0.4 /s
// and 0.8 /s).
Case small_ucs(std::vector<std::string> more = {}) {
    more.insert(more.begin(), {"lab.width=0.03", "lab.height=0.06", "lab.platen_velocity=0.012"});
    return load_case(kCases + "ucs.toml", more);
}

Case small_brazilian(std::vector<std::string> more = {}) {
    more.insert(more.begin(), {"lab.width=0.04", "lab.height=0.02", "lab.platen_velocity=0.016"});
    return load_case(kCases + "brazilian.toml", more);
}

const dem::DemSystem& ucs_packing() {
    static const dem::DemSystem packed = [] {
        PackingReport r;
        return pack_lab_box(small_ucs(), r);
    }();
    return packed;
}

const dem::DemSystem& brazilian_packing() {
    static const dem::DemSystem packed = [] {
        PackingReport r;
        return pack_lab_box(small_brazilian(), r);
    }();
    return packed;
}

const LabResult& ucs_reference() {
    static const LabResult r = run_lab_test(small_ucs(), ucs_packing());
    return r;
}

std::string set(const std::string& key, double value) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", value);
    return key + "=" + buf;
}

TEST(LabTests, UcsCurveHasAPeakAndTheUsualPropertiesOfRock) {
    const LabResult& r = ucs_reference();
    std::printf("small UCS: E %.4g Pa, nu %.4f, UCS %.4g Pa at axial strain %.4g\n", r.young_modulus, r.poisson_ratio,
                r.peak_stress, r.peak_strain);
    ASSERT_TRUE(r.peak_passed) << "the stress did not fall below stop_fraction of the peak";
    EXPECT_GT(r.peak_stress, 0);
    EXPECT_GT(r.young_modulus, 0);
    // nu of a bonded sphere packing with kn/ks > 1 lies in (0, 0.5) (an isotropic elastic solid).
    EXPECT_GT(r.poisson_ratio, 0.0);
    EXPECT_LT(r.poisson_ratio, 0.5);
}

TEST(LabTests, UcsCracksAreMostlyTensile) {
    LabMonitor m(small_ucs().lab, {});
    run_lab_test(small_ucs(), ucs_packing(), &m);
    const LabSample& last = m.samples().back();
    std::printf("UCS cracks: %lld tension, %lld shear\n", last.cracks_tension, last.cracks_shear);
    EXPECT_GT(last.cracks_tension + last.cracks_shear, 0);
    EXPECT_GT(last.cracks_tension, last.cracks_shear) << "PC2004 section 3.3: mostly tensile cracks";
}

TEST(LabTests, ModulusScalesWithTheMicroModuli) {
    // Every stiffness x2 at the same ratios: the quasi-static response at a given stress comes at half
    // the strain, so the secant E doubles and nu does not change (Potyondy & Cundall 2004 section 3).
    // Both are taken at the same stress, half the reference's peak: at each run's own half peak the nu
    // secants would span different parts of a lateral curve that is not linear (microcracks open before
    // half the peak), and the stiffer run's peak differs by its crack path (printed, not asserted; the
    // Brazilian test below checks the strength scaling of a test whose failure is a single split).
    // Measured with the 2026-12-14 parameters at the runs' own half peaks: nu x0.977 for a UCS x0.963.
    const Case base = small_ucs();
    const Case stiff = small_ucs({set("contact.emod", 2 * base.contact.emod), set("bonds.emod", 2 * base.bonds.emod)});
    LabMonitor ma(base.lab, {}), mb(stiff.lab, {});
    const LabResult a = run_lab_test(base, ucs_packing(), &ma);
    const LabResult b = run_lab_test(stiff, ucs_packing(), &mb);
    const double stress = 0.5 * a.peak_stress;
    const LabMonitor::Secant sa = ma.secant_at(stress), sb = mb.secant_at(stress);
    std::printf("moduli x2: at %.4g Pa, E ratio %.5f, nu ratio %.5f; UCS ratio %.5f (not asserted)\n", stress,
                sb.young_modulus / sa.young_modulus, sb.poisson_ratio / sa.poisson_ratio, b.peak_stress / a.peak_stress);
    EXPECT_NEAR(sb.young_modulus / sa.young_modulus, 2.0, 2.0 * 0.02);
    EXPECT_NEAR(sb.poisson_ratio / sa.poisson_ratio, 1.0, 0.02);
}

TEST(LabTests, ModulusDoesNotDependOnTheBondStrengths) {
    // Both bond strengths x2. The strengths enter only the breakage check, so until the first crack of
    // either run the two tests are the same computation: their stress-strain samples must be bitwise
    // equal (the exact form of "the elastic response does not depend on the strengths", Potyondy &
    // Cundall 2004 section 3). The secant E at half the peak is then asserted within 2 %. The secant nu
    // at half the peak is printed, not asserted: with the peak doubled it is taken over twice the
    // strain, and the lateral response of the packing is not linear over that range (platen seating,
    // gaps of bonded pairs closing, microcracks before half the peak). Measured: x1.005 in E, x1.031 in
    // nu on this specimen.
    const Case base = small_ucs();
    const Case strong = small_ucs({set("bonds.tensile_strength", 2 * base.bonds.tensile_strength),
                                   set("bonds.cohesion", 2 * base.bonds.cohesion)});
    LabMonitor ma(base.lab, {}), mb(strong.lab, {});
    const LabResult a = run_lab_test(base, ucs_packing(), &ma);
    const LabResult b = run_lab_test(strong, ucs_packing(), &mb);
    std::printf("strengths x2: UCS ratio %.5f (not asserted), E ratio %.5f, nu ratio %.5f (not asserted)\n",
                b.peak_stress / a.peak_stress, b.young_modulus / a.young_modulus, b.poisson_ratio / a.poisson_ratio);
    std::size_t same = 0;
    const std::vector<LabSample>&sa = ma.samples(), &sb = mb.samples();
    for (; same < std::min(sa.size(), sb.size()); ++same) {
        const LabSample &x = sa[same], &y = sb[same];
        if (x.cracks_tension + x.cracks_shear > 0 || y.cracks_tension + y.cracks_shear > 0) break;
        ASSERT_EQ(x.step, y.step);
        ASSERT_EQ(x.axial_strain, y.axial_strain) << "sample " << same;
        ASSERT_EQ(x.lateral_strain, y.lateral_strain) << "sample " << same;
        ASSERT_EQ(x.stress, y.stress) << "sample " << same;
    }
    std::printf("identical up to the first crack: %zu samples, to stress %.4g Pa (%.0f %% of the weaker peak)\n",
                same, sa[same - 1].stress, 100 * sa[same - 1].stress / a.peak_stress);
    EXPECT_GT(same, 10u) << "the first crack came at once: nothing elastic was compared";
    EXPECT_NEAR(b.young_modulus / a.young_modulus, 1.0, 0.02);
}

TEST(LabTests, UcsIsQuasiStatic) {
    // PHYSICS.md 10e: halving the platen rate changes the peak by under 2 %.
    const Case base = small_ucs();
    const LabResult slow = run_lab_test(small_ucs({set("lab.platen_velocity", 0.5 * base.lab.platen_velocity)}),
                                        ucs_packing());
    std::printf("half platen rate: UCS %.6g -> %.6g Pa (%+.3f %%)\n", ucs_reference().peak_stress, slow.peak_stress,
                100 * (slow.peak_stress / ucs_reference().peak_stress - 1.0));
    EXPECT_LT(std::fabs(slow.peak_stress / ucs_reference().peak_stress - 1.0), 0.02);
}

TEST(LabTests, BrazilianStrengthScalesWithTheBondTensileStrength) {
    // sigma_t = 2 F_max / (pi D t) (ISRM 1978); with both bond strengths x2 it doubles.
    const Case base = small_brazilian();
    const LabResult a = run_lab_test(base, brazilian_packing());
    ASSERT_TRUE(a.peak_passed);
    const LabResult b = run_lab_test(small_brazilian({set("bonds.tensile_strength", 2 * base.bonds.tensile_strength),
                                                      set("bonds.cohesion", 2 * base.bonds.cohesion)}),
                                     brazilian_packing());
    std::printf("Brazilian strengths x2: sigma_t %.6g -> %.6g Pa (ratio %.5f)\n", a.peak_stress, b.peak_stress,
                b.peak_stress / a.peak_stress);
    EXPECT_NEAR(b.peak_stress / a.peak_stress, 2.0, 2.0 * 0.03);
}

// nx x nx x nz touching balls of radius r on a simple cubic lattice filling the box [0, 2 r nx]^2 x [0, 2 r nz].
dem::DemSystem simple_cubic_lattice(int nx, int nz, double r, double density) {
    dem::DemSystem lattice;
    const double spacing = 2 * r;
    long long id = 0;
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < nx; ++j)
            for (int i = 0; i < nx; ++i)
                lattice.balls.add(id++, {(i + 0.5) * spacing, (j + 0.5) * spacing, (k + 0.5) * spacing}, {}, {}, r,
                                  density);
    return lattice;
}

// Direct tension of a simple cubic lattice of touching balls (radius R, spacing 2R), each pair bonded by a
// parallel bond of radius lambda R (PHYSICS.md 3.2; Potyondy & Cundall 2004 eq. 5-6): pulled along z, every
// column carries its load through one bond per layer, the contacts open and carry nothing, so the bar is
// uniform and, in closed form,
//   E = kn_bar A_bar 2R / (2R)^2 = E_bar* pi lambda^2 / 4        (kn_bar = E_bar*/(2R), A_bar = pi lambda^2 R^2)
//   sigma_t = sigma_bar_c A_bar / (2R)^2 = sigma_bar_c pi lambda^2 / 4   (the first bond layer to reach sigma_bar_c)
//   nu = 0                                                        (no lateral coupling in the lattice)
// A 10 x 10 x 24 lattice (R = 2.5 mm), 3 layers held in each grip, pulled at 0.01 m/s each (0.15 /s), no strength
// scatter. The peak is taken from samples every 5 steps, so it is short of the closed form by at most the
// stress of 5 steps (printed); E and nu come from the free balls' least-squares strains.
TEST(LabTests, TensionOfALatticeMatchesTheClosedForm) {
    const double r = 2.5e-3, spacing = 2 * r;
    const int nx = 10, nz = 24;
    Case c = load_case(kCases + "tension.toml",
                       {set("lab.width", nx * spacing), set("lab.height", nz * spacing), set("lab.grip_length", 3 * spacing),
                        "lab.platen_velocity=0.01", "output.series_every=5", set("particles.radius_min", r),
                        set("particles.radius_max", r), "bonds.tensile_strength_sd=0", "bonds.cohesion_sd=0",
                        "bonds.radius_multiplier=1.0"});
    LabMonitor m(c.lab, {});
    const LabResult res = run_lab_test(c, simple_cubic_lattice(nx, nz, r, c.materials.front().density), &m);
    const double pi = std::numbers::pi;
    const double lambda = c.bonds.radius_multiplier;
    const double e_closed = c.bonds.emod * pi * lambda * lambda / 4;
    const double st_closed = c.bonds.tensile_strength * pi * lambda * lambda / 4;
    // the stress gained over one sampling interval at the peak (the last interval before it)
    const auto& samples = m.samples();
    std::size_t peak = 0;
    for (std::size_t k = 1; k < samples.size(); ++k)
        if (samples[k].stress > samples[peak].stress) peak = k;
    const double step_gain = peak > 0 ? samples[peak].stress - samples[peak - 1].stress : 0.0;
    std::printf("tension of a lattice: sigma_t %.6g Pa vs %.6g (%+.4f %%; one sample %.3g Pa), E %.6g Pa vs %.6g "
                "(%+.4f %%), nu %.3g\n",
                res.peak_stress, st_closed, 100 * (res.peak_stress / st_closed - 1), step_gain, res.young_modulus,
                e_closed, 100 * (res.young_modulus / e_closed - 1), res.poisson_ratio);
    ASSERT_TRUE(res.peak_passed);
    EXPECT_LE(res.peak_stress, st_closed * (1 + 1e-3));
    EXPECT_GE(res.peak_stress, st_closed - 1.5 * step_gain - 1e-3 * st_closed);
    EXPECT_NEAR(res.young_modulus / e_closed, 1.0, 0.01);
    EXPECT_LT(std::fabs(res.poisson_ratio), 1e-6);
}

// The small tension prism of tests/cli/tension.sh (30 x 30 x 60 mm, grips of 6 mm, 0.003 m/s each: 0.125 /s over
// the 48 mm between the grips, the strain rate of cases/tension.toml) is quasi-static (PHYSICS.md 10e: halving the
// rate changes the peak by under 2 %), and breaks mostly in tension (Potyondy & Cundall 2004, 3.3).
TEST(LabTests, TensionIsQuasiStatic) {
    auto small = [](double velocity) {
        return load_case(kCases + "tension.toml", {"lab.width=0.03", "lab.height=0.06", "lab.grip_length=0.006",
                                                   set("lab.platen_velocity", velocity)});
    };
    PackingReport pr;
    const dem::DemSystem packed = pack_lab_box(small(0.003), pr);
    LabMonitor m(small(0.003).lab, {});
    const LabResult a = run_lab_test(small(0.003), packed, &m);
    const LabResult b = run_lab_test(small(0.0015), packed);
    const LabSample& last = m.samples().back();
    std::printf("small tension: sigma_t %.6g Pa (E %.4g Pa, nu %.4f; %lld tension, %lld shear cracks); at half the rate "
                "%.6g Pa (%+.3f %%)\n",
                a.peak_stress, a.young_modulus, a.poisson_ratio, last.cracks_tension, last.cracks_shear, b.peak_stress,
                100 * (b.peak_stress / a.peak_stress - 1));
    ASSERT_TRUE(a.peak_passed && b.peak_passed);
    EXPECT_LT(std::fabs(b.peak_stress / a.peak_stress - 1.0), 0.02);
    EXPECT_GT(last.cracks_tension, last.cracks_shear);
}

// The UCS gauge (the middle half of the height, least squares of the balls' displacements) on the same lattice in
// compression: the contacts close and carry their share beside the bonds, kn = E* pi R^2 / 2R each (PHYSICS.md
// 2.3), so E = (E* + E_bar*) pi / 4 and nu = 0. The platens' strain also holds the compliance of the ball-wall
// contacts at the ends (kn = E* pi R^2 / R), so the platens' E is lower: the gauge reads the rock, not the seating.
// 6,000 steps at 0.01 m/s per platen (to 2.3 MPa, far below any bond's strength).
TEST(LabTests, UcsGaugeOfALatticeMatchesTheClosedForm) {
    const double r = 2.5e-3, spacing = 2 * r;
    const int nx = 10, nz = 24;
    const Case c = load_case(kCases + "ucs.toml",
                             {set("lab.width", nx * spacing), set("lab.height", nz * spacing), "lab.platen_velocity=0.01",
                              "run.steps=6000", "output.series_every=10", set("particles.radius_min", r),
                              set("particles.radius_max", r), "bonds.radius_multiplier=1.0"});
    LabMonitor mon(c.lab, {});
    const LabResult res = run_lab_test(c, simple_cubic_lattice(nx, nz, r, c.materials.front().density), &mon);
    const double e_closed = (c.contact.emod + c.bonds.emod) * std::numbers::pi / 4;
    // The secants at 90 % of the largest stress: the first ~3,000 steps carry the loading's start-up waves (the
    // platens' stress against the middle's strain swings the secant by +-1 % and more before them), a random
    // packing's UCS test reaches half its peak far later.
    const double stress = 0.9 * res.peak_stress;
    const LabMonitor::Secant gauge = mon.secant_at(stress, true), platens = mon.secant_at(stress, false);
    std::printf("UCS gauge of a lattice at %.4g Pa: E %.6g Pa vs %.6g (%+.4f %%), nu %.3g; the platens' E %.6g Pa (%.4f "
                "of it)\n",
                stress, gauge.young_modulus, e_closed, 100 * (gauge.young_modulus / e_closed - 1), gauge.poisson_ratio,
                platens.young_modulus, platens.young_modulus / gauge.young_modulus);
    EXPECT_NEAR(gauge.young_modulus / e_closed, 1.0, 0.005);
    EXPECT_LT(std::fabs(gauge.poisson_ratio), 1e-6);
    EXPECT_LT(platens.young_modulus, gauge.young_modulus);
}

}  // namespace
}  // namespace topple::scenario
