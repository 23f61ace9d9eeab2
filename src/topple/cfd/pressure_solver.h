#pragma once
// The pressure equation of the projection (PHYSICS.md 6.3, step 2) as a linear system, and the
// interface of the solvers for it. The system is the 7-point cell-centred operator
//
//   (A p)_c = diagonal_c p_c - sum over the faces f of c between two cells: weight_f p_neighbour
//
// with weight_f = beta_f / h_a^2 > 0, so A is symmetric and diagonally dominant (positive definite when a
// face fixes the pressure, semi-definite with the constants as null space when none does). The solver
// needs nothing else, so a structured multigrid (hypre's SMG/PFMG, DESIGN.md "Scale path") can
// implement PressureSolver on the same description later.
#include <array>
#include <cstddef>
#include <memory>
#include <vector>

#include "topple/cfd/grid.h"

namespace topple::cfd {

struct PressureSystem {
    GridGeometry grid;
    /// Off-diagonal weights on the faces normal to each axis (indexed by grid.face_index); the box's
    /// boundary faces carry 0 (their Dirichlet part, if any, is in `diagonal` and in the right-hand side).
    std::array<std::vector<double>, 3> weight;
    std::vector<double> diagonal;  ///< per cell
    /// No face fixes the pressure: A is singular, the right-hand side is made mean-free and the solution
    /// is the one of mean zero (the pressure reference of PHYSICS.md 6.4).
    bool singular = false;
};

struct PressureSolveResult {
    bool converged = false;
    int iterations = 0;
    /// Final ||b - A p||_2 relative to `scale` (see PressureSolver::solve).
    double relative_residual = 0;
    std::size_t worst_cell = 0;  ///< cell of the largest |b - A p|
};

class PressureSolver {
public:
    virtual ~PressureSolver() = default;
    /// Solves A p = b, starting from the p given (the last step's pressure: a warm start). Converged when
    /// ||b - A p||_2 <= tolerance * scale, where scale > 0 is the caller's measure of the size of the
    /// right-hand side's terms (the fluid solver passes the norm of the gross flux per cell, so that a
    /// flow that is already divergence-free does not ask for a residual below round-off). scale = 0 and
    /// b = 0: p = 0. Never throws for non-convergence: the result says so.
    virtual PressureSolveResult solve(const PressureSystem& system, const std::vector<double>& b,
                                      std::vector<double>& p, double scale, double tolerance,
                                      int max_iterations) = 0;
};

/// y = A x for the system (a plain loop over cells, each writing its own y: thread-independent).
void apply_pressure_operator(const PressureSystem& system, const std::vector<double>& x, std::vector<double>& y);

/// The preconditioners of ConjugateGradient.
/// - jacobi: z = r / diagonal (parallel loops);
/// - incomplete_cholesky: the modified incomplete Cholesky factor MIC(0) of A in the cells' natural order
///   (i fastest), tau = 0.97 and the safety factor sigma = 0.25 of Bridson, "Fluid Simulation for Computer
///   Graphics" (2nd ed., section 5.4); the factor and its two triangular sweeps are serial loops, so its bits
///   do not depend on the thread count either. On the coupled benchmark's 18 x 4 x 24 cells it cuts the
///   iterations from about 96 to about 30 (docs/BENCHMARKS.md).
enum class Preconditioner { jacobi, incomplete_cholesky };

/// Preconditioned conjugate gradient, matrix-free. Every dot product goes through deterministic_sum
/// (core/parallel.h), so the iterates are bitwise independent of the thread count.
class ConjugateGradient final : public PressureSolver {
public:
    explicit ConjugateGradient(Preconditioner preconditioner = Preconditioner::incomplete_cholesky)
        : preconditioner_(preconditioner) {}
    PressureSolveResult solve(const PressureSystem& system, const std::vector<double>& b, std::vector<double>& p,
                              double scale, double tolerance, int max_iterations) override;

private:
    void factor(const PressureSystem& s);
    void precondition(const PressureSystem& s, const std::vector<double>& r, std::vector<double>& z);

    Preconditioner preconditioner_;
    std::vector<double> r_, z_, d_, q_, rhs_;  // work arrays, kept between calls
    std::vector<double> inverse_pivot_;        // MIC(0): 1 / sqrt(e_c) per cell (0 where A has no diagonal)
};

}  // namespace topple::cfd
