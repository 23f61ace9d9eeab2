#include "topple/scenario/lab_test.h"

#include "topple/scenario/packing.h"

#include <xxhash.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "topple/config/load_case.h"
#include "topple/core/signals.h"
#include "topple/io/packing_file.h"

namespace topple::scenario {

std::vector<dem::Wall> lab_platens(const Case& c, Vec3 bottom_point, Vec3 top_point) {
    Case platens = c;
    WallSpec bottom, top;
    bottom.name = "platen.bottom", bottom.point = bottom_point, bottom.normal = {0, 0, 1};
    top.name = "platen.top", top.point = top_point, top.normal = {0, 0, -1};
    // The platens' friction (lab.platen_friction; none in the tension test, whose platens never touch); they resist
    // no rolling.
    bottom.friction = top.friction = c.lab.test == LabTest::tension ? 0.0 : c.lab.platen_friction;
    bottom.rolling_friction = top.rolling_friction = 0;
    platens.walls = {bottom, top};
    return make_walls(platens);
}

namespace {

dem::DemSystem pack_lab_box_afresh(const Case& c, PackingReport& packing) {
    // The packing is a geometric stage: frictionless balls of the case's size distribution grown to its
    // porosity in the specimen's box, with a reference contact law (deformability E* = 100 MPa,
    // kratio 1, no dashpot) instead of the case's, so that the geometry depends only on the seed, the
    // size distribution, the porosity and the box, never on the micro parameters being calibrated.
    Case mould = c;
    WallSpec box;
    box.name = "mould";
    box.type = WallType::box;
    box.min = c.particles.region_min, box.max = c.particles.region_max;
    box.friction = 0;
    mould.walls = {box};
    mould.contact = ContactSection{};
    mould.contact.stiffness = StiffnessMode::deformability;
    mould.contact.emod = 1e8;
    mould.contact.kratio = 1;
    mould.dem.timestep_auto = true;
    mould.dem.safety_factor = 0.8;
    // The growth's own relaxation is short (1,000 steps): the overlap reduction below relaxes in rounds.
    dem::DemSystem packed = build_system(mould, packing, 1000);
    // The overlaps left by the growth, reduced to 1e-5 of the pair's size before bonding: the locked-in
    // stress of the rock is then of the order of its modulus times 1e-5 (24 kPa for 2.4 GPa), which the
    // bonds hold once the mould is taken away.
    const OverlapReduction r = reduce_locked_in_overlap(packed, c.particles.region_min, c.particles.region_max, 1e-5);
    packing.porosity = r.porosity;
    packing.steps += 500LL * r.rounds;
    return packed;
}

// Bump when pack_lab_box (or the packing stages it calls) would give other balls for the same inputs: the
// files of a packing cache made before then are not used.
constexpr int kPackingAlgorithm = 1;

}  // namespace

std::string packing_identity(const Case& c) {
    Case k;  // the defaults everywhere except the inputs the packing reads
    k.run.seed = c.run.seed;
    k.particles = c.particles;
    k.materials = c.materials;
    k.dem = c.dem;
    k.fixed = c.fixed;
    std::string text = resolved_toml(k);
    text.erase(0, text.find('\n') + 1);  // the first line names the case's file, which does not pack
    return fmt::format("pack_lab_box {}\n{}", kPackingAlgorithm, text);
}

dem::DemSystem pack_lab_box(const Case& c, PackingReport& packing, const std::string& cache_dir) {
    if (cache_dir.empty() || c.particles.source != ParticleSource::generate) return pack_lab_box_afresh(c, packing);
    const std::string identity = packing_identity(c);
    const std::string path = fmt::format("{}/{:016x}.packing", cache_dir, XXH64(identity.data(), identity.size(), 0));
    // A file of an older format is a miss: packed again and written over (a cache, not a record). Any other
    // file there is read, and refused if it is damaged or foreign (read_packing_file says why).
    if (std::filesystem::exists(path)) {
        try {
            io::PackingFile f = io::read_packing_file(path);
            if (f.identity == identity) {
                dem::DemSystem s;
                s.balls = std::move(f.balls);
                packing.porosity = f.porosity, packing.coordination = f.coordination, packing.steps = f.steps;
                return s;
            }
        } catch (const io::PackingFileOutdated&) {
        }
    }
    dem::DemSystem s = pack_lab_box_afresh(c, packing);
    std::filesystem::create_directories(cache_dir);
    io::write_packing_file(path, identity, s.balls, packing.porosity, packing.coordination, packing.steps);
    return s;
}

dem::DemSystem build_lab_specimen(const Case& c, const dem::DemSystem& packed, LabGeometry& g, std::size_t& bonds) {
    const LabSection& lab = c.lab;
    // 2. Cut the shape: every ball whose centre is inside it. The cylinder's axis is z; the disc's is y.
    const Vec3 lo = c.particles.region_min, hi = c.particles.region_max, mid = 0.5 * (lo + hi);
    const double radius = 0.5 * lab.width;
    dem::DemSystem s;
    s.settings = make_settings(c);
    s.settings.joints.clear();  // put in at the bonding stage
    const dem::Particles& p = packed.balls;
    double zmin = std::numeric_limits<double>::max(), zmax = -zmin;
    for (std::size_t b = 0; b < p.size(); ++b) {
        const double dx = p.x[b] - mid.x, dy = p.y[b] - mid.y, dz = p.z[b] - mid.z;
        bool inside = true;
        if (lab.test == LabTest::brazilian)
            inside = dx * dx + dz * dz <= radius * radius;
        else if (lab.shape == SpecimenShape::cylinder)
            inside = dx * dx + dy * dy <= radius * radius;
        if (!inside) continue;
        s.balls.add(p.id[b], p.position(b), {}, {}, p.radius[b], p.density[b]);
        zmin = std::min(zmin, p.z[b] - p.radius[b]);
        zmax = std::max(zmax, p.z[b] + p.radius[b]);
    }

    // 3. The platens: planes touching the specimen's lowest and highest points. In the tension
    //    test they stand a largest radius off and move away with the grips: they never touch a ball.
    const bool tension = lab.test == LabTest::tension;
    double clearance = 0;
    if (tension)
        for (std::size_t b = 0; b < s.balls.size(); ++b) clearance = std::max(clearance, s.balls.radius[b]);
    s.walls = lab_platens(c, {mid.x, mid.y, zmin - clearance}, {mid.x, mid.y, zmax + clearance});
    // The tension test's grips: the balls whose centres lie within grip_length of either end are fixed (their
    //    motion prescribed), bonded to the rest like any ball (PFC's direct tension with bonded end layers).
    if (tension)
        for (std::size_t b = 0; b < s.balls.size(); ++b)
            if (s.balls.z[b] < zmin + lab.grip_length || s.balls.z[b] > zmax - lab.grip_length) s.balls.fix(b);
    s.initialize();

    // 4. Bonds, then relaxation with the platens at rest (the packing's locked-in forces find their balance
    //    with the bonds), under local damping 0.7 (PFC's default for lab tests), until the unbalanced-force
    //    ratio is below 1e-3 (checked every 100 steps, at most 20,000).
    bonds = install_bonds(c, s);
    const double alpha = s.settings.local_damping;
    s.settings.local_damping = std::max(alpha, 0.7);
    g.relax_steps = s.relax(1e-3, 20000, 100, [] { throw_if_stop_requested("the specimen's relaxation"); });
    s.settings.local_damping = alpha;
    g.cracks_before_loading = static_cast<long long>(s.cracks.size());

    // 5. Step 0 of the test: at rest (the cracks of the relaxation dropped, the clock and the ledger reset),
    //    then the platens set moving.
    s.restart_at_rest();
    const double inward = tension ? -lab.platen_velocity : lab.platen_velocity;
    s.walls[0].velocity = {0, 0, inward};
    s.walls[1].velocity = {0, 0, -inward};
    if (tension) {
        // initialize() sorted the balls: find the grips again by height (the fixed balls are they)
        const double zmid = 0.5 * (zmin + zmax);
        for (std::size_t b = 0; b < s.balls.size(); ++b)
            if (s.balls.is_fixed(b)) s.balls.vz[b] = s.balls.z[b] > zmid ? lab.platen_velocity : -lab.platen_velocity;
    }

    // The gap the strain is measured over: the platens' (UCS, Brazilian), the free length between the grips'
    // inner faces (tension: the specimen's height less the two grips).
    g.platen_gap = tension ? (zmax - zmin) - 2 * lab.grip_length : s.walls[1].point.z - s.walls[0].point.z;
    if (lab.test == LabTest::brazilian) {
        g.diameter = lab.width, g.thickness = lab.height;
    } else {
        g.area = lab.shape == SpecimenShape::cylinder ? std::numbers::pi * radius * radius : lab.width * lab.depth;
        g.axis_x = mid.x, g.axis_y = mid.y;
    }
    return s;
}

namespace {

// The least-squares radial strain of the balls about the specimen's axis, sum(r0 . u) / sum(|r0|^2) with r0 the
// initial radial vector and u the displacement (extension positive), over the free balls (the tension test's
// grips are fixed; the other specimens have none) whose initial height lies in [z_low, z_high].
double radial_strain(const dem::Particles& p, const LabGeometry& g,
                     double z_low = -std::numeric_limits<double>::infinity(),
                     double z_high = std::numeric_limits<double>::infinity()) {
    double num = 0, den = 0;
    for (std::size_t b = 0; b < p.size(); ++b) {
        if (p.is_fixed(b) || p.z0[b] < z_low || p.z0[b] > z_high) continue;
        const double rx = p.x0[b] - g.axis_x, ry = p.y0[b] - g.axis_y;
        num += rx * (p.x[b] - p.x0[b]) + ry * (p.y[b] - p.y0[b]);
        den += rx * rx + ry * ry;
    }
    return den > 0 ? num / den : 0.0;
}

// The least-squares slope of the axial displacement against the initial height, sum (z0 - mean)(dz) /
// sum (z0 - mean)^2, over the free balls whose initial height lies in [z_low, z_high] (extension positive).
double axial_strain(const dem::Particles& p, double z_low, double z_high) {
    double z_sum = 0, dz_sum = 0, zdz = 0, zz = 0, n = 0;
    for (std::size_t b = 0; b < p.size(); ++b) {
        if (p.is_fixed(b) || p.z0[b] < z_low || p.z0[b] > z_high) continue;
        const double z0 = p.z0[b], dz = p.z[b] - z0;
        z_sum += z0, dz_sum += dz, zdz += z0 * dz, zz += z0 * z0, n += 1;
    }
    const double spread = zz - z_sum * z_sum / std::max(n, 1.0);  // sum (z0 - mean)^2
    return spread > 0 ? (zdz - z_sum * dz_sum / n) / spread : 0.0;
}

}  // namespace

const LabSample& LabMonitor::sample(const dem::DemSystem& sys) {
    LabSample x;
    x.step = sys.step_index;
    x.time = sys.time;
    const dem::Wall& bottom = sys.walls[0];
    const dem::Wall& top = sys.walls[1];
    const double gap = top.point.z - bottom.point.z;
    x.axial_strain = (geometry_.platen_gap - gap) / geometry_.platen_gap;
    // The force of the specimen on each platen, averaged (the two differ by inertia only).
    const double force = 0.5 * (top.force.z - bottom.force.z);
    if (lab_.test == LabTest::tension) {
        sample_tension(sys, x);
    } else if (lab_.test == LabTest::brazilian) {
        x.stress = 2.0 * force / (std::numbers::pi * geometry_.diameter * geometry_.thickness);  // ISRM
    } else {
        x.stress = force / geometry_.area;
        x.lateral_strain = radial_strain(sys.balls, geometry_);
        sample_gauge(sys, x);
    }
    for (const dem::Crack& c : sys.cracks) (c.mode == dem::CrackMode::tension ? x.cracks_tension : x.cracks_shear)++;
    samples_.push_back(x);
    return samples_.back();
}

// Direct tension, tension positive: the grips' pull over the section, (sum_bottom f_z - sum_top f_z) / 2A with
// f the force of the specimen on each grip ball (the two grips differ by inertia only). The strains are those
// of the free balls (not the grips), as an extensometer over the free length would read them: the axial strain
// the least-squares slope of their axial displacement against their initial height, the lateral strain their
// least-squares radial contraction about the axis (positive when the prism narrows, so nu = lateral / axial as
// in the UCS test). Both are exact for a uniform strain (a simple cubic lattice: validate_lab_tests.cpp).
void LabMonitor::sample_tension(const dem::DemSystem& sys, LabSample& x) const {
    const dem::Particles& p = sys.balls;
    const double zmid = 0.5 * (sys.walls[0].point.z + sys.walls[1].point.z);  // the grips move symmetrically
    double pull = 0;
    for (std::size_t b = 0; b < p.size(); ++b)
        if (p.is_fixed(b)) pull += p.z[b] > zmid ? -p.fz[b] : p.fz[b];
    x.stress = 0.5 * pull / geometry_.area;
    constexpr double kAll = std::numeric_limits<double>::infinity();
    x.axial_strain = axial_strain(p, -kAll, kAll);
    x.lateral_strain = -radial_strain(p, geometry_);
}

// The UCS gauge: the balls whose height at step 0 lies in the middle half of the specimen (a quarter of the height
// from each end, away from the loose layers the mould left under the platens), read as an extensometer clipped to
// the specimen's middle would: shortening and radial extension positive, as the platens' strains.
void LabMonitor::sample_gauge(const dem::DemSystem& sys, LabSample& x) const {
    const double z_low = 0.25 * lab_.height, z_high = 0.75 * lab_.height;  // the specimen box is [0, height] in z
    x.gauge_axial_strain = -axial_strain(sys.balls, z_low, z_high);
    x.gauge_lateral_strain = radial_strain(sys.balls, geometry_, z_low, z_high);
}

std::size_t LabMonitor::peak_index() const {
    std::size_t peak = 0;
    for (std::size_t k = 1; k < samples_.size(); ++k)
        if (samples_[k].stress > samples_[peak].stress) peak = k;
    return peak;
}

bool LabMonitor::finished() const {
    if (samples_.empty()) return false;
    const LabSample& last = samples_.back();
    if (last.axial_strain >= lab_.max_strain) return true;
    // After the peak: the stress has fallen below stop_fraction of it, the specimen has cracked (an
    // elastic wobble near the start does not stop the test), and the drop is not the peak sample itself.
    const std::size_t peak = peak_index();
    const double peak_stress = samples_[peak].stress;
    return peak_stress > 0 && peak + 2 < samples_.size() && last.cracks_tension + last.cracks_shear > 0 &&
           last.stress < lab_.stop_fraction * peak_stress;
}

EndZoneCracks end_zone_cracks(const std::vector<dem::Crack>& cracks, long long peak_step, double z_bottom, double z_top) {
    EndZoneCracks e;
    const double band = (z_top - z_bottom) / 8;
    for (const dem::Crack& c : cracks) {
        if (c.step > peak_step) continue;
        ++e.before_peak;
        if (c.z < z_bottom + band || c.z > z_top - band) ++e.near_ends;
    }
    e.fraction = e.before_peak > 0 ? static_cast<double>(e.near_ends) / static_cast<double>(e.before_peak) : 0.0;
    return e;
}

LabResult LabMonitor::result() const {
    LabResult r;
    if (samples_.empty()) return r;
    const std::size_t peak = peak_index();
    r.peak_stress = samples_[peak].stress;
    r.peak_strain = samples_[peak].axial_strain;
    const LabSample& last = samples_.back();
    r.peak_passed = last.stress < lab_.stop_fraction * r.peak_stress;
    r.peak_step = samples_[peak].step;
    if (lab_.test == LabTest::brazilian || r.peak_stress <= 0) return r;
    // E secant at 50 % of the peak (PHYSICS.md 10e): UCS from the gauge, the platens' beside it.
    const bool ucs = lab_.test == LabTest::ucs;
    const Secant s = secant_at(0.5 * r.peak_stress, ucs);
    r.young_modulus = s.young_modulus;
    r.poisson_ratio = s.poisson_ratio;
    if (ucs) {
        const Secant platens = secant_at(0.5 * r.peak_stress);
        r.young_modulus_platens = platens.young_modulus;
        r.poisson_ratio_platens = platens.poisson_ratio;
    }
    return r;
}

LabMonitor::Secant LabMonitor::secant_at(double stress, bool gauge) const {
    Secant s;
    if (samples_.empty()) return s;
    const std::size_t peak = peak_index();
    // Secant modulus from the first sample to the point where the rising curve first reaches `stress`
    // (linear interpolation between the samples around it); nu over the same interval.
    const LabSample& s0 = samples_.front();
    for (std::size_t k = 1; k <= peak; ++k) {
        if (samples_[k].stress < stress) continue;
        const LabSample& a = samples_[k - 1];
        const LabSample& b = samples_[k];
        const double t = b.stress > a.stress ? (stress - a.stress) / (b.stress - a.stress) : 1.0;
        auto axial = [gauge](const LabSample& q) { return gauge ? q.gauge_axial_strain : q.axial_strain; };
        auto lateral = [gauge](const LabSample& q) { return gauge ? q.gauge_lateral_strain : q.lateral_strain; };
        const double eps = axial(a) + t * (axial(b) - axial(a)) - axial(s0);
        const double lat = lateral(a) + t * (lateral(b) - lateral(a)) - lateral(s0);
        if (eps > 0) {
            s.young_modulus = (stress - s0.stress) / eps;
            s.poisson_ratio = lat / eps;
        }
        break;
    }
    return s;
}

std::string LabMonitor::csv_header() {
    return "step,time,axial_strain,lateral_strain,stress,cracks_tension,cracks_shear,cracks,gauge_axial_strain,"
           "gauge_lateral_strain\n";
}

std::string LabMonitor::csv_row(const LabSample& s) {
    return fmt::format("{},{:.12g},{:.12g},{:.12g},{:.12g},{},{},{},{:.12g},{:.12g}\n", s.step, s.time, s.axial_strain,
                       s.lateral_strain, s.stress, s.cracks_tension, s.cracks_shear, s.cracks_tension + s.cracks_shear,
                       s.gauge_axial_strain, s.gauge_lateral_strain);
}

std::vector<LabSample> LabMonitor::read_csv(const std::string& path, long long last_step) {
    std::vector<LabSample> rows;
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
        if (in.eof()) break;  // a torn last line
        LabSample s;
        char comma;
        long long total;
        std::istringstream f(line);
        f >> s.step >> comma >> s.time >> comma >> s.axial_strain >> comma >> s.lateral_strain >> comma >> s.stress >>
            comma >> s.cracks_tension >> comma >> s.cracks_shear >> comma >> total;
        if (!f || s.step > last_step) break;
        f >> comma >> s.gauge_axial_strain >> comma >> s.gauge_lateral_strain;  // absent before 2026-12-21: stay 0
        rows.push_back(s);
    }
    return rows;
}

