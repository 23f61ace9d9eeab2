#pragma once
// `topple calibrate CASE`: finds the micro parameters of the bonded-particle model that give the
// macro properties a calibration case names (E, nu, UCS, Brazilian tensile strength), by running the
// case's UCS and Brazilian lab tests itself (PHYSICS.md 10e; the seed's section 3.1.2, Tables 3-4).
//
// The algorithm (docs/VALIDATION.md "Calibration"): four multiplicative parameters, each paired with the
// macro property it dominates (Potyondy & Cundall 2004 section 3; the PHYSICS.md 10e order):
//   f_E  scales the contact and bond moduli E*, E-bar*        -> Young's modulus E
//   f_k  scales the contact and bond stiffness ratios kappa    -> Poisson's ratio nu
//   f_s  scales both bond strengths sigma-bar_c and c-bar      -> Brazilian tensile strength
//   f_g  scales the bond installation gap (gap_ratio, <= 1)   -> the ratio UCS / tensile strength
// (c-bar / sigma-bar_c, beta-bar and the contact friction keep the case's values. Measured on small dry
// specimens: UCS/sigma_t hardly moves with c-bar (3.31 to 3.53 for c-bar/sigma-bar_c from 1.3 to 60: the
// bonds of a UCS test fail mostly in tension) or with a strength scatter (3.23 -> 3.22 with sd 0.4 of the
// mean), and falls with a lower beta-bar (0.72 -> 0.36: 3.57 -> 3.41) or a higher friction (mu 0.2 -> 0.8:
// 3.23 -> 2.87); it rises with the number of bonds per ball, i.e. the installation gap (gap_ratio 0.1 ->
// 0.3: 3.23 -> 3.63), as the bond coordination number does in Potyondy's and Schoepfer's studies.)
// Each round runs both tests with the current parameters, then takes one secant (quasi-Newton) step per
// pair in log-log space: log f += (log target - log measured) / slope, the slope estimated from the last
// two rounds (defaults 1, 1, 1, 0.11 until two rounds differ; clamped to [0.1, 3], for the gap to [-3, 3] with |slope| >= 0.02; steps
// limited to a factor 2). The specimens are packed once (pack_lab_box is geometric and deterministic), so each round
// differs only by the micro parameters and a later run of the lab case repeats its round exactly.
#include <string>

#include "topple/config/case.h"
#include "topple/scenario/run.h"

namespace topple::scenario {

/// Exit code of a calibration that did not meet its tolerance within max_iterations (its best round
/// is still written).
inline constexpr int kExitNotCalibrated = 4;

/// Runs the calibration of `c` (a case with [calibration]); writes RUN_DIR/calibration.csv, rounds.csv,
/// calibrated.toml and one folder per round with the two lab runs. Returns an exit code.
int calibrate_case(const Case& c, const RunOptions& options);

}  // namespace topple::scenario
