#pragma once
// `topple sweep SWEEP.toml [--out DIR] [--jobs N] [--point K]`: a batch of ordinary runs of one case with
// some keys varied (crossed or zipped) and several packing seeds (docs/CASES.md "Sweeps").
//
// Each point is a run directory DIR/point_KKK made by `topple run CASE --set ... --out DIR/point_KKK` in a
// child process (the same binary; scenario/batch.h runs them), so a point is exactly what a user would get by
// hand, and a point that crashes or diverges does not take the sweep with it. Running the same command again continues: a point
// with a summary.json is done and is not rerun; a point with a checkpoint but no summary (killed midway)
// is resumed from it (`topple resume`); any other is started afresh. `--point K` runs one point only, so a
// scheduler's job array or GNU parallel can spread the points over machines. `--results RDIR` lets a study
// grow commit by commit: the points whose small result files are in RDIR (kept in the repository) are done,
// and every point finished now adds its own there.
//
// After the runs, DIR/sweep.csv has a row per point (the varied values, seed, status, collapse_g,
// failure_surface_angle_deg, failure_mode, wall_seconds) and DIR/summary.json the mean, the standard
// deviation (n - 1) and the count over the seeds of each group of values. Both are rewritten from the
// points' own summaries every time, so they are never older than the runs.
#include <string>

#include "topple/config/case.h"

namespace topple::scenario {

struct SweepOptions {
    std::string out_dir;     ///< default runs/<sweep file stem>
    int jobs = 1;            ///< points run at once
    int threads = 0;         ///< threads per point; 0: the sweep file's `threads`, else the cores shared among the jobs
    int point = -1;          ///< >= 0: run only this point
    /// A results folder kept with the project (e.g. results/<study>): a point whose RESULTS/point_KKK/summary.json
    /// is there counts as done and is not run; each point finished here leaves its small files there
    /// (kSweepResultFiles), and the tables are written there too. Empty: none.
    std::string results_dir;
    std::string packing_cache;  ///< passed to every point (`--packing-cache DIR`); empty: OUT/packings
};

/// The small files of a finished point that a results folder keeps (no snapshots, no checkpoint).
inline constexpr const char* kSweepResultFiles[] = {"summary.json", "stages.csv", "failure_columns.csv",
                                                    "case.resolved.toml", "ergun.csv", "stress_strain.csv"};

/// Runs (or continues) the sweep; returns an exit code: 0 when every point asked for is done, 1 when some
/// failed or diverged, 130 when interrupted.
int run_sweep(const SweepSpec& spec, const SweepOptions& options);

}  // namespace topple::scenario
