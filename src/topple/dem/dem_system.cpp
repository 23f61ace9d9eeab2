#include "topple/dem/dem_system.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "topple/core/error.h"
#include "topple/core/parallel.h"

namespace topple::dem {
namespace {

/// sign(v) in {-1, 0, 1}, without a branch (a velocity's sign is unpredictable).
inline double sign(double v) { return static_cast<double>((v > 0) - (v < 0)); }

/// Ball b's kinematics as the force loops read them (BallKinematics): step()'s first pass and pack_kinematics().
inline BallKinematics packed_kinematics(const Particles& p, std::size_t b) {
    return {p.x[b], p.y[b], p.z[b], p.radius[b], p.vx[b], p.vy[b], p.vz[b], p.mass[b], p.wx[b], p.wy[b], p.wz[b], 0.0};
}

/// Adds the seconds since the last call to `into` (a named phase timer, as waLBerla's timing pools).
class PhaseClock {
public:
    void lap(double& into) {
        const auto now = std::chrono::steady_clock::now();
        into += std::chrono::duration<double>(now - last_).count();
        last_ = now;
    }
    /// Starts the next lap now, without booking the time since the last one (already booked elsewhere).
    void restart() { last_ = std::chrono::steady_clock::now(); }

private:
    std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

/// One half kick of one velocity component with the drag semi-implicit (ExternalLoads, PHYSICS.md 9):
/// v <- (v + h (f + beta u)/m) / (1 + h beta/m). Returns the drag's work over the half kick,
/// h beta (u - v') (v + v')/2: the kinetic energy it gave, exactly. A fixed ball (1/m = 0) keeps its v.
inline double kick_with_drag(double& v, double f, double beta, double u, double h, double inv_mass) {
    if (inv_mass == 0) return 0.0;
    const double v_old = v;
    v = (v_old + h * (f + beta * u) * inv_mass) / (1.0 + h * beta * inv_mass);
    return h * beta * (u - v) * 0.5 * (v_old + v);
}

}  // namespace

void DemSystem::initialize(bool restored) {
    max_radius_ = radius_bound;
    for (double r : balls.radius) max_radius_ = std::max(max_radius_, r);
    grid_.configure(max_radius_, settings.skin, balls.size());
    // The rolling-moment columns exist only where a law has rolling resistance (a checkpoint restores
    // them with the same settings).
    contacts.rolling = settings.contact.rolling_friction > 0;
    wall_contacts.rolling = false;
    for (const Wall& w : walls) wall_contacts.rolling = wall_contacts.rolling || w.contact.rolling_friction > 0;
    if (!restored) {
        sort_spatially();
        rebuild_neighbors();
        dt = settings.timestep_auto ? estimate_timestep() : settings.timestep;
        compute_forces(false);
        const EnergyReport e = energy();
        energy_ledger = {};
        energy_ledger.initial = e.kinetic_translation + e.kinetic_rotation + e.strain;
    } else {
        // The tables and reference positions come from the checkpoint; only the derived indices are
        // rebuilt, so the next step is bitwise the one the uninterrupted run would take.
        contacts.build_gather_index(balls.size());
        wall_contacts.build_gather_index(balls.size());
        bonds.build_gather_index(balls.size());
        joints.build_gather_index(balls.size());
    }
}

void DemSystem::sort_spatially() {
    // Morton (Z-order) code of each ball's cell (edge 2 R_max): balls that touch get nearby indices, so
    // the contact loop finds both balls of a row in the L1/L2 cache. Stable: ties keep their order.
    const std::size_t n = balls.size();
    if (n == 0 || !contacts.i.empty()) return;  // never reorder under an existing contact table
    const double cell = 2.0 * max_radius_ + settings.skin;
    auto spread = [](uint64_t v) {  // 21 bits -> every third bit of 63
        v &= 0x1fffff;
        v = (v | v << 32) & 0x1f00000000ffffULL;
        v = (v | v << 16) & 0x1f0000ff0000ffULL;
        v = (v | v << 8) & 0x100f00f00f00f00fULL;
        v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
        v = (v | v << 2) & 0x1249249249249249ULL;
        return v;
    };
    std::vector<uint64_t> key(n);
    for (std::size_t b = 0; b < n; ++b) {
        auto c = [&](double v, double lo) {
            return static_cast<uint64_t>(std::clamp((v - lo) / cell, 0.0, 2097151.0));
        };
        key[b] = spread(c(balls.x[b], settings.domain_min.x)) | spread(c(balls.y[b], settings.domain_min.y)) << 1 |
                 spread(c(balls.z[b], settings.domain_min.z)) << 2;
    }
    std::vector<uint32_t> order(n);
    for (std::size_t b = 0; b < n; ++b) order[b] = static_cast<uint32_t>(b);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] < key[b]; });
    balls.permute(order);
    if (external.active())
        for (SoaVector<double>* column : external.columns()) {
            SoaVector<double> sorted(n);
            for (std::size_t k = 0; k < n; ++k) sorted[k] = (*column)[order[k]];
            *column = std::move(sorted);
        }
}

void DemSystem::rebuild_neighbors() {
    SoaVector<uint32_t> pi, pj;
    grid_.find_pairs(balls, settings.skin, pi, pj);
    if (settings.joints.empty() && joints.size() == 0)
        merge_pairs(contacts, std::move(pi), std::move(pj), balls.size());
    else
        merge_with_joints(pi, pj);
    SoaVector<uint32_t> wb, ww;
    for (std::size_t b = 0; b < balls.size(); ++b) {
        for (std::size_t w = 0; w < walls.size(); ++w) {
            const Wall& wall = walls[w];
            if (wall_distance(wall, balls.position(b)) < balls.radius[b] + settings.skin) {
                wb.push_back(static_cast<uint32_t>(b));
                ww.push_back(static_cast<uint32_t>(w));
            }
        }
    }
    merge_wall_pairs(wall_contacts, std::move(wb), std::move(ww), balls.size());
    ref_x = balls.x, ref_y = balls.y, ref_z = balls.z;
    wall_travel.assign(walls.size(), 0.0);
    ++rebuilds;
}

bool DemSystem::needs_rebuild(double max_displacement2) const {
    const double half_skin = 0.5 * settings.skin;
    for (double t : wall_travel)
        if (t > half_skin) return true;
    return max_displacement2 > half_skin * half_skin;
}

