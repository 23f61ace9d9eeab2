#pragma once
// A packed box kept on disk (`--packing-cache DIR`, scenario/lab_test.h pack_lab_box): the balls a packing
// left (id, centre, radius, density, mass, 1/mass, 1/inertia, in their order) with the text of the inputs that made them, so that a
// later run of the same inputs (another round of a calibration, a slope of another rock) starts from the
// same balls without packing again. Layout as the checkpoint's: magic "TOPPLEPK", format version (uint32),
// payload size (uint64), XXH64 of the payload (uint64), payload. A damaged or foreign file is refused.
#include <stdexcept>
#include <string>

#include "topple/dem/particles.h"

namespace topple::io {

// 2: the mass, 1/mass and 1/inertia are stored as the packing left them (1 derived them again from the
// radius and density, which differed in the last bit for a ball whose radius the overlap reduction scaled).
inline constexpr uint32_t kPackingFileVersion = 2;

struct PackingFile {
    std::string identity;     ///< the inputs' text (scenario/lab_test.cpp packing_identity)
    double porosity = -1, coordination = -1;
    long long steps = 0;      ///< DEM steps the packing took
    dem::Particles balls;     ///< at rest, free, with the mass and inertia the packing gave them
};

/// Writes the balls' id, centre, radius, density, mass and inverse mass and inertia, with the identity and the packing's report, atomically.
void write_packing_file(const std::string& path, const std::string& identity, const dem::Particles& balls,
                        double porosity, double coordination, long long steps);

/// Thrown by read_packing_file for a file of an older format version: a cache treats it as a miss.
struct PackingFileOutdated : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// Reads and verifies a packing file. Throws PackingFileOutdated for an older format version, else
/// std::runtime_error with the reason (not one, a newer version, size, checksum).
PackingFile read_packing_file(const std::string& path);

}  // namespace topple::io
