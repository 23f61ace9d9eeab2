// The linear parallel bond (dem/models/parallel_bond.h) against hand-computed and analytic numbers.
// References: Potyondy D.O. & Cundall P.A. (2004) "A bonded-particle model for rock", IJRMMS 41(8)
// (PC2004); Itasca PFC 5/6 linearpbond (PHYSICS.md 3 and 5).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "topple/dem/models/parallel_bond.h"

using namespace topple::dem;

namespace {
constexpr double pi = std::numbers::pi;

// Balls of R1 = 1 mm and R2 = 2 mm, lambda = 1: R-bar = 1 mm, A = pi e-6 m^2, I = pi e-12/4 m^4,
// J = pi e-12/2 m^4. E-bar = 1 GPa over L = 3 mm: kn-bar = 3.333e11 Pa/m, ks-bar = kn-bar/2.5.
constexpr double r1 = 1e-3, r2 = 2e-3;
constexpr double dt = 1e-6;

ParallelBondModel base_model() {
    ParallelBondModel m;
    m.emod = 1e9;
    m.kratio = 2.5;
    m.tensile_strength = 1e7;  // 10 MPa
    m.cohesion = 2e7;          // 20 MPa
    m.friction_angle = pi / 6; // 30 degrees
    m.moment_contribution = 1;
    return m;
}

struct Vec {
    double x, y, z;
};

double norm(double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); }

// Load the bond at constant relative velocity v and angular velocity w along a fixed normal n until it
// breaks (or max_steps). Returns the mode, the number of steps including the breaking one, and the
// state at breakage.
struct LoadRun {
    BondBreak mode = BondBreak::none;
    long steps = 0;
    BondState state{};
};

LoadRun load_until_break(BondState s, const ParallelBondModel& m, Vec n, Vec v, Vec w, long max_steps) {
    const BondGeometry g = bond_geometry(m, r1, r2);
    const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
    LoadRun run;
    for (long i = 0; i < max_steps; ++i) {
        run.mode = parallel_bond_update(s, m, g, k.kn, k.ks, n.x, n.y, n.z, v.x, v.y, v.z, w.x, w.y, w.z, dt);
        run.steps = i + 1;
        if (run.mode != BondBreak::none) break;
    }
    run.state = s;
    return run;
}
}  // namespace

// PC2004 Eq. 4 / PHYSICS.md 3.1-3.2: R-bar = lambda min(R1,R2), A = pi R^2, I = pi R^4/4, J = pi R^4/2;
// kn-bar = E-bar/(R1+R2), ks-bar = kn-bar/kappa-bar.
TEST(ParallelBond, GeometryAndStiffness) {
    ParallelBondModel m = base_model();
    const BondGeometry g = bond_geometry(m, r1, r2);
    EXPECT_DOUBLE_EQ(g.radius, 1e-3);
    EXPECT_DOUBLE_EQ(g.area, pi * 1e-6);
    EXPECT_DOUBLE_EQ(g.inertia, pi * 1e-12 / 4);
    EXPECT_DOUBLE_EQ(g.polar, pi * 1e-12 / 2);
    // Order of the radii does not matter; the multiplier scales R-bar.
    m.radius_multiplier = 0.5;
    const BondGeometry h = bond_geometry(m, 3e-3, 2e-3);
    EXPECT_DOUBLE_EQ(h.radius, 1e-3);
    EXPECT_DOUBLE_EQ(h.area, pi * 1e-6);
    const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
    EXPECT_DOUBLE_EQ(k.kn, 1e9 / 3e-3);  // 3.333e11 Pa/m
    EXPECT_DOUBLE_EQ(k.ks, 1e9 / 3e-3 / 2.5);
    // Stiffness of the whole bond: kn A = 1.0472e6 N/m, ks A = 4.1888e5 N/m,
    // kn I = 0.2618 N m/rad, ks J = 0.20944 N m/rad.
    EXPECT_NEAR(k.kn * g.area, 1.0471975511965976e6, 1e-6);
    EXPECT_NEAR(k.ks * g.area, 4.1887902047863906e5, 1e-6);
    EXPECT_NEAR(k.kn * g.inertia, 0.26179938779914941, 1e-15);
    EXPECT_NEAR(k.ks * g.polar, 0.20943951023931953, 1e-15);
}

