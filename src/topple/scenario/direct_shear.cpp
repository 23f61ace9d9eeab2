#include "topple/scenario/direct_shear.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "topple/core/signals.h"
#include "topple/scenario/build_system.h"

namespace topple::scenario {

MohrCoulombFit fit_mohr_coulomb(const std::vector<double>& normal, const std::vector<double>& shear) {
    const std::size_t n = std::min(normal.size(), shear.size());
    double sx = 0, sy = 0;
    for (std::size_t k = 0; k < n; ++k) sx += normal[k], sy += shear[k];
    const double mx = n > 0 ? sx / n : 0, my = n > 0 ? sy / n : 0;
    double sxx = 0, sxy = 0, syy = 0;
    for (std::size_t k = 0; k < n; ++k) {
        sxx += (normal[k] - mx) * (normal[k] - mx);
        sxy += (normal[k] - mx) * (shear[k] - my);
        syy += (shear[k] - my) * (shear[k] - my);
    }
    if (n < 2 || !(sxx > 0)) throw std::invalid_argument("a Mohr-Coulomb fit needs two distinct normal stresses");
    MohrCoulombFit f;
    const double slope = sxy / sxx;
    f.friction_angle = std::atan(slope);
    f.cohesion = my - slope * mx;
    f.r2 = syy > 0 ? sxy * sxy / (sxx * syy) : 1.0;
    return f;
}

DirectShearSpecimen build_direct_shear_specimen(const Case& c, const dem::DemSystem& packed) {
    const LabSection& lab = c.lab;
    DirectShearSpecimen out;
    dem::DemSystem& s = out.sys;
    s.settings = make_settings(c);
    s.settings.joints.clear();  // put in at the bonding stage, through the specimen's middle
    const dem::Particles& p = packed.balls;
    double zmin = std::numeric_limits<double>::max(), zmax = -zmin;
    for (std::size_t b = 0; b < p.size(); ++b) {
        s.balls.add(p.id[b], p.position(b), {}, {}, p.radius[b], p.density[b]);
        zmin = std::min(zmin, p.z[b] - p.radius[b]);
        zmax = std::max(zmax, p.z[b] + p.radius[b]);
    }
    // The grips: the balls whose centres lie within grip_length of either end, bonded to the rest like any ball
    // (as the tension test's end layers); the lower one stays where it is, the upper one is driven.
    for (std::size_t b = 0; b < s.balls.size(); ++b) {
        if (s.balls.z[b] < zmin + lab.grip_length) s.balls.fix(b), ++out.lower_grip;
        if (s.balls.z[b] > zmax - lab.grip_length) s.balls.fix(b), ++out.upper_grip;
    }
    s.initialize();

    // The joint: the case's one set as a single horizontal plane through the middle (dip 0: normal +z).
    out.plane_z = 0.5 * (zmin + zmax);
    Case joint = c;
    JointSetSpec& j = joint.joints.front();
    j.dip = 0, j.dip_direction = 0, j.spacing = 0, j.offset = out.plane_z;
    out.bonds = install_bonds(joint, s);

    // Relaxation at rest, as the other lab specimens (local damping at least 0.7, unbalanced ratio 1e-3).
    const double alpha = s.settings.local_damping;
    s.settings.local_damping = std::max(alpha, 0.7);
    out.relax_steps = s.relax(1e-3, 20000, 100, [] { throw_if_stop_requested("the specimen's relaxation"); });
    s.settings.local_damping = alpha;

    out.area = (c.particles.region_max.x - c.particles.region_min.x) * (c.particles.region_max.y - c.particles.region_min.y);
    double bonded_area = 0;
    for (std::size_t k = 0; k < s.joints.size(); ++k)
        if (s.joints.active[k] && s.joints.state[k].bonded) bonded_area += s.joints.area[k];
    out.joint_bonded_area_fraction = bonded_area / out.area;
    s.restart_at_rest();
    return out;
}

namespace {

/// The grips' balls and what the specimen does to them.
struct Grips {
    std::vector<std::size_t> upper, lower;

