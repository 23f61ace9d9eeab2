// Drag laws, pressure-gradient force and buoyancy (coupling/drag.h; PHYSICS.md 7, 10a, 10b).
//
// Reference values: python3 with mpmath at 30 digits, written from the formulas of PHYSICS.md 7.1-7.2
// independently of the C++ (Re = rho d eps U/mu; Di Felice C_d = (0.63 + 4.8/sqrt Re)^2, chi with log10,
// beta = pi/8 C_d rho d^2 eps^(2-chi) U; Gidaspow V beta/phi; Koch-Hill with eps clipped to [0.4, 1];
// Beetstra eq. 16 as written in PHYSICS.md 7.2).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "topple/coupling/drag.h"

using namespace topple;
using namespace topple::coupling;

namespace {

constexpr double kPi = std::numbers::pi;

struct Point {
    double d, eps, slip, rho, mu, beta;
};

void expect_law(DragLaw law, const Point& p) {
    const double beta = drag_coefficient(law, Formulation::model_a, p.d, p.eps, p.slip, p.rho, p.mu);
    EXPECT_NEAR(beta / p.beta, 1.0, 1e-12) << "law " << static_cast<int>(law) << " eps " << p.eps << " slip "
                                           << p.slip << " d " << p.d;
}

double volume(double d) { return kPi * d * d * d / 6.0; }

}  // namespace

// d = 1 mm, rho_f = 1000, mu = 1.5e-3 (Ergun set-up) and d = 2 mm, mu = 1e-3 (water):
//   eps   U [m/s]  Re_p     Di Felice              Gidaspow               Koch-Hill              Beetstra
//   0.45  0.002    0.6      1.2643560729296114e-4  1.4582225900412624e-4  1.7402531234678484e-4  1.7555012873295307e-4
//   0.7   0.05     23.33    7.543262331319753e-5   9.6304774797544257e-5  8.7108906336827745e-5  1.0131366109948994e-4
//   0.9   0.3      180      1.3059288164689692e-4  1.1802108286597672e-4  1.6402878669649606e-4  1.601398730994421e-4
//   1.0   2.0      1333     4.5538273122844655e-4  3.4557519189487726e-4  -                      5.5462665287408162e-4
//   0.3   0.01     2.0      3.3624544654092101e-4  2.8405233576207714e-4  2.1947706631914713e-4  3.3122228469336952e-4
//  (d = 2 mm, mu = 1e-3)
//   0.55  0.04     44       2.1653334044757967e-4  2.7512735663256068e-4  2.3245942043544683e-4  2.7380298157340928e-4
//   0.85  0.01     17       6.0199716403860446e-5  5.945764680859056e-5   7.0357221427276956e-5  7.5350012539165905e-5
// Koch-Hill at eps = 0.3 is clipped to 0.4: the value equals Koch-Hill at (eps 0.4, U 0.01).
TEST(CouplingDrag, LawsMatchHandComputedValues) {
    const double d1 = 1e-3, mu1 = 1.5e-3, d2 = 2e-3, mu2 = 1e-3, rho = 1000;
    const Point df[] = {{d1, 0.45, 0.002, rho, mu1, 1.2643560729296114e-4}, {d1, 0.7, 0.05, rho, mu1, 7.543262331319753e-5},
                        {d1, 0.9, 0.3, rho, mu1, 1.3059288164689692e-4},    {d1, 1.0, 2.0, rho, mu1, 4.5538273122844655e-4},
                        {d1, 0.3, 0.01, rho, mu1, 3.3624544654092101e-4},   {d2, 0.55, 0.04, rho, mu2, 2.1653334044757967e-4},
                        {d2, 0.85, 0.01, rho, mu2, 6.0199716403860446e-5}};
    const Point gd[] = {{d1, 0.45, 0.002, rho, mu1, 1.4582225900412624e-4}, {d1, 0.7, 0.05, rho, mu1, 9.6304774797544257e-5},
                        {d1, 0.9, 0.3, rho, mu1, 1.1802108286597672e-4},    {d1, 1.0, 2.0, rho, mu1, 3.4557519189487726e-4},
                        {d1, 0.3, 0.01, rho, mu1, 2.8405233576207714e-4},   {d2, 0.55, 0.04, rho, mu2, 2.7512735663256068e-4},
                        {d2, 0.85, 0.01, rho, mu2, 5.945764680859056e-5}};
    const Point kh[] = {{d1, 0.45, 0.002, rho, mu1, 1.7402531234678484e-4}, {d1, 0.7, 0.05, rho, mu1, 8.7108906336827745e-5},
                        {d1, 0.9, 0.3, rho, mu1, 1.6402878669649606e-4},    {d1, 0.3, 0.01, rho, mu1, 2.1947706631914713e-4},
                        {d1, 0.4, 0.01, rho, mu1, 2.1947706631914713e-4},   {d2, 0.55, 0.04, rho, mu2, 2.3245942043544683e-4},
                        {d2, 0.85, 0.01, rho, mu2, 7.0357221427276956e-5}};
    const Point bs[] = {{d1, 0.45, 0.002, rho, mu1, 1.7555012873295307e-4}, {d1, 0.7, 0.05, rho, mu1, 1.0131366109948994e-4},
                        {d1, 0.9, 0.3, rho, mu1, 1.601398730994421e-4},     {d1, 1.0, 2.0, rho, mu1, 5.5462665287408162e-4},
                        {d1, 0.3, 0.01, rho, mu1, 3.3122228469336952e-4},   {d2, 0.55, 0.04, rho, mu2, 2.7380298157340928e-4},
                        {d2, 0.85, 0.01, rho, mu2, 7.5350012539165905e-5}};
    for (const Point& p : df) expect_law(DragLaw::di_felice, p);
    for (const Point& p : gd) expect_law(DragLaw::gidaspow, p);
    for (const Point& p : kh) expect_law(DragLaw::koch_hill, p);
    for (const Point& p : bs) expect_law(DragLaw::beetstra, p);
}

