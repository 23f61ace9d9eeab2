#pragma once
// A crack: one breakage of a parallel bond or of a bonded smooth joint (PHYSICS.md 3.6; Potyondy &
// Cundall 2004 section 2.3). The engine records each one as an event when it happens, in a fixed order
// (by ball chunk, then by row), so the list is the same for any thread count.
#include <cstdint>
#include <vector>

namespace topple::dem {

enum class CrackMode : uint8_t { tension, shear };
enum class CrackSite : uint8_t { matrix, joint };  ///< a parallel bond of the rock matrix, or a bonded joint

struct Crack {
    long long step = 0;             ///< the step in which it broke (DemSystem::step_index after the step)
    double time = 0;                ///< [s]
    double gravity = 0;             ///< |g| at that step [m/s2]
    double x = 0, y = 0, z = 0;     ///< the contact point [m]
    double nx = 0, ny = 0, nz = 0;  ///< the contact normal; the joint normal for a joint [-]
    double radius = 0;              ///< the bond radius R-bar (crack size) [m]
    double energy = 0;              ///< strain energy released [J]
    long long id1 = 0, id2 = 0;     ///< global ids of the two balls
    CrackMode mode = CrackMode::tension;
    CrackSite site = CrackSite::matrix;
};

/// The cracks so far by mode and by site.
struct CrackCounts {
    long long tension = 0, shear = 0, matrix = 0, joint = 0;
};
inline CrackCounts count_cracks(const std::vector<Crack>& cracks) {
    CrackCounts n;
    for (const Crack& c : cracks) {
        (c.mode == CrackMode::tension ? n.tension : n.shear)++;
        (c.site == CrackSite::matrix ? n.matrix : n.joint)++;
    }
    return n;
}

}  // namespace topple::dem
