#pragma once
// From a validated Case to a DemSystem: settings, walls, and the balls (loaded or generated).
#include "topple/config/case.h"
#include "topple/dem/dem_system.h"

namespace topple::scenario {

/// What the packing stage reached (PFC reports the same two numbers after a packing).
struct PackingReport {
    double porosity = -1;            ///< 1 - ball volume / region volume [-]
    double coordination = -1;        ///< mean ball-ball contacts per ball [-]
    long long steps = 0;             ///< DEM steps the packing took
};

/// The DEM settings of a case (no balls, no walls).
dem::DemSettings make_settings(const Case& c);
/// The case's joint sets as the engine's models (degrees already radians in the Case).
std::vector<dem::JointSetModel> make_joint_sets(const Case& c);
/// Bonding stage (PHYSICS.md 3.5, 4.4): puts the case's joint sets into the system and, when the case has
/// [bonds], installs the parallel bonds and the joint contacts within the gap. Returns the bond count.
std::size_t install_bonds(const Case& c, dem::DemSystem& sys);
/// The case's walls (a box becomes six planes).
std::vector<dem::Wall> make_walls(const Case& c);
/// A ready-to-run system: settings, walls, balls (from the CSV, or generated and packed), initialized.
/// relax_cap: the most relaxation steps of a radius expansion (expand_radii).
dem::DemSystem build_system(const Case& c, PackingReport& packing, long long relax_cap = 20000);

}  // namespace topple::scenario
