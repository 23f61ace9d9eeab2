#pragma once
// Smooth-joint contact model (PHYSICS.md 4; Mas Ivars et al. 2011, IJRMMS 48(2):219-244; PFC
// `smoothjoint`; cf. Yade JCFpm with smoothJoint=True). A contact whose two balls lie on opposite
// sides of a joint plane uses the joint normal n_j instead of the ball-ball normal, so the balls slide
// along the plane instead of riding over each other. Plain functions over plain data, no engine
// integration: the contact loop (or a unit test) owns the state and calls smooth_joint_update.
//
// Conventions (SI units):
//  - n_j is the joint unit normal oriented from ball 1's side to ball 2's side (orient_joint_normal).
//  - F_n > 0 is compression; u_n > 0 is opening; F_s is the shear force on ball 2, in the joint plane.
//  - The force on ball 2 is F_n n_j + F_s (ball 1 gets its negative). The joint carries no contact
//    moment (PHYSICS.md 4.3); the caller applies the lever-arm torque (x_c - x_b) x F to each ball.
//
// How dilation is combined with the displacement-based normal force of the unbonded joint: the state
// keeps a dilation offset u_d [m] (SmoothJointState::dilation), the normal opening that slip has forced
// on the joint. The closure of the faces is u_d - u_n, and F_n = k_n A max(0, u_d - u_n). One slipping
// step adds du_d = (|F_s*| - mu F_n)/(k_s A) tan(psi), i.e. tan(psi) times the slip displacement, so
// F_n grows by k_n A du_d = (|F_s*| - mu F_n)(k_n/k_s) tan(psi), PFC's / Mas Ivars' increment, and it
// stays a function of the state (open, re-close and dilate in any order give the same force).
#include <cmath>
#include <numbers>

#include "topple/core/vec3.h"

