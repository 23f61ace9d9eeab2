// SoaVector (core/soa_vector.h): every buffer starts on a cache line, whatever its element's alignment (the
// packed kinematics are alignas(32); plain operator new gives 16, and the vectorized loads of a misaligned
// small buffer crashed a copied DemSystem); large buffers start at different offsets in their pages, so that
// the columns one loop reads do not share an L1 set; and the vector behaves as a std::vector.
#include <gtest/gtest.h>

#include <cstdint>
#include <set>
#include <vector>

#include "topple/core/soa_vector.h"
#include "topple/dem/dem_system.h"

namespace {

std::uintptr_t address(const void* p) { return reinterpret_cast<std::uintptr_t>(p); }

TEST(SoaVector, EveryBufferStartsOnACacheLine) {
    for (std::size_t n : {1u, 3u, 100u, 2000u, 25690u}) {
        topple::SoaVector<topple::dem::BallKinematics> kin(n);
        topple::SoaVector<double> column(n);
        topple::SoaVector<uint16_t> small(n);
        EXPECT_EQ(address(kin.data()) % 64, 0u) << n;
        EXPECT_EQ(address(column.data()) % 64, 0u) << n;
        EXPECT_EQ(address(small.data()) % 64, 0u) << n;
        const topple::SoaVector<topple::dem::BallKinematics> copy = kin;  // what DemSystem's copy does
        EXPECT_EQ(address(copy.data()) % 64, 0u) << n;
    }
}

TEST(SoaVector, LargeColumnsStartInDifferentSetsOfTheirPages) {
    // 22 columns of the paper-scale slope's 25,690 balls, allocated one after the other as a checkpoint's
    // reader does: 22 different offsets within the page (64 lines per page).
    std::vector<topple::SoaVector<double>> columns(22);
    std::set<std::uintptr_t> offsets;
    for (auto& c : columns) {
        c.resize(25690);
        offsets.insert(address(c.data()) % 4096);
    }
    EXPECT_EQ(offsets.size(), columns.size());
}

TEST(SoaVector, BehavesAsAVector) {
    topple::SoaVector<double> v;
    for (int k = 0; k < 10000; ++k) v.push_back(0.5 * k);  // grows through small and large buffers
    ASSERT_EQ(v.size(), 10000u);
    for (int k = 0; k < 10000; ++k) ASSERT_EQ(v[k], 0.5 * k);
    topple::SoaVector<double> w = v;
    w.resize(3);
    w.shrink_to_fit();
    EXPECT_EQ(w, (topple::SoaVector<double>{0.0, 0.5, 1.0}));
    v.swap(w);
    EXPECT_EQ(v.size(), 3u);
    EXPECT_EQ(w.size(), 10000u);
}

}  // namespace
