#include "topple/scenario/slope.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "topple/core/signals.h"
#include "topple/coupling/fluid_coupling.h"
#include "topple/scenario/lab_test.h"

namespace topple::scenario {

double SlopeGeometry::surface_z(double x) const {
    if (x <= x_crest) return z_top;
    if (x >= x_toe) return z_base;
    return z_top - (x - x_crest) * std::tan(face_angle);
}

double SlopeGeometry::area() const {
    const double h = height();
    // The base's rectangle, the crest's rectangle, and the triangle under the face.
    return (x_front - x_back) * (z_base - z_floor) + (x_crest - x_back) * h + 0.5 * (x_toe - x_crest) * h;
}

SlopeGeometry slope_geometry(const Case& c) {
    const SlopeSection& s = c.slope;
    SlopeGeometry g;
    g.x_back = 0;
    g.x_crest = s.crest_length;
    g.x_toe = g.x_crest + s.height / std::tan(s.face_angle);
    g.x_front = g.x_toe + s.toe_apron;
    g.z_floor = 0;
    g.z_base = s.base_thickness;
    g.z_top = s.base_thickness + s.height;
    g.thickness = s.thickness;
    g.face_angle = s.face_angle;
    return g;
}

std::vector<SlopeGauge> slope_gauges(const SlopeGeometry& g, const dem::Particles& balls, double radius) {
    std::vector<SlopeGauge> gauges;
    const double h = g.height();
    auto face_point = [&](double fraction) {  // on the face, `fraction` of H above the toe
        const double z = g.z_base + fraction * h;
        return std::pair{g.x_toe - fraction * h / std::tan(g.face_angle), z};
    };
    const auto [bx, bz] = face_point(0.5);
    gauges.push_back({"A", g.x_crest, g.z_top, {}});
    gauges.push_back({"B", bx, bz, {}});
    for (int k = 1; k <= 9; ++k) {
        if (k == 5) continue;  // that is B
        const auto [x, z] = face_point(0.1 * k);
        gauges.push_back({fmt::format("face_{:.1f}H", 0.1 * k), x, z, {}});
    }
    for (double d : {0.02, 0.05, 0.1, 0.2, 0.3}) {
        if (d >= g.x_crest - g.x_back) break;
        gauges.push_back({fmt::format("crest_{:.2f}m", d), g.x_crest - d, g.z_top, {}});
    }
    for (SlopeGauge& gauge : gauges)
        for (std::size_t b = 0; b < balls.size(); ++b) {
            if (balls.is_fixed(b)) continue;
            const double dx = balls.x0[b] - gauge.x, dz = balls.z0[b] - gauge.z;
            if (dx * dx + dz * dz <= radius * radius) gauge.balls.push_back(b);
        }
    return gauges;
}

double gauge_displacement(const SlopeGauge& gauge, const dem::Particles& balls) {
    if (gauge.balls.empty()) return 0;
    double sum = 0;
    for (std::size_t b : gauge.balls) sum += balls.x[b] - balls.x0[b];
    return sum / static_cast<double>(gauge.balls.size());
}

std::vector<dem::Wall> slope_walls(const Case& c) {
    const SlopeGeometry g = slope_geometry(c);
    Case walls = c;
    WallSpec floor, back, near, far;
    floor.name = "floor", floor.point = {0, 0, g.z_floor}, floor.normal = {0, 0, 1};
    back.name = "back", back.point = {g.x_back, 0, 0}, back.normal = {1, 0, 0};
    near.name = "side.near", near.point = {0, 0, 0}, near.normal = {0, 1, 0};
    far.name = "side.far", far.point = {0, g.thickness, 0}, far.normal = {0, -1, 0};
    // The back wall and the side walls are smooth (the paper's "two smooth walls" front and back; the
    // centrifuge box's back is greased likewise): they hold the rock without friction or rolling resistance.
    for (WallSpec* w : {&back, &near, &far}) w->friction = 0, w->rolling_friction = 0;
    walls.walls = {floor, back, near, far};
    return make_walls(walls);
}

dem::DemSystem build_slope(const Case& c, SlopeReport& report, const std::string& packing_cache) {
    const SlopeSection& sl = c.slope;
    const SlopeGeometry g = slope_geometry(c);

    // 1. The block, packed as a lab specimen is (a geometric stage: the seed, the sizes, the porosity and
    //    the box decide it), without gravity.
    Case block = c;
    block.dem.gravity = {};
    const dem::DemSystem packed = pack_lab_box(block, report.packing, packing_cache);

    // 2. The outline: every ball whose centre lies under the free surface. The density is the
    //    material's, or scaled so that the assembly's mass over the outline's volume is the rock's bulk
    //    density (the seed's unit weight 23.8 kN/m3 is that of the rock, not of a ball).
    const dem::Particles& p = packed.balls;
    std::vector<std::size_t> kept;
    for (std::size_t b = 0; b < p.size(); ++b)
        if (p.z[b] <= g.surface_z(p.x[b])) kept.push_back(b);
    const double volume = g.area() * g.thickness;
    double scale = 1;
    if (sl.bulk_density > 0 && !kept.empty()) {
        double mass = 0;
        for (std::size_t b : kept) mass += p.mass[b];
        scale = sl.bulk_density * volume / mass;
    }
    dem::DemSystem s;
    s.settings = make_settings(c);
    s.settings.joints.clear();  // put in at the bonding stage
    double mass = 0;
    for (std::size_t b : kept) {
        s.balls.add(p.id[b], p.position(b), {}, {}, p.radius[b], p.density[b] * scale);
        mass += s.balls.mass.back();
    }
    report.balls = static_cast<long long>(kept.size());
    report.ball_density = kept.empty() ? 0.0 : s.balls.density.front();
    report.bulk_density = volume > 0 ? mass / volume : 0.0;
    double solid = 0;
    for (std::size_t b : kept) solid += 4.0 / 3.0 * std::numbers::pi * p.radius[b] * p.radius[b] * p.radius[b];
    report.solid_fraction = volume > 0 ? solid / volume : 0.0;

    // 3. Walls, and the fixed base: its bottom layer (bonded base) or all of it (a rigid shelf).
    s.walls = slope_walls(c);
    const double fixed_top = sl.base == SlopeBase::rigid ? g.z_base
                             : sl.fixed_thickness > 0   ? g.z_floor + sl.fixed_thickness
                                                        : g.z_floor + 2 * c.particles.radius_max;
    for (std::size_t b = 0; b < s.balls.size(); ++b)
        if (s.balls.z[b] < fixed_top) {
            s.balls.fix(b);
            ++report.fixed_balls;
        }
    s.initialize();

    // 4. Bonds and joints (the joint sets placed from the toe: make_joint_sets), then the equilibrium at
    //    the first level under local damping 0.7 (PFC's usual solve to a small unbalanced-force ratio).
    report.bonds = install_bonds(c, s);
    const double alpha = s.settings.local_damping;
    s.settings.local_damping = std::max(alpha, 0.7);
    if (c.fluid.enabled) s.set_external_loads(coupling::still_water_loads(s.balls, c.fluid.density, s.settings.gravity));
    report.equilibrium_cycles = s.relax(sl.equilibrium_ratio, sl.equilibrium_cycles, 100,
                                        [] { throw_if_stop_requested("the slope's equilibrium at the first level"); });
    report.equilibrium_ratio = s.unbalanced_force_ratio();
    report.equilibrium_cracks = static_cast<long long>(s.cracks.size());
    s.settings.local_damping = alpha;
    if (!c.joints.empty() && c.joints.front().spacing > 0 && volume > 0) {
        double bonded_area = 0;
        for (std::size_t k = 0; k < s.joints.size(); ++k)
            if (s.joints.set[k] == 0 && s.joints.active[k] && s.joints.state[k].bonded) bonded_area += s.joints.area[k];
        report.joint_bonded_area_fraction = bonded_area * c.joints.front().spacing / volume;
    }

    // 5. Step 0 of the loading: at rest, x0 = the equilibrium at g_start (the gauges' reference).
    s.restart_at_rest();
    return s;
}

}  // namespace topple::scenario