// PC2004 Eq. 5 (dF_n = kn A d_n) and PFC linearpbond tensile failure (sigma >= sigma_c):
// balls pulled apart at u = 0.011 m/s, dt = 1e-6 s: -F_n grows by kn A u dt = 1.1519e-2 N a step and
// the bond breaks in tension on step 2728, the first where -F_n reaches sigma_c A = 31.416 N.
TEST(ParallelBond, PureTensionGrowsAtKnAAndBreaksInTension) {
    const ParallelBondModel m = base_model();
    const BondGeometry g = bond_geometry(m, r1, r2);
    const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
    const double u = 0.011;  // not 0.01: sigma_c A would be exactly 3000 increments, a tie
    const double step = k.kn * g.area * u * dt;

    BondState s{};
    for (int i = 0; i < 100; ++i)
        ASSERT_EQ(parallel_bond_update(s, m, g, k.kn, k.ks, 0, 0, 1, 0, 0, u, 0, 0, 0, dt), BondBreak::none);
    EXPECT_NEAR(s.fn, -k.kn * g.area * (100 * u * dt), 1e-12);  // tension: negative
    EXPECT_DOUBLE_EQ(s.fsx, 0);
    const BondLoad f = parallel_bond_load(s, 0, 0, 1);
    EXPECT_LT(f.fz, 0);  // ball 2 is pulled back toward ball 1 (-n)

    const LoadRun run = load_until_break(BondState{}, m, {0, 0, 1}, {0, 0, u}, {0, 0, 0}, 1000000);
    ASSERT_EQ(run.mode, BondBreak::tension);
    const double strength = m.tensile_strength * g.area;  // 31.416 N
    EXPECT_GE(-run.state.fn, strength * (1 - 1e-12));
    EXPECT_LT(-run.state.fn, strength + step * (1 + 1e-9));
    EXPECT_EQ(run.steps, static_cast<long>(std::ceil(strength / step)));  // 2727.3 -> 2728 steps
    EXPECT_EQ(run.steps, 2728);
    // The state is kept at breakage: its strain energy is the released energy, F^2/(2 kn A).
    EXPECT_NEAR(parallel_bond_strain_energy(run.state, g, k.kn, k.ks),
                run.state.fn * run.state.fn / (2 * k.kn * g.area), 1e-15);
}

// PC2004 Eq. 5 (dF_s = -ks A d_s) and PFC linearpbond shear failure tau >= c - sigma_n tan(phi):
// with F_n = 0 the bond breaks in shear at |F_s| = c A = 62.83 N (whatever phi).
TEST(ParallelBond, PureShearBreaksAtCohesion) {
    for (double phi : {0.0, pi / 6, pi / 4}) {
        ParallelBondModel m = base_model();
        m.friction_angle = phi;
        const BondGeometry g = bond_geometry(m, r1, r2);
        const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
        const double u = 0.011;
        const double step = k.ks * g.area * u * dt;  // 4.61e-3 N a step
        const LoadRun run = load_until_break(BondState{}, m, {0, 0, 1}, {u, 0, 0}, {0, 0, 0}, 1000000);
        ASSERT_EQ(run.mode, BondBreak::shear) << "phi " << phi;
        EXPECT_DOUBLE_EQ(run.state.fn, 0);
        EXPECT_LT(run.state.fsx, 0);  // opposes the sliding of ball 2 (+x)
        const double fs = norm(run.state.fsx, run.state.fsy, run.state.fsz);
        EXPECT_GE(fs, m.cohesion * g.area * (1 - 1e-12));
        EXPECT_LT(fs, m.cohesion * g.area + step * (1 + 1e-9));
    }
}

