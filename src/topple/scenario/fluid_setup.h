#pragma once
// The case's [fluid] (config/case.h FluidSection) as the fluid solver's and the coupling's settings: the one
// place that translates them, as build_system does for the DEM.
#include "topple/cfd/fluid_solver.h"
#include "topple/config/case.h"
#include "topple/coupling/fluid_coupling.h"

namespace topple::scenario {

/// The fluid box [min, max] cut into cells[0] x cells[1] x cells[2] equal cells.
cfd::GridGeometry fluid_grid(const FluidSection& f);
cfd::FluidSettings fluid_settings(const FluidSection& f);
coupling::CouplingSettings coupling_settings(const FluidSection& f);
/// The coupling of a case with [fluid], not yet initialised.
coupling::FluidCoupling make_fluid_coupling(const Case& c);

}  // namespace topple::scenario
