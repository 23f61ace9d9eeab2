#pragma once
// Walls: infinite planes that push balls towards their normal side. A box is six planes facing inwards
// (dem_system expands it). A wall moves with a prescribed velocity and records the force the balls
// put on it and the work that force did.
#include <string>
#include <vector>

#include "topple/core/vec3.h"
#include "topple/dem/models/linear.h"

namespace topple::dem {

struct Wall {
    std::string name;
    Vec3 point;                 ///< a point of the plane [m]
    Vec3 normal;                ///< unit normal, pointing to the side where the balls are
    Vec3 velocity;              ///< prescribed velocity [m/s]
    LinearModel contact;        ///< the contact law of balls on this wall
    Vec3 force;                 ///< force of the balls on the wall, last step [N]
    double work = 0;            ///< work done on the balls by the wall's motion, sum of -F.v dt [J]
};

/// Six inward-facing planes of the box [lo, hi], named NAME.xmin, NAME.xmax, ... NAME.zmax.
std::vector<Wall> box_walls(const std::string& name, Vec3 lo, Vec3 hi, Vec3 velocity, const LinearModel& contact);

}  // namespace topple::dem
