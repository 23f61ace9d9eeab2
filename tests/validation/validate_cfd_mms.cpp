// Validation: method of manufactured solutions for the volume-averaged fluid (PHYSICS.md 6.1, 6.3),
// with a void fraction that varies in space AND time.
//
// Reference: Roache, "Code verification by the method of manufactured solutions", J. Fluids Eng. 124
// (2002) 4-10; Salari & Knupp, Sandia report SAND2000-1444. An exact solution is chosen, the source term
// that makes it solve the equations is added, and the error must fall as h^2 for a second-order scheme.
//
// Domain [0,1]^2 in x-z, one cell across y (slip faces: the slope cases' layout), slip on every face.
// The manufactured fields (omega = 2 pi, e0 = 0.6, e1 = 0.25, U0 = 0.5, P0 = 0.4):
//   eps = e0 + e1 cos(pi x) cos(pi z) cos(omega t)                                  (0.35 .. 0.85)
//   q = eps u:  q_x = A(t) sin(pi x) cos(pi z),   q_z = B(t) cos(pi x) sin(pi z)
//   A = U0 cos t + c(t),  B = -U0 cos t + c(t),   c = e1 omega sin(omega t) / (2 pi)
//   p = P0 cos(pi x) cos(pi z) (1 + 0.5 sin t)
// Continuity holds exactly: div q = pi (A + B) cos(pi x) cos(pi z) = e1 omega sin(omega t) cos cos
// = -d eps/dt. The fields fit the slip walls exactly: q_n = 0, d q_t/dn = 0, d eps/dn = 0, dp/dn = 0
// on x = 0, 1 and z = 0, 1, and the pressure has zero mean over the cells of any of the grids (its
// reference, PHYSICS.md 6.4, is the mean).
//
// Source term (derivation). The solver integrates, per unit density (rho_f = 1 here),
//   d q_a/dt + sum_d d_d(q_d u_a) - sum_d d_d(eps nu (d_d u_a + d_a u_d)) = -eps d_a p + K (Us_a - u_a) + S_a.
// Expanding the products with u = q / eps:
//   S_a = d q_a/dt + sum_d [ (d_d q_d) u_a + q_d d_d u_a ]
//         - nu sum_d [ (d_d eps)(d_d u_a + d_a u_d) + eps (d_dd u_a + d_ad u_d) ]
//         + eps d_a p + K (u_a - Us_a)                       (model A; model B: d_a p instead of eps d_a p)
// with K = 2, Us = (0.3 sin(pi z), 0, 0) so that the implicit exchange is exercised too. The derivatives
// of the quotient u = q / eps (first and second) are taken by forward-mode automatic differentiation
// (dual numbers, exact to round-off) of the closed forms above, so no hand algebra can slip in; the
// time derivative d q_a/dt likewise.
//
// Run: forward Euler for the explicit terms, so dt = 0.5 h^2 (dt ~ h^2 keeps the first-order time error
// at the size of the second-order space error), to T = 0.25 (a quarter of the void fraction's period),
// on 8, 16 and 32 cells per direction. Tolerance: the measured orders of the RMS errors of u_x, u_z and
// p_d between the two finest grids >= 1.8 (and >= 1.6 between the two coarsest).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "topple/cfd/fluid_solver.h"

using namespace topple;
using namespace topple::cfd;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kOmega = 2 * kPi, kE0 = 0.6, kE1 = 0.25, kU0 = 0.5, kP0 = 0.4, kNu = 0.05, kK = 2.0;

// forward-mode dual number: value and one directional derivative
template <typename T>
struct Dual {
    T v{}, d{};
};
template <typename T> Dual<T> operator+(Dual<T> a, Dual<T> b) { return {a.v + b.v, a.d + b.d}; }
template <typename T> Dual<T> operator-(Dual<T> a, Dual<T> b) { return {a.v - b.v, a.d - b.d}; }
template <typename T> Dual<T> operator*(Dual<T> a, Dual<T> b) { return {a.v * b.v, a.d * b.v + a.v * b.d}; }
template <typename T> Dual<T> operator/(Dual<T> a, Dual<T> b) { return {a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v)}; }
template <typename T> Dual<T> operator*(double s, Dual<T> a) { return {s * a.v, s * a.d}; }
template <typename T> Dual<T> operator+(double s, Dual<T> a) { return {s + a.v, a.d}; }
template <typename T> Dual<T> sin(Dual<T> a) { using std::sin, std::cos; return {sin(a.v), cos(a.v) * a.d}; }
template <typename T> Dual<T> cos(Dual<T> a) { using std::sin, std::cos; return {cos(a.v), -1.0 * (sin(a.v) * a.d)}; }
template <typename T> Dual<T> operator*(Dual<T> a, double s) { return s * a; }

