#include "topple/cfd/pressure_solver.h"

#include <cmath>

#include "topple/core/parallel.h"

namespace topple::cfd {

void apply_pressure_operator(const PressureSystem& s, const std::vector<double>& x, std::vector<double>& y) {
    const GridGeometry& g = s.grid;
    const int nx = g.cells[0], ny = g.cells[1], nz = g.cells[2];
    const std::size_t n = g.cell_count();
    const std::size_t sy = static_cast<std::size_t>(nx), sz = static_cast<std::size_t>(nx) * ny;
    y.resize(n);
    const auto& wx = s.weight[0];
    const auto& wy = s.weight[1];
    const auto& wz = s.weight[2];
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const std::size_t c = g.cell_index(i, j, k);
                double v = s.diagonal[c] * x[c];
                if (i > 0) v -= wx[g.face_index(0, i, j, k)] * x[c - 1];
                if (i < nx - 1) v -= wx[g.face_index(0, i + 1, j, k)] * x[c + 1];
                if (j > 0) v -= wy[g.face_index(1, i, j, k)] * x[c - sy];
                if (j < ny - 1) v -= wy[g.face_index(1, i, j + 1, k)] * x[c + sy];
                if (k > 0) v -= wz[g.face_index(2, i, j, k)] * x[c - sz];
                if (k < nz - 1) v -= wz[g.face_index(2, i, j, k + 1)] * x[c + sz];
                y[c] = v;
            }
}

namespace {

double dot(const std::vector<double>& a, const std::vector<double>& b) {
    return deterministic_sum<double>(a.size(), [&](std::size_t k) { return a[k] * b[k]; });
}

double mean(const std::vector<double>& a) {
    return deterministic_sum<double>(a.size(), [&](std::size_t k) { return a[k]; }) / static_cast<double>(a.size());
}

}  // namespace

// MIC(0) (Bridson, section 5.4): with L = F E^-1 + E, E the pivots and F the strictly lower part of A, the
// pivot of cell c is
//   e_c = A_cc - sum_n (w_nc / s_n)^2 - tau sum_n (w_nc / s_n^2) (w_n,n+e_b + w_n,n+e_c')   (s_n = sqrt(e_n))
// over its lower neighbours n = c - e_a, the last sum over the two other axes' upper faces of n (the fill-in
// that IC(0) drops, put back on the diagonal: the row sums of A are kept, the "modified" factor). A pivot
// below sigma A_cc (where the row sum is near zero: the singular system's last cell) falls back to A_cc.
void ConjugateGradient::factor(const PressureSystem& s) {
    constexpr double tau = 0.97, sigma = 0.25;
    const GridGeometry& g = s.grid;
    const int nx = g.cells[0], ny = g.cells[1], nz = g.cells[2];
    const std::size_t sy = static_cast<std::size_t>(nx), sz = static_cast<std::size_t>(nx) * ny;
    inverse_pivot_.assign(g.cell_count(), 0.0);
    const auto& wx = s.weight[0];
    const auto& wy = s.weight[1];
    const auto& wz = s.weight[2];
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const std::size_t c = g.cell_index(i, j, k);
                const double diagonal = s.diagonal[c];
                if (!(diagonal > 0)) continue;  // a cell no face solves: z = 0 there, as Jacobi
                double e = diagonal;
                // the upper faces of a lower neighbour along the two other axes (0 past the box)
                auto upper_x = [&](int in, int jn, int kn) { return in < nx - 1 ? wx[g.face_index(0, in + 1, jn, kn)] : 0.0; };
                auto upper_y = [&](int in, int jn, int kn) { return jn < ny - 1 ? wy[g.face_index(1, in, jn + 1, kn)] : 0.0; };
                auto upper_z = [&](int in, int jn, int kn) { return kn < nz - 1 ? wz[g.face_index(2, in, jn, kn + 1)] : 0.0; };
                if (i > 0) {
                    const std::size_t n = c - 1;
                    const double w = wx[g.face_index(0, i, j, k)], ip = inverse_pivot_[n];
                    e -= (w * ip) * (w * ip) + tau * w * ip * ip * (upper_y(i - 1, j, k) + upper_z(i - 1, j, k));
                }
                if (j > 0) {
                    const std::size_t n = c - sy;
                    const double w = wy[g.face_index(1, i, j, k)], ip = inverse_pivot_[n];
                    e -= (w * ip) * (w * ip) + tau * w * ip * ip * (upper_x(i, j - 1, k) + upper_z(i, j - 1, k));
                }
                if (k > 0) {
                    const std::size_t n = c - sz;
                    const double w = wz[g.face_index(2, i, j, k)], ip = inverse_pivot_[n];
                    e -= (w * ip) * (w * ip) + tau * w * ip * ip * (upper_x(i, j, k - 1) + upper_y(i, j, k - 1));
                }
                if (e < sigma * diagonal) e = diagonal;
                inverse_pivot_[c] = 1.0 / std::sqrt(e);
            }
}

