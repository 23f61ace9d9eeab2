#pragma once
// Checkpoints: the whole DEM state in one binary file, enough to continue bitwise as if never stopped.
// Layout: magic "TOPPLECK", format version (uint32), payload size (uint64), XXH64 of the payload
// (uint64), payload. The payload holds the resolved case text (so `topple resume` needs only the run
// directory), the run's own counters and the DemSystem's state. A file with another magic, another
// version, a wrong size or a wrong checksum is refused with a message that says which.
#include <cstdint>
#include <string>
#include <vector>

#include "topple/dem/dem_system.h"

namespace topple::io {

// 2: bonds, joint rows, cracks, ledger terms; 3: bond loads as columns; 4: the balls' joint slab indices,
// rolling moments and their ledger term; 5: the scenario's own state (the slope's gravity protocol);
// 6: the fluid's loads per ball (ExternalLoads), the ledger's fluid work and the fluid coupling's state
inline constexpr uint32_t kCheckpointVersion = 6;

/// What a scenario keeps besides the DEM state.
struct RunCounters {
    long long steps_total = 0;        ///< the step the run ends at
    long long checkpoint_every = 0;
    double packing_porosity = -1;     ///< reported by the packing stage, -1 if none
    double packing_coordination = -1;
    long long bonds_installed = 0;    ///< bonds at the bonding stage
    // A lab test's fixed geometry (scenario/lab_test.h LabGeometry), 0 when the run is not one
    double lab_platen_gap = 0, lab_area = 0, lab_diameter = 0, lab_thickness = 0, lab_axis_x = 0, lab_axis_y = 0;
};

struct Checkpoint {
    std::string case_toml;            ///< the resolved case (case.resolved.toml)
    RunCounters counters;
    /// A scenario's own state as bytes it writes and reads itself (the slope: its gravity-increase
    /// protocol); empty for the others. io keeps it opaque: it knows no scenario.
    std::string scenario_state;
    /// The fluid coupling's state (coupling::FluidCoupling::save_state), empty without a fluid.
    std::vector<double> fluid_state;
    dem::DemSystem system;
};

/// Writes the checkpoint atomically to `path`.
void write_checkpoint(const std::string& path, const std::string& case_toml, const RunCounters& counters,
                      const std::string& scenario_state, const dem::DemSystem& system,
                      const std::vector<double>& fluid_state = {});

/// Reads and verifies a checkpoint. Throws std::runtime_error with a clear reason (not a checkpoint,
/// version, truncated, checksum mismatch). The system's settings are not in the file: the caller sets
/// them from the case; its state (balls, walls' positions and forces, contact tables, ledger) is.
Checkpoint read_checkpoint(const std::string& path);

}  // namespace topple::io
