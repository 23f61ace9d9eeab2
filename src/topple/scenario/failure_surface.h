#pragma once
// The failure surface and the failure mode of a jointed anti-dip rock slope at the end of a centrifuge-style
// toppling run: the measurement that the centrifuge tests of Adhikary, Dyskin, Jewell & Stewart (1997) "A
// study of the mechanism of flexural toppling failure of rock slopes", Rock Mech. Rock Eng. 30:75, report
// (a basal failure surface through the toe, rising 12-20 degrees above the normal to the joints), and the
// classification of Goodman & Bray (1976) "Toppling of rock slopes", Proc. ASCE Specialty Conf. on Rock
// Eng. for Foundations and Slopes 2:201 (flexural, block, block-flexure), as Amini, Majdi & Aydan (2009)
// "Stability analysis and the stabilization of flexural toppling failure", Rock Mech. Rock Eng. 42:751,
// and Amini, Majdi & Veshadi (2012) "Stability analysis of rock slopes against block-flexure toppling
// failure", Rock Mech. Rock Eng. 45:519, use it.
// It reads only the balls and the bonds that survive, not the rest of the scenario.
//
// Geometry (every length in metres, every angle in degrees). The x-z plane is the slope's cross-section,
// z up, y out of plane: the face points toward +x, from the crest edge (x_crest, z_top) down to the toe
// (x_toe, z_base), x_back < x_crest < x_toe, and the back boundary is at x_back. The joints of set 0 dip
// `dip` INTO the slope (toward -x); a column is the balls of one slab of set 0 (Particles::slab(0, b)).
// Its axis, going up, is a = (cos dip, sin dip): anti-dip columns lean out over the face.
//
// Definitions:
// - Segments. In each column, union-find over the intact bonds whose two balls are in the column; the
//   column's fixed balls (inv_mass == 0) count as one piece, the stable base. The root segment is the
//   one holding the fixed balls, else (a column with none) the one holding the lowest ball (least z0,
//   ties to the lower id). A segment of fewer than min_segment_balls balls is debris and is left out
//   of everything below (a few balls spalled off a face or a crest say nothing about the surface). The
//   segments above the root are the other, non-debris, segments.
// - Toppled. A column is toppled when the mean horizontal displacement x - x0 (toward the face) of the
//   balls of its segments above the root exceeds toppled_displacement (default half the mean radius of
//   the free balls). x0 is the state at 1 g; elastic deflection under the raised gravity is orders of
//   magnitude below a radius, while a column that toppled has moved by many; the mean over the segment
//   rather than the largest ball displacement keeps a stray ball from deciding. Signed, because a
//   toppling column moves toward +x and a column pushed back is not toppling.
// - Basal break. The broken-bond sites between the root and the segments above it are the pairs (a in
//   the root, b in a segment above) that touched at 1 g: |p0_b - p0_a| <= (1 + contact_gap)(r_a + r_b).
//   Every bond that joined two parts that are no longer connected has broken, and a pre-existing cross
//   joint that opened is found the same way (an unbonded joint leaves no crack in the crack list). The
//   basal point is the mean of their contact points p0_a + r_a/(r_a + r_b)(p0_b - p0_a), in 1 g
//   coordinates (x0, z0): where the break lies in the rock as it was, which is what the centrifuge papers'
//   figures draw, and not moved with the toppled columns. A toppled column with no such pair (its
//   segments above do not touch the root) gives no basal point, nor does one whose root moved (its mean
//   |x - x0| exceeds toppled_displacement): without fixed balls, e.g. a column cut off by the back
//   boundary, the root is only its lowest piece, and a break above a moving root is not on the surface.
// - The columns on the surface. Of the toppled columns with a basal point, those whose segment on the basal
//   break has rotated by at least rotated_fraction of the largest such rotation. When the fit is taken (the
//   early stop: the crest has moved 5 % of H) the columns near the face have toppled about their basal
//   breaks, by 7-14 degrees at paper scale, while the rock behind them has leaned and crept as a whole by a
//   few mm and 1-3 degrees; that rock passes the displacement test but has no basal surface yet, and its
//   "breaks" (the lowest separations of its columns) lie deep and flatten the line (paper scale: 3.4 degrees
//   over all 52 toppled columns, 16.7 over the 13 rotated ones; the seed's figures draw the surface under the
//   toppled zone). rotated_fraction = 0 uses every toppled column.
// - The fit. Least squares z = a + b x through the basal points of the columns on the surface, and Theil-Sen
//   (line_fit.h). rise = atan(-b), measured going into the slope from the toe; the failure-surface angle
//   is rise - (90 - dip): the angle between the basal surface and the joints' normal (0 when the surface
//   is normal to the joints). z_at_toe = a + b x_toe says whether the surface emanates from the toe.
//   ends_on: "back" when the line is below z_top at x_back (it meets the back boundary); else "crest"
//   when it is at or below z_top at x_crest (it reaches the top surface between the back and the crest
//   edge); else "face" (it passes above the crest edge, so it leaves the slope through the face).
// - The rigid motion of a segment: the 2-D rotation and translation in x-z that best carry its balls'
//   (x0, z0) to (x, z) (least squares, the 2-D Procrustes / Kabsch solution), rotation positive toward
//   +x (toppling); residual_ratio = RMS residual / L, where L, the segment's length along the column,
//   is the extent of its centres along a (in 1 g coordinates) plus its mean diameter. length_ratio =
//   L / t with t the joint spacing (the column's thickness).
// - Mode of a toppled column, by the balls of its segments above the root:
//   flexural when the long segments (length_ratio >= flexural_min_length_ratio) hold at least
//   mode_majority of them: continuous columns that broke in flexure (Goodman & Bray), one long piece
//   above the basal break, bent or not (residual_ratio is reported as the bending measure);
//   block when the short rigid segments (length_ratio <= block_max_length_ratio and residual_ratio <=
//   rigid_max_residual_ratio) hold at least mode_majority of them: blocks cut by cross joints or
//   breaks that each rotate as a whole;
//   block-flexure otherwise: a mix of long and short pieces, pieces of intermediate length, or short
//   pieces that bent (Amini et al. 2012: some blocks break in flexure, some overturn under their weight).
//   The slope's mode: flexural (block) when at least mode_majority of its toppled columns are flexural
//   (block), else block-flexure; none without a toppled column.
//   Thresholds and why: flexural columns in the centrifuge models are 10-30 joint spacings long (330 mm
//   slopes with 10 mm joints), the blocks of block toppling one to a few (Goodman & Bray's examples); 4
//   and 6 leave a band between them that is neither. A parabolic bend whose tip moves a fraction f of L
//   off the chord gives a residual ratio of about 0.075 f, and elastic strain in a bonded block is below
//   1e-3: 0.005 calls a piece bent when its bend is about 7 % of its length.
// Precision (tests/unit/test_failure_surface.cpp): on synthetic 330 mm slopes of balls 2.5 mm across
// (four across a column), 10 mm joint spacing and dip 80, cut on a known plane through the toe with the
// parts above it rotated by 5 degrees, the angle comes back within 0.04 degrees (least squares and
// Theil-Sen alike) for 0, 12.95 and 20 degrees, also when the parts are cut into rigid blocks 2t long
// (classified "block") or bent instead of rotated ("flexural").
// ok is false, with the reason, when the geometry or the settings are invalid, the balls have no joint
// slabs, or fewer than 3 toppled columns have a basal point; the other fields then hold what was computed
// (the columns, the counts and the mode). Deterministic and independent of the order of the arrays: every
// sum runs in id order.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "topple/dem/contact_table.h"
#include "topple/dem/crack.h"
#include "topple/dem/particles.h"

