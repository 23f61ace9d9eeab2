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
void merge_sorted(const SoaVector<uint32_t>& old_a, const SoaVector<uint32_t>& old_b,
                  const SoaVector<uint32_t>& new_a, const SoaVector<uint32_t>& new_b, Carry&& carry) {
    std::size_t o = 0;
    for (std::size_t k = 0; k < new_a.size(); ++k) {
        while (o < old_a.size() && pair_less(old_a[o], old_b[o], new_a[k], new_b[k])) ++o;
        if (o < old_a.size() && old_a[o] == new_a[k] && old_b[o] == new_b[k]) carry(o, k);
    }
}

}  // namespace

void ContactTable::resize(std::size_t n) {
    resize_all(n, i, j, sx, sy, sz, normal_force);
    if (rolling) resize_all(n, mrx, mry, mrz);
    second_force.assign(n, SideForce{});
}

void build_pair_gather_index(const SoaVector<uint32_t>& i, const SoaVector<uint32_t>& j, std::size_t balls,
                             SoaVector<uint32_t>& first, SoaVector<uint32_t>& second_offset,
                             SoaVector<uint32_t>& second_row, SoaVector<uint32_t>& second_slot) {
    const std::size_t rows = i.size();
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
}

void ContactTable::build_gather_index(std::size_t balls) {
    build_pair_gather_index(i, j, balls, first, second_offset, second_row, second_slot);
    // A new table's slots are zero (resize); the next force evaluation writes the slot of every touching
    // row. A table restored from a checkpoint keeps the forces it was saved with.
    if (second_force.size() != size()) second_force.assign(size(), SideForce{});
}

namespace {

// One merge for both tables: the new pairs, the history of the pairs that were already there (zero for
// the others), the last evaluation's outputs zeroed, then the gather index. A and B name the table's two
// pair columns. Column by column, so that the rebuild never holds a second table beside the first: at
// most one old and one new column at a time (docs/BENCHMARKS.md "Memory").
template <typename Table, SoaVector<uint32_t> Table::*A, SoaVector<uint32_t> Table::*B>
void merge_table(Table& table, SoaVector<uint32_t>&& new_a, SoaVector<uint32_t>&& new_b, std::size_t balls) {
    constexpr uint32_t kNone = ~uint32_t{0};
    std::vector<uint32_t> from(new_a.size(), kNone);  // the old row of each new pair, if it had one
    merge_sorted(table.*A, table.*B, new_a, new_b, [&](std::size_t o, std::size_t k) { from[k] = static_cast<uint32_t>(o); });
    const auto carry = [&from](SoaVector<double>& column) {
        SoaVector<double> next(from.size(), 0.0);
        for (std::size_t k = 0; k < from.size(); ++k)
            if (from[k] != kNone) next[k] = column[from[k]];
        column.swap(next);
    };
    // The last normal force too: the force pass knows by it that the pair touched, and clears its history
    // if it has come apart (tests/unit/test_dem_contact_opening.cpp).
    for (SoaVector<double>* column : table.history_columns()) carry(*column);
    table.*A = std::move(new_a);
    table.*B = std::move(new_b);
    table.clear_outputs();
    table.build_gather_index(balls);
}

}  // namespace

void merge_pairs(ContactTable& table, SoaVector<uint32_t> new_i, SoaVector<uint32_t> new_j, std::size_t balls) {
    merge_table<ContactTable, &ContactTable::i, &ContactTable::j>(table, std::move(new_i), std::move(new_j), balls);
}

std::vector<SoaVector<double>*> ContactTable::history_columns() {
    std::vector<SoaVector<double>*> c{&normal_force, &sx, &sy, &sz};
    if (rolling) c.insert(c.end(), {&mrx, &mry, &mrz});
    return c;
}

void ContactTable::clear_outputs() {
    // Freed before the new one is made: the two are never held together.
    SoaVector<SideForce>().swap(second_force);
    second_force.assign(size(), SideForce{});
}

std::vector<SoaVector<double>*> WallContactTable::history_columns() {
    std::vector<SoaVector<double>*> c{&normal_force, &sx, &sy, &sz};
    if (rolling) c.insert(c.end(), {&mrx, &mry, &mrz});
    return c;
}

void WallContactTable::clear_outputs() {
    for (SoaVector<double>* column : {&fx, &fy, &fz, &mx, &my, &mz}) {
        SoaVector<double>().swap(*column);
        column->assign(size(), 0.0);
    }
}

void WallContactTable::resize(std::size_t n) {
    resize_all(n, ball, wall, sx, sy, sz, fx, fy, fz, mx, my, mz, normal_force);
    if (rolling) resize_all(n, mrx, mry, mrz);
}

