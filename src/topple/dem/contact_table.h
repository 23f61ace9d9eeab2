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
// Parallel bonds and smooth joints have tables of their own (BondTable, JointTable below), with the
// same gather design: the linear table, which every granular run uses, carries no columns for them.
#include <array>
#include <cstdint>
#include <vector>

#include "topple/core/soa_vector.h"
#include "topple/dem/models/parallel_bond.h"
#include "topple/dem/models/smooth_joint.h"

namespace topple::dem {

/// A contact's force and moment on one of its two balls.
struct SideForce {
    double fx = 0, fy = 0, fz = 0;          ///< [N]
    double mx = 0, my = 0, mz = 0;          ///< [N m]
};

struct ContactTable {
    // the pair
    SoaVector<uint32_t> i, j;
    // history (carried across rebuilds)
    SoaVector<double> sx, sy, sz;         ///< shear force on j [N]
    /// Rolling moment on j [N m] (linear.h rolling_resistance), present only when `rolling` is set: a
    /// table without rolling resistance carries no columns for it.
    bool rolling = false;
    SoaVector<double> mrx, mry, mrz;
    // output of the last force evaluation
    SoaVector<double> normal_force;       ///< spring normal force k_n delta_n, 0 when apart [N]
    /// The force and moment of each row on its ball j, stored in the j-sorted order of the gather index
    /// (slot second_slot[row]), so that the gather reads each ball's j side contiguously. The i side is
    /// summed per ball while the rows (sorted by i) are evaluated: DemSystem::first_side.
    SoaVector<SideForce> second_force;
    // gather index over balls (rebuilt with the table)
    SoaVector<uint32_t> first;            ///< size n+1: rows with i == ball are [first[b], first[b+1])
    SoaVector<uint32_t> second_offset;    ///< size n+1
    SoaVector<uint32_t> second_row;       ///< rows with j == ball
    SoaVector<uint32_t> second_slot;      ///< inverse of second_row: the slot of each row

    std::size_t size() const { return i.size(); }
    /// Resizes every per-row column to n rows (new rows zeroed).
    void resize(std::size_t n);
    /// Rebuilds first/second_offset/second_row for `balls` balls (rows must be sorted by (i, j)).
    void build_gather_index(std::size_t balls);
    /// The per-row columns a rebuild carries for a pair that stays: the last normal force and the shear
    /// (and rolling) history.
    std::vector<SoaVector<double>*> history_columns();
    /// The last evaluation's j-side outputs zeroed, one per row (after a rebuild).
    void clear_outputs();
};

/// The CSR gather index of a pair table sorted by (i, j): rows as i are [first[b], first[b+1]); rows as j
/// are second_row[second_offset[b] .. second_offset[b+1]); second_slot is the inverse of second_row.
void build_pair_gather_index(const SoaVector<uint32_t>& i, const SoaVector<uint32_t>& j, std::size_t balls,
                             SoaVector<uint32_t>& first, SoaVector<uint32_t>& second_offset,
                             SoaVector<uint32_t>& second_row, SoaVector<uint32_t>& second_slot);

/// Replaces `table`'s pairs by `new_i`, `new_j` (sorted by (i, j)), keeping the history of the pairs
/// present in both. Rebuilds the gather index.
void merge_pairs(ContactTable& table, SoaVector<uint32_t> new_i, SoaVector<uint32_t> new_j, std::size_t balls);

/// Ball-wall contacts: one row per (ball, wall) pair closer than R + skin, sorted by ball then wall.
struct WallContactTable {
    SoaVector<uint32_t> ball, wall;
    SoaVector<double> sx, sy, sz;         ///< shear force on the ball [N]
    bool rolling = false;                   ///< as ContactTable: the rolling moment columns exist
    SoaVector<double> mrx, mry, mrz;      ///< rolling moment on the ball [N m]
    SoaVector<double> fx, fy, fz;         ///< force on the ball [N]
    SoaVector<double> mx, my, mz;         ///< moment on the ball [N m]
    SoaVector<double> normal_force;
    SoaVector<uint32_t> first;            ///< size n+1: rows of ball b are [first[b], first[b+1])

