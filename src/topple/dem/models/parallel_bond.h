#pragma once
// PFC "linearpbond" parallel bond (PHYSICS.md 3; Potyondy & Cundall 2004): a finite-size elastic
// cylinder between two balls, in parallel with the linear contact of linear.h. It carries tension,
// shear, bending and twist, accumulated incrementally from zero at installation, until it breaks in
// tension or in shear. Plain functions over plain data, 3D only; no engine integration here: the
// contact loop calls parallel_bond_update, adds parallel_bond_load to the linear force, and removes
// the bond when the update reports a breakage.
//
// Sign convention (PHYSICS.md, one convention throughout): the normal force fn is positive in
// COMPRESSION (PFC 5/6 uses tension positive). Stresses sigma are positive in tension.
#include <cmath>
#include <numbers>

#include "topple/dem/models/linear.h"  // rotate_tangential: the bond's loads turn with the frame as F_s does

namespace topple::dem {

/// The parameters of the parallel bond assigned to a class of contacts (PFC names in brackets).
struct ParallelBondModel {
    double radius_multiplier = 1;    ///< lambda-bar [-] (pb_rmul)
    double emod = 0;                 ///< bond effective modulus E-bar* [Pa] (pb_emod)
    double kratio = 1;               ///< kappa-bar* = kn-bar/ks-bar [-] (pb_kratio)
    double tensile_strength = 0;     ///< sigma-bar_c [Pa] (pb_ten)
    double cohesion = 0;             ///< c-bar [Pa] (pb_coh)
    double friction_angle = 0;       ///< phi-bar [rad] (pb_fa, which PFC gives in degrees)
    double moment_contribution = 1;  ///< beta-bar in [0, 1] [-] (pb_mcf)
};

/// Cross-section of the bond cylinder (3D).
struct BondGeometry {
    double radius;   ///< R-bar [m]
    double area;     ///< A-bar [m^2]
    double inertia;  ///< I-bar, second moment of area about a diameter [m^4]
    double polar;    ///< J-bar, polar moment of area [m^4]
};

/// Bond geometry of a ball pair (PHYSICS.md 3.1; Potyondy & Cundall 2004 Eq. 4):
/// R-bar = lambda-bar min(R1, R2), A = pi R-bar^2, I = pi R-bar^4/4, J = pi R-bar^4/2.
inline BondGeometry bond_geometry(const ParallelBondModel& m, double r1, double r2) {
    const double r = m.radius_multiplier * std::fmin(r1, r2);
    const double r2sq = r * r;
    return {r, std::numbers::pi * r2sq, std::numbers::pi * r2sq * r2sq / 4.0,
            std::numbers::pi * r2sq * r2sq / 2.0};
}

/// Bond stiffnesses per unit area [Pa/m] (stress per displacement).
struct BondStiffness {
    double kn, ks;
};

/// Deformability stiffness of the bond (PHYSICS.md 3.2; PFC pb_emod, pb_kratio):
/// kn-bar = E-bar*/L with L = R1 + R2, ks-bar = kn-bar/kappa-bar*.
inline BondStiffness parallel_bond_stiffness(const ParallelBondModel& m, double r1, double r2) {
    const double kn = m.emod / (r1 + r2);
    return {kn, kn / m.kratio};
}

/// The loads carried by an intact bond, all zero at installation. Vectors are in global axes.
struct BondState {
    double fn;             ///< normal force [N], positive in compression (on ball 2 it acts along +n)
    double fsx, fsy, fsz;  ///< shear force on ball 2 [N], normal to n
    double mtx, mty, mtz;  ///< twisting moment on ball 2 [N m], along n
    double mbx, mby, mbz;  ///< bending moment on ball 2 [N m], normal to n
};

enum class BondBreak { none, tension, shear };

/// Maximum stresses in the bond (PHYSICS.md 3.4; Potyondy & Cundall 2004 Eq. 7 with beta-bar,
/// PFC linearpbond pb_mcf), tension positive.
struct BondStress {
    double sigma;     ///< sigma-bar = -fn/A + beta |M_b| R/I, maximum tensile stress [Pa]
    double tau;       ///< tau-bar = |F_s|/A + beta |M_t| R/J, maximum shear stress [Pa]
    double sigma_n;   ///< -fn/A, normal stress from the normal force alone [Pa]
};

inline BondStress parallel_bond_stress(const BondState& s, const ParallelBondModel& m, const BondGeometry& g) {
    const double fs = std::sqrt(s.fsx * s.fsx + s.fsy * s.fsy + s.fsz * s.fsz);
    const double mt = std::sqrt(s.mtx * s.mtx + s.mty * s.mty + s.mtz * s.mtz);
    const double mb = std::sqrt(s.mbx * s.mbx + s.mby * s.mby + s.mbz * s.mbz);
    const double beta = m.moment_contribution;
    const double sigma_n = -s.fn / g.area;
    return {sigma_n + beta * mb * g.radius / g.inertia, fs / g.area + beta * mt * g.radius / g.polar, sigma_n};
}

/// Strength check (PHYSICS.md 3.5; PFC linearpbond): tension if sigma-bar >= sigma-bar_c; else shear
/// if tau-bar >= c-bar - sigma_n tan(phi-bar), with sigma_n = -fn/A (tension positive, bending not
/// included) capped at sigma-bar_c; else intact.
/// The same with the strengths given one by one and tan(phi-bar) precomputed (the contact loop's form).
inline BondBreak parallel_bond_check(const BondStress& st, double tensile_strength, double cohesion,
                                     double tan_friction) {
    if (st.sigma >= tensile_strength) return BondBreak::tension;
    const double tau_c = cohesion - std::fmin(st.sigma_n, tensile_strength) * tan_friction;
    if (st.tau >= tau_c) return BondBreak::shear;
    return BondBreak::none;
}

inline BondBreak parallel_bond_check(const BondStress& st, const ParallelBondModel& m) {
    return parallel_bond_check(st, m.tensile_strength, m.cohesion, std::tan(m.friction_angle));
}

/// One step of the parallel bond (PHYSICS.md 3.3; Potyondy & Cundall 2004 Eqs 5-6; PFC linearpbond).
/// (nx, ny, nz): current unit normal from ball 1 to ball 2; (vx, vy, vz): velocity of ball 2 relative
/// to ball 1 at the contact point [m/s]; (wx, wy, wz): angular velocity of ball 2 minus ball 1
/// [rad/s]; kn_bar, ks_bar [Pa/m]; dt [s]; spin: the rigid spin of the pair about n in this step,
/// ((w1 + w2)/2 . n) dt [rad], from the absolute angular velocities of both balls.
///  1. Rotate the stored loads into the new frame (PHYSICS.md 2.1, 3.3: like F_s of the linear contact):
///     F_s and M_b are projected onto the plane normal to n, turned about n by the spin, and keep their
///     magnitudes (rotate_tangential); M_t keeps its signed component along the new n.
///  2. Increments: d_n = -(v.n) dt (closing positive), F_n += kn A d_n; F_s -= ks A v_t dt;
///     dtheta = w dt = dtheta_t + dtheta_b (twist along n, bend normal to n);
///     M_t -= ks J dtheta_t, M_b -= kn I dtheta_b.
///  3. Stresses and strength (parallel_bond_stress, parallel_bond_check).
/// Returns the failure mode. The state is left as it was at breakage (not zeroed), so that the caller
/// can record the released energy (parallel_bond_strain_energy) before it removes the bond.
/// Steps 1 and 2 of parallel_bond_update: the loads of the bond after this step's rotation and increments.
inline void parallel_bond_increment(BondState& s, const BondGeometry& g, double kn_bar, double ks_bar, double nx,
                                    double ny, double nz, double vx, double vy, double vz, double wx, double wy,
                                    double wz, double dt, double spin = 0) {
    // 1. Rotation into the current contact frame, with the pair's rigid spin.
    rotate_tangential(s.fsx, s.fsy, s.fsz, nx, ny, nz, spin);
    rotate_tangential(s.mbx, s.mby, s.mbz, nx, ny, nz, spin);
    const double mt_along = s.mtx * nx + s.mty * ny + s.mtz * nz;
    s.mtx = mt_along * nx, s.mty = mt_along * ny, s.mtz = mt_along * nz;

    // 2. Force increments.
    const double vn = vx * nx + vy * ny + vz * nz;  // > 0 when separating
    const double kna = kn_bar * g.area, ksa = ks_bar * g.area;
    s.fn += kna * (-vn * dt);
    s.fsx -= ksa * (vx - vn * nx) * dt;
    s.fsy -= ksa * (vy - vn * ny) * dt;
    s.fsz -= ksa * (vz - vn * nz) * dt;

    // Moment increments: twist along n, bending normal to n.
    const double wn = wx * nx + wy * ny + wz * nz;
    const double ksj = ks_bar * g.polar, kni = kn_bar * g.inertia;
    s.mtx -= ksj * wn * nx * dt;
    s.mty -= ksj * wn * ny * dt;
    s.mtz -= ksj * wn * nz * dt;
    s.mbx -= kni * (wx - wn * nx) * dt;
    s.mby -= kni * (wy - wn * ny) * dt;
    s.mbz -= kni * (wz - wn * nz) * dt;
}

inline BondBreak parallel_bond_update(BondState& s, const ParallelBondModel& m, const BondGeometry& g,
                                      double kn_bar, double ks_bar, double nx, double ny, double nz,
                                      double vx, double vy, double vz, double wx, double wy, double wz,
                                      double dt, double spin = 0) {
    parallel_bond_increment(s, g, kn_bar, ks_bar, nx, ny, nz, vx, vy, vz, wx, wy, wz, dt, spin);
    // 3. Strength.
    return parallel_bond_check(parallel_bond_stress(s, m, g), m);
}

/// Force and moment of the bond on ball 2 (ball 1 gets the negatives, plus its own lever-arm moment
/// (x_c - x_1) x (-F), PHYSICS.md 2.2 and 3.3): F = fn n + F_s, M = M_t + M_b.
struct BondLoad {
    double fx, fy, fz;  ///< [N]
    double mx, my, mz;  ///< [N m]
};

inline BondLoad parallel_bond_load(const BondState& s, double nx, double ny, double nz) {
    return {s.fn * nx + s.fsx, s.fn * ny + s.fsy, s.fn * nz + s.fsz,
            s.mtx + s.mbx, s.mty + s.mby, s.mtz + s.mbz};
}

/// Strain energy stored in the bond [J] (PHYSICS.md 5, PFC epbstrain):
/// (F_n^2/(A kn) + |F_s|^2/(A ks) + |M_t|^2/(J ks) + |M_b|^2/(I kn))/2. At breakage it is the
/// released energy.
inline double parallel_bond_strain_energy(const BondState& s, const BondGeometry& g, double kn_bar, double ks_bar) {
    const double fs2 = s.fsx * s.fsx + s.fsy * s.fsy + s.fsz * s.fsz;
    const double mt2 = s.mtx * s.mtx + s.mty * s.mty + s.mtz * s.mtz;
    const double mb2 = s.mbx * s.mbx + s.mby * s.mby + s.mbz * s.mbz;
    return 0.5 * (s.fn * s.fn / (g.area * kn_bar) + fs2 / (g.area * ks_bar) + mt2 / (g.polar * ks_bar) +
                  mb2 / (g.inertia * kn_bar));
}

}  // namespace topple::dem
