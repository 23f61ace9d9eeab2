// Validation: energy conservation and the energy ledger (PHYSICS.md 5).
//
// Reference: a conservative system (linear springs, no friction, no dashpot, no local damping)
// conserves E = E_k + E_strain - W_body - W_wall (W_body = sum m g.dx, the work of gravity, i.e. minus
// the potential energy change; W_wall = 0 for walls at rest). Velocity Verlet is symplectic: the
// energy error stays bounded, O((omega dt)^2), with no drift (Hairer, Lubich & Wanner, "Geometric
// numerical integration", 2006). Here ~200 steps per ball-ball contact.
// Checked: over 1e5 steps, at every sampled step, |E(t) - E(0)| / E(0) <= 1e-4 computed directly from
// the state (kinetic + strain) and the work integrals, and energy().residual / E(0) <= 1e-4.
//
// With friction, dashpots and local damping the ledger must close (PHYSICS.md 5): stored + dissipated
// = initial + work in, |residual| / (initial + body work + wall work) < 1%, with every dissipated
// term (slip, dashpot, local damping) >= 0. Measured separately (same set-up, 40000 steps), the
// residual / input is 6.8e-5 with friction only, 7.0e-6 with local damping only, 1.2e-5 with the
// piston only, and 1.9e-3 with dashpots only: the dashpot term is first order in dt (halving dt gives
// 9.4e-4), since the dashpot force and its power both use the half-step velocity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include "topple/dem/walls.h"
#include "validation_helpers.h"

using namespace topple;
using namespace topple::dem;

namespace {

constexpr double kRadius = 0.01;
constexpr double kDensity = 2500.0;
constexpr double kKn = 1e5;
constexpr double kBox = 0.1;  // cube [0, kBox]^3

// Uniform in [lo, hi) from mt19937_64's raw output (portable, unlike std::uniform_real_distribution).
double uniform(std::mt19937_64& g, double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(g() >> 11) * 0x1.0p-53;
}

/// 4 x 4 x 4 balls on a lattice in a closed box, radii in [0.8, 1] kRadius, random velocities.
DemSystem gas(const LinearModel& model, Vec3 gravity, double dt, double speed, std::uint64_t seed) {
    DemSystem sys;
    const double margin = 0.01;
    sys.settings = validation::fixed_step_settings(dt, gravity, {-margin, -margin, -margin},
                                                   {kBox + margin, kBox + margin, kBox + margin}, 0.1 * kRadius);
    sys.settings.contact = model;
    sys.walls = box_walls("box", {0, 0, 0}, {kBox, kBox, kBox}, {0, 0, 0}, model);
    std::mt19937_64 g(seed);
    const int per_side = 4;
    const double spacing = kBox / per_side;
    long long id = 0;
    for (int i = 0; i < per_side; ++i)
        for (int j = 0; j < per_side; ++j)
            for (int k = 0; k < per_side; ++k) {
                const Vec3 pos{(i + 0.5) * spacing, (j + 0.5) * spacing, (k + 0.5) * spacing};
                const Vec3 vel{uniform(g, -speed, speed), uniform(g, -speed, speed), uniform(g, -speed, speed)};
                const Vec3 omega{uniform(g, -10, 10), uniform(g, -10, 10), uniform(g, -10, 10)};
                sys.balls.add(id++, pos, vel, omega, kRadius * uniform(g, 0.8, 1.0), kDensity);
            }
    sys.initialize();
    return sys;
}

/// Smallest ball-ball contact duration pi sqrt(m_c / k_n) (two of the smallest balls).
double min_contact_time() {
    const double m = validation::sphere_mass(0.8 * kRadius, kDensity);
    return 3.14159265358979323846 * std::sqrt(0.5 * m / kKn);
}

struct Drift {
    double max_direct = 0, max_residual = 0;
    long long collisions = 0;
};

Drift conservative_run(Vec3 gravity) {
    const LinearModel model = validation::linear_model(kKn, 0.5 * kKn, 0.0);  // frictionless, no dashpot
    const double dt = min_contact_time() / 200.0;
    DemSystem sys = gas(model, gravity, dt, 0.5, 12345);
    const double e0 = sys.energy_ledger.initial;
    Drift d;
    const long long steps = 100000;
    std::size_t contacts_prev = 0;
    for (long long s = 1; s <= steps; ++s) {
        sys.step();
        if (s % 50 != 0) continue;
        const EnergyReport e = sys.energy();
        const double direct = e.kinetic_translation + e.kinetic_rotation + e.strain - e.body_work - e.wall_work;
        d.max_direct = std::max(d.max_direct, std::fabs(direct - e0) / e0);
        d.max_residual = std::max(d.max_residual, std::fabs(e.residual) / e0);
        const std::size_t c = sys.active_contacts() + sys.active_wall_contacts();
        if (c > contacts_prev) d.collisions += static_cast<long long>(c - contacts_prev);
        contacts_prev = c;
    }
    const EnergyReport e = sys.energy();
    std::printf("  E(0) = %.6e J, at the end: E_k = %.6e, E_strain = %.3e, W_body = %.6e, W_wall = %.3e, slip = "
                "%.3e, dashpot = %.3e, local = %.3e J; ~%lld contacts formed, %lld steps, dt = %.3e s\n",
                e0, e.kinetic_translation + e.kinetic_rotation, e.strain, e.body_work, e.wall_work, e.slip, e.dashpot,
                e.local_damping, d.collisions, steps, dt);
    return d;
}

}  // namespace

