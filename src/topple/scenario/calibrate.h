#pragma once
// `topple calibrate CASE`: finds the micro parameters of the bonded-particle model that give the
// macro properties a calibration case names (E, nu, UCS, tensile strength), by running the case's UCS and
// Brazilian or direct tension lab tests itself (calibration.brazilian_case or tension_case: the shipped
// calibrations use the direct pull, docs/VALIDATION.md "Calibration"); or those of a joint (its macro friction angle and cohesion,
// from a direct shear case; below) (PHYSICS.md 10e; the seed's section 3.1.2, Tables 3-4).
//
// The algorithm (docs/VALIDATION.md "Calibration"): four multiplicative factors, each paired with the
// macro quantity it dominates (Potyondy & Cundall 2004 section 3; the PHYSICS.md 10e order):
//   f_E  scales the contact and bond moduli E*, E-bar*        -> Young's modulus E
//   f_k  scales the contact and bond stiffness ratios kappa    -> Poisson's ratio nu
//   f_s  scales both bond strengths sigma-bar_c and c-bar      -> the strength level sqrt(UCS sigma_t)
//   f_c  scales the bond cohesion c-bar alone                  -> the ratio UCS / sigma_t (direct tension only)
// (the prism fails partly in shear, so its UCS follows c-bar; the direct pull breaks its bonds in tension, so
// its sigma_t does not: on the dry rock's 50 mm prisms c-bar x 1.5 gave UCS x 1.31, the pull x 1.000 and the
// Brazilian disc x 1.24, ratio slopes 0.67 and 0.14. Against the Brazilian disc f_c stays 1: a lever that weak
// turns over where c-bar rules both tests, and a calibration of known parameters drove c-bar to half and the
// strengths off by 50 % with it.)
// Each round runs both tests on every specimen with the current parameters and compares the MEANS with the
// targets, as a laboratory does (ISRM suggested methods: at least five UCS and ten Brazilian specimens;
// calibration.ucs_specimens / brazilian_specimens; tension_specimens, 3 by default, with a direct tension case).
// One specimen is not enough: between frictionless platens (11 balls across the disc) the Brazilian strength of
// single discs scattered by 10-14 % (sample standard deviation, 10 seeds; 5 % with the platens' friction 0.2),
// the UCS of 50 mm prisms by 4 % (1-2 % at 100 mm) and E and nu of 100 mm prisms by 3.5 % and 6-13 % (2.5 and
// 4.4 % by the gauge), so one pair of specimens gave UCS/sigma_t anywhere from 2.9 to 4.4, and calibrating it
// would fit the packing, not the rock.
// Then one step per pair in log-log space: log f += (log target - log measured) / slope. For E and the
// strength level the slope is 1, exactly: by dimensional analysis of the quasi-static BPM (Potyondy &
// Cundall 2004 section 3; validate_lab_tests checks it) E is proportional to the moduli and the
// strengths to the bond strengths when nothing else changes. For nu it is a secant estimated from the last
// two rounds (default 1 until two rounds differ; clamped to [0.1, 3]). Steps are limited to a factor 2.
// A secant on E or on the strength level would also take in the effect of the kappa step made in the
// same round (a higher kappa lowers E and changes the strengths): one such estimate gave a slope of -0.2,
// clamped to 0.1, and a step that cut the strengths by 40 %. With the exact slope the coupling is
// corrected in the next round instead. For the ratio the slope is fixed at the measured 0.67 (a secant between
// rounds near the targets is mostly the specimens' noise). It stops when all four targets are met, or when the
// driven quantities are within a third of the tolerance. Until 2026-12-21 there was no f_c, and UCS/sigma_t was
// left to the model (docs/VALIDATION.md "What sets UCS/sigma_t": against the Brazilian disc no micro parameter
// moved it much).
// The specimens are packed once (pack_lab_box is geometric and deterministic), so each round differs
// only by the micro parameters, and a run of the lab case with run.seed = s repeats specimen s exactly.
//
// A joint (calibration.direct_shear_case; issue 10): the micro cohesion c and bonded friction angle phi_b of
// the direct shear case's one joint set, against the macro cohesion and friction angle of the Mohr-Coulomb fit
// of its peaks (means over direct_shear_specimens packings). Table 2's 15 kPa and 26 degrees are a plane's; a
// plane of bonded rows with those micro values shows about 8 kPa and 24 degrees, because the rows break one by
// one where their normal stresses scatter (docs/VALIDATION.md "Direct shear of a joint"). The two macro values
// depend on both micro ones (a higher c lowers the fitted angle: the bonds add more at low normal stress), so
// the search is Newton's on (c / c_target, tan phi_b) -> (c_macro / c_target, tan phi_macro): round 1 at the
// case's values, rounds 2 and 3 each move one unknown for a finite-difference Jacobian, then Newton steps on
// it, corrected by Broyden's update after each round; steps at most a factor 2 on c and 0.2 on tan phi_b. The
// micro tensile strength keeps its ratio to c; the sliding friction angle is the case's (the residual follows it).
#include <string>

#include "topple/config/case.h"
#include "topple/scenario/run.h"

namespace topple::scenario {

/// Exit code of a calibration that did not meet its tolerance within max_iterations (its best round
/// is still written).
inline constexpr int kExitNotCalibrated = 4;

/// Runs the calibration of `c` (a case with [calibration]); writes RUN_DIR/calibration.csv, rounds.csv,
/// calibrated.toml and one folder per round with the two lab runs. The specimens run as child processes (of
/// options.executable, else this binary) through the batch runner (scenario/batch.h), `jobs` at a time, their
/// packings in options.packing_cache or else RUN_DIR/packings. Returns an exit code.
int calibrate_case(const Case& c, const RunOptions& options, int jobs = 1);

}  // namespace topple::scenario
