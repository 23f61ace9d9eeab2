#include "topple/dem/particles.h"

#include <numbers>
#include <stdexcept>

namespace topple::dem {

void Particles::add(long long pid, Vec3 pos, Vec3 vel, Vec3 omega, double r, double density) {
    // The slab indices are laid out per set over size() balls: a ball added after them has none.
    if (!joint_slab.empty()) throw std::logic_error("Particles::add after the joint slabs were assigned");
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

void Particles::fix(std::size_t k) {
    vx[k] = vy[k] = vz[k] = 0;
    wx[k] = wy[k] = wz[k] = 0;
    inv_mass[k] = 0;
    inv_inertia[k] = 0;
}

namespace {
template <typename Vector>
void apply_order(Vector& v, const std::vector<uint32_t>& order) {
    Vector out(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
    v = std::move(out);
}
}  // namespace

void Particles::permute(const std::vector<uint32_t>& order) {
    apply_order(id, order);
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius, &density, &mass,
                    &inv_mass, &inv_inertia, &x0, &y0, &z0})
        apply_order(*v, order);
    // The slab indices, one block of size() per joint set, follow their balls.
    const std::size_t n = order.size();
    std::vector<long long> slabs(joint_slab.size());
    for (std::size_t s = 0; n > 0 && s < joint_slab.size() / n; ++s)
        for (std::size_t k = 0; k < n; ++k) slabs[s * n + k] = joint_slab[s * n + order[k]];
    joint_slab = std::move(slabs);
}

}  // namespace topple::dem