// Koch-Hill at eps = 1, phi ln phi -> 0: F0 = 1, F3 = 0.0905, beta = 3 pi mu d (1 + 0.04525 Re_p) (Stokes
// at Re -> 0, no NaN).
TEST(CouplingDrag, KochHillAtUnitVoidFractionIsStokesPlusInertia) {
    const double d = 1e-3, mu = 1e-3, rho = 1000, slip = 0.01;  // Re = 10
    const double beta = koch_hill_beta(d, 1.0, slip, rho, mu);
    EXPECT_NEAR(beta / (3 * kPi * mu * d * (1 + 0.5 * 0.0905 * 10)), 1.0, 1e-13);
    EXPECT_NEAR(koch_hill_beta(d, 1.0, 0.0, rho, mu) / (3 * kPi * mu * d), 1.0, 1e-14);
}

// Model B divides by eps (by the clipped eps for Koch-Hill); model A is the law as written.
TEST(CouplingDrag, ModelBDividesByVoidFraction) {
    const double d = 1e-3, mu = 1.5e-3, rho = 1000, slip = 0.02;
    for (DragLaw law : {DragLaw::di_felice, DragLaw::gidaspow, DragLaw::koch_hill, DragLaw::beetstra}) {
        for (double eps : {0.35, 0.45, 0.7, 0.95}) {
            const double a = drag_coefficient(law, Formulation::model_a, d, eps, slip, rho, mu);
            const double b = drag_coefficient(law, Formulation::model_b, d, eps, slip, rho, mu);
            const double e = law == DragLaw::koch_hill ? std::fmax(eps, 0.4) : eps;
            EXPECT_DOUBLE_EQ(b, a / e);
        }
    }
}