// the manufactured fields, generic in the number type
template <typename N> N eps_of(N x, N z, N t) { using std::cos; return kE0 + kE1 * (cos(kPi * x) * cos(kPi * z) * cos(kOmega * t)); }
template <typename N> N c_of(N t) { using std::sin; return (kE1 * kOmega / (2 * kPi)) * sin(kOmega * t); }
template <typename N> N q_x(N x, N z, N t) { using std::sin, std::cos; return (kU0 * cos(t) + c_of(t)) * (sin(kPi * x) * cos(kPi * z)); }
template <typename N> N q_z(N x, N z, N t) { using std::sin, std::cos; return (c_of(t) + (-kU0) * cos(t)) * (cos(kPi * x) * sin(kPi * z)); }
template <typename N> N u_x(N x, N z, N t) { return q_x(x, z, t) / eps_of(x, z, t); }
template <typename N> N u_z(N x, N z, N t) { return q_z(x, z, t) / eps_of(x, z, t); }
template <typename N> N p_of(N x, N z, N t) { using std::sin, std::cos; return kP0 * (cos(kPi * x) * cos(kPi * z) * (1.0 + 0.5 * sin(t))); }
double us_x(double z) { return 0.3 * std::sin(kPi * z); }

/// Value, first derivatives (x, z, t) and second derivatives in x-z of f at (x, z, t).
struct Derivatives {
    double v = 0, d[2] = {0, 0}, dt = 0, dd[2][2] = {{0, 0}, {0, 0}};
};
template <typename F>
Derivatives derivatives(F f, double x, double z, double t) {
    using D1 = Dual<double>;
    using D2 = Dual<D1>;
    Derivatives r;
    const double p[2] = {x, z};
    for (int a = 0; a < 2; ++a)
        for (int b = a; b < 2; ++b) {
            D2 X{{p[0], b == 0 ? 1.0 : 0.0}, {a == 0 ? 1.0 : 0.0, 0.0}};
            D2 Z{{p[1], b == 1 ? 1.0 : 0.0}, {a == 1 ? 1.0 : 0.0, 0.0}};
            D2 T{{t, 0.0}, {0.0, 0.0}};
            const D2 y = f(X, Z, T);
            r.v = y.v.v;
            r.d[a] = y.d.v;
            r.d[b] = y.v.d;
            r.dd[a][b] = r.dd[b][a] = y.d.d;
        }
    const D1 yt = f(D1{x, 0.0}, D1{z, 0.0}, D1{t, 1.0});
    r.dt = yt.d;
    return r;
}

#define FIELD(name) [](auto x, auto z, auto t) { return name(x, z, t); }

/// The source S (x and z components) at (x, z, t), per unit volume with rho_f = 1.
std::array<double, 2> source(double x, double z, double t, bool model_a) {
    const Derivatives e = derivatives(FIELD(eps_of), x, z, t);
    const Derivatives q[2] = {derivatives(FIELD(q_x), x, z, t), derivatives(FIELD(q_z), x, z, t)};
    const Derivatives u[2] = {derivatives(FIELD(u_x), x, z, t), derivatives(FIELD(u_z), x, z, t)};
    const Derivatives p = derivatives(FIELD(p_of), x, z, t);
    const double us[2] = {us_x(z), 0.0};
    std::array<double, 2> s{};
    for (int a = 0; a < 2; ++a) {
        double v = q[a].dt;
        for (int d = 0; d < 2; ++d) {
            v += q[d].d[d] * u[a].v + q[d].v * u[a].d[d];
            v -= kNu * (e.d[d] * (u[a].d[d] + u[d].d[a]) + e.v * (u[a].dd[d][d] + u[d].dd[a][d]));
        }
        v += (model_a ? e.v : 1.0) * p.d[a];
        v += kK * (u[a].v - us[a]);
        s[a] = v;
    }
    return s;
}

struct Errors {
    double ux = 0, uz = 0, p = 0;
};

