#pragma once
// The dry centrifuge slope (seed section 3.1, Table 2, Figures 4 and 6; Adhikary & Dyskin 2007): a jointed
// anti-dip slope of bonded rock in the x-z plane, its face toward +x, between two smooth side walls a few
// balls apart (pseudo-3D, as the paper), on a base whose bottom is fixed, loaded by raising gravity stage
// by stage (scenario/gravity_protocol.h). This file builds it from a case's [slope] and measures it: the
// horizontal displacement of gauges A (crest edge), B (face, mid-height) and rows along the face and the
// crest, from the equilibrium at 1 g.
//
//        x_back = 0       x_crest            x_toe          x_front
//   z_top  +-----------------+                                 crest_length behind the crest edge
//          |                  \  face_angle
//          |   columns         \  (face)
//          |   (joints dip      \  (face)
//   z_base |    into the slope)  +------------------------+    toe_apron in front of the toe
//          |          base (bonded, jointed)              |
//   z = 0  +==============================================+    fixed bottom layer (or the whole base: rigid)
#include <string>
#include <vector>

#include "topple/config/case.h"
#include "topple/dem/dem_system.h"
#include "topple/scenario/build_system.h"

namespace topple::scenario {

/// The slope's outline in x-z, from the case (z = 0 is the floor, x = 0 the back wall).
struct SlopeGeometry {
    double x_back = 0, x_crest = 0, x_toe = 0, x_front = 0;
    double z_floor = 0, z_base = 0, z_top = 0;
    double thickness = 0;     ///< y from 0 to thickness
    double face_angle = 0;    ///< [rad]
    double height() const { return z_top - z_base; }
    /// The rock's free surface at x: the crest, the face, then the top of the base.
    double surface_z(double x) const;
    /// The outline's area in x-z [m^2]; times the thickness, the volume the assembly's bulk density uses.
    double area() const;
};

SlopeGeometry slope_geometry(const Case& c);

/// One displacement gauge: the balls within the gauge radius of a point (in x-z, any y) at 1 g.
struct SlopeGauge {
    std::string name;         ///< "A", "B", "face_0.3H", "crest_0.05m"
    double x = 0, z = 0;      ///< the point [m]
    std::vector<std::size_t> balls;  ///< free balls near it (array indices; the order is fixed after set-up)
};

/// The gauges of a slope: A at the crest edge and B at the face's mid-height (the paper's monitoring
/// points; their published positions are not given, these are the usual ones), a row along the face at
/// 0.1 H .. 0.9 H and a row along the crest behind the crest edge, so that no rerun is needed to look at
/// another point. Balls are taken from their 1 g positions x0, z0.
std::vector<SlopeGauge> slope_gauges(const SlopeGeometry& g, const dem::Particles& balls, double radius);

/// Mean horizontal displacement x - x0 of a gauge's balls [m] (0 when it has none).
double gauge_displacement(const SlopeGauge& gauge, const dem::Particles& balls);

/// What the set-up reached.
struct SlopeReport {
    PackingReport packing;
    long long balls = 0, fixed_balls = 0;
    double ball_density = 0;      ///< the balls' density after any scaling [kg/m3]
    double bulk_density = 0;      ///< the assembly's mass over the outline's volume [kg/m3]
    std::size_t bonds = 0;
    long long equilibrium_cycles = 0;   ///< cycles to the 1 g equilibrium
    double equilibrium_ratio = 0;       ///< the unbalanced-force ratio reached
    long long equilibrium_cracks = 0;   ///< bonds that broke on the way (dropped with the restart at rest)
    /// The first joint set's bonded contact area per unit joint-plane area, after the equilibrium: the sum of
    /// its bonded rows' areas A times the spacing over the rock's volume (the planes' total area is V / s).
    /// A joint plane's macro cohesion and tension are at most this times the joints' micro values (issue 10:
    /// the micro cohesion must be calibrated, not taken as Table 2's plane value). 0 without a joint set.
    double joint_bonded_area_fraction = 0;
    /// Submerged: the solid volume of the balls over the outline's volume (1 - the assembly's porosity); the
    /// buoyancy -rho_f V g acts on it alone, so the submerged bulk density is bulk_density - rho_f * this.
    double solid_fraction = 0;
    /// Flowing water: the fluid's development around the frozen slope at g_start before the loading.
    double flow_time = 0;              ///< fluid time it ran [s] (0: still water, nothing to develop)
    long long flow_steps = 0;          ///< fluid steps
    double flow_change_rate = 0;       ///< the last step's relative velocity change per second [1/s]
    bool flow_steady = true;           ///< it reached slope.flow_steady_tolerance (false: stopped at flow_max_time)
};

/// Builds the slope of a slope case: packs the block (radius expansion, reference law, overlaps reduced:
/// pack_lab_box), carves the outline, scales the density when slope.bulk_density asks, puts in the walls
/// (floor, back, two smooth side walls), fixes the base's bottom layer (or the whole base), installs the
/// bonds and joints (a plane through the toe when slope.joints_through_toe), brings the slope to rest at
/// g_start under local damping, and restarts it at rest: step 0 of the loading, x0 = the 1 g state.
/// Submerged ([fluid]), the equilibrium is in still water: each ball carries its buoyancy -rho_f V g, the
/// only fluid force on a ball at rest in still water (DESIGN.md).
dem::DemSystem build_slope(const Case& c, SlopeReport& report, const std::string& packing_cache = {});

/// The slope's walls: "floor" (z = 0, the case's friction), "back" (x = 0), "side.near" (y = 0) and
/// "side.far" (y = thickness), the last three frictionless.
std::vector<dem::Wall> slope_walls(const Case& c);

}  // namespace topple::scenario