    Grips(const dem::DemSystem& s, double plane_z) {
        for (std::size_t b = 0; b < s.balls.size(); ++b)
            if (s.balls.is_fixed(b)) (s.balls.z[b] > plane_z ? upper : lower).push_back(b);
    }
    /// The normal and shear loads on the joint: the force of the specimen on each grip, averaged over the
    /// two (they differ by the halves' inertia only). Compression and the upper half's push along +x positive.
    struct Loads {
        double normal = 0, shear = 0;
    };
    Loads loads(const dem::Particles& p) const {
        double up_x = 0, up_z = 0, low_x = 0, low_z = 0;
        for (std::size_t b : upper) up_x += p.fx[b], up_z += p.fz[b];
        for (std::size_t b : lower) low_x += p.fx[b], low_z += p.fz[b];
        return {0.5 * (up_z - low_z), 0.5 * (low_x - up_x)};
    }
    double upper_height(const dem::Particles& p) const {
        double z = 0;
        for (std::size_t b : upper) z += p.z[b];
        return upper.empty() ? 0 : z / static_cast<double>(upper.size());
    }
    /// The upper grip's prescribed velocity (the lower one stays at rest).
    void drive(dem::Particles& p, double vx, double vz) const {
        for (std::size_t b : upper) p.vx[b] = vx, p.vy[b] = 0, p.vz[b] = vz;
    }
};

}  // namespace

DirectShearTest run_direct_shear(const Case& c, DirectShearSpecimen specimen, double normal_stress,
                                 long long sample_every, const std::function<bool()>& stop,
                                 dem::DemSystem* end_state) {
    dem::DemSystem& s = specimen.sys;
    const LabSection& lab = c.lab;
    const Grips grips(s, specimen.plane_z);
    if (grips.upper.empty() || grips.lower.empty())
        throw std::runtime_error("direct shear: a grip holds no ball (lab.grip_length is below the balls' centres)");
    const double target = normal_stress * specimen.area, v = lab.platen_velocity;
    DirectShearTest t;
    t.normal_stress_target = normal_stress;
    const auto stopped = [&] { return stop && stop(); };

    // 1. The normal load. The joint may carry some load already (N_0: the packing's locked-in forces, held by the
    //    grips). The upper grip moves at platen_velocity toward the target (down if N_0 is below it) until it has
    //    covered half of the difference; the secant stiffness k = |N - N_0| / |dz| of that approach sets the
    //    servo's gain: the grip's velocity is alpha (N - N_target) / (k dt), at most platen_velocity, so that each
    //    step closes alpha of the error as a spring of stiffness k would (PFC's servo; alpha = 0.02 stays stable for
    //    a local stiffness up to 100 k, the stiffness of the grip's own bonds being larger than the specimen's). It
    //    holds once the stress has stayed within 1 % of the target for 2,000 steps.
    const double z_start = grips.upper_height(s.balls);
    const double n_start = grips.loads(s.balls).normal;
    const double toward = target >= n_start ? 1.0 : -1.0;  // +1: compress (the grip comes down)
    const double approach_limit = 0.05 * lab.height;      // no change by then: the grips do not hold the specimen
    constexpr long long kMinApproachSteps = 10;
    while (t.normal_steps < kMinApproachSteps ||
           toward * (grips.loads(s.balls).normal - n_start) < 0.5 * std::fabs(target - n_start)) {
        if (stopped()) return t;
        if (std::fabs(z_start - grips.upper_height(s.balls)) > approach_limit)
            throw std::runtime_error(fmt::format("direct shear: the joint carries {:.4g} N after the upper grip moved "
                                                 "{:.3g} m (from {:.4g} N toward the target {:.4g} N)",
                                                 grips.loads(s.balls).normal, approach_limit, n_start, target));
        grips.drive(s.balls, 0, -toward * v);
        s.step();
        ++t.normal_steps;
    }
    const double stiffness = std::fabs(grips.loads(s.balls).normal - n_start) /
                             std::max(std::fabs(z_start - grips.upper_height(s.balls)), 1e-300);
    constexpr double kAlpha = 0.02;
    const double gain = kAlpha / std::max(stiffness, 1e-300);
    const auto servo = [&](double normal) { return std::clamp(gain / s.dt * (normal - target), -v, v); };
    constexpr long long kHoldSteps = 2000, kMaxNormalSteps = 200000;
    for (long long held = 0; held < kHoldSteps;) {
        if (stopped()) return t;
        if (t.normal_steps > kMaxNormalSteps)
            throw std::runtime_error(fmt::format("direct shear: the normal stress did not settle within 1 % of {:.4g} Pa "
                                                 "in {} steps",
                                                 normal_stress, kMaxNormalSteps));
        const double normal = grips.loads(s.balls).normal;
        held = std::fabs(normal - target) <= 0.01 * target ? held + 1 : 0;
        grips.drive(s.balls, 0, servo(normal));
        s.step();
        ++t.normal_steps;
    }
    t.normal_stiffness = std::fabs(grips.loads(s.balls).normal - n_start) / specimen.area /
                         std::max(std::fabs(z_start - grips.upper_height(s.balls)), 1e-300);

    // 2. The shear: the upper grip along +x over shear_travel, the servo holding the normal stress (a constant
    //    normal load, as a shear box with a dead weight). The grip's speed rises linearly to platen_velocity over
    //    the first kRampSteps: started at once, it would send a shear wave of stress rho c_s v into the rock
    //    (about 1.2 kPa per mm/s here), which breaks the joint's bonds before any static load reaches them.
    const double z_shear = grips.upper_height(s.balls);
    constexpr long long kRampSteps = 5000;
    double travel = 0;  // the grip's own: it moves by exactly its velocity times the step (whatever the step is)
    const auto sample = [&](long long k) {
        DirectShearSample x;
        const Grips::Loads f = grips.loads(s.balls);
        x.step = k;
        x.shear_displacement = travel;
        x.normal_displacement = grips.upper_height(s.balls) - z_shear;
        x.shear_stress = f.shear / specimen.area;
        x.normal_stress = f.normal / specimen.area;
        const dem::CrackCounts n = dem::count_cracks(s.cracks);
        x.joint_cracks = n.joint, x.matrix_cracks = n.matrix;
        t.samples.push_back(x);
    };
    sample(0);
    const long long every = std::max<long long>(1, sample_every);
    for (long long k = 1; travel < lab.shear_travel; ++k) {
        if (stopped()) break;
        const double vx = v * std::min(1.0, static_cast<double>(k) / kRampSteps);
        grips.drive(s.balls, vx, servo(grips.loads(s.balls).normal));
        const double dt = s.dt;  // the step this velocity is taken over (the auto timestep may change at a rebuild)
        s.step();
        travel += vx * dt;
        ++t.shear_steps;
        if (k % every == 0 || travel >= lab.shear_travel) sample(k);
    }

    // 3. What the curve gives: the peak, the residual (the last quarter of the travel), the secant stiffness at
    //    half the peak.
    std::size_t peak = 0;
    for (std::size_t k = 1; k < t.samples.size(); ++k)
        if (t.samples[k].shear_stress > t.samples[peak].shear_stress) peak = k;
    const DirectShearSample& top = t.samples[peak];
    t.peak_shear_stress = top.shear_stress;
    t.normal_stress_at_peak = top.normal_stress;
    t.shear_displacement_at_peak = top.shear_displacement;
    double tau = 0, sigma = 0, n = 0;
    for (const DirectShearSample& x : t.samples)
        if (x.shear_displacement >= 0.75 * travel) tau += x.shear_stress, sigma += x.normal_stress, n += 1;
    t.residual_shear_stress = n > 0 ? tau / n : 0;
    t.residual_normal_stress = n > 0 ? sigma / n : 0;
    const double tau_start = t.samples.front().shear_stress;
    const double half = tau_start + 0.5 * (t.peak_shear_stress - tau_start);
    for (std::size_t k = 1; k <= peak; ++k) {
        const DirectShearSample &a = t.samples[k - 1], &b = t.samples[k];
        if (b.shear_stress < half) continue;
        const double f = b.shear_stress > a.shear_stress ? (half - a.shear_stress) / (b.shear_stress - a.shear_stress) : 1;
        const double u = a.shear_displacement + f * (b.shear_displacement - a.shear_displacement);
        if (u > 0) t.shear_stiffness = (half - tau_start) / u;
        break;
    }
    const dem::CrackCounts cracks = dem::count_cracks(s.cracks);
    t.joint_cracks = cracks.joint, t.matrix_cracks = cracks.matrix;
    if (end_state) *end_state = std::move(s);
    return t;
}

std::string direct_shear_csv_header() {
    return "test,normal_stress_target,step,shear_displacement,normal_displacement,shear_stress,normal_stress,"
           "joint_cracks,matrix_cracks\n";
}

std::string direct_shear_csv_rows(int test, const DirectShearTest& t) {
    std::string rows;
    for (const DirectShearSample& x : t.samples)
        rows += fmt::format("{},{:.12g},{},{:.12g},{:.12g},{:.12g},{:.12g},{},{}\n", test, t.normal_stress_target, x.step,
                            x.shear_displacement, x.normal_displacement, x.shear_stress, x.normal_stress,
                            x.joint_cracks, x.matrix_cracks);
    return rows;
}

}  // namespace topple::scenario