// PHYSICS.md 7.2: at low Re and phi >= 0.4, Koch-Hill is exactly 30 pi mu d phi/eps. Beetstra at Re = 0 is
// 3 pi mu d eps (10 phi/eps^2 + eps^2 (1 + 1.5 sqrt phi)) (mpmath: 1.755089322031308e-4 at eps 0.45,
// 1.0019833360528922e-4 at eps 0.6, d = 1 mm, mu = 1.5e-3), which is 1.0157 and 1.0631 times
// 30 pi mu d phi/eps: close to the Koch-Hill limit but not equal (the eps^2 (1 + 1.5 sqrt phi) term).
TEST(CouplingDrag, LowReynoldsLimits) {
    const double d = 1e-3, mu = 1.5e-3, rho = 1000;
    for (double eps : {0.4, 0.45, 0.5, 0.6}) {
        const double phi = 1 - eps;
        const double carman = 30 * kPi * mu * d * phi / eps;
        EXPECT_NEAR(koch_hill_beta(d, eps, 0.0, rho, mu) / carman, 1.0, 1e-14) << eps;
        EXPECT_NEAR(koch_hill_beta(d, eps, 1e-9, rho, mu) / carman, 1.0, 1e-8) << eps;
        const double b0 = 3 * kPi * mu * d * eps * (10 * phi / (eps * eps) + eps * eps * (1 + 1.5 * std::sqrt(phi)));
        EXPECT_NEAR(beetstra_beta(d, eps, 0.0, rho, mu) / b0, 1.0, 1e-14) << eps;
        EXPECT_NEAR(beetstra_beta(d, eps, 1e-9, rho, mu) / b0, 1.0, 1e-8) << eps;  // continuous at Re -> 0
        const double ratio = b0 / carman;
        EXPECT_GT(ratio, 1.0);
        EXPECT_LT(ratio, 1.07);
    }
    EXPECT_NEAR(beetstra_beta(d, 0.45, 0.0, rho, mu), 1.755089322031308e-4, 1e-12 * 1.755e-4);
    EXPECT_NEAR(beetstra_beta(d, 0.6, 0.0, rho, mu), 1.0019833360528922e-4, 1e-12 * 1.002e-4);
}

// Di Felice at Re_p -> 0: finite beta (pi/8) 4.8^2 mu d eps^(1 - 3.7) (1.172086954785155e-4 at eps 0.45,
// d = 1 mm, mu = 1.5e-3), approached continuously: beta(U) - beta(0) ~ sqrt(U) (the 0.63 sqrt|U| term) and
// chi -> 3.7. A particle at rest in still fluid gets zero drag, no NaN.
TEST(CouplingDrag, DiFeliceIsFiniteAndContinuousAtZeroReynolds) {
    const double d = 1e-3, mu = 1.5e-3, rho = 1000;
    for (double eps : {0.45, 0.7, 1.0}) {
        const double limit = kPi / 8 * 4.8 * 4.8 * mu * d * std::pow(eps, 1 - 3.7);
        const double b0 = di_felice_beta(d, eps, 0.0, rho, mu);
        ASSERT_TRUE(std::isfinite(b0));
        EXPECT_NEAR(b0 / limit, 1.0, 1e-14) << eps;
        double previous = INFINITY;
        for (double slip : {1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-14}) {
            const double gap = di_felice_beta(d, eps, slip, rho, mu) / b0 - 1;
            EXPECT_GT(gap, 0.0);
            EXPECT_LT(gap, previous);
            // leading term: 2 * 0.63 sqrt(U) / (4.8 sqrt(mu/(rho d eps)))
            const double lead = 2 * 0.63 * std::sqrt(slip) / (4.8 * std::sqrt(mu / (rho * d * eps)));
            EXPECT_LT(gap, 1.1 * lead);
            if (slip <= 1e-8) {
                EXPECT_NEAR(gap / lead, 1.0, 0.01) << slip;
            }
            previous = gap;
        }
    }
    EXPECT_NEAR(di_felice_beta(d, 0.45, 0.0, rho, mu), 1.172086954785155e-4, 1e-12 * 1.172e-4);
    const Vec3 f = drag_force(DragLaw::di_felice, Formulation::model_a, d, 0.45, rho, mu, Vec3{}, Vec3{});
    EXPECT_EQ(f.x, 0.0);
    EXPECT_EQ(f.y, 0.0);
    EXPECT_EQ(f.z, 0.0);
    for (DragLaw law : {DragLaw::gidaspow, DragLaw::koch_hill, DragLaw::beetstra}) {
        for (double eps : {0.45, 0.9, 1.0}) {
            EXPECT_TRUE(std::isfinite(drag_coefficient(law, Formulation::model_a, d, eps, 0.0, rho, mu)));
        }
    }
}

