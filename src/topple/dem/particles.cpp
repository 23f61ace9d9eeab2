#include "topple/dem/particles.h"

#include <numbers>

namespace topple::dem {

void Particles::add(long long pid, Vec3 pos, Vec3 vel, Vec3 omega, double r, double density) {
    const double m = density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const double inertia = 0.4 * m * r * r;  // solid sphere
    id.push_back(pid);
    x.push_back(pos.x), y.push_back(pos.y), z.push_back(pos.z);
    vx.push_back(vel.x), vy.push_back(vel.y), vz.push_back(vel.z);
    wx.push_back(omega.x), wy.push_back(omega.y), wz.push_back(omega.z);
    fx.push_back(0), fy.push_back(0), fz.push_back(0);
    tx.push_back(0), ty.push_back(0), tz.push_back(0);
    radius.push_back(r);
    this->density.push_back(density);
    mass.push_back(m);
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / inertia);
    x0.push_back(pos.x), y0.push_back(pos.y), z0.push_back(pos.z);
}

}  // namespace topple::dem
