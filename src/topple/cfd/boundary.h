#pragma once
// Boundary conditions of the fluid box (PHYSICS.md 6.4), one per face of the box. This header holds
// the description (what the user asks for); boundary.cpp turns it into ghost values and boundary-face
// values of the staggered fields (how the stencils see it). The values are for the interstitial
// velocity u; the void fraction has zero normal gradient on every face.
//
//   kind              normal velocity on the face           tangential velocity        pressure p_d
//   wall              0                                     wall_velocity (no slip)    zero normal gradient
//   slip              0                                     zero normal gradient       zero normal gradient
//   velocity_inlet    superficial `velocity` into the box   0                          zero normal gradient
//   pressure_outlet   zero gradient, then projected         zero normal gradient       fixed `pressure`
//   zero_gradient     zero gradient (not projected, see     zero normal gradient       zero normal gradient
//                     below)
//
// zero_gradient fixes no pressure: the flux through it is the one extrapolated from the faces inside.
// With a pressure outlet elsewhere the outlet takes up any imbalance; with only velocity faces (the
// pressure reference is then the mean, PHYSICS.md 6.4) the step shifts the zero_gradient faces' flux by
// one value per unit area so that the box's net outflow matches the change of fluid volume inside.
#include <array>
#include <string>

#include "topple/core/vec3.h"
#include "topple/cfd/field.h"

namespace topple::cfd {

enum class BoundaryKind { wall, slip, velocity_inlet, pressure_outlet, zero_gradient };

/// The six faces of the box; the index is 2 * axis + side (side 0: the minus face).
enum class BoxFace { x_minus = 0, x_plus, y_minus, y_plus, z_minus, z_plus };
constexpr int face_number(int axis, int side) { return 2 * axis + side; }

struct FaceBoundary {
    BoundaryKind kind = BoundaryKind::wall;
    /// velocity_inlet: superficial velocity eps*u normal to the face, positive into the box [m/s].
    double velocity = 0;
    /// velocity_inlet: the velocity rises linearly from 0 to `velocity` over this time (0: at once) [s].
    double ramp_time = 0;
    /// pressure_outlet: the dynamic pressure p_d on the face [Pa].
    double pressure = 0;
    /// wall: the velocity of a moving wall (a lid); only its components along the face count [m/s].
    Vec3 wall_velocity{};
};

using BoxBoundaries = std::array<FaceBoundary, 6>;

/// Whether the face fixes the pressure (a Dirichlet condition in the pressure equation).
constexpr bool fixes_pressure(BoundaryKind k) { return k == BoundaryKind::pressure_outlet; }
/// Whether the normal velocity on the face is given by the condition (not computed).
constexpr bool fixes_normal_velocity(BoundaryKind k) {
    return k == BoundaryKind::wall || k == BoundaryKind::slip || k == BoundaryKind::velocity_inlet;
}
/// The inlet's superficial velocity at time t (the ramp applied), positive into the box.
double inlet_velocity(const FaceBoundary& b, double t);
std::string to_string(BoundaryKind k);

// ---- how the conditions fill the staggered fields (boundary.cpp) ----

/// Ghost cells of a cell-centred field (the void fraction): zero normal gradient, ghost = nearest cell.
void fill_zero_gradient_ghosts(PaddedField& f);

/// Tangential ghosts of velocity component a (the field of faces normal to a): for every axis d != a and
/// both sides, the ghost layer beyond the face, so that the face value is the condition's: wall u_a =
/// wall_velocity[a] (ghost = 2 U_w - inside), inlet 0 (ghost = -inside), others zero gradient
/// (ghost = inside).
void fill_tangential_ghosts(PaddedField& u_a, int a, const BoxBoundaries& faces);

}  // namespace topple::cfd
