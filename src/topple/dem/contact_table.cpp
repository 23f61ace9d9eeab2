#include "topple/dem/contact_table.h"

#include <cstdint>

namespace topple::dem {
namespace {

template <typename... Columns>
void resize_all(std::size_t n, Columns&... columns) {
    (columns.resize(n, {}), ...);
}

// Pairs (a, b) compared lexicographically; both tables are sorted this way.
inline bool pair_less(uint32_t a1, uint32_t b1, uint32_t a2, uint32_t b2) {
    return a1 < a2 || (a1 == a2 && b1 < b2);
}

// Walks the old and new sorted pair lists together; for a pair in both, `carry(old_row, new_row)`.
template <typename Carry>
void merge_sorted(const std::vector<uint32_t>& old_a, const std::vector<uint32_t>& old_b,
                  const std::vector<uint32_t>& new_a, const std::vector<uint32_t>& new_b, Carry&& carry) {
    std::size_t o = 0;
    for (std::size_t k = 0; k < new_a.size(); ++k) {
        while (o < old_a.size() && pair_less(old_a[o], old_b[o], new_a[k], new_b[k])) ++o;
        if (o < old_a.size() && old_a[o] == new_a[k] && old_b[o] == new_b[k]) carry(o, k);
    }
}

}  // namespace

void ContactTable::resize(std::size_t n) {
    resize_all(n, i, j, sx, sy, sz, normal_force);
    second_force.assign(n, SideForce{});
}

void ContactTable::build_gather_index(std::size_t balls) {
    const std::size_t rows = size();
    first.assign(balls + 1, 0);
    second_offset.assign(balls + 1, 0);
    for (std::size_t k = 0; k < rows; ++k) {
        ++first[i[k] + 1];
        ++second_offset[j[k] + 1];
    }
    for (std::size_t b = 0; b < balls; ++b) {
        first[b + 1] += first[b];
        second_offset[b + 1] += second_offset[b];
    }
    second_row.resize(rows);
    second_slot.resize(rows);
    std::vector<uint32_t> fill(second_offset.begin(), second_offset.end() - 1);
    for (std::size_t k = 0; k < rows; ++k) {
        second_slot[k] = fill[j[k]]++;
        second_row[second_slot[k]] = static_cast<uint32_t>(k);
    }
    // A new table's slots are zero (resize); the next force evaluation writes the slot of every touching
    // row. A table restored from a checkpoint keeps the forces it was saved with.
    if (second_force.size() != rows) second_force.assign(rows, SideForce{});
}

namespace {

// One merge for both tables: a new table with the new pairs, the shear history of the pairs that were
// already there, then its gather index. A and B name the table's two pair columns.
template <typename Table, auto A, auto B>
void merge_table(Table& table, const std::vector<uint32_t>& new_a, const std::vector<uint32_t>& new_b,
                 std::size_t balls) {
    Table next;
    next.resize(new_a.size());
    next.*A = new_a;
    next.*B = new_b;
    merge_sorted(table.*A, table.*B, new_a, new_b, [&](std::size_t o, std::size_t k) {
        next.sx[k] = table.sx[o];
        next.sy[k] = table.sy[o];
        next.sz[k] = table.sz[o];
    });
    table = std::move(next);
    table.build_gather_index(balls);
}

}  // namespace

void merge_pairs(ContactTable& table, const std::vector<uint32_t>& new_i, const std::vector<uint32_t>& new_j,
                 std::size_t balls) {
    merge_table<ContactTable, &ContactTable::i, &ContactTable::j>(table, new_i, new_j, balls);
}

void WallContactTable::resize(std::size_t n) {
    resize_all(n, ball, wall, sx, sy, sz, fx, fy, fz, mx, my, mz, normal_force);
}

void merge_wall_pairs(WallContactTable& table, const std::vector<uint32_t>& new_ball,
                      const std::vector<uint32_t>& new_wall, std::size_t balls) {
    merge_table<WallContactTable, &WallContactTable::ball, &WallContactTable::wall>(table, new_ball, new_wall, balls);
}

void WallContactTable::build_gather_index(std::size_t balls) {
    first.assign(balls + 1, 0);
    for (uint32_t b : ball) ++first[b + 1];
    for (std::size_t b = 0; b < balls; ++b) first[b + 1] += first[b];
}

}  // namespace topple::dem
