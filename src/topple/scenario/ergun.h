#pragma once
// The Ergun test of the coupling (issue 12; seed 2.6, Table 1 and Figure 3; PHYSICS.md 10a): a bed of fixed
// balls under a flow entering through the bottom of the fluid box, one superficial velocity after another, each
// run until the fluid is steady; the pressure drop between two planes in the bed beside the Ergun equation
//   dp / L = 150 mu U (1 - eps)^2 / (eps^3 d^2) + 1.75 rho_f U^2 (1 - eps) / (eps^3 d)   (Ergun 1952)
// with the bed's porosity eps measured between the planes over the fluid box's whole cross-section (the
// section the superficial velocity U is taken over), and d the balls' Sauter mean diameter sum d^3 / sum d^2.
#include <vector>

#include "topple/cfd/grid.h"
#include "topple/coupling/drag.h"
#include "topple/dem/particles.h"

namespace topple::scenario {

struct ErgunBed {
    double porosity = 0;          ///< 1 - (ball volume between the planes) / (box section x L)
    double sauter_diameter = 0;   ///< sum d^3 / sum d^2 over the balls [m]
    double length = 0;            ///< L = z_high - z_low [m]
};

/// The bed between the planes z_low and z_high over the section of `grid` (exact sphere-slab overlaps).
ErgunBed measure_ergun_bed(const dem::Particles& balls, const cfd::GridGeometry& grid, double z_low, double z_high);

/// The Ergun pressure drop [Pa] over the bed at superficial velocity U.
double ergun_pressure_drop(const ErgunBed& bed, double superficial_velocity, double density, double viscosity);

/// The Ergun equation applied cell by cell (the Gidaspow dense law is Ergun per unit volume, PHYSICS.md 7.2):
/// each vertical column of cells is a bed of the void fractions `eps` its cells hold between the planes (each
/// cell over its overlap with [z_low, z_high]), the columns in parallel under one pressure drop, their
/// superficial velocities averaging U. This is what a flow that follows the bed's porosity field at the
/// cells' scale gives: a bed looser at its sides (the mould's wall layer, the gap to the box) lets more of
/// the flow through there and drops less pressure than the Ergun equation with the mean porosity. [Pa]
double ergun_columns_pressure_drop(const cfd::GridGeometry& grid, const std::vector<double>& eps, double z_low,
                                   double z_high, double sauter_diameter, double superficial_velocity, double density,
                                   double viscosity);

/// The same with the coupling's drag law instead of Ergun's: per cell, the fixed bed's balance of model A,
/// -dp/dz = n f_d / eps with n = (1 - eps) / V and f_d = beta(d, eps, |U_r|) U_r at the interstitial slip
/// U_r = U_c / eps (PHYSICS.md 10a), the columns in parallel. What the coupled fluid should give with that
/// law on this void-fraction field; with Gidaspow it is ergun_columns_pressure_drop. [Pa]
double law_columns_pressure_drop(const cfd::GridGeometry& grid, const std::vector<double>& eps, double z_low,
                                 double z_high, double sauter_diameter, double superficial_velocity, double density,
                                 double viscosity, coupling::DragLaw law, coupling::Formulation formulation);

struct ErgunPoint {
    double superficial_velocity = 0;  ///< U [m/s]
    double pressure_drop = 0;         ///< mean p_d at z_low minus at z_high [Pa]
    double ergun_pressure_drop = 0;   ///< the Ergun equation with the measured bed [Pa]
    double ratio = 0;                 ///< pressure_drop / ergun_pressure_drop
    double ergun_columns_pressure_drop = 0;  ///< ergun_columns_pressure_drop() with the cells' void fractions [Pa]
    double ratio_columns = 0;         ///< pressure_drop / ergun_columns_pressure_drop
    double law_columns_pressure_drop = 0;  ///< law_columns_pressure_drop() with the case's drag law [Pa]
    double ratio_law = 0;             ///< pressure_drop / law_columns_pressure_drop
    double bed_porosity = 0;
    double reynolds = 0;              ///< rho_f U d / mu (superficial, PHYSICS.md 10a)
    double fluid_time = 0;            ///< fluid time this velocity took [s]
    long long fluid_steps = 0;
    bool steady = false;              ///< false: stopped by ergun.max_time
};

}  // namespace topple::scenario