// PFC linearpbond: tau_c = c - sigma_n tan(phi), sigma_n = -F_n/A tension positive. A compressive
// sigma_n = -5 MPa raises the strength to (c + 5 MPa tan 30) A = (20 + 2.887) MPa x A = 71.90 N;
// a tensile sigma_n = +4 MPa (below sigma_c) lowers it to (20 - 2.309) MPa x A = 55.58 N.
TEST(ParallelBond, ShearStrengthRisesWithCompressionAndFallsWithTension) {
    const ParallelBondModel m = base_model();
    const BondGeometry g = bond_geometry(m, r1, r2);
    const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
    const double u = 0.01;
    const double step = k.ks * g.area * u * dt;
    for (double sigma_n : {-5e6, 4e6}) {
        BondState s{};
        s.fn = -sigma_n * g.area;  // held constant: no normal velocity
        const LoadRun run = load_until_break(s, m, {0, 0, 1}, {0, u, 0}, {0, 0, 0}, 1000000);
        ASSERT_EQ(run.mode, BondBreak::shear) << "sigma_n " << sigma_n;
        EXPECT_DOUBLE_EQ(run.state.fn, -sigma_n * g.area);
        const double strength = (m.cohesion - sigma_n * std::tan(m.friction_angle)) * g.area;
        const double fs = norm(run.state.fsx, run.state.fsy, run.state.fsz);
        EXPECT_GE(fs, strength * (1 - 1e-12));
        EXPECT_LT(fs, strength + step * (1 + 1e-9));
    }
    EXPECT_NEAR((m.cohesion + 5e6 * std::tan(pi / 6)) * g.area, 71.900, 1e-3);
}

// PHYSICS.md 3.5 (Itasca's code): sigma_n in the shear strength is capped at sigma_c. With the bending
// term non-negative, sigma >= sigma_n, so the cap is reached only through the check itself: a stress
// state built by hand with sigma_n = 2 sigma_c gives tau_c = c - sigma_c tan(phi).
TEST(ParallelBond, ShearStrengthCapsNormalStressAtTensileStrength) {
    const ParallelBondModel m = base_model();
    const double tau_c = m.cohesion - m.tensile_strength * std::tan(m.friction_angle);  // 14.23 MPa
    EXPECT_EQ(parallel_bond_check({0.9 * m.tensile_strength, 0.99 * tau_c, 2 * m.tensile_strength}, m),
              BondBreak::none);
    EXPECT_EQ(parallel_bond_check({0.9 * m.tensile_strength, tau_c, 2 * m.tensile_strength}, m),
              BondBreak::shear);
    // Tension is checked first: sigma >= sigma_c wins even when tau is above the shear strength.
    EXPECT_EQ(parallel_bond_check({m.tensile_strength, 10 * tau_c, 0}, m), BondBreak::tension);
}

// PC2004 Eq. 6 (dM_b = -kn I dtheta_b) and Eq. 7 with beta (PFC pb_mcf): rotation about x with n = z,
// w = 1 rad/s: |M_b| grows by kn I w dt = 2.618e-7 N m a step; breaks in tension at
// |M_b| = sigma_c I/(beta R) = 7.854e-3 N m (beta = 1) and 1.5708e-2 N m (beta = 0.5).
TEST(ParallelBond, PureBendingBreaksInTension) {
    for (double beta : {1.0, 0.5}) {
        ParallelBondModel m = base_model();
        m.moment_contribution = beta;
        const BondGeometry g = bond_geometry(m, r1, r2);
        const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
        const double w = 1.0;
        const double step = k.kn * g.inertia * w * dt;

        BondState s{};
        for (int i = 0; i < 100; ++i)
            parallel_bond_update(s, m, g, k.kn, k.ks, 0, 0, 1, 0, 0, 0, w, 0, 0, dt);
        EXPECT_NEAR(s.mbx, -k.kn * g.inertia * (100 * w * dt), 1e-18);
        EXPECT_DOUBLE_EQ(s.mtz, 0);

        const LoadRun run = load_until_break(BondState{}, m, {0, 0, 1}, {0, 0, 0}, {w, 0, 0}, 10000000);
        ASSERT_EQ(run.mode, BondBreak::tension) << "beta " << beta;
        const double limit = m.tensile_strength * g.inertia / (beta * g.radius);
        const double mb = norm(run.state.mbx, run.state.mby, run.state.mbz);
        EXPECT_GE(mb, limit * (1 - 1e-12));
        EXPECT_LT(mb, limit + step * (1 + 1e-9));
        EXPECT_DOUBLE_EQ(run.state.fn, 0);
    }
    EXPECT_NEAR(1e7 * (pi * 1e-12 / 4) / 1e-3, 7.853981633974483e-3, 1e-15);
}

