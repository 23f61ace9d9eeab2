#pragma once
// Packings of polydisperse balls in a box region (PHYSICS.md 10e asks for the slope's size
// distribution in every specimen):
// - random placement without overlap (the start of a gravity deposition);
// - radius expansion (PFC's usual method): balls placed at random at a fraction of their size, grown
//   in steps without friction under local damping until the target porosity, then relaxed.
#include <cstdint>
#include <vector>

#include "topple/config/case.h"
#include "topple/dem/dem_system.h"

namespace topple::scenario {

/// Radius of ball k of a seeded uniform distribution in [r_min, r_max].
double seeded_radius(uint64_t seed, long long k, double r_min, double r_max);

/// `count` balls at random in [lo, hi] (centres at least one radius inside), no two overlapping.
/// Throws InputError (key particles.count) when the region cannot hold them.
std::vector<ParticleInit> place_without_overlap(const std::string& case_file, Vec3 lo, Vec3 hi, long long count,
                                                double r_min, double r_max, double density, uint64_t seed);

/// Number of balls of the seeded radius sequence (seeded_radius) whose volumes first add up to
/// (1 - porosity) volume: the porosity reached is then within one ball's volume of the target.
long long balls_for_porosity(double volume, double porosity, double r_min, double r_max, uint64_t seed);

struct ExpansionResult {
    double porosity, coordination;
    long long steps;
};

/// The fraction of their final radius at which the balls of a radius expansion are placed: the size
/// at which they would fill the region to a porosity of 0.8, so that they can be placed without overlap.
double expansion_start_scale(double target_porosity);

/// Grows the balls of `sys` (already holding them at their final radius, mass and inertia, placed
/// without overlap at `start_scale` times that radius) from that fraction of their radius to full size without friction, with local damping 0.7, then relaxes until
/// the unbalanced-force ratio is below 1e-3 (or relax_cap steps). Restores the case's friction and damping;
/// resets velocities, the ledger and the clock so that the run starts at step 0 from rest.
ExpansionResult expand_radii(dem::DemSystem& sys, Vec3 lo, Vec3 hi, double start_scale,
                             long long relax_cap = 20000);

struct OverlapReduction {
    double overlap_before, overlap_after;  ///< mean relative overlap delta/(R1 + R2) of touching pairs [-]
    double porosity;
    int rounds;
};

/// Lowers the locked-in overlaps of a packing (PHYSICS.md 3.5: bonds are installed after the locked-in
/// isotropic stress has been reduced; Potyondy & Cundall 2004 section 3.1) until the mean relative
/// overlap of the touching pairs is at most `target`: shrinks every radius by the mean relative overlap
/// less the target, relaxes 500 steps without friction under local damping 0.7, and repeats (at most 30
/// rounds). The locked-in stress of the material is then about its modulus times the target. Mass and
/// inertia follow the radii; velocities end at zero.
OverlapReduction reduce_locked_in_overlap(dem::DemSystem& sys, Vec3 lo, Vec3 hi, double target);

}  // namespace topple::scenario
