#pragma once
// Counter-based random numbers: value = hash(seed, stream, counter). No hidden state, so a result
// never depends on the order in which threads draw numbers, and a checkpoint needs no RNG state.
#include <cmath>
#include <cstdint>

namespace topple {

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mix with good avalanche.
constexpr uint64_t mix64(uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/// Uniform double in [0, 1) for (seed, stream, counter).
constexpr double uniform01(uint64_t seed, uint64_t stream, uint64_t counter) {
    uint64_t h = mix64(mix64(mix64(seed) ^ stream) ^ counter);
    return static_cast<double>(h >> 11) * 0x1.0p-53;
}

/// Standard normal deviate for (seed, stream, counter), by Box-Muller on two uniforms.
inline double normal01(uint64_t seed, uint64_t stream, uint64_t counter) {
    double u1 = uniform01(seed, stream, 2 * counter);
    double u2 = uniform01(seed, stream, 2 * counter + 1);
    if (u1 < 1e-300) u1 = 1e-300;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace topple
