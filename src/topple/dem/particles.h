#pragma once
// The balls, in structure-of-arrays: one array per property, so the hot loops read plain arrays.
// Index != id: `id` holds the global particle id, stable for the whole run (and across a later MPI
// decomposition); the array order is free to change (e.g. a spatial sort).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "topple/core/soa_vector.h"
#include "topple/core/vec3.h"

namespace topple::dem {

struct Particles {
    SoaVector<long long> id;
    // state at full steps (velocity Verlet, PHYSICS.md 1.2)
    SoaVector<double> x, y, z;        ///< centre [m]
    SoaVector<double> vx, vy, vz;     ///< velocity [m/s]
    SoaVector<double> wx, wy, wz;     ///< angular velocity [rad/s]
    // the total force and moment of the last force evaluation, local damping included: the first
    // half-kick of the next step uses them, so they are part of the state (and of a checkpoint)
    SoaVector<double> fx, fy, fz;     ///< [N]
    SoaVector<double> tx, ty, tz;     ///< [N m]
    SoaVector<double> radius;         ///< [m]
    SoaVector<double> density;        ///< [kg/m3] (kept as given, so that particles.csv reads back exactly)
    SoaVector<double> mass;           ///< [kg]
    SoaVector<double> inv_mass;       ///< 1/m, 0 for a fixed ball [1/kg]
    SoaVector<double> inv_inertia;    ///< 1/I, I = 2/5 m R^2 for a solid sphere [1/(kg m2)]
    SoaVector<double> x0, y0, z0;     ///< position at step 0, for the displacement output [m]
    /// joint_slab[s size() + b]: the slab of joint set s (joint_plane_index) that held ball b's centre when
    /// the joints were installed (PHYSICS.md 4.4). The ball keeps it however far the rock moves, so a new
    /// pair gets the law of the rock it belongs to, not that of the fixed planes. Empty without joint sets.
    std::vector<long long> joint_slab;

    std::size_t size() const { return id.size(); }

    /// Reorders every array: ball k of the result is ball order[k] of the input.
    void permute(const std::vector<uint32_t>& order);
    /// Appends one ball; derives mass and inertia from radius and density.
    void add(long long pid, Vec3 pos, Vec3 vel, Vec3 omega, double r, double density);
    /// Fixes ball k where it is: zero velocity and spin, and inv_mass = inv_inertia = 0, so that the kicks
    /// never move it. Its mass stays (it still enters a contact's effective mass, and its weight the
    /// reported forces); forces on it are still computed.
    void fix(std::size_t k);
    bool is_fixed(std::size_t k) const { return inv_mass[k] == 0; }
    long long slab(std::size_t set, std::size_t k) const { return joint_slab[set * size() + k]; }
    Vec3 position(std::size_t k) const { return {x[k], y[k], z[k]}; }
    Vec3 velocity(std::size_t k) const { return {vx[k], vy[k], vz[k]}; }
    Vec3 angular_velocity(std::size_t k) const { return {wx[k], wy[k], wz[k]}; }
    Vec3 force(std::size_t k) const { return {fx[k], fy[k], fz[k]}; }
};

}  // namespace topple::dem
