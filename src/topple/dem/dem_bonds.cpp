// The parallel-bond and smooth-joint rows of a force evaluation, and bond installation (PHYSICS.md 3-4).
// The rows are evaluated inside the ball chunks of ball_contact_forces (dem_system.cpp), after the
// chunk's linear rows: the i sides are added to first_side in row order, the j sides go to each table's
// gather slots, so the sums are the same for any thread count.
#include <algorithm>
#include <cmath>
#include <string>

#include "topple/core/error.h"
#include "topple/core/rng.h"
#include "topple/dem/dem_system.h"

namespace topple::dem {
namespace {

/// The pair geometry every bonded row needs: unit normal from A to B, the lever arms from each centre
/// to the contact point (the middle of the overlap or gap, as for the linear contact), and the velocity
/// of B relative to A at the contact point (PHYSICS.md 2.1).
struct PairKinematics {
    double nx, ny, nz, la, lb, vx, vy, vz;
};

inline PairKinematics pair_kinematics(const BallKinematics& A, const BallKinematics& B) {
    const double ex = B.x - A.x, ey = B.y - A.y, ez = B.z - A.z;
    const double d = std::sqrt(ex * ex + ey * ey + ez * ez);
    PairKinematics k;
    k.nx = ex / d, k.ny = ey / d, k.nz = ez / d;
    const double overlap = A.r + B.r - d;
    k.la = A.r - 0.5 * overlap, k.lb = B.r - 0.5 * overlap;
    const double qx = k.la * A.wx + k.lb * B.wx, qy = k.la * A.wy + k.lb * B.wy, qz = k.la * A.wz + k.lb * B.wz;
    k.vx = B.vx - A.vx - (qy * k.nz - qz * k.ny);
    k.vy = B.vy - A.vy - (qz * k.nx - qx * k.nz);
    k.vz = B.vz - A.vz - (qx * k.ny - qy * k.nx);
    return k;
}

/// Applies a force F on B at the contact point (and -F on A), plus a pure moment M on B (-M on A):
/// the j side into its slot, the i side added to A's sum. Lever-arm moments as in the linear pass:
/// M_A = l_A c, M_B = l_B c with c = -(n x F).
inline void apply_pair_load(const PairKinematics& k, double fx, double fy, double fz, double mx, double my,
                            double mz, SideForce& second, SideForce& first) {
    const double cx = k.nz * fy - k.ny * fz, cy = k.nx * fz - k.nz * fx, cz = k.ny * fx - k.nx * fy;
    second = {fx, fy, fz, mx + k.lb * cx, my + k.lb * cy, mz + k.lb * cz};
    first.fx -= fx, first.fy -= fy, first.fz -= fz;
    first.mx += k.la * cx - mx, first.my += k.la * cy - my, first.mz += k.la * cz - mz;
}

inline Crack make_crack(const DemSystem& s, uint32_t a, uint32_t b, const PairKinematics& k, double nx, double ny,
                        double nz, double radius, double energy, CrackMode mode, CrackSite site) {
    const Particles& p = s.balls;
    Crack c;
    c.step = s.step_index + 1;  // the step being computed
    c.time = s.time + s.dt;
    c.gravity = norm(s.settings.gravity);
    c.x = p.x[a] + k.la * k.nx, c.y = p.y[a] + k.la * k.ny, c.z = p.z[a] + k.la * k.nz;
    c.nx = nx, c.ny = ny, c.nz = nz;
    c.radius = radius;
    c.energy = energy;
    c.id1 = p.id[a], c.id2 = p.id[b];
    c.mode = mode;
    c.site = site;
    return c;
}

}  // namespace

namespace {

// Bonds are evaluated in chunks like the linear rows (dem_system.cpp): gather the balls' kinematics into
// contiguous staging arrays, the law in a vectorized loop, then scatter in row order. The bond loads and
// strengths are the table's own columns, contiguous over the chunk's rows: the law reads and writes them
// in place (no copy through the staging). The loop does the operations of
// parallel_bond_increment / parallel_bond_stress / parallel_bond_check, in their order, so the results
// are the bits of the scalar law (tests/unit/test_dem_parallel_bond.cpp tests that law).
constexpr std::size_t kBondChunk = 128;

struct BondStaging {
    double ex[kBondChunk], ey[kBondChunk], ez[kBondChunk], ra[kBondChunk], rb[kBondChunk];
    double dvx[kBondChunk], dvy[kBondChunk], dvz[kBondChunk];
    double wax[kBondChunk], way[kBondChunk], waz[kBondChunk], wbx[kBondChunk], wby[kBondChunk], wbz[kBondChunk];
    // out: the load on B (force, moment about B's centre) and the moment on A
    double fx[kBondChunk], fy[kBondChunk], fz[kBondChunk], mx[kBondChunk], my[kBondChunk], mz[kBondChunk];
    double max_[kBondChunk], may[kBondChunk], maz[kBondChunk];
    int broke[kBondChunk];  // 0 intact, 1 tension, 2 shear
};

/// The law on rows begin .. begin + count of table t, with their kinematics staged in st.
[[gnu::noinline]] void evaluate_staged_bonds(BondStaging& st, BondTable& t, std::size_t begin, std::size_t count,
                           const ParallelBondModel& model, double tan_friction, double step_dt) {
    const double rmul = model.radius_multiplier, emod = model.emod, kratio = model.kratio;
    // restrict: the table's columns and the staging arrays do not overlap
    double* __restrict fn = t.fn.data() + begin;
    double* __restrict fsx = t.fsx.data() + begin;
    double* __restrict fsy = t.fsy.data() + begin;
    double* __restrict fsz = t.fsz.data() + begin;
    double* __restrict mtx = t.mtx.data() + begin;
    double* __restrict mty = t.mty.data() + begin;
    double* __restrict mtz = t.mtz.data() + begin;
    double* __restrict mbx = t.mbx.data() + begin;
    double* __restrict mby = t.mby.data() + begin;
    double* __restrict mbz = t.mbz.data() + begin;
    const double* __restrict ten_ = t.tensile_strength.data() + begin;
    const double* __restrict coh_ = t.cohesion.data() + begin;
#pragma GCC ivdep
    for (std::size_t q = 0; q < count; ++q) {
        // pair_kinematics
        const double ex = st.ex[q], ey = st.ey[q], ez = st.ez[q], ra = st.ra[q], rb = st.rb[q];
        const double d = std::sqrt(ex * ex + ey * ey + ez * ez);
        const double nx = ex / d, ny = ey / d, nz = ez / d;
        const double overlap = ra + rb - d;
        const double la = ra - 0.5 * overlap, lb = rb - 0.5 * overlap;
        const double qx = la * st.wax[q] + lb * st.wbx[q], qy = la * st.way[q] + lb * st.wby[q],
                     qz = la * st.waz[q] + lb * st.wbz[q];
        const double vx = st.dvx[q] - (qy * nz - qz * ny);
        const double vy = st.dvy[q] - (qz * nx - qx * nz);
        const double vz = st.dvz[q] - (qx * ny - qy * nx);
        // bond_geometry, parallel_bond_stiffness (fmin of two finite radii = the smaller)
        const double r = rmul * (rb < ra ? rb : ra);
        const double r2sq = r * r;
        BondGeometry g{r, std::numbers::pi * r2sq, std::numbers::pi * r2sq * r2sq / 4.0,
                       std::numbers::pi * r2sq * r2sq / 2.0};
        const double kn = emod / (ra + rb);
        const double ks = kn / kratio;
        BondState s{fn[q], fsx[q], fsy[q], fsz[q], mtx[q], mty[q], mtz[q], mbx[q], mby[q], mbz[q]};
        // rigid spin of the pair about n (PHYSICS.md 2.1, 3.3), as the linear law
        const double spin = pair_spin(st.wax[q], st.way[q], st.waz[q], st.wbx[q], st.wby[q], st.wbz[q], nx, ny, nz,
                                      step_dt);
        parallel_bond_increment(s, g, kn, ks, nx, ny, nz, vx, vy, vz, st.wbx[q] - st.wax[q], st.wby[q] - st.way[q],
                                st.wbz[q] - st.waz[q], step_dt, spin);
        const BondStress stress = parallel_bond_stress(s, model, g);
        // parallel_bond_check, branch-free
        const double ten = ten_[q];
        const bool tension = stress.sigma >= ten;
        const double tau_c = coh_[q] - (stress.sigma_n < ten ? stress.sigma_n : ten) * tan_friction;
        const bool shear = stress.tau >= tau_c;
        st.broke[q] = tension ? 1 : (shear ? 2 : 0);
        fn[q] = s.fn, fsx[q] = s.fsx, fsy[q] = s.fsy, fsz[q] = s.fsz;
        mtx[q] = s.mtx, mty[q] = s.mty, mtz[q] = s.mtz;
        mbx[q] = s.mbx, mby[q] = s.mby, mbz[q] = s.mbz;
        // parallel_bond_load and apply_pair_load
        const BondLoad load = parallel_bond_load(s, nx, ny, nz);
        const double cx = nz * load.fy - ny * load.fz, cy = nx * load.fz - nz * load.fx,
                     cz = ny * load.fx - nx * load.fy;
        st.fx[q] = load.fx, st.fy[q] = load.fy, st.fz[q] = load.fz;
        st.mx[q] = load.mx + lb * cx, st.my[q] = load.my + lb * cy, st.mz[q] = load.mz + lb * cz;
        st.max_[q] = la * cx - load.mx, st.may[q] = la * cy - load.my, st.maz[q] = la * cz - load.mz;
    }
}

}  // namespace

void DemSystem::bond_forces(std::size_t b0, std::size_t b1, double tan_friction, Dissipation& sum,
                            std::vector<Crack>& out) {
    BondTable& t = bonds;
    const BallKinematics* kin = kinematics_.data();
    SideForce* first = first_side.data();
    const double step_dt = evaluating_kick_ ? dt : 0.0;
    const ParallelBondModel& model = settings.bond;
    BondStaging st;
    for (std::size_t begin = t.first[b0]; begin < t.first[b1]; begin += kBondChunk) {
        const std::size_t end = std::min<std::size_t>(t.first[b1], begin + kBondChunk), count = end - begin;
        // 1. Gather.
        for (std::size_t q = 0; q < count; ++q) {
            const std::size_t k = begin + q;
            if (q + kPrefetchRows < count) prefetch_kinematics(kin + t.j[k + kPrefetchRows]);
            const BallKinematics& A = kin[t.i[k]];
            const BallKinematics& B = kin[t.j[k]];
            st.ex[q] = B.x - A.x, st.ey[q] = B.y - A.y, st.ez[q] = B.z - A.z, st.ra[q] = A.r, st.rb[q] = B.r;
            st.dvx[q] = B.vx - A.vx, st.dvy[q] = B.vy - A.vy, st.dvz[q] = B.vz - A.vz;
            st.wax[q] = A.wx, st.way[q] = A.wy, st.waz[q] = A.wz, st.wbx[q] = B.wx, st.wby[q] = B.wy, st.wbz[q] = B.wz;
        }
        // 2. The law (the loads updated in the table).
        evaluate_staged_bonds(st, t, begin, count, model, tan_friction, step_dt);
        // 3. Scatter in row order: j side to its slot, i side to ball i's sum; breakages recorded.
        for (std::size_t q = 0; q < count; ++q) {
            const std::size_t k = begin + q;
            const uint32_t a = t.i[k], b = t.j[k];
            // The j-side slots are scattered over the table: ask for a later row's line ahead.
            if (q + kPrefetchRows < count) __builtin_prefetch(&t.second_force[t.second_slot[k + kPrefetchRows]], 1);
            SideForce& second = t.second_force[t.second_slot[k]];
            // An evaluation without a kick adds no increment: nothing can break there (a bond of zero strength
            // would otherwise "break" at installation).
            if (st.broke[q] && evaluating_kick_) {
                // The bond's loads vanish at once (PHYSICS.md 3.5); its strain energy is released.
                const BallKinematics& A = kin[a];
                const BallKinematics& B = kin[b];
                const PairKinematics pk = pair_kinematics(A, B);
                const BondGeometry g = bond_geometry(model, A.r, B.r);
                const BondStiffness ks = parallel_bond_stiffness(model, A.r, B.r);
                const double released = parallel_bond_strain_energy(t.state(k), g, ks.kn, ks.ks);
                sum.breakage += released;
                sum.bond_broke = true;
                out.push_back(make_crack(*this, a, b, pk, pk.nx, pk.ny, pk.nz, g.radius, released,
                                         st.broke[q] == 1 ? CrackMode::tension : CrackMode::shear, CrackSite::matrix));
                t.set_state(k, BondState{});
                bond_keep_[k] = 0;
                second = {};
                continue;
            }
            second = {st.fx[q], st.fy[q], st.fz[q], st.mx[q], st.my[q], st.mz[q]};
            SideForce& f = first[a];
            f.fx -= st.fx[q], f.fy -= st.fy[q], f.fz -= st.fz[q];
            f.mx += st.max_[q], f.my += st.may[q], f.mz += st.maz[q];
        }
    }
}

void DemSystem::joint_forces(std::size_t b0, std::size_t b1, const SmoothJointTangents* tangents, Dissipation& sum,
                             std::vector<Crack>& out) {
    JointTable& t = joints;
    const BallKinematics* kin = kinematics_.data();
    SideForce* first = first_side.data();
    const double step_dt = evaluating_kick_ ? dt : 0.0;
    for (uint32_t k = t.first[b0]; k < t.first[b1]; ++k) {
        const uint32_t a = t.i[k], b = t.j[k];
        const BallKinematics& A = kin[a];
        const BallKinematics& B = kin[b];
        const SmoothJointModel& law = settings.joints[t.set[k]].law;
        const SmoothJointTangents& tan = tangents[t.set[k]];
        if (t.active[k] && !t.state[k].bonded) {
            // An unbonded joint contact ends (PHYSICS.md 4.3) when the balls have slid past each other along
            // the joint (their discs projected on the plane no longer overlap: tangential offset > R1 + R2;
            // Yade ends it after a slide of the same order), or when it is open and the balls have come
            // apart. Its force goes now, the strain energy it still held is booked with the slip; it starts
            // afresh if the balls touch again.
            const double ex = B.x - A.x, ey = B.y - A.y, ez = B.z - A.z;
            const double d2 = ex * ex + ey * ey + ez * ez;
            const double en = ex * t.njx[k] + ey * t.njy[k] + ez * t.njz[k];
            const double rsum = A.r + B.r;
            const SmoothJointState& js = t.state[k];
            const bool open = js.fn == 0 && js.fsx == 0 && js.fsy == 0 && js.fsz == 0;
            if (d2 - en * en > rsum * rsum || (open && d2 > t.reach2[k])) {
                sum.slip += joint_strain_energy(js, t.area[k], law);
                t.state[k] = {};
                t.active[k] = 0;
            }
        }
        if (!t.active[k]) {
            // A joint contact that forms during the run starts unbonded, with no force, when the balls
            // first touch (PHYSICS.md 4.4): its equilibrium gap is zero.
            const double ex = B.x - A.x, ey = B.y - A.y, ez = B.z - A.z;
            const double rsum = A.r + B.r;
            if (ex * ex + ey * ey + ez * ez >= rsum * rsum) {
                t.second_force[t.second_slot[k]] = {};
                continue;
            }
            SmoothJointState fresh = smooth_joint_state(law);
            fresh.bonded = false;
            t.state[k] = fresh;
            // i's side to j's side by the balls' slabs, not by where their centres are now (PHYSICS.md 4.3-4.4).
            const std::size_t set = t.set[k];
            const Vec3 nj =
                orient_joint_normal(joint_normal(settings.joints[set].planes), balls.slab(set, a), balls.slab(set, b));
            t.njx[k] = nj.x, t.njy[k] = nj.y, t.njz[k] = nj.z;
            t.area[k] = smooth_joint_area(law, A.r, B.r);
            t.reach2[k] = rsum * rsum;
            t.active[k] = 1;
        }
        const PairKinematics pk = pair_kinematics(A, B);
        SmoothJointState& st = t.state[k];
        const SmoothJointState before = st;
        double slip = 0, dilation = 0;
        const JointBreak broke = smooth_joint_update(st, law, tan, t.area[k], t.njx[k], t.njy[k], t.njz[k], pk.vx,
                                                     pk.vy, pk.vz, step_dt, &slip, &dilation);
        sum.dilation += dilation;
        if (broke == JointBreak::none) sum.slip += slip;
        if (broke != JointBreak::none) {
            // Released: the strain energy the bonded joint would hold after this step less what the unbonded
            // joint keeps (PHYSICS.md 5). The drop of a shear break from the cohesive force to the friction
            // limit is the breakage's, not the slip's: this step books no slip.
            const Vec3 nj{t.njx[k], t.njy[k], t.njz[k]};
            const Vec3 du{pk.vx * step_dt, pk.vy * step_dt, pk.vz * step_dt};
            const double dun = dot(du, nj);
            const Vec3 dus = du - dun * nj;
            SmoothJointState trial = before;
            trial.fn -= law.kn * t.area[k] * dun;
            trial.fsx -= law.ks * t.area[k] * dus.x, trial.fsy -= law.ks * t.area[k] * dus.y;
            trial.fsz -= law.ks * t.area[k] * dus.z;
            const double released =
                std::fmax(0.0, joint_strain_energy(trial, t.area[k], law) - joint_strain_energy(st, t.area[k], law));
            sum.breakage += released;
            out.push_back(make_crack(*this, a, b, pk, nj.x, nj.y, nj.z, std::sqrt(t.area[k] / std::numbers::pi),
                                     released, broke == JointBreak::tension ? CrackMode::tension : CrackMode::shear,
                                     CrackSite::joint));
        }
        const Vec3 f = smooth_joint_force(st, {t.njx[k], t.njy[k], t.njz[k]});
        apply_pair_load(pk, f.x, f.y, f.z, 0.0, 0.0, 0.0, t.second_force[t.second_slot[k]], first[a]);
    }
}

void DemSystem::assign_joint_slabs() {
    // The slab of each set that holds each centre now (PHYSICS.md 4.4), kept for the rest of the run.
    Particles& p = balls;
    const std::size_t n = p.size(), sets = settings.joints.size();
    p.joint_slab.resize(sets * n);
    for (std::size_t s = 0; s < sets; ++s)
        for (std::size_t b = 0; b < n; ++b)
            p.joint_slab[s * n + b] = joint_plane_index(settings.joints[s].planes, p.position(b));
}

int DemSystem::joint_set_between(uint32_t a, uint32_t b) const {
    for (std::size_t s = 0; s < settings.joints.size(); ++s)
        if (balls.slab(s, a) != balls.slab(s, b)) return static_cast<int>(s);
    return -1;
}

void DemSystem::merge_with_joints(const SoaVector<uint32_t>& pi, const SoaVector<uint32_t>& pj) {
    // A pair keeps the table it is in; a pair new to both goes to the joint table when its balls lie in
    // different slabs of a set (the first such set, in the case's order), else to the linear table. The slabs
    // are the balls' own (assigned at installation), so the classification follows the rock as it moves.
    // Joint sets that are in the settings from initialize() on get their slabs at this first rebuild.
    if (balls.joint_slab.empty()) assign_joint_slabs();
    if (balls.joint_slab.size() != settings.joints.size() * balls.size())
        throw RunError(step_index, -1,
                       "the balls have joint slab indices for " +
                           std::to_string(balls.size() ? balls.joint_slab.size() / balls.size() : 0) +
                           " joint sets, the settings have " + std::to_string(settings.joints.size()));
    SoaVector<uint32_t> ci, cj, ji, jj;
    SoaVector<uint16_t> jset;
    ci.reserve(pi.size()), cj.reserve(pi.size());
    const ContactTable& c = contacts;
    const JointTable& t = joints;
    std::size_t oc = 0, oj = 0;
    auto less = [](uint32_t a1, uint32_t b1, uint32_t a2, uint32_t b2) { return a1 < a2 || (a1 == a2 && b1 < b2); };
    for (std::size_t k = 0; k < pi.size(); ++k) {
        const uint32_t a = pi[k], b = pj[k];
        while (oc < c.size() && less(c.i[oc], c.j[oc], a, b)) ++oc;
        while (oj < t.size() && less(t.i[oj], t.j[oj], a, b)) ++oj;
        const bool in_contacts = oc < c.size() && c.i[oc] == a && c.j[oc] == b;
        const bool in_joints = oj < t.size() && t.i[oj] == a && t.j[oj] == b;
        int set = -1;
        if (in_joints)
            set = t.set[oj];
        else if (!in_contacts)
            set = joint_set_between(a, b);
        if (set < 0) {
            ci.push_back(a), cj.push_back(b);
        } else {
            ji.push_back(a), jj.push_back(b), jset.push_back(static_cast<uint16_t>(set));
        }
    }
    merge_pairs(contacts, std::move(ci), std::move(cj), balls.size());
    merge_joint_pairs(joints, ji, jj, jset, balls.size());
}

std::size_t DemSystem::install_bonds(const BondInstallation& spec) {
    // Search pairs out to the largest installation gap, which may exceed the Verlet skin.
    const double search_skin = std::max(settings.skin, spec.gap_ratio * max_radius_);
    NeighborGrid search;
    search.configure(max_radius_, search_skin, balls.size());
    SoaVector<uint32_t> pi, pj;
    search.find_pairs(balls, search_skin, pi, pj);
    // The joints are installed now: each ball's slab of each set is fixed from its present centre.
    assign_joint_slabs();
    const Particles& p = balls;
    BondTable next;
    JointTable joint_rows;
    for (std::size_t k = 0; k < pi.size(); ++k) {
        const uint32_t a = pi[k], b = pj[k];
        const double gap = norm(p.position(b) - p.position(a)) - p.radius[a] - p.radius[b];
        if (gap >= spec.gap_ratio * std::fmin(p.radius[a], p.radius[b])) continue;
        const int set = joint_set_between(a, b);
        if (set >= 0) {
            // A joint contact within the gap starts now, bonded as its set says, with zero force at the
            // present gap (its equilibrium gap, PHYSICS.md 4.3). No parallel bond crosses a joint.
            const JointSetModel& js = settings.joints[static_cast<std::size_t>(set)];
            const Vec3 nj = orient_joint_normal(joint_normal(js.planes), p.slab(static_cast<std::size_t>(set), a),
                                                p.slab(static_cast<std::size_t>(set), b));
            joint_rows.i.push_back(a), joint_rows.j.push_back(b);
            joint_rows.set.push_back(static_cast<uint16_t>(set));
            joint_rows.active.push_back(1);
            joint_rows.state.push_back(smooth_joint_state(js.law));
            joint_rows.njx.push_back(nj.x), joint_rows.njy.push_back(nj.y), joint_rows.njz.push_back(nj.z);
            joint_rows.area.push_back(smooth_joint_area(js.law, p.radius[a], p.radius[b]));
            const double rsum = p.radius[a] + p.radius[b];
            joint_rows.reach2.push_back(std::max(rsum * rsum, dot(p.position(b) - p.position(a), p.position(b) - p.position(a))));
            continue;
        }
        if (!spec.parallel_bonds) continue;
        next.i.push_back(a), next.j.push_back(b);
        // Strengths: normal draws keyed by the ball ids, truncated at zero by redrawing (at most 64 tries).
        const uint64_t lo = static_cast<uint64_t>(std::min(p.id[a], p.id[b]));
        const uint64_t hi = static_cast<uint64_t>(std::max(p.id[a], p.id[b]));
        const uint64_t stream = mix64(lo) ^ hi;
        auto draw = [&](double mean, double sd, uint64_t which) {
            if (sd <= 0) return mean;
            for (uint64_t attempt = 0; attempt < 64; ++attempt) {
                const double v = mean + sd * normal01(spec.seed ^ which, stream, attempt);
                if (v > 0) return v;
            }
            return mean;
        };
        next.tensile_strength.push_back(draw(spec.tensile_strength, spec.tensile_strength_sd, 0x7465ULL));
        next.cohesion.push_back(draw(spec.cohesion, spec.cohesion_sd, 0x636fULL));
    }
    next.resize(next.i.size());  // loads zero; the strengths are already in place
    next.build_gather_index(balls.size());
    bonds = std::move(next);
    joint_rows.second_force.assign(joint_rows.size(), SideForce{});
    joint_rows.build_gather_index(balls.size());
    joints = std::move(joint_rows);
    // Linear rows across a joint leave the linear table (the others keep their history); the rebuild then
    // puts every pair across a joint that is not yet a joint row in the joint table, inactive.
    if (!settings.joints.empty()) {
        SoaVector<uint32_t> ki, kj;
        for (std::size_t k = 0; k < contacts.size(); ++k)
            if (joint_set_between(contacts.i[k], contacts.j[k]) < 0)
                ki.push_back(contacts.i[k]), kj.push_back(contacts.j[k]);
        merge_pairs(contacts, std::move(ki), std::move(kj), balls.size());
    }
    rebuild_neighbors();
    if (settings.timestep_auto) dt = estimate_timestep();
    compute_forces(false);
    if (step_index == 0) {
        // Bonding before step 0 is part of the set-up: the ledger starts from the bonded state (the linear
        // rows that became joint rows took their strain energy with them).
        restart_energy_ledger();
    }
    return bonds.size();
}

std::size_t DemSystem::active_joints() const {
    std::size_t n = 0;
    for (std::size_t k = 0; k < joints.size(); ++k) n += joints.active[k] && joints.state[k].fn > 0 ? 1 : 0;
    return n;
}

}  // namespace topple::dem