// PC2004 Eq. 6 (dM_t = -ks J dtheta_t) and Eq. 7: twist about n = z at w = 10 rad/s: |M_t| grows by
// ks J w dt = 2.094e-6 N m a step; with beta = 1 breaks in shear at |M_t| = c J/R = 3.1416e-2 N m
// (beta = 0.5, PFC pb_mcf: at c J/(beta R) = 6.2832e-2 N m).
TEST(ParallelBond, PureTwistBreaksInShear) {
    for (double beta : {1.0, 0.5}) {
        ParallelBondModel m = base_model();
        m.moment_contribution = beta;
        const BondGeometry g = bond_geometry(m, r1, r2);
        const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
        const double w = 10.0;
        const double step = k.ks * g.polar * w * dt;

        BondState s{};
        for (int i = 0; i < 100; ++i) parallel_bond_update(s, m, g, k.kn, k.ks, 0, 0, 1, 0, 0, 0, 0, 0, w, dt);
        EXPECT_NEAR(s.mtz, -k.ks * g.polar * (100 * w * dt), 1e-18);
        EXPECT_DOUBLE_EQ(s.mbx, 0);
        EXPECT_DOUBLE_EQ(s.mby, 0);

        const LoadRun run = load_until_break(BondState{}, m, {0, 0, 1}, {0, 0, 0}, {0, 0, w}, 10000000);
        ASSERT_EQ(run.mode, BondBreak::shear) << "beta " << beta;
        const double limit = m.cohesion * g.polar / (beta * g.radius);
        const double mt = norm(run.state.mtx, run.state.mty, run.state.mtz);
        EXPECT_GE(mt, limit * (1 - 1e-12));
        EXPECT_LT(mt, limit + step * (1 + 1e-9));
    }
    EXPECT_NEAR(2e7 * (pi * 1e-12 / 2) / 1e-3, 3.141592653589793e-2, 1e-15);
}

