// Broad phase: the grid finds exactly the pairs a brute-force search finds, sorted by (i, j).
#include <gtest/gtest.h>

#include "topple/core/rng.h"
#include "topple/dem/neighbor_grid.h"

using namespace topple;
using namespace topple::dem;

TEST(NeighborGrid, SameAsBruteForce) {
    Particles p;
    const int n = 2000;
    for (int k = 0; k < n; ++k) {
        Vec3 x{uniform01(3, 0, k) * 0.1, uniform01(3, 1, k) * 0.05, uniform01(3, 2, k) * 0.08};
        p.add(k, x, {}, {}, 1e-3 + 1e-3 * uniform01(3, 3, k), 2500);
    }
    const double skin = 3e-4;
    NeighborGrid g;
    g.configure({0, 0, 0}, {0.1, 0.05, 0.08}, 2e-3, skin, p.size());
    topple::SoaVector<uint32_t> pi, pj;
    g.find_pairs(p, skin, pi, pj);
    topple::SoaVector<uint32_t> bi, bj;
    for (int a = 0; a < n; ++a)
        for (int b = a + 1; b < n; ++b) {
            const Vec3 d = p.position(b) - p.position(a);
            const double reach = p.radius[a] + p.radius[b] + skin;
            if (dot(d, d) < reach * reach) bi.push_back(a), bj.push_back(b);
        }
    EXPECT_GT(bi.size(), 100u);
    EXPECT_EQ(pi, bi);
    EXPECT_EQ(pj, bj);
}