TEST(Energy, ConservedWithoutGravity) {
    const Drift d = conservative_run({0, 0, 0});
    std::printf("no gravity: max |E - E(0)|/E(0) = %.3e (direct), max |residual|/E(0) = %.3e (tolerance 1e-4)\n",
                d.max_direct, d.max_residual);
    EXPECT_LE(d.max_direct, 1e-4);
    EXPECT_LE(d.max_residual, 1e-4);
    EXPECT_GT(d.collisions, 100);
}

TEST(Energy, ConservedWithGravity) {
    const Drift d = conservative_run({0, 0, -9.81});
    std::printf("gravity: max |E - E(0)|/E(0) = %.3e (direct), max |residual|/E(0) = %.3e (tolerance 1e-4)\n",
                d.max_direct, d.max_residual);
    EXPECT_LE(d.max_direct, 1e-4);
    EXPECT_LE(d.max_residual, 1e-4);
    EXPECT_GT(d.collisions, 100);
}

// Friction, dashpots, local damping, gravity and a moving wall (a piston pushes the x-max wall in by
// 1 cm, then stops): every dissipated term is >= 0 and the ledger closes within 1% of the energy put in.
TEST(Energy, LedgerClosesWithDissipation) {
    LinearModel model = validation::linear_model(kKn, 0.5 * kKn, 0.5);
    model.dashpot = Dashpot::critical;
    model.damping_normal = 0.2;
    model.damping_shear = 0.2;
    const double dt = min_contact_time() / 200.0;
    DemSystem sys = gas(model, {0, 0, -9.81}, dt, 0.5, 777);
    sys.settings.local_damping = 0.1;
    Wall* piston = nullptr;
    for (Wall& w : sys.walls)
        if (w.name == "box.xmax") piston = &w;
    ASSERT_NE(piston, nullptr);
    const double piston_speed = 0.2, piston_time = 0.05;
    piston->velocity = {-piston_speed, 0, 0};
    double worst = 0;
    const long long steps = 40000;
    for (long long s = 1; s <= steps; ++s) {
        sys.step();
        if (sys.time >= piston_time) piston->velocity = {0, 0, 0};
        if (s % 100 != 0) continue;
        const EnergyReport e = sys.energy();
        const double put_in = sys.energy_ledger.initial + e.body_work + e.wall_work;
        worst = std::max(worst, std::fabs(e.residual) / put_in);
        ASSERT_GE(e.slip, 0);
        ASSERT_GE(e.dashpot, 0);
        ASSERT_GE(e.local_damping, 0);
    }
    const EnergyReport e = sys.energy();
    const double put_in = sys.energy_ledger.initial + e.body_work + e.wall_work;
    std::printf("initial %.4e + body work %.4e + wall work %.4e = %.4e J put in; stored: kinetic %.4e, strain %.4e; "
                "dissipated: slip %.4e, dashpot %.4e, local damping %.4e; residual %.3e J = %.3e of the input "
                "(worst over the run %.3e, tolerance 1e-2)\n",
                sys.energy_ledger.initial, e.body_work, e.wall_work, put_in, e.kinetic_translation + e.kinetic_rotation,
                e.strain, e.slip, e.dashpot, e.local_damping, e.residual, std::fabs(e.residual) / put_in, worst);
    EXPECT_LT(worst, 0.01);
    EXPECT_GT(e.slip, 0);
    EXPECT_GT(e.dashpot, 0);
    EXPECT_GT(e.local_damping, 0);
    EXPECT_GT(e.wall_work, 0);  // the piston pushed the balls
}

