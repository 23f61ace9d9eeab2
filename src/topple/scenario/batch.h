#pragma once
// A batch of ordinary runs, each a child process of this binary (`topple run CASE --set ... --out DIR`), a
// given number at a time: the one runner behind `topple sweep` (its points) and `topple calibrate` (its
// specimens). A run in a child is exactly what a user gets by hand, and one that crashes or diverges does not
// take the batch with it. A run whose directory holds a checkpoint is resumed from it (`topple resume`); any
// other starts afresh (--force). On SIGINT/SIGTERM the batch starts nothing more, asks the running children to
// checkpoint and stop, and waits for them.
#include <cstddef>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace topple::scenario {

/// One run of a batch.
struct BatchRun {
    std::string case_file;           ///< the case, as `topple run` takes it
    std::vector<std::string> sets;   ///< "key=value" overrides (--set), in order
    std::string dir;                 ///< its run directory
    std::string log;                 ///< where its stdout and stderr go (appended)
};

struct BatchOptions {
    int jobs = 1;                    ///< runs at once
    int threads = 0;                 ///< OpenMP threads of each run; 0: not given (the run's own default)
    std::string executable;          ///< the topple binary to run; empty: this process's own
    std::string packing_cache;       ///< passed on as --packing-cache (empty: none)
    /// Called when run k starts, with its command line (for a progress line).
    std::function<void(std::size_t k, const std::vector<std::string>& args)> on_start;
    /// Called when run k ends, with its exit code and wall seconds.
    std::function<void(std::size_t k, int exit_code, double seconds)> on_end;
};

struct BatchResult {
    std::map<std::size_t, int> exit_codes;  ///< of the runs that were started, by index
    bool interrupted = false;               ///< a stop was asked: some runs may not have started
};

/// Runs `runs` (all of them: the caller leaves out those it counts as done), `jobs` at a time.
BatchResult run_batch(const std::vector<BatchRun>& runs, const BatchOptions& options);

/// Whether a run directory holds a checkpoint to resume from.
bool run_resumable(const std::string& dir);

}  // namespace topple::scenario
