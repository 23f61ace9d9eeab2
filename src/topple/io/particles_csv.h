#pragma once
// The balls as CSV, in the same format as a case's CSV input (docs/CASES.md): one row per ball,
// sorted by id (never by array order, which a spatial sort may change), every double printed with
// "%.17g" so that reading the file back gives the same bits. Runs compare these files bitwise.
#include <string>

#include "topple/dem/particles.h"

namespace topple::io {

/// The header line of the particles CSV (without the newline).
inline constexpr const char* particles_csv_header = "id,x,y,z,radius,density,vx,vy,vz,wx,wy,wz";

/// The whole CSV text: header, then one row per ball sorted by id.
std::string particles_csv(const dem::Particles& balls);

/// Writes particles_csv(balls) to `path` atomically. Throws std::runtime_error.
void write_particles_csv(const std::string& path, const dem::Particles& balls);

}  // namespace topple::io