void merge_wall_pairs(WallContactTable& table, SoaVector<uint32_t> new_ball, SoaVector<uint32_t> new_wall,
                      std::size_t balls) {
    merge_table<WallContactTable, &WallContactTable::ball, &WallContactTable::wall>(table, std::move(new_ball),
                                                                                     std::move(new_wall), balls);
}

void WallContactTable::build_gather_index(std::size_t balls) {
    first.assign(balls + 1, 0);
    for (uint32_t b : ball) ++first[b + 1];
    for (std::size_t b = 0; b < balls; ++b) first[b + 1] += first[b];
}

void BondTable::resize(std::size_t n) {
    resize_all(n, i, j, tensile_strength, cohesion);
    for (SoaVector<double>* column : load_columns()) column->resize(n, 0.0);
    second_force.assign(n, SideForce{});
}

void BondTable::build_gather_index(std::size_t balls) {
    build_pair_gather_index(i, j, balls, first, second_offset, second_row, second_slot);
    if (second_force.size() != size()) second_force.assign(size(), SideForce{});
}

void BondTable::remove_rows(const std::vector<uint8_t>& keep, std::size_t balls) {
    // The j-side forces move with their rows to the new slots, so that the table still holds the last
    // evaluation of the bonds that remain (the gather of this step reads them).
    std::vector<SideForce> kept_force;
    std::size_t m = 0;
    for (std::size_t k = 0; k < size(); ++k) {
        if (!keep[k]) continue;
        i[m] = i[k], j[m] = j[k];
        set_state(m, state(k));
        tensile_strength[m] = tensile_strength[k], cohesion[m] = cohesion[k];
        kept_force.push_back(second_force[second_slot[k]]);
        ++m;
    }
    resize_all(m, i, j, tensile_strength, cohesion);
    for (SoaVector<double>* column : load_columns()) column->resize(m);
    build_pair_gather_index(i, j, balls, first, second_offset, second_row, second_slot);
    second_force.assign(m, SideForce{});
    for (std::size_t k = 0; k < m; ++k) second_force[second_slot[k]] = kept_force[k];
}

void JointTable::resize(std::size_t n) {
    resize_all(n, i, j, set, active, state, njx, njy, njz, area, reach2);
    second_force.assign(n, SideForce{});
}

void JointTable::build_gather_index(std::size_t balls) {
    build_pair_gather_index(i, j, balls, first, second_offset, second_row, second_slot);
    if (second_force.size() != size()) second_force.assign(size(), SideForce{});
}

void merge_joint_pairs(JointTable& table, const SoaVector<uint32_t>& new_i, const SoaVector<uint32_t>& new_j,
                       const SoaVector<uint16_t>& new_set, std::size_t balls) {
    // The new rows: every new pair, plus the active rows of the old table that the new list lacks (a joint
    // contact lives until it breaks or ends by its own criterion, dem_bonds.cpp), in (i, j) order.
    SoaVector<uint32_t> ai, aj;
    SoaVector<uint16_t> aset;
    std::vector<long> from;  // old row carried into each new row, -1 if none
    std::size_t o = 0;
    auto take_old = [&](std::size_t k) {
        ai.push_back(table.i[k]), aj.push_back(table.j[k]), aset.push_back(table.set[k]);
        from.push_back(static_cast<long>(k));
    };
    for (std::size_t k = 0; k < new_i.size(); ++k) {
        while (o < table.size() && pair_less(table.i[o], table.j[o], new_i[k], new_j[k])) {
            if (table.active[o]) take_old(o);
            ++o;
        }
        if (o < table.size() && table.i[o] == new_i[k] && table.j[o] == new_j[k]) {
            take_old(o++);
        } else {
            ai.push_back(new_i[k]), aj.push_back(new_j[k]), aset.push_back(new_set[k]);
            from.push_back(-1);
        }
    }
    for (; o < table.size(); ++o)
        if (table.active[o]) take_old(o);
    JointTable next;
    next.resize(ai.size());
    next.i = std::move(ai), next.j = std::move(aj), next.set = std::move(aset);
    for (std::size_t k = 0; k < from.size(); ++k) {
        if (from[k] < 0) continue;
        const std::size_t q = static_cast<std::size_t>(from[k]);
        next.active[k] = table.active[q], next.state[k] = table.state[q];
        next.njx[k] = table.njx[q], next.njy[k] = table.njy[q], next.njz[k] = table.njz[q];
        next.area[k] = table.area[q];
        next.reach2[k] = table.reach2[q];
    }
    table = std::move(next);
    table.build_gather_index(balls);
}

}  // namespace topple::dem