// z = M^-1 r. Jacobi: r / A_cc. MIC(0): L q = r forward, then L^T z = q backward, in the cells' order.
void ConjugateGradient::precondition(const PressureSystem& s, const std::vector<double>& r, std::vector<double>& z) {
    const std::size_t n = r.size();
    z.resize(n);
    if (preconditioner_ == Preconditioner::jacobi) {
#pragma omp parallel for schedule(static) if (n > kParallelMin)
        for (std::size_t c = 0; c < n; ++c) z[c] = s.diagonal[c] > 0 ? r[c] / s.diagonal[c] : 0.0;
        return;
    }
    const GridGeometry& g = s.grid;
    const int nx = g.cells[0], ny = g.cells[1], nz = g.cells[2];
    const std::size_t sy = static_cast<std::size_t>(nx), sz = static_cast<std::size_t>(nx) * ny;
    const auto& wx = s.weight[0];
    const auto& wy = s.weight[1];
    const auto& wz = s.weight[2];
    const std::vector<double>& ip = inverse_pivot_;
    std::vector<double>& q = z;  // the forward sweep's result, overwritten in place by the backward one
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const std::size_t c = g.cell_index(i, j, k);
                double t = r[c];
                if (i > 0) t += wx[g.face_index(0, i, j, k)] * ip[c - 1] * q[c - 1];
                if (j > 0) t += wy[g.face_index(1, i, j, k)] * ip[c - sy] * q[c - sy];
                if (k > 0) t += wz[g.face_index(2, i, j, k)] * ip[c - sz] * q[c - sz];
                q[c] = t * ip[c];
            }
    for (int k = nz - 1; k >= 0; --k)
        for (int j = ny - 1; j >= 0; --j)
            for (int i = nx - 1; i >= 0; --i) {
                const std::size_t c = g.cell_index(i, j, k);
                double t = q[c];
                if (i < nx - 1) t += wx[g.face_index(0, i + 1, j, k)] * ip[c] * z[c + 1];
                if (j < ny - 1) t += wy[g.face_index(1, i, j + 1, k)] * ip[c] * z[c + sy];
                if (k < nz - 1) t += wz[g.face_index(2, i, j, k + 1)] * ip[c] * z[c + sz];
                z[c] = t * ip[c];
            }
}

PressureSolveResult ConjugateGradient::solve(const PressureSystem& s, const std::vector<double>& b,
                                                    std::vector<double>& p, double scale, double tolerance,
                                                    int max_iterations) {
    const std::size_t n = s.grid.cell_count();
    PressureSolveResult result;
    p.resize(n, 0.0);
    rhs_ = b;
    // A singular system (no pressure fixed) has a solution only for a mean-free right-hand side: remove
    // the mean (the round-off of a balanced flux, or the imbalance of extrapolated fluxes).
    if (s.singular) {
        const double m = mean(rhs_);
        for (double& v : rhs_) v -= m;
    }
    const double bnorm = std::sqrt(dot(rhs_, rhs_));
    if (scale <= 0) scale = bnorm;
    if (scale <= 0) {
        // Nothing drives a pressure: still fluid, or a flow with no divergence to remove.
        for (double& v : p) v = 0;
        result.converged = true;
        return result;
    }
    const double target = tolerance * scale;
    if (preconditioner_ == Preconditioner::incomplete_cholesky) factor(s);

    apply_pressure_operator(s, p, q_);
    r_.resize(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (std::size_t c = 0; c < n; ++c) r_[c] = rhs_[c] - q_[c];
    precondition(s, r_, z_);
    d_ = z_;
    double rz = dot(r_, z_);
    double rnorm = std::sqrt(dot(r_, r_));
    int it = 0;
    while (rnorm > target && it < max_iterations) {
        apply_pressure_operator(s, d_, q_);
        const double dq = dot(d_, q_);
        if (!(dq > 0)) break;  // breakdown (only at round-off level, or a non-finite input)
        const double alpha = rz / dq;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
        for (std::size_t c = 0; c < n; ++c) {
            p[c] += alpha * d_[c];
            r_[c] -= alpha * q_[c];
        }
        precondition(s, r_, z_);
        const double rz_new = dot(r_, z_);
        const double beta = rz_new / rz;
        rz = rz_new;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
        for (std::size_t c = 0; c < n; ++c) d_[c] = z_[c] + beta * d_[c];
        rnorm = std::sqrt(dot(r_, r_));
        ++it;
    }
    if (s.singular) {
        const double m = mean(p);
        for (double& v : p) v -= m;
    }
    result.iterations = it;
    result.relative_residual = rnorm / scale;
    result.converged = std::isfinite(rnorm) && rnorm <= target;
    double worst = -1;
    for (std::size_t c = 0; c < n; ++c) {
        if (std::isnan(r_[c])) {  // the first NaN names the cell
            result.worst_cell = c;
            break;
        }
        if (std::fabs(r_[c]) > worst) {
            worst = std::fabs(r_[c]);
            result.worst_cell = c;
        }
    }
    return result;
}

}  // namespace topple::cfd