namespace topple::scenario {

struct ColumnGeometry {
    double x_back = 0, x_crest = 0, x_toe = 0;  ///< the back boundary, the crest edge, the toe [m]
    double z_base = 0, z_top = 0;               ///< the toe's level and the top surface [m]
    double dip_deg = 80;                        ///< dip of joint set 0, into the slope (toward -x) [deg]
    double joint_spacing = 0;                   ///< t: the columns' thickness, normal to the joints [m]
};

struct FailureSurfaceInput {
    const dem::Particles& balls;  ///< now (x, z), at 1 g (x0, z0), radius, joint_slab, inv_mass
    /// The surviving bonds as (i, j) array indices (intact_bond_pairs below for a BondTable); only those
    /// whose two balls are in one column are used.
    std::vector<std::pair<uint32_t, uint32_t>> intact_bonds;
    ColumnGeometry geometry;
};

struct FailureSurfaceSettings {
    double toppled_displacement = 0;          ///< [m]; 0 = half the mean radius of the free balls
    int min_segment_balls = 4;                ///< smaller connected pieces are debris
    double contact_gap = 0.05;                ///< pairs closer than (1 + gap)(r_a + r_b) at 1 g touched [-]
    double flexural_min_length_ratio = 6;     ///< L / t of a long (flexural) segment, at least
    double block_max_length_ratio = 4;        ///< L / t of a short (block) segment, at most
    double rigid_max_residual_ratio = 0.005;  ///< RMS rigid-fit residual / L of a rigid segment, at most
    double mode_majority = 2.0 / 3.0;         ///< share that decides a column's and the slope's mode
    double rotated_fraction = 0.5;            ///< columns on the surface: basal rotation >= this x the largest [-]
};

enum class FailureMode { none, flexural, block, block_flexure };
/// "none", "flexural", "block", "block-flexure".
const char* failure_mode_name(FailureMode mode);

/// One column (a slab of joint set 0), for the CSV of a run.
struct ColumnFailure {
    long long slab = 0;
    int balls = 0;                 ///< all balls of the column
    int segments_above_root = 0;   ///< non-debris segments other than the root
    int debris_balls = 0;          ///< balls in segments of fewer than min_segment_balls
    double mean_displacement = 0;  ///< mean x - x0 of the balls of the segments above the root [m]
    bool toppled = false;
    double root_displacement = 0;     ///< mean |x - x0| of the root's balls (toppled columns only) [m]
    int basal_sites = 0;              ///< pairs that touched at 1 g across the basal break (0: no basal point)
    bool on_surface = false;          ///< its basal point is in the fit (rotated_fraction)
    double basal_x = 0, basal_z = 0;  ///< the basal point, in 1 g coordinates [m]
    // The segment on the basal break (the one with the most basal sites; ties to the lower least id).
    double basal_length_ratio = 0;    ///< its L / t [-]
    double basal_residual_ratio = 0;  ///< its rigid-fit RMS residual / L [-]
    double basal_rotation_deg = 0;    ///< its rotation, positive toward +x [deg]
    // Over all segments above the root.
    double min_length_ratio = 0, max_length_ratio = 0, max_residual_ratio = 0;
    FailureMode mode = FailureMode::none;  ///< none unless toppled
};

struct FailureSurface {
    bool ok = false;
    std::string reason;               ///< why ok is false; empty when ok
    double angle_deg = 0;             ///< least squares: rise - (90 - dip) [deg]
    double robust_angle_deg = 0;      ///< the same from the Theil-Sen slope [deg]
    double rise_deg = 0;              ///< the least-squares line's rise into the slope [deg]
    double r_squared = 0;             ///< of the least-squares fit [-]
    double intercept = 0, slope = 0;  ///< z = intercept + slope x of the least-squares line [m], [-]
    double z_at_toe = 0;              ///< the line at x_toe [m]
    std::string ends_on;              ///< "crest", "back" or "face" (definitions above)
    int columns_total = 0, columns_toppled = 0;
    int columns_used = 0;             ///< in the fit: toppled, with a basal point, rotated enough
    int columns_with_basal_point = 0; ///< toppled with a basal point
    double rotation_threshold_deg = 0;  ///< rotated_fraction x the largest basal rotation [deg]
    double angle_all_toppled_deg = 0;   ///< the least-squares angle over every toppled column with a basal point
    int columns_flexural = 0, columns_block = 0, columns_block_flexure = 0;
    FailureMode mode = FailureMode::none;
    double toppled_displacement = 0;     ///< the threshold used [m]
    std::vector<ColumnFailure> columns;  ///< one per slab of set 0, slab ascending
};

/// The basal fracture as the seed draws and measures it (sections 3.1.4 and 4.1, Figures 9 and 12: the angle
/// "between the vertical line of joints and the bottom fracture surface" in the crack distribution): a line
/// through the rock's own cracks (matrix, not the joints' bonds) that formed at the collapse load or above,
/// inside the slope (x from the back boundary to the toe, z from the toe's level to the top), in the
/// coordinates where they broke. Least squares and Theil-Sen; the angle is rise - (90 - dip) as above.
struct CrackBandFit {
    bool ok = false;
    std::string reason;             ///< why ok is false; empty when ok
    int cracks_used = 0;
    double angle_deg = 0;           ///< least squares [deg]
    double robust_angle_deg = 0;    ///< Theil-Sen [deg]
    double r_squared = 0;
    double z_at_toe = 0;            ///< the least-squares line at x_toe [m]
};

/// At least `min_cracks` (default 5) cracks are needed. `min_gravity`: |g| of the collapse stage [m/s2].
CrackBandFit fit_crack_band(const std::vector<dem::Crack>& cracks, const ColumnGeometry& geometry, double min_gravity,
                            int min_cracks = 5);

/// The bonds of `bonds` as (i, j) pairs, for FailureSurfaceInput::intact_bonds.
std::vector<std::pair<uint32_t, uint32_t>> intact_bond_pairs(const dem::BondTable& bonds);

/// Measures the failure surface and the mode (definitions above).
FailureSurface measure_failure_surface(const FailureSurfaceInput& input, const FailureSurfaceSettings& settings);

}  // namespace topple::scenario
