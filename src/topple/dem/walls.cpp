#include "topple/dem/walls.h"

namespace topple::dem {

std::vector<Wall> box_walls(const std::string& name, Vec3 lo, Vec3 hi, Vec3 velocity, const LinearModel& contact) {
    std::vector<Wall> w;
    const char* axis = "xyz";
    for (int a = 0; a < 3; ++a) {
        Vec3 n;
        n[a] = 1;
        w.push_back({name + "." + axis[a] + "min", lo, n, velocity, contact, {}, 0, {}, 0});
        w.push_back({name + "." + axis[a] + "max", hi, -n, velocity, contact, {}, 0, {}, 0});
    }
    return w;
}

}  // namespace topple::dem