void DemSystem::step() {
    PhaseClock clock;
    PhaseTimes& t = phase_times;
    // 1. First half kick and drift (velocity Verlet, PHYSICS.md 1.2), with the forces of the last
    //    evaluation (local damping included). Gravity work is m g . dx, exact for the drift. The same pass
    //    over the balls packs their kinematics for the force loops, takes the largest displacement since
    //    the last rebuild and tests the domain: one read of the ball arrays instead of four.
    const std::size_t n = balls.size();
    const double h = 0.5 * dt;
    const Vec3 g = settings.gravity;
    Particles& p = balls;
    const ExternalLoads& ext = external;
    const bool fluid = ext.active();
    kinematics_.resize(n);
    BallKinematics* kin = kinematics_.data();
    const Vec3 lo = settings.domain_min, hi = settings.domain_max;
    struct Work {
        double body = 0, fluid = 0;
        double max_displacement2 = 0;  // a maximum and a flag: exact in any order
        bool outside = false;
        Work& operator+=(const Work& o) {
            body += o.body, fluid += o.fluid;
            max_displacement2 = std::max(max_displacement2, o.max_displacement2);
            outside = outside || o.outside;
            return *this;
        }
    };
    const Work work = deterministic_sum<Work>(n, [&](std::size_t b) {
        Work w;
        const double im = p.inv_mass[b];
        if (fluid) {
            w.fluid += kick_with_drag(p.vx[b], p.fx[b], ext.beta[b], ext.ux[b], h, im);
            w.fluid += kick_with_drag(p.vy[b], p.fy[b], ext.beta[b], ext.uy[b], h, im);
            w.fluid += kick_with_drag(p.vz[b], p.fz[b], ext.beta[b], ext.uz[b], h, im);
        } else {
            p.vx[b] += h * p.fx[b] * im;
            p.vy[b] += h * p.fy[b] * im;
            p.vz[b] += h * p.fz[b] * im;
        }
        p.wx[b] += h * p.tx[b] * p.inv_inertia[b];
        p.wy[b] += h * p.ty[b] * p.inv_inertia[b];
        p.wz[b] += h * p.tz[b] * p.inv_inertia[b];
        const double dx = dt * p.vx[b], dy = dt * p.vy[b], dz = dt * p.vz[b];
        p.x[b] += dx, p.y[b] += dy, p.z[b] += dz;
        kin[b] = packed_kinematics(p, b);
        const double ux = p.x[b] - ref_x[b], uy = p.y[b] - ref_y[b], uz = p.z[b] - ref_z[b];
        w.max_displacement2 = ux * ux + uy * uy + uz * uz;
        w.outside = !(p.x[b] >= lo.x && p.x[b] <= hi.x && p.y[b] >= lo.y && p.y[b] <= hi.y && p.z[b] >= lo.z &&
                      p.z[b] <= hi.z);
        if (im > 0) {
            w.body = p.mass[b] * (g.x * dx + g.y * dy + g.z * dz);
            // The explicit fluid force is constant over the step, like gravity: its work is F . dx.
            if (fluid) w.fluid += ext.fx[b] * dx + ext.fy[b] * dy + ext.fz[b] * dz;
        }
        return w;
    });
    const double body_work = work.body;
    energy_ledger.fluid_work += work.fluid;
    energy_ledger.body_work += body_work;
    clock.lap(t.kick_drift);

    // 2. Walls move with their prescribed velocity.
    for (std::size_t w = 0; w < walls.size(); ++w) {
        walls[w].point += dt * walls[w].velocity;
        wall_travel[w] += dt * norm(walls[w].velocity);
    }

    // 3. Verlet lists: rebuilt when a ball moved more than half the skin since the last rebuild.
    bool rebuilt = false;
    if (needs_rebuild(work.max_displacement2)) {
        rebuild_neighbors();
        rebuilt = true;
    }
    clock.lap(t.rebuild);

    // 4. Forces at the new positions, then the second half kick. (A rebuild does not reorder the balls: the
    //    kinematics packed above stay valid.)
    outside_domain_ = work.outside;
    kinematics_packed_ = true;
    compute_forces(true);  // times its own phases
    ++step_index;
    time += dt;
    clock.restart();
    check_faults();
    clock.lap(t.checks);
    if (rebuilt && settings.timestep_auto) dt = estimate_timestep();
}