// PC2004 Eqs 5-6: elastic stiffnesses kn A, ks A, kn I, ks J of a bonded pair, all four loads applied
// at once along an oblique normal n = (1, 2, 2)/3 (they are uncoupled), small displacements.
TEST(ParallelBond, ElasticStiffnessesOfABondedPair) {
    const ParallelBondModel m = base_model();
    const BondGeometry g = bond_geometry(m, r1, r2);
    const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
    const Vec n{1.0 / 3, 2.0 / 3, 2.0 / 3};
    const Vec t1{2.0 / 3, 1.0 / 3, -2.0 / 3};  // unit, normal to n
    const Vec t2{2.0 / 3, -2.0 / 3, 1.0 / 3};  // unit, normal to n and t1
    const double a = 1e-3, b = 2e-3;           // opening and sliding speeds [m/s]
    const double c = 0.5, d = 0.3;             // twist and bending rates [rad/s]
    const Vec v{a * n.x + b * t1.x, a * n.y + b * t1.y, a * n.z + b * t1.z};
    const Vec w{c * n.x + d * t2.x, c * n.y + d * t2.y, c * n.z + d * t2.z};
    const int steps = 10;
    BondState s{};
    for (int i = 0; i < steps; ++i)
        ASSERT_EQ(parallel_bond_update(s, m, g, k.kn, k.ks, n.x, n.y, n.z, v.x, v.y, v.z, w.x, w.y, w.z, dt),
                  BondBreak::none);
    const double t = steps * dt;
    // Normal: opening a t = 1e-8 m -> F_n = -kn A a t (tension).
    EXPECT_NEAR(s.fn / (-a * t), k.kn * g.area, 1e-9 * k.kn * g.area);
    // Shear along -t1: |F_s| = ks A b t.
    EXPECT_NEAR(-(s.fsx * t1.x + s.fsy * t1.y + s.fsz * t1.z) / (b * t), k.ks * g.area, 1e-9 * k.ks * g.area);
    EXPECT_NEAR(s.fsx * n.x + s.fsy * n.y + s.fsz * n.z, 0, 1e-15);
    // Twist along -n: |M_t| = ks J c t.
    EXPECT_NEAR(-(s.mtx * n.x + s.mty * n.y + s.mtz * n.z) / (c * t), k.ks * g.polar, 1e-9 * k.ks * g.polar);
    // Bending along -t2: |M_b| = kn I d t.
    EXPECT_NEAR(-(s.mbx * t2.x + s.mby * t2.y + s.mbz * t2.z) / (d * t), k.kn * g.inertia, 1e-9 * k.kn * g.inertia);
    EXPECT_NEAR(s.mbx * n.x + s.mby * n.y + s.mbz * n.z, 0, 1e-20);
    // Force and moment on ball 2: F = F_n n + F_s, M = M_t + M_b.
    const BondLoad f = parallel_bond_load(s, n.x, n.y, n.z);
    EXPECT_DOUBLE_EQ(f.fx, s.fn * n.x + s.fsx);
    EXPECT_DOUBLE_EQ(f.my, s.mty + s.mby);
}

// PHYSICS.md 2.1 and 3.3 (the bond loads are rotated with the contact frame like F_s): the normal
// turns about y by 0.01 rad a step, 100 steps, no relative motion. F_s and M_b stay normal to n with
// their magnitudes (here exactly the rigid rotation, since they lie in the plane of the turn or along
// its axis); M_t keeps its component along the new n.
TEST(ParallelBond, StateRotatesWithTheNormal) {
    const ParallelBondModel m = base_model();
    const BondGeometry g = bond_geometry(m, r1, r2);
    const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
    BondState s{};
    s.fn = 1.0;
    s.fsx = 2.0;   // normal to n = z, in the plane of the turn
    s.mby = 3e-4;  // normal to n = z, along the axis of the turn
    s.mtz = 4e-4;  // along n
    const double a = 0.01;
    double angle = 0;
    for (int i = 0; i < 100; ++i) {
        angle += a;
        const double nx = std::sin(angle), nz = std::cos(angle);
        ASSERT_EQ(parallel_bond_update(s, m, g, k.kn, k.ks, nx, 0, nz, 0, 0, 0, 0, 0, 0, dt), BondBreak::none);
        EXPECT_NEAR(s.fsx * nx + s.fsz * nz, 0, 1e-12);                    // F_s normal to n
        EXPECT_NEAR(norm(s.fsx, s.fsy, s.fsz), 2.0, 1e-12);                // magnitude kept
        EXPECT_NEAR(s.mbx * nx + s.mbz * nz, 0, 1e-16);                    // M_b normal to n
        EXPECT_NEAR(norm(s.mbx, s.mby, s.mbz), 3e-4, 1e-16);
    }
    EXPECT_DOUBLE_EQ(s.fn, 1.0);
    // Rigid rotation of (2, 0, 0) by 1 rad about y: 2 (cos 1, 0, -sin 1).
    EXPECT_NEAR(s.fsx, 2 * std::cos(1.0), 1e-12);
    EXPECT_NEAR(s.fsz, -2 * std::sin(1.0), 1e-12);
    EXPECT_NEAR(s.mby, 3e-4, 1e-16);
    // Twist: the signed component along the new n each step, 4e-4 cos(0.01)^100 in all.
    const double mt_along = s.mtx * std::sin(angle) + s.mtz * std::cos(angle);
    EXPECT_NEAR(mt_along, 4e-4 * std::pow(std::cos(a), 100), 1e-16);
    EXPECT_NEAR(norm(s.mtx, s.mty, s.mtz), std::fabs(mt_along), 1e-16);  // along n only
}