namespace topple::dem {

/// One set of parallel, fully persistent joint planes n_j . x = offset + k spacing, k integer
/// (PHYSICS.md 4.4).
struct JointSet {
    double dip = 0;            ///< delta [rad], 0 = horizontal plane
    double dip_direction = 0;  ///< alpha [rad], azimuth of the dip measured clockwise from north (+y)
    double spacing = 1;        ///< s [m], measured normal to the planes; 0 = a single plane
    double offset = 0;         ///< c_0 [m]: the plane k = 0 is n_j . x = c_0
};

/// Upward unit normal of a plane of dip delta and dip direction alpha (x east, y north, z up):
/// n_j = (sin delta sin alpha, sin delta cos alpha, cos delta) (PHYSICS.md 4.2).
/// In an x-z section with the joint dipping toward -x (alpha = 270 deg): n_j = (-sin delta, 0, cos delta).
inline Vec3 joint_normal(double dip, double dip_direction) {
    const double sd = std::sin(dip);
    return {sd * std::sin(dip_direction), sd * std::cos(dip_direction), std::cos(dip)};
}

inline Vec3 joint_normal(const JointSet& set) { return joint_normal(set.dip, set.dip_direction); }

/// Index of the slab of the joint set that holds point x: floor((n_j . x - c_0)/s) (PHYSICS.md 4.4).
/// Slab k lies between planes k and k + 1; a point exactly on plane k belongs to slab k. A set with
/// spacing 0 is a single plane: slab 0 on its upper (normal) side, -1 below.
inline long long joint_plane_index(const JointSet& set, Vec3 x) {
    const double d = dot(joint_normal(set), x) - set.offset;
    if (set.spacing <= 0) return d >= 0 ? 0 : -1;
    return static_cast<long long>(std::floor(d / set.spacing));
}

// A contact is a joint contact when its two balls lie in different slabs of a set, i.e. at least one
// plane of the set passes between them (PHYSICS.md 4.4, fully persistent joints). The slab is a property
// of the ball, taken from its centre when the joints are installed (Particles::joint_slab): a rock that
// moves carries its joints with it, while the planes n_j . x = c_k stay where they were.

/// n_j oriented from ball 1's side to ball 2's side (PHYSICS.md 4.3), by their slab indices: the index
/// grows along n_j, so n_j when ball 2's slab is above ball 1's, else -n_j. Fix it once, when the joint
/// contact is activated: it must not flip while the contact lives.
inline Vec3 orient_joint_normal(Vec3 nj, long long slab1, long long slab2) { return slab2 < slab1 ? -nj : nj; }

/// Parameters of the smooth joints of one joint set (PFC sj_* names in brackets).
struct SmoothJointModel {
    double kn = 0, ks = 0;             ///< normal and shear stiffness [Pa/m] (sj_kn, sj_ks), > 0
    double friction = 0;               ///< mu_j = tan phi_j of the unbonded joint [-] (sj_fric)
    double dilation_angle = 0;         ///< psi [rad] (sj_da)
    double radius_multiplier = 1;      ///< lambda [-]: A = pi (lambda min(R1, R2))^2 (sj_rmul)
    bool bonded = false;               ///< joints start bonded (sj_state)
    double tensile_strength = 0;       ///< sigma_c [Pa] (sj_ten)
    double cohesion = 0;               ///< c [Pa] (sj_coh)
    double friction_angle_bonded = 0;  ///< phi_b [rad] (sj_fa)
};

/// History of one smooth-joint contact. Create it with smooth_joint_state(model) when the contact
/// becomes a joint contact (u_n = 0 there: the equilibrium gap is the gap at creation, as Yade's initD).
struct SmoothJointState {
    double fn = 0;                 ///< normal force [N], compression positive
    double fsx = 0, fsy = 0, fsz = 0;  ///< shear force on ball 2 [N], in the joint plane
    double un = 0;                 ///< total normal displacement since creation [m], opening positive
    bool bonded = false;
    double dilation = 0;           ///< u_d [m]: normal opening forced by dilation (see the file comment)
};

enum class JointBreak { none, tension, shear };

/// Joint area A = pi Rbar^2, Rbar = lambda min(R1, R2) (PHYSICS.md 4.3).
inline double smooth_joint_area(const SmoothJointModel& m, double r1, double r2) {
    const double rbar = m.radius_multiplier * std::fmin(r1, r2);
    return std::numbers::pi * rbar * rbar;
}

/// A fresh joint contact: no force, no displacement, bonded as the model says.
inline SmoothJointState smooth_joint_state(const SmoothJointModel& m) {
    SmoothJointState s;
    s.bonded = m.bonded;
    return s;
}

/// The force on ball 2: F_n n_j + F_s (ball 1 gets -F; no contact moment, PHYSICS.md 4.3).
inline Vec3 smooth_joint_force(const SmoothJointState& s, Vec3 nj) {
    return s.fn * nj + Vec3{s.fsx, s.fsy, s.fsz};
}

/// Strain energy stored in the joint springs: (F_n^2/(A k_n) + |F_s|^2/(A k_s))/2 [J] (PHYSICS.md 5).
inline double joint_strain_energy(const SmoothJointState& s, double area, const SmoothJointModel& m) {
    const double s2 = s.fsx * s.fsx + s.fsy * s.fsy + s.fsz * s.fsz;
    return 0.5 * (s.fn * s.fn / (area * m.kn) + s2 / (area * m.ks));
}

/// The tangents of a model's angles, tan(phi_b) and tan(psi): a contact loop computes them once per set,
/// not once per contact and step (the law's bits are the same either way).
struct SmoothJointTangents {
    double friction_bonded = 0;  ///< tan(friction_angle_bonded)
    double dilation = 0;         ///< tan(dilation_angle)
};

inline SmoothJointTangents smooth_joint_tangents(const SmoothJointModel& m) {
    return {std::tan(m.friction_angle_bonded), std::tan(m.dilation_angle)};
}

namespace detail {

/// The unbonded (or broken) law, PHYSICS.md 4.3, for one step whose normal increment is already in
/// s.un. fs_old is the shear force before the step (in the plane), dus the shear displacement increment.
inline void smooth_joint_unbonded(SmoothJointState& s, const SmoothJointModel& m, double tan_dilation, double area,
                                  Vec3 fs_old, Vec3 dus, double* slip_energy, double* dilation_work) {
    const double kna = m.kn * area, ksa = m.ks * area;
    const double closure = s.dilation - s.un;  // > 0: the faces are pressed together
    Vec3 fs{};
    double fn = 0, slip = 0, dil = 0;
    bool slipping = true;  // an open joint releases its shear force
    if (closure > 0) {
        const double fn_trial = kna * closure;
        const Vec3 trial = fs_old - ksa * dus;
        const double t = norm(trial), limit = m.friction * fn_trial;
        fn = fn_trial;
        fs = trial;
        slipping = t > limit;
        if (slipping) {
            // Coulomb slip; the limit uses F_n before this step's dilation (Mas Ivars 2011, PFC).
            fs = (limit / t) * trial;
            const double excess = t - limit;
            const double dd = excess / ksa * tan_dilation;  // tan(psi) x slip displacement
            s.dilation += dd;
            fn = kna * std::fmax(0.0, s.dilation - s.un);  // = fn_trial + excess (kn/ks) tan(psi)
            dil = 0.5 * (fn_trial + fn) * dd;              // work of F_n over the dilation opening
        }
    }
    // Slip (PHYSICS.md 5): elastic part -(F_new - F_old)/(k_s A), slip part the rest of dus;
    // -1/2 (F_old + F_new) . slip part. Zero when sticking; when the joint opens, F_new = 0 and the
    // released shear strain energy is counted here, so the balance closes.
    if (slipping) {
        const Vec3 dslip = dus + (1.0 / ksa) * (fs - fs_old);
        slip = -0.5 * dot(fs_old + fs, dslip);
    }
    s.fn = fn;
    s.fsx = fs.x, s.fsy = fs.y, s.fsz = fs.z;
    if (slip_energy) *slip_energy = slip;
    if (dilation_work) *dilation_work = dil;
}

}  // namespace detail

/// One step of the smooth-joint law (PHYSICS.md 4.3; Mas Ivars et al. 2011; PFC smoothjoint).
/// (njx, njy, njz): joint unit normal oriented from ball 1's side to ball 2's side; (vx, vy, vz):
/// velocity of ball 2 relative to ball 1 at the contact point [m/s]. Kinematics:
/// du = v dt, du_n = du . n_j (opening positive), du_s = du - du_n n_j; u_n += du_n.
///  - Bonded: F_n -= k_n A du_n (tension allowed), F_s -= k_s A du_s. The bond breaks in tension when
///    F_n < 0 and -F_n/A >= sigma_c, else in shear when |F_s| > 0 and |F_s|/A >= c + (F_n/A) tan(phi_b)
///    (compression raises the shear strength). On a break the joint becomes unbonded and this same
///    step is redone with the unbonded law from the state before the step, so the returned force
///    already obeys it (tension: open, zero force; shear: F_s limited to mu F_n).
///  - Unbonded: F_n = k_n A max(0, u_d - u_n) from the total displacement (u_d the dilation offset);
///    open (u_n >= u_d): F = 0, u_n keeps accumulating so the joint carries load again only once the
///    faces close. Closed: trial F_s* = F_s - k_s A du_s; if |F_s*| > mu F_n then F_s = mu F_n F_s*/|F_s*|
///    and F_n += (|F_s*| - mu F_n)(k_n/k_s) tan(psi).
/// *slip_energy (if non-null) receives this step's frictional slip dissipation [J] (PHYSICS.md 5);
/// *dilation_work (if non-null) this step's work of F_n over the dilation opening [J], the strain
/// energy dilation puts into the normal spring (a source: W_boundary + W_dil = dE_strain + E_slip).
/// Both are overwritten, not accumulated. Returns the break mode of this step.
/// `tan` holds smooth_joint_tangents(m); the overload below computes it.
inline JointBreak smooth_joint_update(SmoothJointState& s, const SmoothJointModel& m, const SmoothJointTangents& tan,
                                      double area, double njx, double njy, double njz, double vx, double vy,
                                      double vz, double dt, double* slip_energy, double* dilation_work) {
    const Vec3 nj{njx, njy, njz};
    const Vec3 du{vx * dt, vy * dt, vz * dt};
    const double dun = dot(du, nj);
    const Vec3 dus = du - dun * nj;
    // The stored shear force is kept in the plane (n_j is fixed for the contact: this only removes
    // round-off).
    Vec3 fs_old{s.fsx, s.fsy, s.fsz};
    fs_old -= dot(fs_old, nj) * nj;
    s.un += dun;

    if (!s.bonded) {
        detail::smooth_joint_unbonded(s, m, tan.dilation, area, fs_old, dus, slip_energy, dilation_work);
        return JointBreak::none;
    }

    const double fn = s.fn - m.kn * area * dun;
    const Vec3 fs = fs_old - m.ks * area * dus;
    const double tau = norm(fs) / area, sigma = fn / area;
    JointBreak mode = JointBreak::none;
    if (fn < 0 && -sigma >= m.tensile_strength)
        mode = JointBreak::tension;
    else if (tau > 0 && tau >= m.cohesion + sigma * tan.friction_bonded)
        mode = JointBreak::shear;
    if (mode == JointBreak::none) {
        s.fn = fn;
        s.fsx = fs.x, s.fsy = fs.y, s.fsz = fs.z;
        if (slip_energy) *slip_energy = 0;
        if (dilation_work) *dilation_work = 0;
        return mode;
    }
    s.bonded = false;
    detail::smooth_joint_unbonded(s, m, tan.dilation, area, fs_old, dus, slip_energy, dilation_work);
    return mode;
}

inline JointBreak smooth_joint_update(SmoothJointState& s, const SmoothJointModel& m, double area, double njx,
                                      double njy, double njz, double vx, double vy, double vz, double dt,
                                      double* slip_energy, double* dilation_work) {
    return smooth_joint_update(s, m, smooth_joint_tangents(m), area, njx, njy, njz, vx, vy, vz, dt, slip_energy,
                               dilation_work);
}

}  // namespace topple::dem