    std::size_t size() const { return ball.size(); }
    void resize(std::size_t n);
    /// As ContactTable's.
    std::vector<SoaVector<double>*> history_columns();
    void clear_outputs();
    /// Rebuilds `first` for `balls` balls (rows must be sorted by ball).
    void build_gather_index(std::size_t balls);
};

/// Same as merge_pairs, for ball-wall rows.
void merge_wall_pairs(WallContactTable& table, SoaVector<uint32_t> new_ball, SoaVector<uint32_t> new_wall,
                      std::size_t balls);

/// Parallel bonds (PHYSICS.md 3), installed once and never re-formed. One row per bond, sorted by (i, j)
/// (array indices); a bond lives until it breaks, whether or not its balls touch or are in the Verlet
/// list. The linear part of a bonded contact is the pair's row in ContactTable, as for any pair.
struct BondTable {
    SoaVector<uint32_t> i, j;
    // The loads each bond carries (the fields of BondState, one column each, zero at installation): the
    // vectorized law reads and writes them in place, rows begin..end being contiguous.
    SoaVector<double> fn, fsx, fsy, fsz, mtx, mty, mtz, mbx, mby, mbz;
    SoaVector<double> tensile_strength;   ///< sigma-bar_c of each bond [Pa] (scatter drawn at installation)
    SoaVector<double> cohesion;           ///< c-bar of each bond [Pa]
    SoaVector<SideForce> second_force;    ///< j side, in slot order (as ContactTable)
    SoaVector<uint32_t> first, second_offset, second_row, second_slot;

    std::size_t size() const { return i.size(); }
    /// The loads of bond k as one BondState (the scalar law's form), and back.
    BondState state(std::size_t k) const {
        return {fn[k], fsx[k], fsy[k], fsz[k], mtx[k], mty[k], mtz[k], mbx[k], mby[k], mbz[k]};
    }
    void set_state(std::size_t k, const BondState& s) {
        fn[k] = s.fn, fsx[k] = s.fsx, fsy[k] = s.fsy, fsz[k] = s.fsz, mtx[k] = s.mtx, mty[k] = s.mty;
        mtz[k] = s.mtz, mbx[k] = s.mbx, mby[k] = s.mby, mbz[k] = s.mbz;
    }
    /// The ten load columns in BondState's order: the one list that resizing, the checkpoint and the
    /// memory count go through.
    std::array<SoaVector<double>*, 10> load_columns() {
        return {&fn, &fsx, &fsy, &fsz, &mtx, &mty, &mtz, &mbx, &mby, &mbz};
    }
    std::array<const SoaVector<double>*, 10> load_columns() const {
        return {&fn, &fsx, &fsy, &fsz, &mtx, &mty, &mtz, &mbx, &mby, &mbz};
    }
    void resize(std::size_t n);
    void build_gather_index(std::size_t balls);
    /// Removes the rows with keep[k] == 0 (broken bonds) and rebuilds the gather index.
    void remove_rows(const std::vector<uint8_t>& keep, std::size_t balls);
};

/// Smooth-joint contacts (PHYSICS.md 4): pairs whose balls lie on opposite sides of a joint plane. A row
/// is created when such a pair enters the Verlet list and becomes active when the balls first touch (or
/// at bond installation, when their gap is within the tolerance); from then on it follows the joint law
/// with the set's normal, oriented from i's side to j's side at activation. Rows are merged like
/// ContactTable's; an active row is kept even when the pair leaves the Verlet list, until it breaks
/// free and ends (DemSystem::joint_forces).
struct JointTable {
    SoaVector<uint32_t> i, j;
    SoaVector<uint16_t> set;              ///< index of the joint set (DemSettings::joints)
    SoaVector<uint8_t> active;            ///< 0 until activation
    SoaVector<SmoothJointState> state;
    SoaVector<double> njx, njy, njz;      ///< oriented joint normal, fixed at activation
    SoaVector<double> area;               ///< A = pi (lambda min(R1, R2))^2 [m^2]
    /// Squared centre distance beyond which an unbonded joint contact ends: (R1 + R2)^2, or the squared
    /// distance at installation when the balls were apart then (within the gap) [m^2].
    SoaVector<double> reach2;
    SoaVector<SideForce> second_force;
    SoaVector<uint32_t> first, second_offset, second_row, second_slot;

    std::size_t size() const { return i.size(); }
    void resize(std::size_t n);
    void build_gather_index(std::size_t balls);
};

/// Replaces the joint table's pairs by new_i, new_j, new_set (sorted by (i, j)), keeping the state of the
/// pairs present in both, and the active rows that are not in the new list.
void merge_joint_pairs(JointTable& table, const SoaVector<uint32_t>& new_i, const SoaVector<uint32_t>& new_j,
                       const SoaVector<uint16_t>& new_set, std::size_t balls);

}  // namespace topple::dem