// PHYSICS.md 10a: a fixed bed (d = 1 mm, eps = 0.45, rho_f = 1000, mu = 1.5e-3, L = 15.6 mm), steady, model
// A: -dp/dx = n f_d / eps with n = phi/V and f_d = beta_i u, u = U/eps the interstitial velocity. Gidaspow
// (eps 0.45 < 0.8) is the Ergun equation exactly; Di Felice gives the table's column (0.85-0.87 of Ergun).
// mpmath, same formulas: Ergun 5.8671193, 11.816626, 23.962798, 62.378601, 132.99588, 298.9465 Pa;
// Di Felice 5.0993172, 10.235753, 20.560998, 52.811687, 112.50024, 255.88141 Pa.
TEST(CouplingDrag, ErgunFixedBed) {
    const double d = 1e-3, eps = 0.45, phi = 1 - eps, rho = 1000, mu = 1.5e-3, length = 0.0156;
    const double n = phi / volume(d);
    struct Row {
        double u_sup, ergun_table, df_table;
    };
    const Row rows[] = {{0.0005, 5.87, 5.10}, {0.001, 11.82, 10.24}, {0.002, 23.96, 20.56},
                        {0.005, 62.38, 52.81}, {0.010, 133.0, 112.5}, {0.020, 298.9, 255.9}};
    for (const Row& r : rows) {
        const double u = r.u_sup / eps;
        const double ergun = length * (150 * mu * r.u_sup * phi * phi / (eps * eps * eps * d * d) +
                                       1.75 * rho * r.u_sup * r.u_sup * phi / (eps * eps * eps * d));
        const double dp_gd = length * n * drag_coefficient(DragLaw::gidaspow, Formulation::model_a, d, eps, u, rho, mu) * u / eps;
        const double dp_df = length * n * drag_coefficient(DragLaw::di_felice, Formulation::model_a, d, eps, u, rho, mu) * u / eps;
        EXPECT_NEAR(dp_gd / ergun, 1.0, 1e-9) << r.u_sup;
        EXPECT_NEAR(ergun / r.ergun_table, 1.0, 0.005) << r.u_sup;  // the table rounds to 3-4 digits
        EXPECT_NEAR(dp_df / r.df_table, 1.0, 0.01) << r.u_sup;
        const double ratio = dp_df / ergun;
        EXPECT_GT(ratio, 0.84) << r.u_sup;
        EXPECT_LT(ratio, 0.875) << r.u_sup;
    }
    // Model B's beta/eps does not give Ergun in the fixed bed with the model-A balance (by design of 10a).
    const double u = 0.001 / eps;
    EXPECT_GT(drag_coefficient(DragLaw::gidaspow, Formulation::model_b, d, eps, u, rho, mu) /
                  drag_coefficient(DragLaw::gidaspow, Formulation::model_a, d, eps, u, rho, mu),
              2.2);
}