// Gravity changed mid-run through DemSystem::set_gravity (PHYSICS.md 5: the ledger must close across it). A
// bed of the 64 balls with friction 0.5, settled by relax() under local damping 0.7 (unbalanced ratio < 1e-3)
// and made step 0 at rest by restart_at_rest() (the ledger's residual is then exactly 0); then local damping
// 0.3. Gravity is doubled after 2,000 steps at rest and the bed settles again (20,000 steps). Reference: the
// same settled bed restarted at rest under double gravity (the same event, with no change of g inside the
// run). The ledger closes as well across the change as in the reference (measured: 2.141e-4 and 2.139e-4 of
// the input, the bed's own oscillation). For comparison, the same change made by assigning settings.gravity
// directly (the next half kick then still uses m g_old) is printed: 2.157e-4.
TEST(Energy, LedgerClosesAcrossAGravityChange) {
    LinearModel model = validation::linear_model(kKn, 0.5 * kKn, 0.5);
    const double dt = min_contact_time() / 200.0;
    DemSystem bed = gas(model, {0, 0, -9.81}, dt, 0.0, 4242);
    bed.settings.local_damping = 0.7;  // to settle
    const long long relax_steps = bed.relax(1e-3, 400000);
    ASSERT_LT(bed.unbalanced_force_ratio(), 1e-3);
    bed.settings.local_damping = 0.3;
    bed.restart_at_rest();
    ASSERT_EQ(bed.step_index, 0);
    ASSERT_EQ(bed.energy().residual, 0.0);
    ASSERT_EQ(bed.balls.vz[0], 0.0);
    const Vec3 g2{0, 0, -19.62};

    DemSystem reference = bed;
    reference.set_gravity(g2);
    reference.restart_at_rest();
    DemSystem changed = bed, edited = bed;
    for (int k = 0; k < 2000; ++k) changed.step(), edited.step();
    changed.set_gravity(g2);
    edited.settings.gravity = g2;

    auto worst_residual = [](DemSystem& s, long long steps) {
        double worst = 0;
        for (long long k = 1; k <= steps; ++k) {
            s.step();
            if (k % 100 != 0) continue;
            const EnergyReport e = s.energy();
            const double put_in = s.energy_ledger.initial + e.body_work + e.wall_work;
            worst = std::max(worst, std::fabs(e.residual) / put_in);
        }
        return worst;
    };
    const double w_reference = worst_residual(reference, 20000);
    const double w_changed = worst_residual(changed, 20000);
    const double w_edited = worst_residual(edited, 20000);
    const EnergyReport e = changed.energy();
    std::printf("settled in %lld steps; after doubling g: body work %.4e J, local damping %.4e J, slip %.4e J; worst "
                "|residual|/input: %.3e (set_gravity), %.3e (reference: restarted under 2 g), %.3e (settings.gravity "
                "assigned)\n",
                relax_steps, e.body_work, e.local_damping, e.slip, w_changed, w_reference, w_edited);
    EXPECT_GT(e.body_work, 0);
    EXPECT_LE(w_changed, 1.1 * w_reference + 1e-9);
}