void DemSystem::pack_kinematics() {
    const Particles& p = balls;
    const std::size_t n = p.size();
    kinematics_.resize(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (std::size_t b = 0; b < n; ++b)
        kinematics_[b] = packed_kinematics(p, b);
}

void DemSystem::compute_forces(bool kick) {
    PhaseClock clock;
    // Without a kick this evaluates the forces of the present state: the incremental laws (shear springs,
    // bonds, joints) then add no increment.
    evaluating_kick_ = kick;
    if (!kinematics_packed_) pack_kinematics();  // step() packs them in its first pass
    kinematics_packed_ = false;
    clock.lap(phase_times.pack);
    const Dissipation ball = ball_contact_forces();
    clock.lap(phase_times.ball_contacts);
    const Dissipation wall = wall_contact_forces();
    clock.lap(phase_times.wall_contacts);
    if (ball.overlap_fault || wall.overlap_fault) fault_ = StepFault::overlap;
    if (kick) {
        energy_ledger.slip += ball.slip + wall.slip;
        energy_ledger.dashpot += ball.dashpot + wall.dashpot;
        energy_ledger.breakage += ball.breakage;
        energy_ledger.dilation += ball.dilation;
        energy_ledger.rolling += ball.rolling + wall.rolling;
    }
    if (ball.bond_broke) bonds.remove_rows(bond_keep_, balls.size());
    gather_and_kick(kick);
    clock.lap(phase_times.gather_kick);
}

namespace {

// Rows are evaluated in chunks of kChunk, in three passes per chunk (gather, arithmetic, scatter):
// the arithmetic then reads contiguous staging arrays that stay in the L1/L2 cache, and vectorizes
// without gather instructions. Each lane does the scalar IEEE operations, so the bits do not depend on
// the vector width, and the chunks are fixed, so they do not depend on the thread count either.
// (Measured: 64 and 128 were slower, 512 and 1024 much slower; one-line padding of the arrays: no change.)
constexpr std::size_t kChunk = 256;
constexpr std::size_t kBallChunk = 64;  // balls per unit of parallel work (their rows as i: ~kChunk)

/// The touching rows of one chunk, in structure-of-arrays.
struct ContactStaging {
    std::size_t count = 0;
    uint32_t row[kChunk];
    double ex[kChunk], ey[kChunk], ez[kChunk];        // x_B - x_A
    double ra[kChunk], rb[kChunk], mc[kChunk];      // radii, effective mass m_A m_B/(m_A + m_B)
    double dvx[kChunk], dvy[kChunk], dvz[kChunk];     // v_B - v_A
    double wax[kChunk], way[kChunk], waz[kChunk], wbx[kChunk], wby[kChunk], wbz[kChunk];
    double sx[kChunk], sy[kChunk], sz[kChunk];        // shear force history in, then out
    double fx[kChunk], fy[kChunk], fz[kChunk], cx[kChunk], cy[kChunk], cz[kChunk], la[kChunk], lb[kChunk];
    double fn[kChunk], slip[kChunk], dashpot[kChunk];
    double mrx[kChunk], mry[kChunk], mrz[kChunk], rolling[kChunk];  // rolling moment in, then out; its dissipation
    bool overlap_fault = false;                      // an overlap beyond the limit in this piece
};

/// The linear law on the staged rows of a chunk. The model's choices are template parameters, resolved
/// once per call (DESIGN.md: no model switch inside the hot loop), so the loop vectorizes.
template <bool Deform, Dashpot Mode, bool Tension, bool Rolling>
[[gnu::noinline]] void evaluate_staged_rows(ContactStaging& st, const LinearModel& model, double step_dt,
                                           double overlap_limit) {
    const std::size_t count = st.count;  // a local bound: the stores below cannot change it
    const double kn_direct = model.kn, ks_direct = model.ks, emod = model.emod, kratio = model.kratio;
    const double beta_n = model.damping_normal, beta_s = model.damping_shear, friction = model.friction;
    const double rolling_friction = model.rolling_friction;
    // restrict: the staging arrays do not overlap
    const double* __restrict ex = st.ex;
    const double* __restrict ey = st.ey;
    const double* __restrict ez = st.ez;
    const double* __restrict ra_ = st.ra;
    const double* __restrict rb_ = st.rb;
    const double* __restrict mc_ = st.mc;
    const double* __restrict dvx = st.dvx;
    const double* __restrict dvy = st.dvy;
    const double* __restrict dvz = st.dvz;
    const double* __restrict wax = st.wax;
    const double* __restrict way = st.way;
    const double* __restrict waz = st.waz;
    const double* __restrict wbx = st.wbx;
    const double* __restrict wby = st.wby;
    const double* __restrict wbz = st.wbz;
    double* __restrict sx = st.sx;
    double* __restrict sy = st.sy;
    double* __restrict sz = st.sz;
    double* __restrict fx = st.fx;
    double* __restrict fy = st.fy;
    double* __restrict fz = st.fz;
    double* __restrict cx = st.cx;
    double* __restrict cy = st.cy;
    double* __restrict cz = st.cz;
    double* __restrict la_ = st.la;
    double* __restrict lb_ = st.lb;
    double* __restrict fn = st.fn;
    double* __restrict slip = st.slip;
    double* __restrict dashpot = st.dashpot;
    double* __restrict mrx = st.mrx;
    double* __restrict mry = st.mry;
    double* __restrict mrz = st.mrz;
    double* __restrict rolling = st.rolling;
    int overlap_fault = 0;
#pragma GCC ivdep
    for (std::size_t q = 0; q < count; ++q) {
        const double d = std::sqrt(ex[q] * ex[q] + ey[q] * ey[q] + ez[q] * ez[q]);
        const double inv = 1.0 / d;
        const double nx = ex[q] * inv, ny = ey[q] * inv, nz = ez[q] * inv;
        const double ra = ra_[q], rb = rb_[q];
        const double overlap = ra + rb - d;
        overlap_fault |= overlap > overlap_limit * (ra < rb ? ra : rb) ? 1 : 0;
        // The contact point is in the middle of the overlap: R - delta/2 from each centre (PFC; LIGGGHTS).
        const double la = ra - 0.5 * overlap, lb = rb - 0.5 * overlap;
        // Velocity of B relative to A at the contact point: (v_B - v_A) - (l_A w_A + l_B w_B) x n.
        const double qx = la * wax[q] + lb * wbx[q], qy = la * way[q] + lb * wby[q], qz = la * waz[q] + lb * wbz[q];
        LinearInput in;
        in.nx = nx, in.ny = ny, in.nz = nz;
        in.overlap = overlap;
        in.vx = dvx[q] - (qy * nz - qz * ny);
        in.vy = dvy[q] - (qz * nx - qx * nz);
        in.vz = dvz[q] - (qx * ny - qy * nx);
        const Stiffness s = Deform ? deformability_stiffness(emod, kratio, ra, rb) : Stiffness{kn_direct, ks_direct};
        const double mc = mc_[q];
        in.kn = s.kn, in.ks = s.ks;
        in.cn = dashpot_coefficient<Mode>(beta_n, mc, s.kn);
        in.cs = dashpot_coefficient<Mode>(beta_s, mc, s.ks);
        in.friction = friction;
        in.dashpot_tension = Tension;
        in.dt = step_dt;
        in.spin = pair_spin(wax[q], way[q], waz[q], wbx[q], wby[q], wbz[q], nx, ny, nz, step_dt);
        const LinearOutput out = linear_force(in, sx[q], sy[q], sz[q]);
        if constexpr (Rolling) {
            // The rolling moment on B (linear.h), capped at mu_r R_eff k_n delta_n.
            const double kr = rolling_stiffness(s.ks, ra, rb);
            const double limit = rolling_friction * rolling_radius(ra, rb) * out.normal_force;
            rolling[q] = rolling_resistance(mrx[q], mry[q], mrz[q], nx, ny, nz, in.spin, wbx[q] - wax[q],
                                            wby[q] - way[q], wbz[q] - waz[q], kr, limit, step_dt);
        }
        // Moments about each centre: M_A = (l_A n) x (-F) = l_A c, M_B = (-l_B n) x F = l_B c, c = -(n x F).
        fx[q] = out.fx, fy[q] = out.fy, fz[q] = out.fz;
        cx[q] = nz * out.fy - ny * out.fz;
        cy[q] = nx * out.fz - nz * out.fx;
        cz[q] = ny * out.fx - nx * out.fy;
        la_[q] = la, lb_[q] = lb;
        fn[q] = out.normal_force;
        slip[q] = out.slip_energy;
        dashpot[q] = out.dashpot_energy;
    }
    st.overlap_fault = overlap_fault != 0;
}

template <bool Deform, Dashpot Mode, bool Tension>
void evaluate_staged_rolling(ContactStaging& st, const LinearModel& m, double dt, double limit) {
    if (m.rolling_friction > 0)
        evaluate_staged_rows<Deform, Mode, Tension, true>(st, m, dt, limit);
    else
        evaluate_staged_rows<Deform, Mode, Tension, false>(st, m, dt, limit);
}

template <bool Deform, Dashpot Mode>
void evaluate_staged_tension(ContactStaging& st, const LinearModel& m, double dt, double limit) {
    if (m.dashpot_tension)
        evaluate_staged_rolling<Deform, Mode, true>(st, m, dt, limit);
    else
        evaluate_staged_rolling<Deform, Mode, false>(st, m, dt, limit);
}

template <bool Deform>
void evaluate_staged_mode(ContactStaging& st, const LinearModel& m, double dt, double limit) {
    switch (m.dashpot) {
        case Dashpot::none: return evaluate_staged_tension<Deform, Dashpot::none>(st, m, dt, limit);
        case Dashpot::critical: return evaluate_staged_tension<Deform, Dashpot::critical>(st, m, dt, limit);
        case Dashpot::gamma: return evaluate_staged_tension<Deform, Dashpot::gamma>(st, m, dt, limit);
    }
}

void evaluate_staged(ContactStaging& st, const LinearModel& m, double dt, double limit) {
    if (m.deformability)
        evaluate_staged_mode<true>(st, m, dt, limit);
    else
        evaluate_staged_mode<false>(st, m, dt, limit);
}

}  // namespace

DemSystem::Dissipation DemSystem::ball_contact_forces() {
    const BallKinematics* kin = kinematics_.data();
    const LinearModel model = settings.contact;
    const double step_dt = evaluating_kick_ ? dt : 0.0;
    const double overlap_limit = settings.max_overlap;
    ContactTable& c = contacts;
    const std::size_t n = balls.size();
    const bool rolling = c.rolling;
    first_side.resize(n);
    SideForce* first = first_side.data();
    const bool bonded = bonds.size() > 0, jointed = joints.size() > 0;
    bond_keep_.assign(bonds.size(), 1);
    const double bond_tan_friction = std::tan(settings.bond.friction_angle);
    std::vector<SmoothJointTangents> joint_tangents(settings.joints.size());
    for (std::size_t set = 0; set < settings.joints.size(); ++set)
        joint_tangents[set] = smooth_joint_tangents(settings.joints[set].law);
    // Work is split by balls: a chunk owns kBallChunk balls and all their rows as i (contiguous, the
    // rows are sorted by i), so it alone sums their i sides. Fixed chunks: the same sums for any
    // thread count.
    const std::size_t nchunks = (n + kBallChunk - 1) / kBallChunk;
    std::vector<Dissipation> partial(nchunks);
    // Breakages of each chunk, appended to `cracks` in chunk order after the loop.
    std::vector<std::vector<Crack>> chunk_cracks(bonded || jointed ? nchunks : 0);
#pragma omp parallel if (c.size() + bonds.size() + joints.size() > kParallelMin)
    {
        ContactStaging st;  // per thread
#pragma omp for schedule(static)
        for (std::size_t chunk = 0; chunk < nchunks; ++chunk) {
            const std::size_t b0 = chunk * kBallChunk, b1 = std::min(n, b0 + kBallChunk);
            for (std::size_t b = b0; b < b1; ++b) first[b] = {};
            Dissipation sum;
            // The i side of the ball whose rows are being scattered, summed in registers and stored whole
            // after each row (a store, no reload: the rows of one ball follow each other, sorted by i). The
            // order of the sums is the rows' order, as before, so the bits are those of a per-row
            // read-modify-write of first[i].
            uint32_t owner = static_cast<uint32_t>(b0);
            SideForce own{};
            for (std::size_t begin = c.first[b0]; begin < c.first[b1]; begin += kChunk) {
                const std::size_t end = std::min<std::size_t>(c.first[b1], begin + kChunk);
                // 1. Gather the touching rows. Every row is written to the next staging slot and the slot
                //    is kept only if the row touches: no branch on touching, which is unpredictable. A row
                //    that was touching (its normal force is not 0; a rebuild carries it) and is now apart loses
                //    its force and shear history (rare: a well-predicted branch).
                std::size_t m = 0;
                for (std::size_t k = begin; k < end; ++k) {
                    if (k + kPrefetchRows < end) prefetch_kinematics(kin + c.j[k + kPrefetchRows]);
                    const BallKinematics& A = kin[c.i[k]];
                    const BallKinematics& B = kin[c.j[k]];
                    const double ex = B.x - A.x, ey = B.y - A.y, ez = B.z - A.z;
                    const double rsum = A.r + B.r;
                    const bool touching = ex * ex + ey * ey + ez * ez < rsum * rsum;
                    st.row[m] = static_cast<uint32_t>(k);
                    st.ex[m] = ex, st.ey[m] = ey, st.ez[m] = ez;
                    st.ra[m] = A.r, st.rb[m] = B.r, st.mc[m] = A.m * B.m / (A.m + B.m);
                    st.dvx[m] = B.vx - A.vx, st.dvy[m] = B.vy - A.vy, st.dvz[m] = B.vz - A.vz;
                    st.wax[m] = A.wx, st.way[m] = A.wy, st.waz[m] = A.wz;
                    st.wbx[m] = B.wx, st.wby[m] = B.wy, st.wbz[m] = B.wz;
                    st.sx[m] = c.sx[k], st.sy[m] = c.sy[k], st.sz[m] = c.sz[k];
                    if (rolling) st.mrx[m] = c.mrx[k], st.mry[m] = c.mry[k], st.mrz[m] = c.mrz[k];
                    m += touching ? 1 : 0;
                    if (!touching & (c.normal_force[k] != 0)) {
                        c.sx[k] = c.sy[k] = c.sz[k] = 0;
                        if (rolling) c.mrx[k] = c.mry[k] = c.mrz[k] = 0;
                        c.normal_force[k] = 0;
                        c.second_force[c.second_slot[k]] = {};
                    }
                }
                st.count = m;
                // 2. The contact law on contiguous data.
                evaluate_staged(st, model, step_dt, overlap_limit);
                sum.overlap_fault = sum.overlap_fault || st.overlap_fault;
                // 3. Scatter: history back to the row, the j side to its slot, the i side summed per ball
                //    in row order; energies in row order.
                for (std::size_t q = 0; q < m; ++q) {
                    const uint32_t k = st.row[q];
                    // The j-side slots are scattered over the table: ask for a later row's line ahead.
                    if (q + kPrefetchRows < m) __builtin_prefetch(&c.second_force[c.second_slot[st.row[q + kPrefetchRows]]], 1);
                    c.sx[k] = st.sx[q], c.sy[k] = st.sy[q], c.sz[k] = st.sz[q];
                    c.normal_force[k] = st.fn[q];
                    const double fx = st.fx[q], fy = st.fy[q], fz = st.fz[q];
                    const double cx = st.cx[q], cy = st.cy[q], cz = st.cz[q];
                    const double la = st.la[q], lb = st.lb[q];
                    SideForce& second = c.second_force[c.second_slot[k]];
                    second = {fx, fy, fz, lb * cx, lb * cy, lb * cz};
                    const uint32_t i = c.i[k];
                    const bool same = i == owner;  // a select, not a branch: a ball has ~2 touching rows
                    own.fx = (same ? own.fx : 0.0) - fx;
                    own.fy = (same ? own.fy : 0.0) - fy;
                    own.fz = (same ? own.fz : 0.0) - fz;
                    own.mx = (same ? own.mx : 0.0) + la * cx;
                    own.my = (same ? own.my : 0.0) + la * cy;
                    own.mz = (same ? own.mz : 0.0) + la * cz;
                    owner = i;
                    sum.slip += st.slip[q];
                    sum.dashpot += st.dashpot[q];
                    if (rolling) {
                        // The rolling moment: M_r on j, -M_r on i.
                        const double mx = st.mrx[q], my = st.mry[q], mz = st.mrz[q];
                        c.mrx[k] = mx, c.mry[k] = my, c.mrz[k] = mz;
                        second.mx += mx, second.my += my, second.mz += mz;
                        own.mx -= mx, own.my -= my, own.mz -= mz;
                        sum.rolling += st.rolling[q];
                    }
                    first[i] = own;
                }
            }
            // 4. The chunk's bonds and joint rows (dem_bonds.cpp), after its linear rows.
            if (bonded) bond_forces(b0, b1, bond_tan_friction, sum, chunk_cracks[chunk]);
            if (jointed) joint_forces(b0, b1, joint_tangents.data(), sum, chunk_cracks[chunk]);
            partial[chunk] = sum;
        }
    }
    Dissipation total;
    for (const Dissipation& d : partial) total += d;
    for (const std::vector<Crack>& list : chunk_cracks) cracks.insert(cracks.end(), list.begin(), list.end());
    return total;
}

namespace {

/// The touching ball-wall rows of a piece of the wall table, in structure-of-arrays, for the vectorized law.
/// Each wall has its own model, so the law's parameters are staged per row.
constexpr std::size_t kWallChunk = 256;

struct WallStaging {
    std::size_t count = 0;
    uint32_t row[kWallChunk];
    double nx[kWallChunk], ny[kWallChunk], nz[kWallChunk], overlap[kWallChunk], lever[kWallChunk];
    double vx[kWallChunk], vy[kWallChunk], vz[kWallChunk], spin[kWallChunk];
    double kn[kWallChunk], ks[kWallChunk], cn[kWallChunk], cs[kWallChunk], friction[kWallChunk];
    double tension[kWallChunk];                                 // 1: the normal dashpot may pull
    double sx[kWallChunk], sy[kWallChunk], sz[kWallChunk];      // shear force history in, then out
    double fx[kWallChunk], fy[kWallChunk], fz[kWallChunk], fn[kWallChunk], slip[kWallChunk], dashpot[kWallChunk];
};

/// The linear law on the staged wall rows (the ball is body 2, the wall body 1).
[[gnu::noinline]] void evaluate_staged_walls(WallStaging& st, double step_dt) {
    const std::size_t count = st.count;
    const double* __restrict nx = st.nx;
    const double* __restrict ny = st.ny;
    const double* __restrict nz = st.nz;
    const double* __restrict overlap = st.overlap;
    const double* __restrict vx = st.vx;
    const double* __restrict vy = st.vy;
    const double* __restrict vz = st.vz;
    const double* __restrict spin = st.spin;
    const double* __restrict kn = st.kn;
    const double* __restrict ks = st.ks;
    const double* __restrict cn = st.cn;
    const double* __restrict cs = st.cs;
    const double* __restrict friction = st.friction;
    const double* __restrict tension = st.tension;
    double* __restrict sx = st.sx;
    double* __restrict sy = st.sy;
    double* __restrict sz = st.sz;
    double* __restrict fx = st.fx;
    double* __restrict fy = st.fy;
    double* __restrict fz = st.fz;
    double* __restrict fn = st.fn;
    double* __restrict slip = st.slip;
    double* __restrict dashpot = st.dashpot;
#pragma GCC ivdep
    for (std::size_t q = 0; q < count; ++q) {
        LinearInput in;
        in.nx = nx[q], in.ny = ny[q], in.nz = nz[q];
        in.overlap = overlap[q];
        in.vx = vx[q], in.vy = vy[q], in.vz = vz[q];
        in.kn = kn[q], in.ks = ks[q], in.cn = cn[q], in.cs = cs[q];
        in.friction = friction[q];
        in.dashpot_tension = tension[q] != 0;
        in.dt = step_dt;
        in.spin = spin[q];
        const LinearOutput out = linear_force(in, sx[q], sy[q], sz[q]);
        fx[q] = out.fx, fy[q] = out.fy, fz[q] = out.fz;
        fn[q] = out.normal_force;
        slip[q] = out.slip_energy;
        dashpot[q] = out.dashpot_energy;
    }
}

}  // namespace

/// The wall rows are worth threads from two reduction blocks on: a row costs tens of ns (the gather computes its
/// stiffness and dashpot before the touching test), against a few us to start a parallel region. The quick slope's
/// 4,557 balls (826 rows touching) have more than 2,048 wall rows and fewer than kParallelMin's 4,096: the pass
/// gained 20-30 % on 2 threads from the change (docs/BENCHMARKS.md).
constexpr std::size_t kWallParallelMin = 2 * kReductionBlock;

DemSystem::Dissipation DemSystem::wall_contact_forces() {
    const BallKinematics* kin = kinematics_.data();
    double step_dt = dt;
    const double overlap_limit = settings.max_overlap;
    WallContactTable& wc = wall_contacts;
    const std::size_t wrows = wc.size();
    if (!evaluating_kick_) step_dt = 0.0;  // an evaluation of the present state adds no shear increment
    const std::size_t nblocks = (wrows + kReductionBlock - 1) / kReductionBlock;
    std::vector<Dissipation> partial(nblocks);
    // Ball-wall contacts: the wall is body 1 (velocity v_wall, no rotation), the ball body 2. Gather, law and
    // scatter per piece, as the ball rows (ball_contact_forces).
#pragma omp parallel if (wrows > kWallParallelMin)
    {
        WallStaging st;  // per thread
#pragma omp for schedule(static)
        for (std::size_t blk = 0; blk < nblocks; ++blk) {
            Dissipation sum;
            const std::size_t blk_end = std::min(wrows, (blk + 1) * kReductionBlock);
            for (std::size_t begin = blk * kReductionBlock; begin < blk_end; begin += kWallChunk) {
                const std::size_t end = std::min(blk_end, begin + kWallChunk);
                // 1. Gather: every row is written to the next slot, kept only if it touches (no branch on
                //    touching). A row that was touching (its normal force is not 0; a rebuild carries it) and
                //    is now apart loses its force and history.
                std::size_t m = 0;
                int fault = 0;
                for (std::size_t k = begin; k < end; ++k) {
                    const BallKinematics& B = kin[wc.ball[k]];
                    const Wall& wall = walls[wc.wall[k]];
                    const double nx = wall.normal.x, ny = wall.normal.y, nz = wall.normal.z;
                    const double overlap = B.r - wall_distance(wall, {B.x, B.y, B.z});
                    const bool touching = overlap > 0;
                    fault |= touching & (overlap > overlap_limit * B.r);
                    const double l = B.r - 0.5 * overlap;
                    const double qx = l * B.wx, qy = l * B.wy, qz = l * B.wz;
                    const LinearModel& wm = wall.contact;
                    const Stiffness s = linear_stiffness(wm, B.r, 0.0);
                    st.row[m] = static_cast<uint32_t>(k);
                    st.nx[m] = nx, st.ny[m] = ny, st.nz[m] = nz;
                    st.overlap[m] = overlap, st.lever[m] = l;
                    st.vx[m] = B.vx - wall.velocity.x - (qy * nz - qz * ny);
                    st.vy[m] = B.vy - wall.velocity.y - (qz * nx - qx * nz);
                    st.vz[m] = B.vz - wall.velocity.z - (qx * ny - qy * nx);
                    st.spin[m] = pair_spin(0, 0, 0, B.wx, B.wy, B.wz, nx, ny, nz, step_dt);  // the wall does not rotate
                    st.kn[m] = s.kn, st.ks[m] = s.ks;
                    st.cn[m] = dashpot_coefficient(wm.dashpot, wm.damping_normal, B.m, s.kn);  // m_c = the ball's mass
                    st.cs[m] = dashpot_coefficient(wm.dashpot, wm.damping_shear, B.m, s.ks);
                    st.friction[m] = wm.friction;
                    st.tension[m] = wm.dashpot_tension ? 1.0 : 0.0;
                    st.sx[m] = wc.sx[k], st.sy[m] = wc.sy[k], st.sz[m] = wc.sz[k];
                    m += touching ? 1 : 0;
                    if (!touching & (wc.normal_force[k] != 0)) {
                        wc.sx[k] = wc.sy[k] = wc.sz[k] = 0;
                        if (wc.rolling) wc.mrx[k] = wc.mry[k] = wc.mrz[k] = 0;
                        wc.fx[k] = wc.fy[k] = wc.fz[k] = 0;
                        wc.mx[k] = wc.my[k] = wc.mz[k] = 0;
                        wc.normal_force[k] = 0;
                    }
                }
                st.count = m;
                if (fault) sum.overlap_fault = true;
                // 2. The law.
                evaluate_staged_walls(st, step_dt);
                // 3. Scatter in row order: the force and moment on the ball, the history; energies.
                for (std::size_t q = 0; q < m; ++q) {
                    const uint32_t k = st.row[q];
                    const double nx = st.nx[q], ny = st.ny[q], nz = st.nz[q], l = st.lever[q];
                    const double fx = st.fx[q], fy = st.fy[q], fz = st.fz[q];
                    wc.sx[k] = st.sx[q], wc.sy[k] = st.sy[q], wc.sz[k] = st.sz[q];
                    wc.fx[k] = fx, wc.fy[k] = fy, wc.fz[k] = fz;
                    wc.mx[k] = -l * (ny * fz - nz * fy);
                    wc.my[k] = -l * (nz * fx - nx * fz);
                    wc.mz[k] = -l * (nx * fy - ny * fx);
                    wc.normal_force[k] = st.fn[q];
                    sum.slip += st.slip[q];
                    sum.dashpot += st.dashpot[q];
                    const LinearModel& wm = walls[wc.wall[k]].contact;
                    if (wm.rolling_friction > 0) {
                        // Rolling resistance against the wall (R_eff = R, the wall does not rotate), on the ball.
                        const BallKinematics& B = kin[wc.ball[k]];
                        const double kr = rolling_stiffness(st.ks[q], B.r, 0.0);
                        const double limit = wm.rolling_friction * rolling_radius(B.r, 0.0) * st.fn[q];
                        sum.rolling += rolling_resistance(wc.mrx[k], wc.mry[k], wc.mrz[k], nx, ny, nz, st.spin[q],
                                                          B.wx, B.wy, B.wz, kr, limit, step_dt);
                        wc.mx[k] += wc.mrx[k], wc.my[k] += wc.mry[k], wc.mz[k] += wc.mrz[k];
                    }
                }
            }
            partial[blk] = sum;
        }
    }
    Dissipation total;
    for (const Dissipation& d : partial) total += d;
    return total;
}

void DemSystem::gather_and_kick(bool kick) {
    Particles& p = balls;
    const std::size_t n = p.size();
    const double step_dt = dt;
    const ContactTable& c = contacts;
    const SideForce* first = first_side.data();
    const SideForce* second = c.second_force.data();
    const WallContactTable& wc = wall_contacts;
    const std::size_t wrows = wc.size();
    const BondTable& bt = bonds;
    const JointTable& jt = joints;
    // Gather per ball in a fixed order (rows as i, rows as j of the linear, bond and joint tables, wall
    // rows), add gravity and local damping, then the second half kick. Energy sums go per fixed block of
    // balls.
    const Vec3 g = settings.gravity;
    const double alpha_free = settings.local_damping;
    const double h = 0.5 * step_dt;
    const ExternalLoads& ext = external;
    const bool fluid = ext.active();
    int not_finite = 0;
    const std::size_t nblocks = (n + kReductionBlock - 1) / kReductionBlock;
    std::vector<double> partial(nblocks), partial_fluid(nblocks), partial_driven(nblocks);
#pragma omp parallel for schedule(static) reduction(| : not_finite) if (n > kParallelMin)
    for (std::size_t blk = 0; blk < nblocks; ++blk) {
        double damping = 0, fluid_work = 0, driven_work = 0;
        const std::size_t end = std::min(n, (blk + 1) * kReductionBlock);
        for (std::size_t b = blk * kReductionBlock; b < end; ++b) {
            const double m = p.mass[b];
            const SideForce& a = first[b];
            double fx = m * g.x + a.fx, fy = m * g.y + a.fy, fz = m * g.z + a.fz;
            double tx = a.mx, ty = a.my, tz = a.mz;
            if (fluid) {  // the explicit part of the fluid's loads (ExternalLoads); the drag is in the kicks
                fx += ext.fx[b], fy += ext.fy[b], fz += ext.fz[b];
                tx += ext.tx[b], ty += ext.ty[b], tz += ext.tz[b];
            }
            for (uint32_t q = c.second_offset[b]; q < c.second_offset[b + 1]; ++q) {
                const SideForce& f = second[q];
                fx += f.fx, fy += f.fy, fz += f.fz;
                tx += f.mx, ty += f.my, tz += f.mz;
            }
            if (!bt.second_offset.empty())
                for (uint32_t q = bt.second_offset[b]; q < bt.second_offset[b + 1]; ++q) {
                    const SideForce& f = bt.second_force[q];
                    fx += f.fx, fy += f.fy, fz += f.fz;
                    tx += f.mx, ty += f.my, tz += f.mz;
                }
            if (!jt.second_offset.empty())
                for (uint32_t q = jt.second_offset[b]; q < jt.second_offset[b + 1]; ++q) {
                    const SideForce& f = jt.second_force[q];
                    fx += f.fx, fy += f.fy, fz += f.fz;
                    tx += f.mx, ty += f.my, tz += f.mz;
                }
            for (uint32_t k = wc.first[b]; k < wc.first[b + 1]; ++k) {
                fx += wc.fx[k], fy += wc.fy[k], fz += wc.fz[k];
                tx += wc.mx[k], ty += wc.my[k], tz += wc.mz[k];
            }
            if (!std::isfinite(fx + fy + fz + tx + ty + tz)) not_finite = 1;
            // Local damping (PHYSICS.md 1.3): -alpha |F_i| sign(v_i) per degree of freedom, with the
            // half-step velocity, as PFC's central-difference form. None on a fixed ball: it would never
            // act (the kicks do not move it) but would be booked as dissipated if it has a prescribed velocity.
            const double alpha = p.inv_mass[b] > 0 ? alpha_free : 0.0;
            const double dfx = -alpha * std::fabs(fx) * sign(p.vx[b]), dfy = -alpha * std::fabs(fy) * sign(p.vy[b]),
                         dfz = -alpha * std::fabs(fz) * sign(p.vz[b]);
            const double dtx = -alpha * std::fabs(tx) * sign(p.wx[b]), dty = -alpha * std::fabs(ty) * sign(p.wy[b]),
                         dtz = -alpha * std::fabs(tz) * sign(p.wz[b]);
            p.fx[b] = fx + dfx, p.fy[b] = fy + dfy, p.fz[b] = fz + dfz;
            p.tx[b] = tx + dtx, p.ty[b] = ty + dty, p.tz[b] = tz + dtz;
            if (!kick) continue;
            const double im = p.inv_mass[b], ii = p.inv_inertia[b];
            if (im == 0) {
                // A fixed ball with a prescribed velocity (a grip) works on the balls it touches like a wall:
                // minus the force they exert on it (its own weight apart) times its displacement.
                const double vx = p.vx[b], vy = p.vy[b], vz = p.vz[b];
                if (vx != 0 || vy != 0 || vz != 0)
                    driven_work -= ((fx - m * g.x) * vx + (fy - m * g.y) * vy + (fz - m * g.z) * vz) * step_dt;
            }
            if (fluid) {
                fluid_work += kick_with_drag(p.vx[b], p.fx[b], ext.beta[b], ext.ux[b], h, im);
                fluid_work += kick_with_drag(p.vy[b], p.fy[b], ext.beta[b], ext.uy[b], h, im);
                fluid_work += kick_with_drag(p.vz[b], p.fz[b], ext.beta[b], ext.uz[b], h, im);
            } else {
                p.vx[b] += h * p.fx[b] * im, p.vy[b] += h * p.fy[b] * im, p.vz[b] += h * p.fz[b] * im;
            }
            p.wx[b] += h * p.tx[b] * ii, p.wy[b] += h * p.ty[b] * ii, p.wz[b] += h * p.tz[b] * ii;
            // Dissipation of the damping force with the full-step velocity.
            damping -= (dfx * p.vx[b] + dfy * p.vy[b] + dfz * p.vz[b] + dtx * p.wx[b] + dty * p.wy[b] +
                        dtz * p.wz[b]) * step_dt;
        }
        partial[blk] = damping;
        partial_fluid[blk] = fluid_work;
        partial_driven[blk] = driven_work;
    }
    if (not_finite) fault_ = StepFault::not_finite;
    if (kick) {
        for (double d : partial) energy_ledger.local_damping += d;
        for (double w : partial_driven)
            if (w != 0) energy_ledger.wall_work += w;  // booked with the walls' work; 0 without driven balls
        if (fluid)
            for (double w : partial_fluid) energy_ledger.fluid_work += w;
    }

    // Force of the balls on each wall, and the work the wall's motion does on the balls.
    for (Wall& w : walls) w.force = {};
    for (std::size_t k = 0; k < wrows; ++k) walls[wc.wall[k]].force -= Vec3{wc.fx[k], wc.fy[k], wc.fz[k]};
    if (kick) {
        for (Wall& w : walls) {
            const double work = -dot(w.force, w.velocity) * step_dt;
            w.work += work;
            energy_ledger.wall_work += work;
        }
    }
    update_servo_walls();  // after the work of this step's motion is booked: the new velocity is the next step's
}

void DemSystem::update_servo_walls() {
    bool any = false;
    for (const Wall& w : walls) any = any || w.servo.on();
    if (!any) return;
    // The stiffness each servo wall feels: the sum of its touching rows' kn (PFC's servo gain).
    std::vector<double> stiffness(walls.size(), 0.0);
    const WallContactTable& wc = wall_contacts;
    for (std::size_t r = 0; r < wc.size(); ++r) {
        const Wall& w = walls[wc.wall[r]];
        if (!w.servo.on() || !(wc.normal_force[r] > 0)) continue;
        stiffness[wc.wall[r]] += linear_stiffness(w.contact, balls.radius[wc.ball[r]], 0).kn;
    }
    for (std::size_t k = 0; k < walls.size(); ++k) {
        Wall& w = walls[k];
        if (!w.servo.on()) continue;
        // The balls push the wall against its normal (which points to their side): compression positive.
        w.servo_measured = -dot(w.force, w.normal) / w.servo.area;
        const double error = w.servo.stress - w.servo_measured;
        double speed = 0;
        if (stiffness[k] > 0 && dt > 0) {
            speed = w.servo.gain * error * w.servo.area / (stiffness[k] * dt);
        } else if (error > 0) {
            speed = w.servo.max_speed;  // touching nothing: approach the balls at the largest speed
        }
        if (w.servo.max_speed > 0) speed = std::clamp(speed, -w.servo.max_speed, w.servo.max_speed);
        w.velocity = speed * w.normal;
    }
}

void DemSystem::check_faults() {
    const Particles& p = balls;
    const std::size_t n = p.size();
    const Vec3 lo = settings.domain_min, hi = settings.domain_max;
    // The domain test was taken in step()'s first pass (the positions have not moved since); the scan for the
    // first offending ball runs only when a fault is seen.
    const bool outside = outside_domain_;
    outside_domain_ = false;
    if (!outside && fault_ == StepFault::none) return;
    const StepFault fault = fault_;
    fault_ = StepFault::none;
    for (std::size_t b = 0; b < n; ++b) {
        const bool finite = std::isfinite(p.x[b] + p.y[b] + p.z[b] + p.vx[b] + p.vy[b] + p.vz[b] + p.fx[b] +
                                          p.fy[b] + p.fz[b] + p.tx[b] + p.ty[b] + p.tz[b]);
        if (!finite)
            throw RunError(step_index, p.id[b], "ball " + std::to_string(p.id[b]) + " has a non-finite state");
        if (!(p.x[b] >= lo.x && p.x[b] <= hi.x && p.y[b] >= lo.y && p.y[b] <= hi.y && p.z[b] >= lo.z &&
              p.z[b] <= hi.z))
            throw RunError(step_index, p.id[b],
                           "ball " + std::to_string(p.id[b]) + " left the domain at (" + std::to_string(p.x[b]) +
                               ", " + std::to_string(p.y[b]) + ", " + std::to_string(p.z[b]) + ")");
    }
    if (fault == StepFault::overlap) {
        const ContactTable& c = contacts;
        for (std::size_t k = 0; k < c.size(); ++k) {
            const uint32_t a = c.i[k], b = c.j[k];
            const double dx = p.x[b] - p.x[a], dy = p.y[b] - p.y[a], dz = p.z[b] - p.z[a];
            const double ov = p.radius[a] + p.radius[b] - std::sqrt(dx * dx + dy * dy + dz * dz);
            if (ov > settings.max_overlap * std::fmin(p.radius[a], p.radius[b]))
                throw RunError(step_index, p.id[a],
                               "overlap of balls " + std::to_string(p.id[a]) + " and " + std::to_string(p.id[b]) +
                                   " is " + std::to_string(ov / std::fmin(p.radius[a], p.radius[b])) +
                                   " of the smaller radius (limit dem.max_overlap = " +
                                   std::to_string(settings.max_overlap) + "): the timestep is too large or the "
                                   "stiffness too low");
        }
        for (std::size_t k = 0; k < wall_contacts.size(); ++k) {
            const uint32_t b = wall_contacts.ball[k];
            const Wall& w = walls[wall_contacts.wall[k]];
            const double ov = p.radius[b] - wall_distance(w, p.position(b));
            if (ov > settings.max_overlap * p.radius[b])
                throw RunError(step_index, p.id[b],
                               "overlap of ball " + std::to_string(p.id[b]) + " with wall " + w.name + " is " +
                                   std::to_string(ov / p.radius[b]) + " of its radius (limit dem.max_overlap = " +
                                   std::to_string(settings.max_overlap) + ")");
        }
    }
    if (fault == StepFault::not_finite) throw RunError(step_index, -1, "a force is not finite");
}

double DemSystem::estimate_timestep() const {
    const Particles& p = balls;
    const std::size_t n = p.size();
    const ContactTable& c = contacts;
    const LinearModel& model = settings.contact;
    // Critical-damping reduction factor sqrt(1 + zeta^2) - zeta (PHYSICS.md 1.4), zeta of a pair of
    // equal balls of mass m: c / (2 sqrt(m_c k)), m_c = m/2.
    auto damping_factor = [&](const LinearModel& lm, double m, double k) {
        const double mc = 0.5 * m;
        const double zeta = std::max(dashpot_coefficient(lm.dashpot, lm.damping_normal, mc, k),
                                     dashpot_coefficient(lm.dashpot, lm.damping_shear, mc, k)) /
                            (2.0 * std::sqrt(mc * k));
        return std::sqrt(1.0 + zeta * zeta) - zeta;
    };
    double dt_min = std::numeric_limits<double>::max();
#pragma omp parallel for schedule(static) reduction(min : dt_min) if (n > kParallelMin)
    for (std::size_t b = 0; b < n; ++b) {
        // Sum over the Verlet pairs (touching or within the skin): a contact that forms before the next
        // rebuild is already counted.
        double k_tran = 0, k_rot = 0;
        const double rb = p.radius[b];
        auto add_pair = [&](const LinearModel& lm, double r_other) {
            const Stiffness s = linear_stiffness(lm, rb, r_other);
            k_tran += s.kn + s.ks;
            k_rot += s.ks * rb * rb;
            if (lm.rolling_friction > 0) k_rot += rolling_stiffness(s.ks, rb, r_other);  // the rolling spring
        };
        for (uint32_t k = c.first[b]; k < c.first[b + 1]; ++k) add_pair(model, p.radius[c.j[k]]);
        for (uint32_t q = c.second_offset[b]; q < c.second_offset[b + 1]; ++q)
            add_pair(model, p.radius[c.i[c.second_row[q]]]);
        for (uint32_t k = wall_contacts.first[b]; k < wall_contacts.first[b + 1]; ++k)
            add_pair(walls[wall_contacts.wall[k]].contact, 0.0);
        // Parallel bonds, in parallel with the linear spring (PHYSICS.md 1.4, 3.2): translation kn-bar A +
        // ks-bar A; rotation the shear spring's lever arm, bending kn-bar I and twist ks-bar J.
        auto add_bond = [&](double r_other) {
            const BondGeometry bg = bond_geometry(settings.bond, rb, r_other);
            const BondStiffness bs = parallel_bond_stiffness(settings.bond, rb, r_other);
            k_tran += (bs.kn + bs.ks) * bg.area;
            k_rot += bs.ks * bg.area * rb * rb + bs.kn * bg.inertia + bs.ks * bg.polar;
        };
        if (!bonds.first.empty()) {
            for (uint32_t k = bonds.first[b]; k < bonds.first[b + 1]; ++k) add_bond(p.radius[bonds.j[k]]);
            for (uint32_t q = bonds.second_offset[b]; q < bonds.second_offset[b + 1]; ++q)
                add_bond(p.radius[bonds.i[bonds.second_row[q]]]);
        }
        // Joint rows replace the linear spring: (kn + ks) A. Both springs have the lever arm r to the contact
        // point (PHYSICS.md 1.4): the joint normal is not along the centre line, so the normal spring's force,
        // not only the shear spring's, has a moment about the centre.
        auto add_joint = [&](uint32_t row, double r_other) {
            const SmoothJointModel& law = settings.joints[joints.set[row]].law;
            const double area = smooth_joint_area(law, rb, r_other);
            k_tran += (law.kn + law.ks) * area;
            k_rot += (law.kn + law.ks) * area * rb * rb;
        };
        if (!joints.first.empty()) {
            for (uint32_t k = joints.first[b]; k < joints.first[b + 1]; ++k) add_joint(k, p.radius[joints.j[k]]);
            for (uint32_t q = joints.second_offset[b]; q < joints.second_offset[b + 1]; ++q) {
                const uint32_t row = joints.second_row[q];
                add_joint(row, p.radius[joints.i[row]]);
            }
        }
        if (k_tran == 0) add_pair(model, rb);  // a free ball: as if it touched one equal ball
        const double inertia = 1.0 / p.inv_inertia[b];
        const Stiffness s1 = linear_stiffness(model, rb, rb);
        const double f = damping_factor(model, p.mass[b], s1.kn);
        const double dt_b = f * std::min(std::sqrt(p.mass[b] / k_tran), std::sqrt(inertia / k_rot));
        dt_min = std::min(dt_min, dt_b);
    }
    return settings.safety_factor * dt_min;
}

void DemSystem::set_gravity(Vec3 g) {
    settings.gravity = g;
    // Before initialize() there are no forces yet: it evaluates them with this g.
    if (first_side.size() != balls.size()) return;
    // The rows' outputs of the last evaluation are those of the present positions and velocities; only the
    // sum per ball depends on g: m g, and the local damping -alpha |F_i| sign(v_i) of the new total
    // (PHYSICS.md 1.3). Summing them again is that re-evaluation without increments. The damping's sign is
    // taken from the velocities as they are now (a re-evaluation between steps would do the same).
    gather_and_kick(false);
}

void ExternalLoads::reset(std::size_t n) {
    for (SoaVector<double>* column : columns()) column->assign(n, 0.0);
}

void DemSystem::set_external_loads(ExternalLoads loads) {
    const std::size_t n = balls.size();
    for (const SoaVector<double>* column : loads.columns())
        if (!column->empty() && column->size() != n)
            throw std::invalid_argument("external loads for " + std::to_string(column->size()) + " balls, the system has " +
                                        std::to_string(n));
    if (loads.active())
        for (const SoaVector<double>* column : loads.columns())
            if (column->size() != n) throw std::invalid_argument("external loads with an empty column");
    external = std::move(loads);
    // As set_gravity: only the sums per ball depend on the explicit load.
    if (first_side.size() == n) gather_and_kick(false);
}

Vec3 DemSystem::total_force(std::size_t b) const {
    const Vec3 f = balls.force(b);
    return external.active() ? f + external.drag(b, balls.velocity(b)) : f;
}

void DemSystem::restart_at_rest() {
    Particles& p = balls;
    for (std::size_t b = 0; b < p.size(); ++b) {
        p.vx[b] = p.vy[b] = p.vz[b] = p.wx[b] = p.wy[b] = p.wz[b] = 0;
        p.x0[b] = p.x[b], p.y0[b] = p.y[b], p.z0[b] = p.z[b];
    }
    cracks.clear();
    step_index = 0;
    time = 0;
    phase_times = {};
    for (Wall& w : walls) w.work = 0;
    // The stored forces held the damping and dashpot forces of the old velocities: the forces at rest are
    // evaluated again (no increment), and the ledger starts from the strain they hold (PHYSICS.md 5).
    compute_forces(false);
    restart_energy_ledger();
}

void DemSystem::restart_energy_ledger() {
    const EnergyReport e = energy();
    energy_ledger = {};
    energy_ledger.initial = e.kinetic_translation + e.kinetic_rotation + e.strain + e.bond_strain + e.joint_strain;
}

long long DemSystem::relax(double unbalanced_ratio_target, long long max_steps, long long check_every,
                          const std::function<void()>& each_check) {
    long long steps = 0;
    while (steps < max_steps) {
        if (each_check) each_check();
        for (long long q = 0; q < check_every; ++q) step();
        steps += check_every;
        if (unbalanced_force_ratio() < unbalanced_ratio_target) break;
    }
    return steps;
}

EnergyReport DemSystem::energy() const {
    const Particles& p = balls;
    struct Sum {
        double kt = 0, kr = 0;
        Sum& operator+=(const Sum& o) { kt += o.kt, kr += o.kr; return *this; }
    };
    const Sum kin = deterministic_sum<Sum>(p.size(), [&](std::size_t b) {
        // A fixed ball (inv_inertia = 0) has no kinetic energy of its own: its motion is prescribed.
        const double m = p.inv_mass[b] > 0 ? p.mass[b] : 0.0;
        const double inertia = p.inv_inertia[b] > 0 ? 1.0 / p.inv_inertia[b] : 0.0;
        return Sum{0.5 * m * (p.vx[b] * p.vx[b] + p.vy[b] * p.vy[b] + p.vz[b] * p.vz[b]),
                   0.5 * inertia * (p.wx[b] * p.wx[b] + p.wy[b] * p.wy[b] + p.wz[b] * p.wz[b])};
    });
    const ContactTable& c = contacts;
    const LinearModel& model = settings.contact;
    double strain = deterministic_sum<double>(c.size(), [&](std::size_t k) {
        if (c.normal_force[k] <= 0) return 0.0;
        const double ra = p.radius[c.i[k]], rb = p.radius[c.j[k]];
        const Stiffness s = linear_stiffness(model, ra, rb);
        const double e = linear_strain_energy(c.normal_force[k],
                                              c.sx[k] * c.sx[k] + c.sy[k] * c.sy[k] + c.sz[k] * c.sz[k], s.kn, s.ks);
        if (!c.rolling) return e;
        return e + rolling_strain_energy(c.mrx[k] * c.mrx[k] + c.mry[k] * c.mry[k] + c.mrz[k] * c.mrz[k],
                                         rolling_stiffness(s.ks, ra, rb));
    });
    const WallContactTable& wc = wall_contacts;
    strain += deterministic_sum<double>(wc.size(), [&](std::size_t k) {
        if (wc.normal_force[k] <= 0) return 0.0;
        const double r = p.radius[wc.ball[k]];
        const Stiffness s = linear_stiffness(walls[wc.wall[k]].contact, r, 0.0);
        const double e = linear_strain_energy(wc.normal_force[k],
                                              wc.sx[k] * wc.sx[k] + wc.sy[k] * wc.sy[k] + wc.sz[k] * wc.sz[k], s.kn, s.ks);
        if (!wc.rolling) return e;
        return e + rolling_strain_energy(wc.mrx[k] * wc.mrx[k] + wc.mry[k] * wc.mry[k] + wc.mrz[k] * wc.mrz[k],
                                         rolling_stiffness(s.ks, r, 0.0));
    });
    const BondTable& bt = bonds;
    const double bond_strain = deterministic_sum<double>(bt.size(), [&](std::size_t k) {
        const double ra = p.radius[bt.i[k]], rb = p.radius[bt.j[k]];
        const BondStiffness bs = parallel_bond_stiffness(settings.bond, ra, rb);
        return parallel_bond_strain_energy(bt.state(k), bond_geometry(settings.bond, ra, rb), bs.kn, bs.ks);
    });
    const JointTable& jt = joints;
    const double joint_strain = deterministic_sum<double>(jt.size(), [&](std::size_t k) {
        if (!jt.active[k]) return 0.0;
        return joint_strain_energy(jt.state[k], jt.area[k], settings.joints[jt.set[k]].law);
    });
    EnergyReport e;
    e.kinetic_translation = kin.kt;
    e.kinetic_rotation = kin.kr;
    e.strain = strain;
    e.bond_strain = bond_strain;
    e.joint_strain = joint_strain;
    const EnergyLedger& l = energy_ledger;
    e.body_work = l.body_work, e.wall_work = l.wall_work;
    e.local_damping = l.local_damping, e.slip = l.slip, e.dashpot = l.dashpot;
    e.breakage = l.breakage, e.dilation = l.dilation, e.rolling = l.rolling;
    e.fluid_work = l.fluid_work;
    // PHYSICS.md 5: stored + dissipated = initial + work in (body, boundary, dilation, fluid).
    e.residual = (e.kinetic_translation + e.kinetic_rotation + e.strain + e.bond_strain + e.joint_strain +
                  l.local_damping + l.slip + l.dashpot + l.breakage + l.rolling) -
                 (l.initial + l.body_work + l.wall_work + l.dilation + l.fluid_work);
    return e;
}

double DemSystem::unbalanced_force_ratio() const {
    // Unbalanced force: the resultant before local damping, i.e. f - f_damp. With damping in the
    // stored force we recompute the resultant from the contacts: the ratio is a diagnostic only. Fixed
    // balls are left out: a support carries loads that never become motion.
    const Particles& p = balls;
    const Vec3 g = settings.gravity;
    const ContactTable& c = contacts;
    const WallContactTable& wc = wall_contacts;
    struct Sum {
        double f = 0;
        double count = 0;
        Sum& operator+=(const Sum& o) { f += o.f, count += o.count; return *this; }
    };
    const Sum unbalanced = deterministic_sum<Sum>(p.size(), [&](std::size_t b) {
        if (p.is_fixed(b)) return Sum{};
        const double m = p.mass[b];
        const SideForce& a = first_side[b];
        double fx = m * g.x + a.fx, fy = m * g.y + a.fy, fz = m * g.z + a.fz;
        if (external.active()) {  // the fluid's loads are part of the ball's resultant
            const Vec3 drag = external.drag(b, p.velocity(b));
            fx += external.fx[b] + drag.x, fy += external.fy[b] + drag.y, fz += external.fz[b] + drag.z;
        }
        auto add_j_sides = [&](const SoaVector<uint32_t>& offset, const SoaVector<SideForce>& side) {
            if (offset.empty()) return;
            for (uint32_t q = offset[b]; q < offset[b + 1]; ++q) fx += side[q].fx, fy += side[q].fy, fz += side[q].fz;
        };
        add_j_sides(c.second_offset, c.second_force);
        add_j_sides(bonds.second_offset, bonds.second_force);
        add_j_sides(joints.second_offset, joints.second_force);
        for (uint32_t k = wc.first[b]; k < wc.first[b + 1]; ++k) fx += wc.fx[k], fy += wc.fy[k], fz += wc.fz[k];
        return Sum{std::sqrt(fx * fx + fy * fy + fz * fz), 1.0};
    });
    Sum contact = deterministic_sum<Sum>(c.size(), [&](std::size_t k) {
        if (c.normal_force[k] <= 0) return Sum{};
        const SideForce& f = c.second_force[c.second_slot[k]];
        return Sum{std::sqrt(f.fx * f.fx + f.fy * f.fy + f.fz * f.fz), 1.0};
    });
    contact += deterministic_sum<Sum>(wc.size(), [&](std::size_t k) {
        if (wc.normal_force[k] <= 0) return Sum{};
        return Sum{std::sqrt(wc.fx[k] * wc.fx[k] + wc.fy[k] * wc.fy[k] + wc.fz[k] * wc.fz[k]), 1.0};
    });
    if (contact.count == 0 || unbalanced.count == 0) return 1.0;
    return (unbalanced.f / unbalanced.count) / (contact.f / contact.count);
}

namespace {
template <typename... V>
std::size_t bytes_of(const V&... v) {
    return (std::size_t{0} + ... + (v.capacity() * sizeof(typename V::value_type)));
}
}  // namespace

std::size_t DemSystem::memory_bytes() const {
    const Particles& p = balls;
    const ContactTable& c = contacts;
    const WallContactTable& w = wall_contacts;
    std::size_t bond_loads = 0;
    for (const SoaVector<double>* column : bonds.load_columns()) bond_loads += bytes_of(*column);
    return bond_loads + bytes_of(p.id, p.x, p.y, p.z, p.vx, p.vy, p.vz, p.wx, p.wy, p.wz, p.fx, p.fy, p.fz, p.tx, p.ty, p.tz,
                    p.radius, p.density, p.mass, p.inv_mass, p.inv_inertia, p.x0, p.y0, p.z0, p.joint_slab) +
           bytes_of(c.i, c.j, c.sx, c.sy, c.sz, c.mrx, c.mry, c.mrz, c.normal_force, c.second_force, c.first,
                    c.second_offset, c.second_row, c.second_slot) +
           bytes_of(w.ball, w.wall, w.sx, w.sy, w.sz, w.mrx, w.mry, w.mrz, w.fx, w.fy, w.fz, w.mx, w.my, w.mz,
                    w.normal_force, w.first) +
           bytes_of(bonds.i, bonds.j, bonds.tensile_strength, bonds.cohesion, bonds.second_force,
                    bonds.first, bonds.second_offset, bonds.second_row, bonds.second_slot) +
           bytes_of(joints.i, joints.j, joints.set, joints.active, joints.state, joints.njx, joints.njy, joints.njz,
                    joints.area, joints.reach2, joints.second_force, joints.first, joints.second_offset, joints.second_row,
                    joints.second_slot) +
           bytes_of(cracks) + bytes_of(external.fx, external.fy, external.fz, external.tx, external.ty, external.tz,
                                        external.beta, external.ux, external.uy, external.uz) +
           bytes_of(ref_x, ref_y, ref_z, wall_travel, first_side, kinematics_) + grid_.memory_bytes();
}

std::size_t DemSystem::active_contacts() const {
    return deterministic_sum<std::size_t>(contacts.size(),
                                          [&](std::size_t k) { return contacts.normal_force[k] > 0 ? 1u : 0u; });
}

std::size_t DemSystem::active_wall_contacts() const {
    return deterministic_sum<std::size_t>(wall_contacts.size(),
                                          [&](std::size_t k) { return wall_contacts.normal_force[k] > 0 ? 1u : 0u; });
}

}  // namespace topple::dem
