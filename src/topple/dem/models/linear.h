#pragma once
// PFC "linear" contact model (PHYSICS.md 2): a linear normal spring that carries no tension, an
// incremental shear spring with Coulomb slip, optional normal and shear dashpots. Plain functions
// over plain data; the contact loops call them and unit tests call them with hand-computed numbers.
#include <cmath>
#include <numbers>

namespace topple::dem {

enum class Dashpot { none, critical, gamma };

/// The parameters of the linear model assigned to a class of contacts (ball-ball, or ball-wall).
struct LinearModel {
    bool deformability = false;   ///< kn = A E*/L, ks = kn/kratio (PHYSICS.md 2.3) instead of kn, ks given
    double kn = 0, ks = 0;        ///< direct stiffnesses [N/m]
    double emod = 0, kratio = 1;  ///< effective modulus [Pa], kn/ks [-]
    double friction = 0;          ///< Coulomb coefficient [-]
    Dashpot dashpot = Dashpot::none;
    double damping_normal = 0;    ///< ratio of critical [-] or gamma [1/s]
    double damping_shear = 0;
    bool dashpot_tension = true;  ///< PFC dp_mode 0: the normal dashpot may pull
    double rolling_friction = 0;  ///< mu_r of the rolling resistance (PFC rrlinear rr_fric) [-]; 0 = none
};

struct Stiffness {
    double kn, ks;
};

/// Contact stiffness of a ball pair (r2 > 0) or of a ball on a wall (r2 = 0).
/// Deformability (PHYSICS.md 2.3): A = pi rbar^2, rbar = min(R1, R2) or R1 for a wall;
/// L = R1 + R2, or R1 for a wall; kn = A E*/L, ks = kn/kratio.
inline Stiffness deformability_stiffness(double emod, double kratio, double r1, double r2) {
    const double rbar = r2 > 0 ? (r1 < r2 ? r1 : r2) : r1;  // not std::fmin: its NaN rule does not vectorize
    const double length = r2 > 0 ? r1 + r2 : r1;
    const double kn = std::numbers::pi * rbar * rbar * emod / length;
    return {kn, kn / kratio};
}

inline Stiffness linear_stiffness(const LinearModel& m, double r1, double r2) {
    return m.deformability ? deformability_stiffness(m.emod, m.kratio, r1, r2) : Stiffness{m.kn, m.ks};
}

/// Dashpot coefficient c [N s/m] of one direction: 2 beta sqrt(m_c k) (PFC, ratio of critical damping)
/// or gamma m_c (LIGGGHTS hooke/stiffness), m_c the effective mass of the contact.
/// The mode is a template parameter in the hot loop (resolved once outside it, DESIGN.md), a runtime
/// argument elsewhere; one formula serves both.
template <Dashpot Mode>
inline double dashpot_coefficient(double ratio_or_gamma, double m_c, double k) {
    if constexpr (Mode == Dashpot::critical) return 2.0 * ratio_or_gamma * std::sqrt(m_c * k);
    if constexpr (Mode == Dashpot::gamma) return ratio_or_gamma * m_c;
    return 0.0;
}

inline double dashpot_coefficient(Dashpot mode, double ratio_or_gamma, double m_c, double k) {
    switch (mode) {
        case Dashpot::critical: return dashpot_coefficient<Dashpot::critical>(ratio_or_gamma, m_c, k);
        case Dashpot::gamma: return dashpot_coefficient<Dashpot::gamma>(ratio_or_gamma, m_c, k);
        case Dashpot::none: break;
    }
    return 0.0;
}

/// Rotates a stored tangential quantity (a shear force, a rolling or bending moment) into the current
/// contact frame (PHYSICS.md 2.1): projected onto the plane normal to the new unit normal n, turned about n
/// by the rigid spin of the pair, `spin` = ((w1 + w2)/2 . n) dt [rad], to first order (t + spin n x t, as
/// Yade's ScGeom::rotate), then rescaled to its old magnitude, so that neither step changes the load's size.
/// A vector that lies along n has no direction in the plane and becomes zero. With spin = 0 the bits are
/// those of the projection alone. Branch-free (every choice is a select), so that contact loops vectorize.
[[gnu::always_inline]] inline void rotate_tangential(double& x, double& y, double& z, double nx, double ny,
                                                     double nz, double spin) {
    const double old2 = x * x + y * y + z * z;
    const double along = x * nx + y * ny + z * nz;
    const double px = x - along * nx, py = y - along * ny, pz = z - along * nz;
    // the rigid spin about n: p + spin (n x p)
    const double qx = px + spin * (ny * pz - nz * py);
    const double qy = py + spin * (nz * px - nx * pz);
    const double qz = pz + spin * (nx * py - ny * px);
    const double q2 = qx * qx + qy * qy + qz * qz;
    const double keep_raw = std::sqrt(old2 / (q2 > 0 ? q2 : 1.0));
    const double keep = q2 > 0 ? keep_raw : 0.0;
    x = qx * keep, y = qy * keep, z = qz * keep;
}

/// The slider of an incremental spring (the shear spring's Coulomb limit, the rolling spring's moment limit):
/// the trial load (tx, ty, tz) = old - k d is held at |t| <= limit, in place. The part of the increment d that
/// is not elastic, d_slip = d + (new - old)/k, dissipates -1/2 (old + new) . d_slip (PHYSICS.md 5); `old` is
/// (rx, ry, rz), the stored load after rotate_tangential. Branch-free (selects), for the contact loops.
/// Returns the energy dissipated [J] (0 when it did not slip); `slipped` tells whether the trial exceeded the
/// limit. (An out-parameter, not a returned struct: GCC 12 keeps a {bool, double} aggregate in memory once the
/// flag is read, and the contact loop then does not vectorize.)
[[gnu::always_inline]] inline double cap_spring(double& tx, double& ty, double& tz, double rx, double ry, double rz,
                                                double dx, double dy, double dz, double k, double limit,
                                                bool& slipped) {
    const double t2 = tx * tx + ty * ty + tz * tz;
    const bool slip = t2 > limit * limit;
    const double scale_raw = limit / std::sqrt(t2 > 0 ? t2 : 1.0);
    const double scale = slip ? scale_raw : 1.0;
    tx *= scale, ty *= scale, tz *= scale;
    const double ux = dx + (tx - rx) / k;
    const double uy = dy + (ty - ry) / k;
    const double uz = dz + (tz - rz) / k;
    const double dissipated = -0.5 * ((rx + tx) * ux + (ry + ty) * uy + (rz + tz) * uz);
    slipped = slip;
    return slip ? dissipated : 0.0;
}

/// The rigid spin of a pair about its contact normal in one step, ((w1 + w2)/2 . n) dt [rad] (PHYSICS.md 2.1:
/// the mean of the two bodies' spins; a wall does not rotate, w1 = 0): the angle rotate_tangential turns by.
[[gnu::always_inline]] inline double pair_spin(double w1x, double w1y, double w1z, double w2x, double w2y, double w2z,
                                               double nx, double ny, double nz, double dt) {
    return 0.5 * ((w1x + w2x) * nx + (w1y + w2y) * ny + (w1z + w2z) * nz) * dt;
}

/// Input of one evaluation of the linear law at an active contact (overlap > 0).
struct LinearInput {
    double nx, ny, nz;        ///< unit normal from body 1 to body 2
    double overlap;           ///< delta_n = R1 + R2 - distance > 0 [m]
    double vx, vy, vz;        ///< velocity of body 2 relative to body 1 at the contact point [m/s]
    double kn, ks;            ///< [N/m]
    double cn, cs;            ///< dashpot coefficients [N s/m]
    double friction;          ///< [-]
    bool dashpot_tension;
    double dt;                ///< [s]
    double spin = 0;          ///< rigid spin of the pair about n in this step, ((w1 + w2)/2 . n) dt [rad]
};

/// Output: the force on body 2 (body 1 gets its negative) and the energy dissipated in this step.
struct LinearOutput {
    double fx, fy, fz;        ///< [N]
    double normal_force;      ///< spring part k_n delta_n [N] (for strain energy and friction)
    double slip_energy;       ///< friction dissipation of the step [J], >= 0
    double dashpot_energy;    ///< dashpot dissipation of the step [J]
};

/// One step of the linear law. (sx, sy, sz) is the shear force history on body 2 [N], updated in
/// place: rotated into the new tangent plane (projection and rigid spin, magnitude kept, PHYSICS.md 2.1), then
/// F_s <- F_s - k_s v_t dt, then limited to mu k_n delta_n (Coulomb, PFC: the linear normal force).
/// The shear dashpot acts only while the contact sticks (PFC and LIGGGHTS both do so).
/// Written without branches (every choice is a select), so that the contact loop vectorizes; the
/// selects give the same bits as the branches would.
[[gnu::always_inline]] inline LinearOutput linear_force(const LinearInput& in, double& sx, double& sy, double& sz) {
    LinearOutput out;
    const double vn = in.vx * in.nx + in.vy * in.ny + in.vz * in.nz;  // > 0 when separating
    const double vtx = in.vx - vn * in.nx, vty = in.vy - vn * in.ny, vtz = in.vz - vn * in.nz;

    // Rotate the stored shear force into the current tangent plane with the pair's rigid spin, keeping its
    // magnitude. Every operand is computed unconditionally, then selected: the loop if-converts and vectorizes.
    double rx = sx, ry = sy, rz = sz;  // rotated old force
    rotate_tangential(rx, ry, rz, in.nx, in.ny, in.nz, in.spin);
    double tx = rx - in.ks * vtx * in.dt;
    double ty = ry - in.ks * vty * in.dt;
    double tz = rz - in.ks * vtz * in.dt;

    const double fn_spring = in.kn * in.overlap;
    const double fn_total = fn_spring - in.cn * vn;
    const double fn = (in.dashpot_tension || fn_total > 0) ? fn_total : 0.0;
    const double fn_dashpot = fn - fn_spring;

    // Coulomb: the spring is held at the limit when the trial force exceeds it; the slip displacement
    // is the part of the increment v_t dt that is not elastic (cap_spring); the shear dashpot is off while
    // slipping.
    bool slipped;
    out.slip_energy = cap_spring(tx, ty, tz, rx, ry, rz, vtx * in.dt, vty * in.dt, vtz * in.dt, in.ks,
                                 in.friction * fn_spring, slipped);
    const double cs = slipped ? 0.0 : in.cs;
    const double dx = -cs * vtx, dy = -cs * vty, dz = -cs * vtz;
    sx = tx, sy = ty, sz = tz;
    out.fx = fn * in.nx + tx + dx;
    out.fy = fn * in.ny + ty + dy;
    out.fz = fn * in.nz + tz + dz;
    out.normal_force = fn_spring;
    out.dashpot_energy = -(fn_dashpot * vn + dx * vtx + dy * vty + dz * vtz) * in.dt;
    return out;
}

/// Strain energy stored in a linear contact: (F_n^2/k_n + |F_s|^2/k_s)/2 [J] (PHYSICS.md 5).
inline double linear_strain_energy(double fn_spring, double s2, double kn, double ks) {
    return 0.5 * (fn_spring * fn_spring / kn + s2 / ks);
}

// Rolling resistance, PFC "rrlinear" (PFC 5/6 docs; Iwashita & Oda 1998, Am. Soc. Civ. Eng. J. Eng. Mech.
// 124(3):285; Ai, Chen, Rotter & Ooi 2011, Powder Technol. 206:269, their "type C" elastic-plastic model
// without the viscous part). A rolling spring between the two bodies resists their relative bending
// rotation, and a limit caps its moment:
//   kr = ks R_eff^2,   R_eff = R1 R2/(R1 + R2) (ball-ball) or R1 (ball-wall)
//   dtheta_b = (w2 - w1 - ((w2 - w1).n) n) dt       the relative rotation in the contact plane (no twist)
//   M_r <- M_r - kr dtheta_b,   |M_r| <= mu_r R_eff F_n   (F_n the linear normal force k_n delta_n)
// M_r acts on body 2 and -M_r on body 1. Like the shear force, the stored M_r is turned with the contact
// frame each step (rotate_tangential). mu_r = 0 is the plain linear model.

/// R_eff of the rolling resistance: R1 R2/(R1 + R2) for a ball pair (r2 > 0), R1 on a wall (r2 = 0).
inline double rolling_radius(double r1, double r2) { return r2 > 0 ? r1 * r2 / (r1 + r2) : r1; }

/// Rolling stiffness kr = ks R_eff^2 [N m/rad].
inline double rolling_stiffness(double ks, double r1, double r2) {
    const double r = rolling_radius(r1, r2);
    return ks * r * r;
}

/// One step of the rolling resistance. (mx, my, mz) is the rolling moment on body 2 [N m], updated in
/// place: rotated into the current contact plane with the pair's rigid spin (as the shear force), then
/// M_r <- M_r - kr (w_rel in the plane) dt, then capped at `limit` = mu_r R_eff F_n. (wx, wy, wz) is the
/// angular velocity of body 2 minus body 1 [rad/s]. Returns the energy the cap dissipated in this step
/// [J], >= 0: -1/2 (M_old + M_new) . dtheta_slip with dtheta_slip = dtheta_b + (M_new - M_old)/kr (the
/// shear slip's form, PHYSICS.md 5). Branch-free, for the vectorized contact loop.
[[gnu::always_inline]] inline double rolling_resistance(double& mx, double& my, double& mz, double nx, double ny,
                                                        double nz, double spin, double wx, double wy, double wz,
                                                        double kr, double limit, double dt) {
    double rx = mx, ry = my, rz = mz;  // rotated old moment
    rotate_tangential(rx, ry, rz, nx, ny, nz, spin);
    const double wn = wx * nx + wy * ny + wz * nz;
    const double bx = (wx - wn * nx) * dt, by = (wy - wn * ny) * dt, bz = (wz - wn * nz) * dt;  // dtheta_b
    double tx = rx - kr * bx, ty = ry - kr * by, tz = rz - kr * bz;
    bool slipped;
    const double dissipated = cap_spring(tx, ty, tz, rx, ry, rz, bx, by, bz, kr, limit, slipped);
    mx = tx, my = ty, mz = tz;
    return dissipated;
}

/// Strain energy of the rolling spring, |M_r|^2/(2 kr) [J].
inline double rolling_strain_energy(double m2, double kr) { return 0.5 * m2 / kr; }

}  // namespace topple::dem
