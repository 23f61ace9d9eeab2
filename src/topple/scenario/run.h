#pragma once
// A run of a case: one directory with everything it produces (DESIGN.md "One run, one directory"),
// the explicit step loop, checkpoints, resume, and the stop/diverge paths.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "topple/config/case.h"
#include "topple/dem/dem_system.h"

namespace topple::scenario {

struct RunOptions {
    std::string out_dir;                       ///< default runs/<case name>
    int threads = 0;                           ///< 0: the case's run.threads, else all cores
    std::optional<long long> steps;            ///< overrides run.steps
    std::optional<long long> checkpoint_every; ///< overrides output.checkpoint_every
    bool force = false;                        ///< allow writing into a non-empty directory
    bool quiet = false;                        ///< no progress line
    /// A folder of packed boxes (`--packing-cache DIR`, pack_lab_box): a lab test or a slope whose packing is
    /// there reads it instead of packing; one that is not packs and leaves it there. Empty: no cache.
    std::string packing_cache;
    /// The topple binary that runs the child processes of a batch (`topple calibrate`'s specimens); empty: this
    /// process's own (tests, which are not topple, name it).
    std::string executable;
};

/// Exit codes of `topple run` / `topple resume`.
enum ExitCode { kExitOk = 0, kExitInputError = 2, kExitDiverged = 3, kExitInterrupted = 130 };

/// Runs the case from step 0. Returns an exit code; the messages go to stdout and RUN_DIR/log.txt.
int run_case(Case c, const RunOptions& options);

/// Makes a system read from a checkpoint ready to go on under its case, as `topple resume` does: the settings
/// and walls from the case, the gravity and each wall's position, velocity, force and work from the checkpoint,
/// then initialize(restored). Throws std::invalid_argument when the checkpoint's walls or joint sets do not fit
/// the case.
void restore_under_case(const Case& c, dem::DemSystem& s);

/// Continues the run in `run_dir` from its checkpoint to the end the run was set up for.
int resume_run(const std::string& run_dir, int threads, bool quiet = false);

}  // namespace topple::scenario
