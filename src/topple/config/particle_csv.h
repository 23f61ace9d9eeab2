#pragma once
// The particle CSV of a case ([particles] source = "csv"); format in docs/CASES.md.
#include <string>
#include <vector>

#include "topple/config/case.h"

namespace topple {

/// Reads the balls of a particle CSV file. The header (line 1) names the columns: x, y, z, radius
/// required; id, density, vx, vy, vz, wx, wy, wz optional, in any order. Rows without an id column
/// get their 0-based row index; rows without a density column get material_density. Every centre
/// must lie inside domain. Throws InputError naming path, the 1-based line and the column.
std::vector<ParticleInit> load_particle_csv(const std::string& path, double material_density,
                                            const DomainSection& domain);

}  // namespace topple
