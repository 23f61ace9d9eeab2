#pragma once
// The angle of repose of a heap of balls poured onto a rough base, measured as the slope of the heap's
// free-surface profile: the surface height as a function of the radial distance from the heap's axis, fitted
// by a straight line over the middle of the heap's height. This is the measurement of Zhou, Wright, Yang,
// Xu & Yu (1999) "Rolling friction in the dynamic simulation of sandpile formation", Physica A 269:536, and
// of Ai, Chen, Rotter & Ooi (2011) "Assessment of rolling resistance models in discrete element
// simulations", Powder Technology 206:269 (their heap tests of the rolling-resistance models), used here for
// the rolling-resistance acceptance case cases/repose.toml.
//
// Definitions (every length in metres, every angle in degrees):
// - The base is the fixed balls (inv_mass == 0). base_z is the top of the base: the largest z + r of the
//   fixed balls. Without fixed balls it is the lowest z - r of the free balls (a heap on a flat floor).
// - The heap is the free balls (inv_mass > 0) whose centre is above base_z. Balls that rolled off the base
//   and fell below it are not part of the heap; balls that rolled out onto the base still are, and lie
//   below the fitted band (their surface is about one diameter above base_z).
// - The axis (centre_x, centre_y) is the mean x, y of the heap balls.
// - The radial bins are rings [k w, (k + 1) w) of the radial distance rho of a ball's centre from the axis.
//   The surface point of a bin is the top of its highest heap ball: (rho of that ball's centre, z + r).
//   Taking that ball's own rho rather than the bin's middle keeps the within-bin position of the highest
//   ball out of the profile (on a slope it is near the ring's inner edge). Ties go to the lower id, so the
//   result does not depend on the order of the arrays.
// - The heap height H is the highest surface point minus base_z.
// - The fit uses the bins whose surface lies between fit_low H and fit_high H above base_z: the top of a
//   heap is rounded and its toe is a spread-out fringe of single balls, and neither is the slope.
//   Least squares h(rho) = a + b rho over those bins; angle_deg = atan(-b); r_squared is the fit's
//   coefficient of determination. robust_angle_deg is the Theil-Sen slope (the median of the slopes of
//   all pairs of surface points; Sen 1968), which a few stray balls on the surface do not move.
// - toe_radius is where the fitted line meets base_z: -a / b with h measured from base_z (NaN if b >= 0).
// - The same least-squares fit per azimuthal sector (sector s holds the balls whose angle about the axis,
//   atan2(y, x) measured from -pi, lies in [s, s + 1) 2 pi / sectors), with the bins, base_z and band of
//   the whole heap, leaving out the bins whose segment is narrower at its middle than a bin is deep
//   ((k + 1/2) w 2 pi / sectors < w; bin 0 with 8 sectors): there a sector's segment is a sliver that
//   holds a ball or two, which seldom include the top of the surface. sector_angle_deg[s] is NaN for a
//   sector with fewer than 3 bins in the band.
//   angle_sd_deg is the sample standard deviation (n - 1) of the sector angles that were fitted (0 with
//   fewer than two): the heap's asymmetry and the scatter of the measurement itself.
// Precision (tests/unit/test_scenario_heap.cpp): on cones of 90 mm foot radius built of 1.8-2.2 mm balls,
// whose tops lie up to about a radius under the cone, the default settings give 6-7 bins in the band and
// the angle within -0.1 +- 0.2 degrees (mean +- standard deviation over 20 cones per angle, 20-40
// degrees), the sectors within about 0.5 degrees of each other. A smaller heap has fewer bins in the band.
// ok is false, with the reason, when the settings are invalid, there is no heap, or fewer than 3 bins of
// the whole heap are in the band; the other fields then hold what was computed before it failed.
#include <string>
#include <utility>
#include <vector>

#include "topple/dem/particles.h"

namespace topple::scenario {

struct HeapFitSettings {
    double bin_width = 0;                  ///< radial bin width [m]; 0 = 2 x the mean diameter of the free balls
    double fit_low = 0.2, fit_high = 0.8;  ///< the band of the fit, as fractions of the heap height above base_z
    int sectors = 8;                       ///< azimuthal sectors, fitted one by one for the spread
};

struct HeapFit {
    bool ok = false;
    std::string reason;                 ///< why ok is false; empty when ok
    double angle_deg = 0;               ///< angle of repose: atan of minus the least-squares slope [deg]
    double angle_sd_deg = 0;            ///< sample standard deviation of the sector angles [deg]
    double r_squared = 0;               ///< of the least-squares fit of the whole heap [-]
    double robust_angle_deg = 0;        ///< atan of minus the Theil-Sen slope [deg]
    double height = 0;                  ///< H: highest surface point above base_z [m]
    double base_z = 0;                  ///< top of the base [m]
    double centre_x = 0, centre_y = 0;  ///< the heap's axis [m]
    double toe_radius = 0;              ///< rho where the fitted line meets base_z [m]
    double bin_width = 0;               ///< the bin width used [m]
    int bins_used = 0;                  ///< bins of the whole heap in the band
    int balls_on_heap = 0;
    std::vector<double> sector_angle_deg;  ///< one per sector, NaN where it could not be fitted
    std::vector<std::pair<double, double>>
        profile;  ///< (rho, surface height above base_z) per non-empty bin, rho ascending [m]
};

/// Fits the free surface of the heap in `balls` (definitions above). Deterministic, independent of the
/// order of the arrays.
HeapFit fit_heap_surface(const dem::Particles& balls, const HeapFitSettings& settings);

}  // namespace topple::scenario
