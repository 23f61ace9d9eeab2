#pragma once
// Loops and reductions whose result does not depend on the number of threads.
// A reduction is cut into fixed-size blocks (independent of the thread count); each block is summed
// in index order, then the block sums are added in block order. Any thread count gives the same bits.
#include <omp.h>

#include <cstddef>
#include <vector>

namespace topple {

inline constexpr std::size_t kReductionBlock = 1024;

/// Loops shorter than this run on one thread: starting a parallel region costs microseconds, more than
/// a few thousand light iterations (a 10-ball case ran 20x slower on 2 threads without it). Used in
/// `if(...)` clauses; it changes who computes, never what is computed.
inline constexpr std::size_t kParallelMin = 4096;

/// Sum of f(k) for k in [0, n), bitwise independent of the thread count. T must support += and T{}.
template <typename T, typename F>
T deterministic_sum(std::size_t n, F&& f) {
    const std::size_t nblocks = (n + kReductionBlock - 1) / kReductionBlock;
    std::vector<T> partial(nblocks, T{});
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (std::size_t b = 0; b < nblocks; ++b) {
        T s{};
        const std::size_t end = std::min(n, (b + 1) * kReductionBlock);
        for (std::size_t k = b * kReductionBlock; k < end; ++k) s += f(k);
        partial[b] = s;
    }
    T total{};
    for (const T& s : partial) total += s;
    return total;
}

/// Threads used by the parallel loops (OpenMP's current setting).
inline int thread_count() { return omp_get_max_threads(); }

}  // namespace topple