// PHYSICS.md 2.1 and 3.3: a pair spinning as a rigid body about its normal (spin = ((w1 + w2)/2 . n) dt per
// step, no relative motion) carries its bond loads round with it. n = z, 1,000 steps of spin 1e-3 rad:
// F_s and M_b turn by 1000 atan(1e-3) about z (the first-order turn, rescaled to the old magnitude) and keep
// their magnitudes; F_n and M_t stay as they are.
TEST(ParallelBond, LoadsTurnWithTheRigidSpinOfThePair) {
    const ParallelBondModel m = base_model();
    const BondGeometry g = bond_geometry(m, r1, r2);
    const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
    BondState s{};
    s.fn = 1.0, s.fsx = 2.0, s.mby = 3e-4, s.mtz = 4e-4;
    const double spin = 1e-3;
    for (int i = 0; i < 1000; ++i)
        ASSERT_EQ(parallel_bond_update(s, m, g, k.kn, k.ks, 0, 0, 1, 0, 0, 0, 0, 0, 0, dt, spin), BondBreak::none);
    const double turn = 1000 * std::atan(spin);
    EXPECT_NEAR(s.fsx, 2 * std::cos(turn), 1e-12);
    EXPECT_NEAR(s.fsy, 2 * std::sin(turn), 1e-12);
    EXPECT_EQ(s.fsz, 0.0);
    EXPECT_NEAR(s.mbx, -3e-4 * std::sin(turn), 1e-16);
    EXPECT_NEAR(s.mby, 3e-4 * std::cos(turn), 1e-16);
    EXPECT_EQ(s.fn, 1.0);
    EXPECT_EQ(s.mtz, 4e-4);
    EXPECT_NEAR(turn, 1.0, 1e-6);  // W t = 1 rad, less (W dt)^2/3 of it
}

// PHYSICS.md 5 (PFC epbstrain): the strain energy equals the work done on the bond by the increments
// (trapezoid of force against displacement, exact for a linear spring). Monotonic pure tension,
// 2000 steps (F_n = -20.9 N, below the 31.4 N strength), then all four modes together.
TEST(ParallelBond, StrainEnergyEqualsWorkOfTheIncrements) {
    const ParallelBondModel m = base_model();
    const BondGeometry g = bond_geometry(m, r1, r2);
    const BondStiffness k = parallel_bond_stiffness(m, r1, r2);
    {
        const double u = 0.01;
        BondState s{};
        double work = 0;
        for (int i = 0; i < 2000; ++i) {
            const double before = s.fn;
            ASSERT_EQ(parallel_bond_update(s, m, g, k.kn, k.ks, 0, 0, 1, 0, 0, u, 0, 0, 0, dt), BondBreak::none);
            work += 0.5 * (before + s.fn) * (-u * dt);  // F_n d_n, both negative in tension
        }
        const double energy = parallel_bond_strain_energy(s, g, k.kn, k.ks);
        EXPECT_NEAR(energy, work, 1e-12 * work);
        // Closed form: (kn A) delta^2/2 with delta = 2000 u dt = 2e-5 m: 2.0944e-4 J.
        EXPECT_NEAR(energy, 0.5 * k.kn * g.area * 2e-5 * 2e-5, 1e-12 * energy);
    }
    {
        const Vec v{0.003, -0.002, 0.001};  // n = z: opening 1 mm/s, sliding in x and y
        const Vec w{0.2, 0.1, -0.4};        // bending about x and y, twist about z
        BondState s{};
        double work = 0;
        for (int i = 0; i < 500; ++i) {
            const BondState b = s;
            ASSERT_EQ(parallel_bond_update(s, m, g, k.kn, k.ks, 0, 0, 1, v.x, v.y, v.z, w.x, w.y, w.z, dt),
                      BondBreak::none);
            // The bond resists: work done on it is -(load on ball 2) . (motion of ball 2).
            work += 0.5 * (b.fn + s.fn) * (-v.z * dt);
            work -= 0.5 * ((b.fsx + s.fsx) * v.x + (b.fsy + s.fsy) * v.y) * dt;
            work -= 0.5 * (b.mtz + s.mtz) * w.z * dt;
            work -= 0.5 * ((b.mbx + s.mbx) * w.x + (b.mby + s.mby) * w.y) * dt;
        }
        EXPECT_NEAR(parallel_bond_strain_energy(s, g, k.kn, k.ks), work, 1e-12 * work);
    }
}

