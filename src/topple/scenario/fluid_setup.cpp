#include "topple/scenario/fluid_setup.h"

namespace topple::scenario {

cfd::GridGeometry fluid_grid(const FluidSection& f) {
    cfd::GridGeometry g;
    g.origin = f.min;
    for (int k = 0; k < 3; ++k) {
        g.cells[k] = static_cast<int>(f.cells[static_cast<std::size_t>(k)]);
        g.spacing[k] = (f.max[k] - f.min[k]) / static_cast<double>(g.cells[k]);
    }
    return g;
}

cfd::FluidSettings fluid_settings(const FluidSection& f) {
    cfd::FluidSettings s;
    s.fluid.density = f.density;
    s.fluid.viscosity = f.viscosity;
    s.formulation = f.formulation == FluidFormulation::model_a ? cfd::Formulation::model_a : cfd::Formulation::model_b;
    s.hybrid_advection = f.advection == FluidAdvection::hybrid;
    s.upwind_fraction = f.advection == FluidAdvection::upwind ? 1.0 : 0.0;
    s.pressure_tolerance = f.pressure_tolerance;
    s.pressure_max_iterations = static_cast<int>(f.pressure_max_iterations);
    s.pressure_preconditioner = f.pressure_jacobi ? cfd::Preconditioner::jacobi : cfd::Preconditioner::incomplete_cholesky;
    for (std::size_t k = 0; k < 6; ++k) {
        const FluidBoundarySpec& b = f.boundary[k];
        cfd::FaceBoundary& face = s.faces[k];  // both in the order x-, x+, y-, y+, z-, z+
        switch (b.type) {
            case FluidBoundaryType::wall: face.kind = cfd::BoundaryKind::wall; break;
            case FluidBoundaryType::slip: face.kind = cfd::BoundaryKind::slip; break;
            case FluidBoundaryType::velocity_inlet: face.kind = cfd::BoundaryKind::velocity_inlet; break;
            case FluidBoundaryType::pressure_outlet: face.kind = cfd::BoundaryKind::pressure_outlet; break;
            case FluidBoundaryType::zero_gradient: face.kind = cfd::BoundaryKind::zero_gradient; break;
        }
        face.velocity = b.velocity;
        face.ramp_time = b.ramp_time;
        face.pressure = b.pressure;
    }
    return s;
}

coupling::CouplingSettings coupling_settings(const FluidSection& f) {
    coupling::CouplingSettings s;
    switch (f.drag) {
        case DragLaw::di_felice: s.drag = coupling::DragLaw::di_felice; break;
        case DragLaw::gidaspow: s.drag = coupling::DragLaw::gidaspow; break;
        case DragLaw::koch_hill: s.drag = coupling::DragLaw::koch_hill; break;
        case DragLaw::beetstra: s.drag = coupling::DragLaw::beetstra; break;
    }
    s.interval = f.coupling_interval;
    s.max_courant = f.max_courant;
    s.void_fraction_min = f.void_fraction_min;
    return s;
}

coupling::FluidCoupling make_fluid_coupling(const Case& c) {
    return coupling::FluidCoupling(fluid_grid(c.fluid), fluid_settings(c.fluid), coupling_settings(c.fluid));
}

}  // namespace topple::scenario
