#pragma once
// Fluid-particle drag laws and the pressure-gradient and buoyancy forces (PHYSICS.md 7). Plain functions
// over plain numbers: the exchange loop (later) calls them per particle, and the unit tests call them with
// hand-computed values (tests/unit/test_coupling_drag.cpp).
//
// Conventions (SI units):
//  - u is the interstitial fluid velocity at the particle, v the particle velocity, U_r = u - v, and every
//    law takes |U_r| (`slip`). The drag on the particle is f_d = beta_i U_r; beta_i [kg/s] is what the laws
//    return. The fluid receives -f_d through the cell weights (void_fraction.h).
//  - Re_p = rho_f d eps |U_r| / mu, the Reynolds number of the superficial slip eps U_r, as in every CFDEM
//    drag model (`Rep = ds*voidfraction*magUr/nuf`, PHYSICS.md 7).
//  - eps > 0 is the caller's (the void fraction's floor eps_min, void_fraction.h); eps <= 1.
//  - Model A (the default, PHYSICS.md 6.1) uses beta_i as the law gives it; model B divides it by eps, as
//    CFDEM does (`if (modelType_=="B") dragCoefficient /= voidfraction`).
//  - The fluid solver uses the dynamic pressure p_d = p - rho_f g.x (DESIGN.md, "Physics conventions"), so
//    the total fluid force on a particle is f_d - V grad(p_d) - rho_f V g: buoyancy once, explicitly, and
//    never again through a hydrostatic pressure gradient (PHYSICS.md 7.3).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "topple/core/vec3.h"

