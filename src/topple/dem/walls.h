#pragma once
// Walls: infinite planes that push balls towards their normal side. A box is six planes facing inwards
// (dem_system expands it). A wall moves with a prescribed velocity and records the force the balls
// put on it and the work that force did.
#include <string>
#include <vector>

#include "topple/core/vec3.h"
#include "topple/dem/models/linear.h"

namespace topple::dem {

/// A servo-controlled wall (PFC's servo mechanism; Potyondy 2012, the material genesis): its velocity along its
/// normal follows the difference between a target normal stress and the stress the balls put on it,
///     v = G (sigma_target - sigma) n,   G = gain A / (sum of the touching rows' kn * dt),
/// so that one step moves the wall by gain times the distance that would bring its force to the target if the
/// contacts it touches were all there is (gain 0.5 as PFC; at most 1 for a stable loop). Set each step from that
/// step's forces; the wall then moves with it in the next (its velocity is in the checkpoint).
struct WallServo {
    double stress = 0;       ///< target compressive normal stress [Pa]
    double area = 0;         ///< the area the stress acts on [m^2]; 0 = no servo
    double gain = 0.5;       ///< the fraction of the force error closed per step, (0, 1]
    double max_speed = 0;    ///< largest wall speed [m/s]; 0 = no limit (then a wall touching nothing does not move)
    bool on() const { return area > 0; }
};

struct Wall {
    std::string name;
    Vec3 point;                 ///< a point of the plane [m]
    Vec3 normal;                ///< unit normal, pointing to the side where the balls are
    Vec3 velocity;              ///< prescribed velocity [m/s]
    LinearModel contact;        ///< the contact law of balls on this wall
    Vec3 force;                 ///< force of the balls on the wall, last step [N]
    double work = 0;            ///< work done on the balls by the wall's motion, sum of -F.v dt [J]
    WallServo servo;            ///< off unless servo.area > 0: then the velocity follows the servo law
    /// The compressive normal stress of the balls on the wall, last step [Pa] (servo walls; 0 otherwise).
    double servo_measured = 0;
};

/// The signed distance of a point (a ball's centre) from the wall's plane along its normal: positive on the
/// balls' side; a ball of radius R touches the wall when it is below R.
inline double wall_distance(const Wall& wall, Vec3 centre) { return dot(centre - wall.point, wall.normal); }

/// Six inward-facing planes of the box [lo, hi], named NAME.xmin, NAME.xmax, ... NAME.zmax.
std::vector<Wall> box_walls(const std::string& name, Vec3 lo, Vec3 hi, Vec3 velocity, const LinearModel& contact);

}  // namespace topple::dem
