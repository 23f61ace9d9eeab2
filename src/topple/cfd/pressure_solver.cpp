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

void precondition(const PressureSystem& s, const std::vector<double>& r, std::vector<double>& z) {
    const std::size_t n = r.size();
    z.resize(n);
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (std::size_t c = 0; c < n; ++c) z[c] = s.diagonal[c] > 0 ? r[c] / s.diagonal[c] : 0.0;
}

}  // namespace

PressureSolveResult JacobiConjugateGradient::solve(const PressureSystem& s, const std::vector<double>& b,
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