LabResult run_lab_test(const Case& c, const dem::DemSystem& packed, LabMonitor* monitor_out) {
    LabGeometry g;
    std::size_t bonds = 0;
    dem::DemSystem s = build_lab_specimen(c, packed, g, bonds);
    LabMonitor monitor(c.lab, g);
    monitor.sample(s);
    const long long limit = lab_step_limit(c.lab, g, s.dt);
    const long long last = c.run.steps > 0 ? std::min(c.run.steps, limit) : limit;
    const long long every = std::max<long long>(1, c.output.series_every);
    while (s.step_index < last) {
        s.step();
        if (s.step_index % every == 0 || s.step_index == last) {
            monitor.sample(s);
            if (monitor.finished()) break;
        }
    }
    if (monitor_out) *monitor_out = monitor;
    return monitor.result();
}

long long lab_step_limit(const LabSection& lab, const LabGeometry& g, double dt) {
    return static_cast<long long>(std::ceil(lab.max_strain * g.platen_gap / (2.0 * lab.platen_velocity * dt))) + 1;
}

Case specimen_case(const Case& c, int k) {
    Case one = c;
    one.run.seed = c.run.seed + static_cast<uint64_t>(k);
    return one;
}

LabResult mean_lab_result(const Case& c, int count) {
    LabResult mean;
    for (int k = 0; k < count; ++k) {
        const Case one = specimen_case(c, k);
        PackingReport r;
        const LabResult x = run_lab_test(one, pack_lab_box(one, r));
        mean.young_modulus += x.young_modulus / count;
        mean.poisson_ratio += x.poisson_ratio / count;
        mean.peak_stress += x.peak_stress / count;
        mean.peak_strain += x.peak_strain / count;
    }
    return mean;
}

}  // namespace topple::scenario