// Natural frequency of a bonded pair (PC2004 / PFC, the timestep estimate of PHYSICS.md 1.4): two equal
// balls (R = 1 mm, rho = 2650 kg/m^3, m = 1.110e-5 kg) bonded along x oscillate in the normal mode
// with period T = 2 pi sqrt(m_c/(kn A)), m_c = m/2, kn A = (E/(2R)) pi R^2 = 1.5708e6 N/m:
// T = 1.181e-5 s. The relative motion is integrated with the engine's velocity Verlet (half kick,
// drift, force from the bond at the half-step velocity, half kick), dt = 0.05 sqrt(m_c/(kn A)).
TEST(ParallelBond, BondedPairOscillatesAtTheAnalyticPeriod) {
    const ParallelBondModel m = base_model();
    const double r = 1e-3;
    const BondGeometry g = bond_geometry(m, r, r);
    const BondStiffness k = parallel_bond_stiffness(m, r, r);
    const double mass = 2650.0 * 4.0 / 3.0 * pi * r * r * r;
    const double m_c = mass / 2;
    const double kna = k.kn * g.area;
    EXPECT_NEAR(kna, 1.5707963267948966e6, 1e-6);
    const double period = 2 * pi * std::sqrt(m_c / kna);
    EXPECT_NEAR(period, 1.1811e-5, 1e-8);
    const double h = 0.05 * std::sqrt(m_c / kna);

    BondState s{};
    double gap = 0;      // opening of the pair along x [m]
    double vel = 0.01;   // relative velocity of ball 2 from ball 1 [m/s]; amplitude 1.9e-8 m
    double acc = 0;
    std::vector<double> crossings;  // upward zero crossings of the gap
    double t = 0;
    while (crossings.size() < 11 && t < 20 * period) {
        const double v_half = vel + 0.5 * h * acc;
        const double gap_old = gap;
        gap += h * v_half;
        t += h;
        ASSERT_EQ(parallel_bond_update(s, m, g, k.kn, k.ks, 1, 0, 0, v_half, 0, 0, 0, 0, 0, h), BondBreak::none);
        ASSERT_NEAR(s.fn, -kna * gap, 1e-12);  // the bond force follows the gap exactly
        acc = s.fn / m_c;                      // on ball 2 along +n; relative motion with m_c
        vel = v_half + 0.5 * h * acc;
        if (gap_old < 0 && gap >= 0) crossings.push_back(t - h * gap / (gap - gap_old));
    }
    ASSERT_EQ(crossings.size(), 11u);
    const double measured = (crossings.back() - crossings.front()) / 10;
    EXPECT_NEAR(measured, period, 0.01 * period);
    // Velocity Verlet's own period, 2 h / (2 asin(omega h / 2)) x pi: here 1e-4 shorter than T.
    EXPECT_NEAR(measured, pi * h / std::asin(0.025), 1e-4 * period);
}
