#pragma once
// ParaView snapshots: VTK XML PolyData (.vtp) files with the binary data appended raw after the XML
// header (format="appended", encoding="raw", header_type="UInt64", byte_order="LittleEndian"), and
// the .pvd collection that lists them with their times.
//
// Points are written sorted by ball id, never in array order, so two runs that differ only by the
// internal order of the balls write the same bytes. Each file carries its time and step as FieldData
// (TimeValue, Step), which ParaView reads as the time of the data set.
#include <array>
#include <string>
#include <vector>

#include "topple/dem/dem_system.h"

namespace topple::io {

/// The balls: points = centres, one vertex cell per point; PointData id (Int64), radius,
/// velocity (3), angular_velocity (3), displacement (3, x - x0), force (3), contacts (Int32: touching
/// ball-ball and ball-wall rows of the ball, normal_force > 0). Written atomically.
void write_particles_vtp(const std::string& path, const dem::DemSystem& sys);
/// The same file as text (for tests and for writers that bundle several files).
std::string particles_vtp(const dem::DemSystem& sys);

/// One line cell per touching ball-ball contact (normal_force > 0), from one centre to the other
/// (two points per line, so the file stands alone); CellData normal_force and ids (Int64, 2: the
/// two ball ids, smaller first). Lines sorted by (smaller id, larger id). Written atomically.
void write_contacts_vtp(const std::string& path, const dem::DemSystem& sys);
std::string contacts_vtp(const dem::DemSystem& sys);

/// The cracks so far (PHYSICS.md 3.6): one vertex per crack at its contact point; PointData normal (3),
/// radius (the bond radius, the crack's size), mode (Int32: 0 tension, 1 shear), site (Int32: 0 rock
/// matrix, 1 joint), step (Int64), energy. In ParaView, a Glyph filter with a disc oriented by `normal`
/// and scaled by `radius` draws them as PC2004 does. Written atomically.
void write_cracks_vtp(const std::string& path, const dem::DemSystem& sys);
std::string cracks_vtp(const dem::DemSystem& sys);

/// A field on a uniform grid of cells (the fluid): VTK XML ImageData (.vti) with CellData, appended raw.
/// Each array has one value per cell (components = 1) or three (a vector, interleaved x, y, z), in the grid's
/// order (i fastest, then j, then k). FieldData TimeValue and Step as the particle files.
struct CellArray {
    std::string name;
    int components = 1;
    std::vector<double> values;       ///< cells x components
};
struct CellGrid {
    Vec3 origin{}, spacing{1, 1, 1};
    std::array<int, 3> cells{1, 1, 1};
};
void write_cells_vti(const std::string& path, const CellGrid& grid, const std::vector<CellArray>& arrays, double time,
                     long long step);
std::string cells_vti(const CellGrid& grid, const std::vector<CellArray>& arrays, double time, long long step);

/// The .pvd collection file: one DataSet per snapshot, with its time and its path relative to the
/// .pvd file. A resumed run rebuilds it with read(), drops the entries after the checkpoint time
/// with truncate_after(), then goes on adding.
class PvdIndex {
public:
    struct Entry {
        double time = 0;
        std::string file;
        int part = 0;                 ///< data sets of one time with different parts are shown together
    };

    /// Adds a snapshot. A file already listed is replaced (the snapshot was rewritten), not repeated.
    /// `part` 0 is the balls; the fluid's grid of the same time is part 1, so ParaView shows both at once.
    void add(double time, const std::string& file_relative, int part = 0);
    /// Writes the collection atomically; times are printed with %.17g (read() gives the same bits).
    void write(const std::string& path) const;
    /// Drops every entry whose time is > `time` (an entry at exactly `time` stays).
    void truncate_after(double time);
    /// The collection in `path`; empty when the file does not exist. Throws std::runtime_error
    /// naming the file if it exists but is not a collection this class can read.
    static PvdIndex read(const std::string& path);

    /// The collection as text (what write() writes).
    std::string text() const;
    const std::vector<Entry>& entries() const { return entries_; }
    std::size_t size() const { return entries_.size(); }
    bool empty() const { return entries_.empty(); }

private:
    std::vector<Entry> entries_;
};

}  // namespace topple::io
