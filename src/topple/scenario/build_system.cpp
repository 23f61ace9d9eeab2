#include "topple/scenario/build_system.h"

#include <cmath>

#include "topple/scenario/packing.h"
#include "topple/scenario/slope.h"

namespace topple::scenario {
namespace {

dem::LinearModel make_contact_model(const ContactSection& s) {
    dem::LinearModel m;
    m.deformability = s.stiffness == StiffnessMode::deformability;
    m.kn = s.kn, m.ks = s.ks, m.emod = s.emod, m.kratio = s.kratio > 0 ? s.kratio : 1.0;
    m.friction = s.friction;
    m.dashpot = s.damping_mode == DampingMode::critical ? dem::Dashpot::critical
                : s.damping_mode == DampingMode::gamma  ? dem::Dashpot::gamma
                                                        : dem::Dashpot::none;
    m.damping_normal = s.damping_normal;
    m.damping_shear = s.damping_shear;
    m.dashpot_tension = s.dashpot_tension;
    m.rolling_friction = s.rolling_friction;
    return m;
}

double mean_radius(const Case& c) {
    if (c.particles.source == ParticleSource::generate) return 0.5 * (c.particles.radius_min + c.particles.radius_max);
    double s = 0;
    for (const ParticleInit& p : c.particles.initial) s += p.radius;
    return c.particles.initial.empty() ? 0.0 : s / static_cast<double>(c.particles.initial.size());
}

double material_density(const Case& c) {
    for (const Material& m : c.materials)
        if (m.name == c.particles.material) return m.density;
    return c.materials.empty() ? 0.0 : c.materials.front().density;
}

dem::ParallelBondModel make_bond_model(const BondsSection& b) {
    dem::ParallelBondModel m;
    m.radius_multiplier = b.radius_multiplier;
    m.emod = b.emod;
    m.kratio = b.kratio;
    m.tensile_strength = b.tensile_strength;
    m.cohesion = b.cohesion;
    m.friction_angle = b.friction_angle;
    m.moment_contribution = b.moment_contribution;
    return m;
}

dem::JointSetModel make_joint_set(const JointSetSpec& j) {
    dem::JointSetModel m;
    m.planes = {j.dip, j.dip_direction, j.spacing, j.offset};
    m.law.kn = j.kn, m.law.ks = j.ks;
    m.law.friction = std::tan(j.friction_angle);
    m.law.dilation_angle = j.dilation_angle;
    m.law.radius_multiplier = j.radius_multiplier;
    m.law.bonded = j.bonded;
    m.law.tensile_strength = j.tensile_strength;
    m.law.cohesion = j.cohesion;
    m.law.friction_angle_bonded = j.bonded_friction_angle;
    return m;
}

}  // namespace

std::vector<dem::JointSetModel> make_joint_sets(const Case& c) {
    std::vector<dem::JointSetModel> sets;
    for (const JointSetSpec& j : c.joints) {
        dem::JointSetModel m = make_joint_set(j);
        // A slope's joints are placed from its toe: a plane of every set passes through the toe line
        // (y along it), offset by the set's own offset.
        if (c.slope.enabled && c.slope.joints_through_toe) {
            const SlopeGeometry g = slope_geometry(c);
            m.planes.offset += dot(dem::joint_normal(m.planes), Vec3{g.x_toe, 0, g.z_base});
        }
        sets.push_back(m);
    }
    return sets;
}

std::size_t install_bonds(const Case& c, dem::DemSystem& sys) {
    sys.settings.joints = make_joint_sets(c);
    if (!c.bonds.enabled && sys.settings.joints.empty()) return 0;
    dem::BondInstallation spec;
    spec.parallel_bonds = c.bonds.enabled;
    spec.gap_ratio = c.bonds.gap_ratio;
    spec.tensile_strength = c.bonds.tensile_strength;
    spec.tensile_strength_sd = c.bonds.tensile_strength_sd;
    spec.cohesion = c.bonds.cohesion;
    spec.cohesion_sd = c.bonds.cohesion_sd;
    spec.seed = c.run.seed;
    return sys.install_bonds(spec);
}

dem::DemSettings make_settings(const Case& c) {
    dem::DemSettings s;
    s.contact = make_contact_model(c.contact);
    s.bond = make_bond_model(c.bonds);
    s.joints = make_joint_sets(c);
    s.timestep_auto = c.dem.timestep_auto;
    s.timestep = c.dem.timestep;
    s.safety_factor = c.dem.safety_factor;
    s.local_damping = c.dem.local_damping;
    s.gravity = c.dem.gravity;
    s.skin = c.dem.skin > 0 ? c.dem.skin : 0.1 * mean_radius(c);
    s.max_overlap = c.dem.max_overlap;
    s.domain_min = c.domain.min;
    s.domain_max = c.domain.max;
    return s;
}

std::vector<dem::Wall> make_walls(const Case& c) {
    std::vector<dem::Wall> walls;
    const dem::LinearModel ball_model = make_contact_model(c.contact);
    for (const WallSpec& w : c.walls) {
        dem::LinearModel m = ball_model;
        if (w.friction >= 0) m.friction = w.friction;
        if (w.rolling_friction >= 0) m.rolling_friction = w.rolling_friction;
        if (w.type == WallType::plane) {
            dem::Wall plane{w.name, w.point, normalized(w.normal), w.velocity, m, {}, 0, {}, 0};
            plane.servo = {w.servo_stress, w.servo_area, w.servo_gain, w.servo_max_speed};
            walls.push_back(plane);
        } else {
            for (dem::Wall& face : dem::box_walls(w.name, w.min, w.max, w.velocity, m)) walls.push_back(face);
        }
    }
    return walls;
}

dem::DemSystem build_system(const Case& c, PackingReport& packing, long long relax_cap) {
    dem::DemSystem sys;
    sys.settings = make_settings(c);
    sys.settings.joints.clear();  // the joints start at the bonding stage (install_bonds), after packing
    sys.walls = make_walls(c);
    const ParticlesSection& ps = c.particles;
    const double density = material_density(c);
    if (ps.source == ParticleSource::csv) {
        for (const ParticleInit& p : ps.initial) {
            sys.balls.add(p.id, p.x, p.v, p.w, p.radius, p.density);
            if (!p.fixed) continue;
            // Not integrated; it keeps the velocity and spin of its row (a prescribed motion, zero by default).
            const std::size_t k = sys.balls.size() - 1;
            sys.balls.fix(k);
            sys.balls.vx[k] = p.v.x, sys.balls.vy[k] = p.v.y, sys.balls.vz[k] = p.v.z;
            sys.balls.wx[k] = p.w.x, sys.balls.wy[k] = p.w.y, sys.balls.wz[k] = p.w.z;
        }
    } else if (ps.method == PackingMethod::deposition) {
        for (const ParticleInit& p : place_without_overlap(c.file, ps.region_min, ps.region_max, ps.count,
                                                           ps.radius_min, ps.radius_max, density, c.run.seed))
            sys.balls.add(p.id, p.x, p.v, p.w, p.radius, p.density);
    } else {
        // Radius expansion: as many balls as the target porosity asks, placed without overlap at a
        // fraction of their size, then grown.
        const Vec3 lo = ps.region_min, hi = ps.region_max, size = hi - lo;
        const long long n = balls_for_porosity(size.x * size.y * size.z, ps.porosity, ps.radius_min, ps.radius_max,
                                                 c.run.seed);
        const double s0 = expansion_start_scale(ps.porosity);
        for (const ParticleInit& p : place_without_overlap(c.file, lo, hi, n, s0 * ps.radius_min, s0 * ps.radius_max,
                                                           density, c.run.seed))
            sys.balls.add(p.id, p.x, p.v, p.w, p.radius / s0, p.density);
        const ExpansionResult e = expand_radii(sys, lo, hi, s0, relax_cap);
        packing.porosity = e.porosity;
        packing.coordination = e.coordination;
        packing.steps = e.steps;
    }
    // [[fixed]] boxes, after packing: the balls there now stay where they are.
    for (const FixedRegion& f : c.fixed)
        for (std::size_t b = 0; b < sys.balls.size(); ++b)
            if (inside_box(sys.balls.position(b), f.min, f.max)) sys.balls.fix(b);
    sys.initialize();
    return sys;
}

}  // namespace topple::scenario
