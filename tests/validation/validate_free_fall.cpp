// Validation: a ball in free fall (ballistic flight under a constant gravity, no contact).
//
// Reference: Newtonian mechanics, x(t) = x0 + v0 t + g t^2 / 2, v(t) = v0 + g t, omega constant. The
// velocity Verlet scheme (PHYSICS.md 1.2) integrates a constant force exactly, so the simulated state
// matches these to round-off at every step. The work of gravity sum m g.dx equals m g.(x - x0) and
// the energy E_k - W_body stays at its initial value E(0) (both errors taken relative to E(0)).
// Tolerance: 1e-10 relative (round-off of ~1e4 steps), on the displacement and the velocity change.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;

TEST(FreeFall, ExactParabolaWithVelocityVerlet) {
    const Vec3 g{0.3, -0.2, -9.81}, x0{0.1, -0.2, 0.3}, v0{1.0, 2.0, 3.0}, w0{5.0, -3.0, 1.0};
    const double dt = 1e-4, radius = 0.01, density = 2500.0;
    const long long steps = 10000;
    DemSystem sys;
    sys.settings = validation::fixed_step_settings(dt, g, {-10, -10, -10}, {10, 10, 10}, 0.1 * radius);
    sys.settings.contact = validation::linear_model(1e5, 1e5, 0.5);
    sys.balls.add(0, x0, v0, w0, radius, density);
    sys.initialize();
    const double mass = sys.balls.mass[0];
    const double e0 = sys.energy_ledger.initial;

    double worst_x = 0, worst_v = 0, worst_w = 0, worst_e = 0;
    for (long long s = 1; s <= steps; ++s) {
        sys.step();
        const double t = static_cast<double>(s) * dt;
        const Vec3 disp = v0 * t + 0.5 * t * t * g;  // analytic x - x0
        const Vec3 dv = t * g;                        // analytic v - v0
        worst_x = std::max(worst_x, norm((sys.balls.position(0) - x0) - disp) / norm(disp));
        worst_v = std::max(worst_v, norm((sys.balls.velocity(0) - v0) - dv) / norm(dv));
        worst_w = std::max(worst_w, norm(sys.balls.angular_velocity(0) - w0) / norm(w0));
        const EnergyReport e = sys.energy();
        const double work = mass * dot(g, disp);
        worst_e = std::max(worst_e, std::fabs(e.body_work - work) / e0);  // work crosses 0 at t ~ 0.6 s: scale by E(0)
        worst_e = std::max(worst_e, std::fabs(e.kinetic_translation + e.kinetic_rotation - e.body_work - e0) / e0);
    }
    const double t = static_cast<double>(steps) * dt;
    const Vec3 x_end = x0 + v0 * t + 0.5 * t * t * g;
    std::printf("after %lld steps (t = %.4f s): z = %.15f m (analytic %.15f); worst relative error over the run: "
                "displacement %.2e, velocity change %.2e, angular velocity %.2e, gravity work and energy %.2e "
                "(tolerance 1e-10)\n",
                steps, t, sys.balls.z[0], x_end.z, worst_x, worst_v, worst_w, worst_e);
    EXPECT_LT(worst_x, 1e-10);
    EXPECT_LT(worst_v, 1e-10);
    EXPECT_LT(worst_w, 1e-14);
    EXPECT_LT(worst_e, 1e-10);
}
