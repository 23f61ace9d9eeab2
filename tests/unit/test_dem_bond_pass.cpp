// The engine's vectorized bond pass (dem_bonds.cpp, evaluate_staged_bonds) restates the parallel-bond law
// inline, in lanes; this checks that it gives the bits of the scalar law (models/parallel_bond.h:
// bond_geometry, parallel_bond_stiffness, pair_spin, parallel_bond_increment, parallel_bond_stress,
// parallel_bond_check) on 400 random bonded pairs over three steps, loaded in every direction, with random
// strengths so that some bonds break in tension, some in shear and the rest stay (issue 13).
// The reference repeats the engine's kinematics (the first half kick and drift of velocity Verlet, then the
// pair's normal, lever arms and relative contact velocity, PHYSICS.md 1.2, 2.2) in the same operations.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <utility>

#include "topple/dem/dem_system.h"

using namespace topple;
using namespace topple::dem;

namespace {

constexpr double kDt = 1e-6;
constexpr int kPairs = 400;

struct Kin {
    double x, y, z, r, vx, vy, vz, wx, wy, wz;
};

/// Ball b as the next force evaluation sees it: after the first half kick and the drift.
Kin predicted(const Particles& p, std::size_t b) {
    const double h = 0.5 * kDt, im = p.inv_mass[b], ii = p.inv_inertia[b];
    Kin k;
    k.vx = p.vx[b] + h * p.fx[b] * im, k.vy = p.vy[b] + h * p.fy[b] * im, k.vz = p.vz[b] + h * p.fz[b] * im;
    k.wx = p.wx[b] + h * p.tx[b] * ii, k.wy = p.wy[b] + h * p.ty[b] * ii, k.wz = p.wz[b] + h * p.tz[b] * ii;
    k.x = p.x[b] + kDt * k.vx, k.y = p.y[b] + kDt * k.vy, k.z = p.z[b] + kDt * k.vz;
    k.r = p.radius[b];
    return k;
}

struct Expected {
    BondState state;
    BondBreak mode;
};

/// The scalar law on bond k of the table, with the kinematics of the step to come.
Expected scalar_law(const DemSystem& sys, std::size_t k) {
    const BondTable& t = sys.bonds;
    const Kin A = predicted(sys.balls, t.i[k]), B = predicted(sys.balls, t.j[k]);
    const double ex = B.x - A.x, ey = B.y - A.y, ez = B.z - A.z;
    const double d = std::sqrt(ex * ex + ey * ey + ez * ez);
    const double nx = ex / d, ny = ey / d, nz = ez / d;
    const double overlap = A.r + B.r - d;
    const double la = A.r - 0.5 * overlap, lb = B.r - 0.5 * overlap;
    const double qx = la * A.wx + lb * B.wx, qy = la * A.wy + lb * B.wy, qz = la * A.wz + lb * B.wz;
    const double vx = (B.vx - A.vx) - (qy * nz - qz * ny);
    const double vy = (B.vy - A.vy) - (qz * nx - qx * nz);
    const double vz = (B.vz - A.vz) - (qx * ny - qy * nx);
    const ParallelBondModel& m = sys.settings.bond;
    const BondGeometry g = bond_geometry(m, A.r, B.r);
    const BondStiffness s = parallel_bond_stiffness(m, A.r, B.r);
    Expected e{t.state(k), BondBreak::none};
    const double spin = pair_spin(A.wx, A.wy, A.wz, B.wx, B.wy, B.wz, nx, ny, nz, kDt);
    parallel_bond_increment(e.state, g, s.kn, s.ks, nx, ny, nz, vx, vy, vz, B.wx - A.wx, B.wy - A.wy, B.wz - A.wz,
                            kDt, spin);
    e.mode = parallel_bond_check(parallel_bond_stress(e.state, m, g), t.tensile_strength[k], t.cohesion[k],
                                 std::tan(m.friction_angle));
    return e;
}

std::pair<long long, long long> key(const DemSystem& sys, std::size_t k) {
    const long long a = sys.balls.id[sys.bonds.i[k]], b = sys.balls.id[sys.bonds.j[k]];
    return {std::min(a, b), std::max(a, b)};
}

}  // namespace

