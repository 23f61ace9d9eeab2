// Broad phase: the grid finds exactly the pairs a brute-force search finds, sorted by (i, j), for a box of
// balls, a thin slab (as a slope between its side walls) with balls flung far out (a sparse bounding box, where
// the cell budget enlarges the cells), a single ball and none.
#include <gtest/gtest.h>

#include "topple/core/rng.h"
#include "topple/dem/neighbor_grid.h"

using namespace topple;
using namespace topple::dem;

namespace {
void brute_force(const Particles& p, double skin, topple::SoaVector<uint32_t>& bi, topple::SoaVector<uint32_t>& bj) {
    bi.clear(), bj.clear();
    const std::size_t n = p.size();
    for (std::size_t a = 0; a < n; ++a)
        for (std::size_t b = a + 1; b < n; ++b) {
            const Vec3 d = p.position(b) - p.position(a);
            const double reach = p.radius[a] + p.radius[b] + skin;
            if (dot(d, d) < reach * reach) bi.push_back(static_cast<uint32_t>(a)), bj.push_back(static_cast<uint32_t>(b));
        }
}
}  // namespace

TEST(NeighborGrid, SameAsBruteForce) {
    Particles p;
    const int n = 2000;
    for (int k = 0; k < n; ++k) {
        Vec3 x{uniform01(3, 0, k) * 0.1, uniform01(3, 1, k) * 0.05, uniform01(3, 2, k) * 0.08};
        p.add(k, x, {}, {}, 1e-3 + 1e-3 * uniform01(3, 3, k), 2500);
    }
    const double skin = 3e-4;
    NeighborGrid g;
    g.configure(2e-3, skin, p.size());
    topple::SoaVector<uint32_t> pi, pj;
    g.find_pairs(p, skin, pi, pj);
    topple::SoaVector<uint32_t> bi, bj;
    brute_force(p, skin, bi, bj);
    EXPECT_GT(bi.size(), 100u);
    EXPECT_EQ(pi, bi);
    EXPECT_EQ(pj, bj);
}

TEST(NeighborGrid, ThinSlabWithOutliersSameAsBruteForce) {
    Particles p;
    const int n = 3000;
    for (int k = 0; k < n; ++k) {
        // A slab 11 mm thick; every 500th ball far out (5 m away), so the bounding box is sparse and the cell
        // budget makes the cells larger than the edge needed.
        Vec3 x{uniform01(5, 0, k) * 0.3, uniform01(5, 1, k) * 0.011, uniform01(5, 2, k) * 0.2};
        if (k % 500 == 7) x = x + Vec3{5.0, 0.0, 3.0 * uniform01(5, 4, k)};
        p.add(k, x, {}, {}, 1.5e-3 + 1.5e-3 * uniform01(5, 3, k), 2500);
    }
    const double skin = 2e-4;
    NeighborGrid g;
    g.configure(3e-3, skin, p.size());
    topple::SoaVector<uint32_t> pi, pj, bi, bj;
    g.find_pairs(p, skin, pi, pj);
    brute_force(p, skin, bi, bj);
    EXPECT_GT(bi.size(), 1000u);
    EXPECT_EQ(pi, bi);
    EXPECT_EQ(pj, bj);
    // The same balls again after they moved (the grid follows their box at each search).
    for (std::size_t b = 0; b < p.size(); ++b) p.x[b] -= 0.5 * p.z[b];
    g.find_pairs(p, skin, pi, pj);
    brute_force(p, skin, bi, bj);
    EXPECT_EQ(pi, bi);
    EXPECT_EQ(pj, bj);
}

TEST(NeighborGrid, OneBallAndNone) {
    Particles p;
    NeighborGrid g;
    g.configure(2e-3, 1e-4, 0);
    topple::SoaVector<uint32_t> pi, pj;
    g.find_pairs(p, 1e-4, pi, pj);
    EXPECT_TRUE(pi.empty());
    p.add(0, {1, 2, 3}, {}, {}, 1e-3, 2500);
    g.find_pairs(p, 1e-4, pi, pj);
    EXPECT_TRUE(pi.empty());
}
