// topple: the command-line interface. It only parses arguments and calls scenario/ (the library does
// the work, so tests and benchmarks drive the same code).
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "topple/config/load_case.h"
#include "topple/core/error.h"
#include "topple/scenario/calibrate.h"
#include "topple/scenario/run.h"
#include "topple/scenario/report.h"
#include "topple/scenario/sweep.h"

int main(int argc, char** argv) {
    using namespace topple;
    CLI::App app{"topple: CFD-DEM for water-related rock-slope stability"};
    app.require_subcommand(1);

    std::string case_file, run_dir, out_dir;
    std::vector<std::string> sets;
    int threads = 0;
    long long steps = -1, checkpoint_every = -1;
    bool force = false, quiet = false;
    std::string packing_cache;
    const char* packing_cache_help =
        "a folder of packed boxes: a lab test or slope packs once, later runs of the same packing read it";

    CLI::App* run = app.add_subcommand("run", "run a case from step 0 into its run directory");
    run->add_option("case", case_file, "case file (TOML)")->required();
    run->add_option("--out", out_dir, "run directory (default runs/<run.name>)");
    run->add_option("--threads", threads, "OpenMP threads (default: run.threads, else all cores)")
        ->check(CLI::Range(1, 4096));
    run->add_option("--steps", steps, "number of steps (overrides run.steps)")->check(CLI::NonNegativeNumber);
    run->add_option("--checkpoint-every", checkpoint_every, "checkpoint interval in steps (overrides output.checkpoint_every)")
        ->check(CLI::NonNegativeNumber);
    run->add_option("--set", sets, "override a case value: key.path=value (repeatable)");
    run->add_flag("--force", force, "overwrite a non-empty run directory");
    run->add_flag("--quiet", quiet, "no progress line");
    run->add_option("--packing-cache", packing_cache, packing_cache_help);

    CLI::App* calibrate = app.add_subcommand(
        "calibrate", "find the bonded rock's micro parameters that give a calibration case's macro targets");
    calibrate->add_option("case", case_file, "calibration case (TOML with [calibration])")->required();
    calibrate->add_option("--out", out_dir, "run directory (default runs/<run.name>)");
    calibrate->add_option("--threads", threads, "OpenMP threads (default: run.threads, else all cores)")
        ->check(CLI::Range(1, 4096));
    calibrate->add_option("--set", sets, "override a case value: key.path=value (repeatable)");
    calibrate->add_flag("--force", force, "overwrite a non-empty run directory");
    int calibrate_jobs = 1;
    calibrate->add_option("--jobs", calibrate_jobs, "a rock's specimens run at once (default 1)")->check(CLI::Range(1, 4096));
    calibrate->add_option("--packing-cache", packing_cache, std::string(packing_cache_help) + " (default RUN_DIR/packings)");

    CLI::App* check = app.add_subcommand("check", "validate a case and print it with every default filled");
    check->add_option("case", case_file, "case file (TOML)")->required();
    check->add_option("--set", sets, "override a case value: key.path=value (repeatable)");

    CLI::App* sweep = app.add_subcommand(
        "sweep", "run a case over the values of some keys and several packing seeds, one run directory per point");
    std::string sweep_file;
    int jobs = 1, point = -1;
    sweep->add_option("sweep", sweep_file, "sweep file (TOML with [sweep])")->required();
    sweep->add_option("--out", out_dir, "output folder (default runs/<sweep file stem>)");
    sweep->add_option("--jobs", jobs, "points run at once (default 1)")->check(CLI::Range(1, 4096));
    sweep->add_option("--point", point, "run only point K (0-based; for job arrays)")->check(CLI::NonNegativeNumber);
    sweep->add_option("--threads", threads, "threads per point (default: the sweep's threads, else the cores shared among the jobs)")
        ->check(CLI::Range(1, 4096));
    std::string results_dir;
    sweep->add_option("--results", results_dir,
                      "a results folder: points whose summary.json is there are done; finished points add theirs");
    sweep->add_option("--packing-cache", packing_cache, std::string(packing_cache_help) + " (default OUT/packings)");

    CLI::App* report = app.add_subcommand(
        "report", "an HTML page and its Markdown twin per run or sweep folder, beside the paper's results");
    std::vector<std::string> report_dirs;
    report->add_option("dirs", report_dirs, "run directories or sweep folders")->required();
    std::string study_dir;
    report->add_option("--study", study_dir,
                       "also one page over all the slope runs given (dry, still water, flows) in this folder");

    CLI::App* resume = app.add_subcommand("resume", "continue a run from its checkpoint to its end");
    resume->add_option("run_dir", run_dir, "run directory")->required();
    resume->add_option("--threads", threads, "OpenMP threads")->check(CLI::Range(1, 4096));
    resume->add_flag("--quiet", quiet, "no progress line");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help prints and exits 0; a wrong command line is an input error like a wrong case (exit 2).
        return app.exit(e) == 0 ? 0 : scenario::kExitInputError;
    }

    try {
        if (*check) {
            const Case c = load_case(case_file, sets);
            for (const std::string& w : c.warnings) std::fprintf(stderr, "%s\n", w.c_str());
            std::fputs(resolved_toml(c).c_str(), stdout);
            return 0;
        }
        if (*calibrate) {
            const Case c = load_case(case_file, sets);
            if (!c.calibration.enabled) {
                std::fprintf(stderr, "error: %s has no [calibration] table: `topple calibrate` needs a calibration "
                             "case (docs/CASES.md); run a lab case with `topple run`\n", case_file.c_str());
                return scenario::kExitInputError;
            }
            scenario::RunOptions o;
            o.out_dir = out_dir;
            o.threads = threads > 0 ? threads : c.run.threads;
            o.force = force;
            o.packing_cache = packing_cache;
            return scenario::calibrate_case(c, o, calibrate_jobs);
        }
        if (*run) {
            Case c = load_case(case_file, sets);
            if (c.calibration.enabled) {
                std::fprintf(stderr, "error: %s is a calibration case: run it with `topple calibrate %s`\n",
                             case_file.c_str(), case_file.c_str());
                return scenario::kExitInputError;
            }
            scenario::RunOptions o;
            o.out_dir = out_dir;
            o.threads = threads;
            if (steps >= 0) o.steps = steps;
            if (checkpoint_every >= 0) o.checkpoint_every = checkpoint_every;
            o.force = force;
            o.quiet = quiet;
            o.packing_cache = packing_cache;
            return scenario::run_case(std::move(c), o);
        }
        if (*resume) return scenario::resume_run(run_dir, threads, quiet);
        if (*report) return scenario::write_reports(report_dirs, study_dir);
        if (*sweep) {
            const SweepSpec spec = load_sweep(sweep_file);
            scenario::SweepOptions o;
            o.out_dir = out_dir;
            o.jobs = jobs;
            o.threads = threads;
            o.point = point;
            o.results_dir = results_dir;
            o.packing_cache = packing_cache;
            return scenario::run_sweep(spec, o);
        }
    } catch (const InputError& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return scenario::kExitInputError;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
    return 0;
}