TEST(BondPass, GivesTheBitsOfTheScalarLawOnRandomPairs) {
    DemSystem sys;
    sys.settings.timestep_auto = false;
    sys.settings.timestep = kDt;
    sys.settings.gravity = {0, 0, 0};
    sys.settings.local_damping = 0;
    sys.settings.domain_min = {-1, -1, -1};
    sys.settings.domain_max = {3, 3, 3};
    sys.settings.skin = 2e-4;
    sys.settings.contact.kn = 1e4, sys.settings.contact.ks = 1e4, sys.settings.contact.friction = 0.5;
    ParallelBondModel& m = sys.settings.bond;
    m.emod = 1e9, m.kratio = 2.5, m.friction_angle = std::numbers::pi / 6, m.moment_contribution = 1;
    // Pairs 0.1 m apart on a grid, each of two balls a small gap apart along a random direction, every ball with
    // a random velocity and spin: each bond is loaded in tension or compression, shear, twist and bending.
    std::mt19937_64 rng(20261221);
    std::uniform_real_distribution<double> u(-1, 1), radius(1e-3, 2e-3);
    for (int k = 0; k < kPairs; ++k) {
        const Vec3 c{0.05 + 0.1 * (k % 20), 0.05 + 0.1 * (k / 20), 1.0};
        Vec3 dir{u(rng), u(rng), u(rng)};
        dir = (1.0 / norm(dir)) * dir;
        const double ra = radius(rng), rb = radius(rng);
        const double gap = 0.02 * std::min(ra, rb);
        const Vec3 a = c - 0.5 * (ra + rb + gap) * dir, b = c + 0.5 * (ra + rb + gap) * dir;
        sys.balls.add(2 * k, a, {u(rng), u(rng), u(rng)}, {500 * u(rng), 500 * u(rng), 500 * u(rng)}, ra, 2500);
        sys.balls.add(2 * k + 1, b, {u(rng), u(rng), u(rng)}, {500 * u(rng), 500 * u(rng), 500 * u(rng)}, rb, 2500);
    }
    sys.initialize();
    BondInstallation spec;
    spec.gap_ratio = 0.1;
    spec.tensile_strength = 6e5, spec.tensile_strength_sd = 3e5;
    spec.cohesion = 9e5, spec.cohesion_sd = 4.5e5;
    ASSERT_EQ(sys.install_bonds(spec), static_cast<std::size_t>(kPairs));

    int intact = 0, tension = 0, shear = 0;
    for (int step = 0; step < 3; ++step) {
        std::map<std::pair<long long, long long>, Expected> expected;
        for (std::size_t k = 0; k < sys.bonds.size(); ++k) expected[key(sys, k)] = scalar_law(sys, k);
        const std::size_t cracks_before = sys.cracks.size();
        sys.step();
        // Intact bonds: the loads bit for bit.
        std::size_t still = 0;
        for (std::size_t k = 0; k < sys.bonds.size(); ++k) {
            const auto it = expected.find(key(sys, k));
            ASSERT_NE(it, expected.end());
            ASSERT_EQ(it->second.mode, BondBreak::none) << "bond " << k << " should have broken";
            const BondState got = sys.bonds.state(k), want = it->second.state;
            EXPECT_EQ(got.fn, want.fn);
            EXPECT_EQ(got.fsx, want.fsx);
            EXPECT_EQ(got.fsy, want.fsy);
            EXPECT_EQ(got.fsz, want.fsz);
            EXPECT_EQ(got.mtx, want.mtx);
            EXPECT_EQ(got.mty, want.mty);
            EXPECT_EQ(got.mtz, want.mtz);
            EXPECT_EQ(got.mbx, want.mbx);
            EXPECT_EQ(got.mby, want.mby);
            EXPECT_EQ(got.mbz, want.mbz);
            ++still;
        }
        // Broken bonds: each one a crack of the scalar law's mode.
        for (std::size_t c = cracks_before; c < sys.cracks.size(); ++c) {
            const Crack& crack = sys.cracks[c];
            const auto it = expected.find({std::min(crack.id1, crack.id2), std::max(crack.id1, crack.id2)});
            ASSERT_NE(it, expected.end());
            const BondBreak mode = crack.mode == CrackMode::tension ? BondBreak::tension : BondBreak::shear;
            EXPECT_EQ(mode, it->second.mode);
            (mode == BondBreak::tension ? tension : shear) += 1;
        }
        std::size_t broke_expected = 0;
        for (const auto& [k, e] : expected) broke_expected += e.mode != BondBreak::none;
        EXPECT_EQ(sys.cracks.size() - cracks_before, broke_expected);
        EXPECT_EQ(still + broke_expected, expected.size());
        intact = static_cast<int>(still);
    }
    // The draw exercises all three outcomes.
    EXPECT_GT(intact, 50);
    EXPECT_GT(tension, 10);
    EXPECT_GT(shear, 10);
    std::printf("bonds after 3 steps: %d intact, %d broke in tension, %d in shear\n", intact, tension, shear);
}