Errors run(int n, bool model_a) {
    GridGeometry g;
    g.cells = {n, 1, n};
    const double h = 1.0 / n;
    g.spacing = {h, 0.5, h};
    FluidSettings s;
    s.fluid = {1.0, kNu};
    s.formulation = model_a ? Formulation::model_a : Formulation::model_b;
    for (auto& f : s.faces) f.kind = BoundaryKind::slip;
    s.pressure_tolerance = 1e-12;
    FluidSolver fluid(g, s);

    auto eps_field = [&](double t) {
        std::vector<double> e(g.cell_count());
        for (int k = 0; k < n; ++k)
            for (int i = 0; i < n; ++i) {
                const Vec3 c = g.cell_centre(i, 0, k);
                e[g.cell_index(i, 0, k)] = eps_of(c.x, c.z, t);
            }
        return e;
    };
    fluid.set_void_fraction(eps_field(0));
    fluid.set_velocity([](int a, Vec3 x) {
        return a == 0 ? u_x(x.x, x.z, 0.0) : a == 2 ? u_z(x.x, x.z, 0.0) : 0.0;
    });
    ExchangeFields ex;
    ex.k_sl.assign(g.cell_count(), kK);
    ex.k_sl_us_x.resize(g.cell_count());
    ex.source_x.resize(g.cell_count());
    ex.source_z.resize(g.cell_count());
    for (int k = 0; k < n; ++k)
        for (int i = 0; i < n; ++i) ex.k_sl_us_x[g.cell_index(i, 0, k)] = kK * us_x(g.cell_centre(i, 0, k).z);

    const double t_end = 0.25;
    const int steps = n * n / 2;  // dt = 0.5 h^2
    const double dt = t_end / steps;
    for (int m = 0; m < steps; ++m) {
        const double t = m * dt;
        for (int k = 0; k < n; ++k)
            for (int i = 0; i < n; ++i) {
                const Vec3 c = g.cell_centre(i, 0, k);
                const auto sc = source(c.x, c.z, t, model_a);
                ex.source_x[g.cell_index(i, 0, k)] = sc[0];
                ex.source_z[g.cell_index(i, 0, k)] = sc[1];
            }
        fluid.set_next_void_fraction(eps_field((m + 1) * dt));
        const StepReport r = fluid.step(dt, ex);
        EXPECT_EQ(r.status, StepStatus::ok);
        if (r.status != StepStatus::ok) return {1, 1, 1};
    }
    const double t = fluid.time();
    Errors err;
    double sum_x = 0, sum_z = 0;
    int count_x = 0, count_z = 0;
    for (int k = 0; k < n; ++k)
        for (int i = 0; i <= n; ++i) {
            const Vec3 f = g.face_centre(0, i, 0, k);
            const double e = fluid.face_velocity(0, i, 0, k) - u_x(f.x, f.z, t);
            sum_x += e * e, ++count_x;
        }
    for (int k = 0; k <= n; ++k)
        for (int i = 0; i < n; ++i) {
            const Vec3 f = g.face_centre(2, i, 0, k);
            const double e = fluid.face_velocity(2, i, 0, k) - u_z(f.x, f.z, t);
            sum_z += e * e, ++count_z;
        }
    double mean_p = 0, mean_exact = 0;
    for (int k = 0; k < n; ++k)
        for (int i = 0; i < n; ++i) {
            const Vec3 c = g.cell_centre(i, 0, k);
            mean_p += fluid.dynamic_pressure()[g.cell_index(i, 0, k)];
            mean_exact += p_of(c.x, c.z, t);
        }
    mean_p /= n * n;
    mean_exact /= n * n;
    double sum_p = 0;
    for (int k = 0; k < n; ++k)
        for (int i = 0; i < n; ++i) {
            const Vec3 c = g.cell_centre(i, 0, k);
            const double e = (fluid.dynamic_pressure()[g.cell_index(i, 0, k)] - mean_p) - (p_of(c.x, c.z, t) - mean_exact);
            sum_p += e * e;
        }
    err.ux = std::sqrt(sum_x / count_x);
    err.uz = std::sqrt(sum_z / count_z);
    err.p = std::sqrt(sum_p / (n * n));
    return err;
}

void check_orders(bool model_a) {
    const int grids[3] = {8, 16, 32};
    Errors e[3];
    for (int g = 0; g < 3; ++g) {
        e[g] = run(grids[g], model_a);
        std::printf("MMS model %s  n = %2d: RMS error u_x %.3e  u_z %.3e  p_d %.3e\n", model_a ? "A" : "B", grids[g],
                    e[g].ux, e[g].uz, e[g].p);
    }
    for (int g = 0; g < 2; ++g) {
        const double ox = std::log2(e[g].ux / e[g + 1].ux), oz = std::log2(e[g].uz / e[g + 1].uz),
                     op = std::log2(e[g].p / e[g + 1].p);
        std::printf("MMS model %s  order %2d -> %2d: u_x %.3f  u_z %.3f  p_d %.3f\n", model_a ? "A" : "B", grids[g],
                    grids[g + 1], ox, oz, op);
        const double need = g == 1 ? 1.8 : 1.6;
        EXPECT_GE(ox, need);
        EXPECT_GE(oz, need);
        EXPECT_GE(op, need);
    }
}

}  // namespace

TEST(CfdManufactured, SecondOrderModelA) { check_orders(true); }
TEST(CfdManufactured, SecondOrderModelB) { check_orders(false); }
