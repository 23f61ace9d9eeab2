#pragma once
// The persistent contact table (DESIGN.md "Data layout"). One row per pair of balls that the Verlet
// list holds (closer than R1 + R2 + skin), sorted by (i, j) with i < j (array indices). The rows carry
// their history (shear force, accumulated energies) across neighbour-list rebuilds: a rebuild merges
// the new pair list with the old table, so a pair that stays keeps its history.
//
// Forces are computed per row, then gathered per ball: rows where the ball is i are contiguous
// ([first[i], first[i+1])) and are summed as they are evaluated; rows where it is j are listed in a CSR
// index (second_offset, second_row), and each row writes its j-side force into its slot there. Every
// sum visits rows in a fixed order, so it does not depend on the thread count, and no atomics are needed.
//
// Later models (parallel bond, smooth joint) add columns here (a model kind per row, bond state);
// a bonded row is kept by the merge even when its pair leaves the Verlet list.
#include <cstdint>
#include <vector>

namespace topple::dem {

/// A contact's force and moment on one of its two balls.
struct SideForce {
    double fx = 0, fy = 0, fz = 0;          ///< [N]
    double mx = 0, my = 0, mz = 0;          ///< [N m]
};

struct ContactTable {
    // the pair
    std::vector<uint32_t> i, j;
    // history (carried across rebuilds)
    std::vector<double> sx, sy, sz;         ///< shear force on j [N]
    // output of the last force evaluation
    std::vector<double> normal_force;       ///< spring normal force k_n delta_n, 0 when apart [N]
    /// The force and moment of each row on its ball j, stored in the j-sorted order of the gather index
    /// (slot second_slot[row]), so that the gather reads each ball's j side contiguously. The i side is
    /// summed per ball while the rows (sorted by i) are evaluated: DemSystem::first_side.
    std::vector<SideForce> second_force;
    // gather index over balls (rebuilt with the table)
    std::vector<uint32_t> first;            ///< size n+1: rows with i == ball are [first[b], first[b+1])
    std::vector<uint32_t> second_offset;    ///< size n+1
    std::vector<uint32_t> second_row;       ///< rows with j == ball
    std::vector<uint32_t> second_slot;      ///< inverse of second_row: the slot of each row

    std::size_t size() const { return i.size(); }
    /// Resizes every per-row column to n rows (new rows zeroed).
    void resize(std::size_t n);
    /// Rebuilds first/second_offset/second_row for `balls` balls (rows must be sorted by (i, j)).
    void build_gather_index(std::size_t balls);
};

/// Replaces `table`'s pairs by `new_i`, `new_j` (sorted by (i, j)), keeping the history of the pairs
/// present in both. Rebuilds the gather index.
void merge_pairs(ContactTable& table, const std::vector<uint32_t>& new_i, const std::vector<uint32_t>& new_j,
                 std::size_t balls);

/// Ball-wall contacts: one row per (ball, wall) pair closer than R + skin, sorted by ball then wall.
struct WallContactTable {
    std::vector<uint32_t> ball, wall;
    std::vector<double> sx, sy, sz;         ///< shear force on the ball [N]
    std::vector<double> fx, fy, fz;         ///< force on the ball [N]
    std::vector<double> mx, my, mz;         ///< moment on the ball [N m]
    std::vector<double> normal_force;
    std::vector<uint32_t> first;            ///< size n+1: rows of ball b are [first[b], first[b+1])

    std::size_t size() const { return ball.size(); }
    void resize(std::size_t n);
    /// Rebuilds `first` for `balls` balls (rows must be sorted by ball).
    void build_gather_index(std::size_t balls);
};

/// Same as merge_pairs, for ball-wall rows.
void merge_wall_pairs(WallContactTable& table, const std::vector<uint32_t>& new_ball,
                      const std::vector<uint32_t>& new_wall, std::size_t balls);

}  // namespace topple::dem
