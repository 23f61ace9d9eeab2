// Contact table: history carried across rebuilds, gather index.
#include <gtest/gtest.h>

#include "topple/dem/contact_table.h"

using namespace topple::dem;

TEST(ContactTable, MergeKeepsHistoryOfPairsThatStay) {
    ContactTable t;
    merge_pairs(t, {0, 0, 1}, {1, 2, 2}, 3);
    t.sx[1] = 7.0;  // pair (0,2)
    t.sy[2] = 3.0;  // pair (1,2)
    merge_pairs(t, {0, 1, 1}, {2, 2, 3}, 4);
    ASSERT_EQ(t.size(), 3u);
    EXPECT_EQ(t.i[0], 0u);
    EXPECT_EQ(t.j[0], 2u);
    EXPECT_DOUBLE_EQ(t.sx[0], 7.0);  // (0,2) kept its history
    EXPECT_DOUBLE_EQ(t.sy[1], 3.0);  // (1,2) too
    EXPECT_DOUBLE_EQ(t.sx[2], 0.0);  // (1,3) is new
}

TEST(ContactTable, GatherIndex) {
    ContactTable t;
    merge_pairs(t, {0, 0, 1, 2}, {1, 3, 3, 3}, 4);
    EXPECT_EQ(t.first, (topple::SoaVector<uint32_t>{0, 2, 3, 4, 4}));
    EXPECT_EQ(t.second_offset, (topple::SoaVector<uint32_t>{0, 0, 1, 1, 4}));
    // rows where ball 3 is j: 1, 2, 3 in row order
    EXPECT_EQ(std::vector<uint32_t>(t.second_row.begin() + 1, t.second_row.end()),
              (std::vector<uint32_t>{1, 2, 3}));
}

TEST(WallContactTable, MergeAndIndex) {
    WallContactTable t;
    merge_wall_pairs(t, {0, 2, 2}, {1, 0, 3}, 3);
    t.sz[2] = 5.0;
    merge_wall_pairs(t, {1, 2}, {0, 3}, 3);
    EXPECT_DOUBLE_EQ(t.sz[1], 5.0);
    EXPECT_EQ(t.first, (topple::SoaVector<uint32_t>{0, 0, 1, 2}));
}