namespace topple::coupling {

enum class DragLaw { di_felice, gidaspow, koch_hill, beetstra };

/// PHYSICS.md 6.1: model A (pressure shared between the phases, the default) or model B (beta / eps).
enum class Formulation { model_a, model_b };

/// Particle Reynolds number Re_p = rho_f d eps |U_r| / mu (PHYSICS.md 7).
inline double particle_reynolds(double d, double eps, double slip, double rho_f, double mu) {
    return rho_f * d * eps * slip / mu;
}

/// Di Felice's exponent with the log10 of Xu & Yu's correction (PHYSICS.md 7.1; CFDEM `DiFeliceDrag.C`):
/// chi = 3.7 - 0.65 exp(-(1.5 - log10 Re_p)^2 / 2). At Re_p = 0 it is its limit 3.7 (no log of zero).
inline double di_felice_chi(double re) {
    if (!(re > 0)) return 3.7;
    const double t = 1.5 - std::log10(re);
    return 3.7 - 0.65 * std::exp(-0.5 * t * t);
}

/// Di Felice (1994) [PHYSICS.md 7.1; CFDEM `DiFeliceDrag.C`; Di Felice, Int. J. Multiphase Flow 20:153]:
/// C_d = (0.63 + 4.8/sqrt(Re_p))^2, beta_i = (pi/8) C_d rho_f d^2 eps^(2 - chi) |U_r| (model A).
/// Written without the division by Re_p: C_d |U_r| = (0.63 sqrt|U_r| + 4.8 sqrt(mu/(rho_f d eps)))^2, since
/// |U_r|/Re_p = mu/(rho_f d eps). So |U_r| = 0 needs no guard and gives the finite limit
/// beta_i(0) = (pi/8) 4.8^2 mu d eps^(1 - 3.7) (PHYSICS.md 9, "dense bed at low Re"); a particle at rest in
/// still fluid gets a finite beta and zero drag, and beta is continuous as Re_p -> 0.
inline double di_felice_beta(double d, double eps, double slip, double rho_f, double mu) {
    const double re = particle_reynolds(d, eps, slip, rho_f, mu);
    const double chi = di_felice_chi(re);
    const double s = 0.63 * std::sqrt(slip) + 4.8 * std::sqrt(mu / (rho_f * d * eps));
    return 0.125 * std::numbers::pi * rho_f * d * d * std::pow(eps, 2.0 - chi) * s * s;
}

/// Wen & Yu's sphere drag times Re_p: C_d Re_p = 24 (1 + 0.15 Re_p^0.687) below Re_p = 1000,
/// 0.44 Re_p above (PHYSICS.md 7.2). Finite at Re_p = 0.
inline double wen_yu_cd_re(double re) { return re < 1000.0 ? 24.0 * (1.0 + 0.15 * std::pow(re, 0.687)) : 0.44 * re; }

/// The switch of Gidaspow's law between Ergun and Wen-Yu (PHYSICS.md 7.2, Gidaspow 1994; CFDEM
/// `GidaspowDrag.C` `switchingVoidfraction`).
inline constexpr double kGidaspowSwitch = 0.8;

/// Gidaspow (1994): Ergun for eps <= 0.8, Wen & Yu above [PHYSICS.md 7.2; CFDEM `GidaspowDrag.C`].
/// Per unit mixture volume beta = 150 phi^2 mu/(eps d^2) + 1.75 phi rho_f |U_r|/d (dense), or
/// (3/4) C_d eps phi rho_f |U_r| eps^-2.65 / d (dilute); per particle beta_i = V beta / phi (CFDEM
/// `betaP = beta/phi`, `dragCoefficient = Vs*betaP`). The factor phi is cancelled by hand, so eps = 1 is
/// fine. In the dilute branch C_d |U_r| = (C_d Re_p) mu/(rho_f d eps), finite at |U_r| = 0.
/// The law jumps at eps = 0.8 (PHYSICS.md 7.2); a fixed bed below 0.8 gives the Ergun equation exactly
/// (PHYSICS.md 10a).
inline double gidaspow_beta(double d, double eps, double slip, double rho_f, double mu) {
    const double volume = std::numbers::pi * d * d * d / 6.0;
    const double phi = 1.0 - eps;
    if (eps <= kGidaspowSwitch) return volume * (150.0 * phi * mu / (eps * d * d) + 1.75 * rho_f * slip / d);
    const double re = particle_reynolds(d, eps, slip, rho_f, mu);
    const double cd_slip = wen_yu_cd_re(re) * mu / (rho_f * d * eps);  // C_d |U_r|
    return volume * 0.75 * cd_slip * eps * rho_f * std::pow(eps, -2.65) / d;
}

/// Koch & Hill (2001), as in CFDEM `KochHillDrag.C` (after van Buijtenen et al. 2011) [PHYSICS.md 7.2]:
/// F0 = [1 + 3 sqrt(phi/2) + (135/64) phi ln phi + 16.14 phi] / [1 + 0.681 phi - 8.48 phi^2 + 8.16 phi^3]
/// for phi < 0.4, F0 = 10 phi/eps^3 for phi >= 0.4; F3 = 0.0673 + 0.212 phi + 0.0232/eps^5;
/// beta_i = 3 pi mu d eps^2 (F0 + F3 Re_p / 2) (the 1/2: Koch & Hill's Re uses the radius).
/// eps is clipped to [0.4, 1] first, as CFDEM clips the interpolated void fraction for this law
/// (PHYSICS.md 7.4), and the clipped value is used everywhere, Re_p included. At low Re_p and
/// phi >= 0.4 the law is 30 pi mu d phi / eps exactly (PHYSICS.md 7.2).
inline double koch_hill_beta(double d, double eps, double slip, double rho_f, double mu) {
    const double e = std::clamp(eps, 0.4, 1.0);
    const double phi = 1.0 - e;
    double f0;
    if (phi < 0.4) {
        const double phi_log_phi = phi > 0 ? phi * std::log(phi) : 0.0;  // -> 0 as phi -> 0
        f0 = (1.0 + 3.0 * std::sqrt(0.5 * phi) + (135.0 / 64.0) * phi_log_phi + 16.14 * phi) /
             (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi * phi * phi);
    } else {
        f0 = 10.0 * phi / (e * e * e);
    }
    const double f3 = 0.0673 + 0.212 * phi + 0.0232 / std::pow(e, 5);
    const double re = particle_reynolds(d, e, slip, rho_f, mu);
    return 3.0 * std::numbers::pi * mu * d * e * e * (f0 + 0.5 * f3 * re);
}

/// Beetstra, van der Hoef & Kuipers (2007), AIChE J. 53(2):489, eq. 16 [PHYSICS.md 7.2; CFDEM-PFM
/// `BeetstraDrag.C`; the same F in OpenFOAM's multiphaseEuler `Beetstra.C`]: beta_i = 3 pi mu d eps F_B,
/// F_B = 10 phi/eps^2 + eps^2 (1 + 1.5 sqrt(phi))
///       + (0.413 Re_p / (24 eps^2)) [1/eps + 3 eps phi + 8.4 Re_p^-0.343] / [1 + 10^(3 phi) Re_p^-(1+4 phi)/2].
/// The last term is evaluated multiplied through by Re_p^q, q = (1 + 4 phi)/2 > 0, so that Re_p = 0 gives
/// its limit 0 instead of inf/inf. At low Re_p the law tends to 3 pi mu d eps (10 phi/eps^2 +
/// eps^2 (1 + 1.5 sqrt(phi))) = 30 pi mu d phi/eps + 3 pi mu d eps^3 (1 + 1.5 sqrt(phi)): the second term
/// makes it eps^4 (1 + 1.5 sqrt(phi))/(10 phi) above 30 pi mu d phi/eps: 6.3 % at phi = 0.4, 1.6 % at
/// phi = 0.55 (PHYSICS.md 7.2 says the two agree; that holds exactly for Koch-Hill only).
inline double beetstra_beta(double d, double eps, double slip, double rho_f, double mu) {
    const double phi = 1.0 - eps;
    const double re = particle_reynolds(d, eps, slip, rho_f, mu);
    double f = 10.0 * phi / (eps * eps) + eps * eps * (1.0 + 1.5 * std::sqrt(std::max(phi, 0.0)));
    if (re > 0) {
        const double q = 0.5 * (1.0 + 4.0 * phi);
        const double rq = std::pow(re, q);
        const double num = re * rq * (1.0 / eps + 3.0 * eps * phi) + 8.4 * std::pow(re, 1.0 - 0.343) * rq;
        const double den = rq + std::pow(10.0, 3.0 * phi);
        f += 0.413 / (24.0 * eps * eps) * num / den;
    }
    return 3.0 * std::numbers::pi * mu * d * eps * f;
}

/// The void fraction a law actually uses: Koch-Hill's clipped value (see koch_hill_beta), else eps.
inline double law_void_fraction(DragLaw law, double eps) {
    return law == DragLaw::koch_hill ? std::clamp(eps, 0.4, 1.0) : eps;
}

/// The drag coefficient beta_i [kg/s] of one particle, f_d = beta_i (u - v): the law's model-A value,
/// divided by the void fraction for model B (by the clipped one for Koch-Hill, as CFDEM divides by the
/// value the law used).
inline double drag_coefficient(DragLaw law, Formulation form, double d, double eps, double slip, double rho_f,
                               double mu) {
    double beta = 0;
    switch (law) {
        case DragLaw::di_felice: beta = di_felice_beta(d, eps, slip, rho_f, mu); break;
        case DragLaw::gidaspow: beta = gidaspow_beta(d, eps, slip, rho_f, mu); break;
        case DragLaw::koch_hill: beta = koch_hill_beta(d, eps, slip, rho_f, mu); break;
        case DragLaw::beetstra: beta = beetstra_beta(d, eps, slip, rho_f, mu); break;
    }
    return form == Formulation::model_b ? beta / law_void_fraction(law, eps) : beta;
}

/// Drag f_d = beta_i (u - v) of one particle, with beta_i from drag_coefficient at |u - v|.
inline Vec3 drag_force(DragLaw law, Formulation form, double d, double eps, double rho_f, double mu, Vec3 u,
                       Vec3 v) {
    const Vec3 ur = u - v;
    return drag_coefficient(law, form, d, eps, norm(ur), rho_f, mu) * ur;
}

/// Pressure-gradient force f_p = -V grad(p_d) (PHYSICS.md 7.3; CFDEM `gradPForce.C`), with p_d the dynamic
/// pressure the fluid solver carries: the flow-induced part only.
inline Vec3 pressure_gradient_force(double volume, Vec3 grad_pd) { return -volume * grad_pd; }

/// The volume of a sphere of diameter d, pi d^3 / 6: the V of the forces below (one expression, so that the
/// buoyancy of the loads, of the still-water set-up and of the reported resultants are the same bits).
inline double sphere_volume_of_diameter(double d) { return std::numbers::pi / 6 * d * d * d; }

/// Buoyancy f_b = -rho_f V g (PHYSICS.md 7.3; CFDEM `Archimedes.C`), g the current gravity vector (scaled
/// by N in the centrifuge: the water is as heavy as the rock is). Added once, on the DEM side, because the
/// solver's pressure is p_d.
inline Vec3 buoyancy_force(double rho_f, double volume, Vec3 g) { return -(rho_f * volume) * g; }

/// Total fluid force on a particle (DESIGN.md): f_d + f_p + f_b = beta_i (u - v) - V grad(p_d) - rho_f V g.
/// In still fluid (u = v = 0, grad p_d = 0) this is exactly -rho_f V g.
inline Vec3 fluid_force(double beta, Vec3 u, Vec3 v, double volume, Vec3 grad_pd, double rho_f, Vec3 g) {
    return beta * (u - v) + pressure_gradient_force(volume, grad_pd) + buoyancy_force(rho_f, volume, g);
}

}  // namespace topple::coupling