// PHYSICS.md 10b: single sphere (eps = 1) settling at its terminal velocity, where the Di Felice drag equals
// the buoyant weight (rho_p - rho_f) V g, g = 9.81, rho_f = 1000. Solved here by bisection on the drag of
// drag_coefficient (beta U increases with U). mpmath: 0.0075477531, 0.072894021, 0.14230017, 0.44920628,
// 0.67481537, 0.12772738, 0.22564754, 0.11619525 m/s.
TEST(CouplingDrag, SingleSphereTerminalVelocity) {
    struct Row {
        double rho_p, mu, d, v_table;
    };
    const Row rows[] = {{2650, 1.0e-3, 0.1e-3, 0.00755}, {2650, 1.0e-3, 0.5e-3, 0.0729}, {2650, 1.0e-3, 1e-3, 0.1423},
                        {2650, 1.0e-3, 5e-3, 0.4492},    {2650, 1.0e-3, 10e-3, 0.6748}, {2650, 1.5e-3, 1e-3, 0.1277},
                        {2426, 1.0e-3, 2e-3, 0.2257},    {2426, 1.5e-3, 1e-3, 0.1162}};
    const double rho = 1000, g = 9.81;
    for (const Row& r : rows) {
        const double weight = (r.rho_p - rho) * volume(r.d) * g;
        double lo = 0, hi = 10;
        for (int it = 0; it < 200; ++it) {
            const double mid = 0.5 * (lo + hi);
            const double drag = drag_coefficient(DragLaw::di_felice, Formulation::model_a, r.d, 1.0, mid, rho, r.mu) * mid;
            (drag < weight ? lo : hi) = mid;
        }
        EXPECT_NEAR(lo / r.v_table, 1.0, 0.005) << r.d << " " << r.mu;
        // chi is irrelevant at eps = 1: model B is model A
        EXPECT_EQ(drag_coefficient(DragLaw::di_felice, Formulation::model_b, r.d, 1.0, lo, rho, r.mu),
                  drag_coefficient(DragLaw::di_felice, Formulation::model_a, r.d, 1.0, lo, rho, r.mu));
    }
}

// DESIGN.md: with the dynamic pressure, a particle at rest in still fluid feels exactly -rho_f V g, at 1 g and
// in the centrifuge at 20 g, for every law (beta finite at zero slip), and the net force with its weight is
// (rho_p - rho_f) V g.
TEST(CouplingDrag, StillFluidGivesExactlyBuoyancy) {
    const double d = 1e-3, rho = 1000, mu = 1e-3, rho_p = 2426;
    const double v = volume(d);
    for (double n_g : {1.0, 20.0}) {
        const Vec3 g{0, 0, -9.81 * n_g};
        for (DragLaw law : {DragLaw::di_felice, DragLaw::gidaspow, DragLaw::koch_hill, DragLaw::beetstra}) {
            for (double eps : {0.45, 1.0}) {
                const double beta = drag_coefficient(law, Formulation::model_a, d, eps, 0.0, rho, mu);
                const Vec3 f = fluid_force(beta, Vec3{}, Vec3{}, v, Vec3{}, rho, g);
                EXPECT_EQ(f.x, 0.0);
                EXPECT_EQ(f.y, 0.0);
                EXPECT_EQ(f.z, -rho * v * g.z);
                EXPECT_EQ(f.z, (-rho * v) * g.z);
                const Vec3 net = f + (rho_p * v) * g;
                EXPECT_NEAR(net.z / ((rho_p - rho) * v * g.z), 1.0, 1e-14);
            }
        }
    }
    // the two helpers on their own
    const Vec3 fp = pressure_gradient_force(2.0, Vec3{1, -2, 3});
    EXPECT_EQ(fp.x, -2.0);
    EXPECT_EQ(fp.y, 4.0);
    EXPECT_EQ(fp.z, -6.0);
    const Vec3 fb = buoyancy_force(1000, 1e-6, Vec3{0, 0, -9.81});
    EXPECT_DOUBLE_EQ(fb.z, 1000 * 1e-6 * 9.81);
}
