#pragma once
// The balls as CSV, in the same format as a case's CSV input (docs/CASES.md): one row per ball,
// sorted by id (never by array order, which a spatial sort may change), every double printed with
// "%.17g" so that reading the file back gives the same bits. Runs compare these files bitwise.
#include <string>

#include "topple/dem/particles.h"
#include "topple/io/atomic_file.h"

namespace topple::io {

/// The header line of the particles CSV (without the newline).
inline constexpr const char* particles_csv_header = "id,x,y,z,radius,density,vx,vy,vz,wx,wy,wz,fixed";

/// The CSV: header, then one row per ball sorted by id, streamed to `out` in pieces.
void particles_csv(const dem::Particles& balls, ByteSink& out);
/// The same as one string (tests).
std::string particles_csv(const dem::Particles& balls);

/// Writes particles_csv(balls) to `path` atomically. Throws std::runtime_error.
void write_particles_csv(const std::string& path, const dem::Particles& balls);

}  // namespace topple::io

#include <vector>

#include "topple/dem/crack.h"

namespace topple::io {

/// The header of cracks.csv (PHYSICS.md 3.6): one row per crack, in the order they happened.
inline constexpr const char* cracks_csv_header =
    "step,time,gravity_level,x,y,z,nx,ny,nz,radius,mode,site,id1,id2,energy";

/// cracks.csv: mode is "tension" or "shear", site "matrix" (a parallel bond of the rock) or "joint"
/// (a bonded smooth joint); gravity_level is |g| / 9.81; doubles with %.17g.
void cracks_csv(const std::vector<dem::Crack>& cracks, ByteSink& out);
std::string cracks_csv(const std::vector<dem::Crack>& cracks);
void write_cracks_csv(const std::string& path, const std::vector<dem::Crack>& cracks);

}  // namespace topple::io
