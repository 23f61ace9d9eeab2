#include "topple/scenario/calibrate.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <memory>
#include <numbers>
#include <thread>

#include "topple/config/load_case.h"
#include "topple/core/error.h"
#include "topple/core/log.h"
#include "topple/io/atomic_file.h"
#include "topple/config/toml_reader.h"
#include "topple/scenario/batch.h"
#include "topple/scenario/lab_test.h"

namespace topple::scenario {
namespace fs = std::filesystem;
namespace {

constexpr std::size_t kPairs = 4;  // E, nu, the strength level sqrt(UCS sigma_t), the ratio UCS / sigma_t
constexpr double kDegrees = 180.0 / std::numbers::pi;  // degrees per radian

/// The micro parameters a round runs with.
struct Micro {
    double contact_emod, contact_kratio, bond_emod, bond_kratio, tensile_strength, cohesion;
};

Micro micro_of(const Case& c) {
    return {c.contact.emod,          c.contact.kratio, c.bonds.emod, c.bonds.kratio, c.bonds.tensile_strength,
            c.bonds.cohesion};
}

Micro scaled(const Micro& m0, const std::array<double, kPairs>& logf) {
    const double fe = std::exp(logf[0]), fk = std::exp(logf[1]), fs = std::exp(logf[2]), fc = std::exp(logf[3]);
    return {m0.contact_emod * fe, m0.contact_kratio * fk, m0.bond_emod * fe, m0.bond_kratio * fk,
            m0.tensile_strength * fs, m0.cohesion * fs * fc};
}

struct Macro {
    double young_modulus = 0, poisson_ratio = 0, ucs = 0, tensile_strength = 0;
};

/// The macro values as the quantities the four factors drive: E, nu, the strength level sqrt(UCS sigma_t) (both
/// strengths scale with the bond strengths together) and the ratio UCS / sigma_t (the bond cohesion over its
/// tensile strength: the prism's failure is partly in shear, the direct pull's almost only in tension).
std::array<double, kPairs> driven(const Macro& m) {
    return {m.young_modulus, m.poisson_ratio, std::sqrt(m.ucs * m.tensile_strength), m.ucs / m.tensile_strength};
}

nlohmann::json read_summary(const std::string& dir) {
    std::ifstream in(dir + "/summary.json");
    if (!in) throw std::runtime_error("the lab run in " + dir + " wrote no summary.json");
    return nlohmann::json::parse(in);
}

double relative(double obtained, double target) { return (obtained - target) / target; }

/// One test's specimens (specimen_case 0, 1, ...): the cases, their seeds and their packings' porosities (the
/// packings themselves are in the packing cache).
struct Specimens {
    std::vector<Case> cases;
    std::vector<uint64_t> seeds;
    std::vector<double> porosities;
    std::vector<std::size_t> balls;
    std::size_t mean_balls = 0;
    double mean_porosity = 0;
};

/// Packs `count` specimens of a lab case through the packing cache (pack_lab_box), or takes a packing of `reuse`
/// where it is the same (packing_identity: the direct tension prism of the shipped calibrations is packed as the
/// UCS prism is).
Specimens pack_specimens(const Case& lab, int count, const std::string& cache, const Specimens* reuse = nullptr) {
    Specimens s;
    for (int k = 0; k < count; ++k) {
        s.cases.push_back(specimen_case(lab, k));
        double porosity = -1;
        if (reuse)
            for (std::size_t j = 0; j < reuse->cases.size() && porosity < 0; ++j)
                if (packing_identity(reuse->cases[j]) == packing_identity(s.cases.back())) {
                    s.balls.push_back(reuse->balls[j]);
                    porosity = reuse->porosities[j];
                }
        if (porosity < 0) {
            PackingReport r;
            s.balls.push_back(pack_lab_box(s.cases.back(), r, cache).balls.size());
            porosity = r.porosity;
        }
        s.porosities.push_back(porosity);
        s.seeds.push_back(s.cases.back().run.seed);
        s.mean_balls += s.balls.back();
        s.mean_porosity += porosity;
    }
    s.mean_balls /= s.seeds.size();
    s.mean_porosity /= static_cast<double>(s.seeds.size());
    return s;
}

/// One lab run of a round: its specimen set, the specimen's index in it, and the run.
struct SpecimenRun {
    const Specimens* set;
    std::size_t k;
    BatchRun run;
};

/// The specimen `k` of `set` as a run of its lab case file into ROUND_DIR/<test>_seedNN, with its seed and the
/// given overrides (written so that they read back to the same bits).
SpecimenRun specimen_run(const Specimens& set, std::size_t k, const std::string& round_dir,
                         std::vector<std::string> sets) {
    const std::string dir =
        fmt::format("{}/{}_seed{:02}", round_dir, lab_test_name(set.cases.front().lab.test), set.seeds[k]);
    sets.insert(sets.begin(), fmt::format("run.seed={}", set.seeds[k]));
    return {&set, k, {set.cases[k].file, std::move(sets), dir, dir + ".log.txt"}};
}

/// Runs a round's specimens through the batch runner (scenario/batch.h), `batch_options.jobs` at a time, logging
/// each as it ends (`line`: what it measured). Returns their summaries in the order of `runs`; `rc` is the exit code
/// of the first failed run (kExitInterrupted when stopped), else kExitOk.
std::vector<nlohmann::json> run_specimens(const std::vector<SpecimenRun>& runs, const BatchOptions& batch_options,
                                          const std::function<std::string(const nlohmann::json&)>& line, int& rc,
                                          Log& log) {
    std::vector<BatchRun> batch;
    for (const SpecimenRun& r : runs) batch.push_back(r.run);
    std::vector<nlohmann::json> out(runs.size());
    BatchOptions o = batch_options;
    std::size_t ended = 0;
    o.on_end = [&](std::size_t i, int code, double seconds) {
        ++ended;
        const SpecimenRun& r = runs[i];
        const char* test = lab_test_name(r.set->cases.front().lab.test);
        if (code != kExitOk) {
            log.info("  {} specimen (seed {}) failed: exit code {} after {:.1f} s ({}.log.txt)", test, r.set->seeds[r.k],
                     code, seconds, r.run.dir);
            return;
        }
        out[i] = read_summary(r.run.dir);
        // Progress: a round is 8 lab runs by default (15 against the Brazilian disc), minutes on full-size specimens.
        log.info("  {} specimen {}/{} (seed {}): {} in {:.1f} s ({}/{} of the round)", test, r.k + 1, r.set->seeds.size(),
                 r.set->seeds[r.k], line(out[i]), out[i].at("wall_seconds").get<double>(), ended, runs.size());
    };
    const BatchResult result = run_batch(batch, o);
    rc = result.interrupted ? kExitInterrupted : kExitOk;
    for (std::size_t i = 0; i < runs.size() && rc == kExitOk; ++i) {
        const auto it = result.exit_codes.find(i);
        rc = it == result.exit_codes.end() ? kExitInterrupted : it->second;
    }
    return out;
}

/// The rock's round: every specimen of each set with the micro parameters `m` (--set of the six values); appends a
/// line per specimen to `csv`, in set order. Returns each set's summaries (complete only when `rc` is kExitOk).
std::vector<std::vector<nlohmann::json>> run_round(const std::vector<const Specimens*>& sets, const Micro& m,
                                                   const std::string& round_dir, const BatchOptions& batch_options,
                                                   std::string& csv, int& rc, Log& log) {
    using config_detail::toml_float;
    std::vector<SpecimenRun> runs;
    for (const Specimens* set : sets)
        for (std::size_t k = 0; k < set->seeds.size(); ++k)
            runs.push_back(specimen_run(
                *set, k, round_dir,
                {"contact.emod=" + toml_float(m.contact_emod), "contact.kratio=" + toml_float(m.contact_kratio),
                 "bonds.emod=" + toml_float(m.bond_emod), "bonds.kratio=" + toml_float(m.bond_kratio),
                 "bonds.tensile_strength=" + toml_float(m.tensile_strength), "bonds.cohesion=" + toml_float(m.cohesion)}));
    const std::vector<nlohmann::json> summaries = run_specimens(
        runs, batch_options,
        [](const nlohmann::json& j) {
            return j.contains("ucs") ? fmt::format("UCS {:.4g} MPa", 1e-6 * j.at("ucs").get<double>())
                                     : fmt::format("sigma_t {:.4g} MPa", 1e-6 * j.at("tensile_strength").get<double>());
        },
        rc, log);
    std::vector<std::vector<nlohmann::json>> out(sets.size());
    if (rc != kExitOk) return out;
    for (std::size_t i = 0, r = 0; i < sets.size(); ++i)
        for (std::size_t k = 0; k < sets[i]->seeds.size(); ++k, ++r) {
            const nlohmann::json& j = summaries[r];
            out[i].push_back(j);
            csv += sets[i]->cases.front().lab.test == LabTest::ucs
                       ? fmt::format("ucs,{},{:.17g},{:.17g},{:.17g},\n", sets[i]->seeds[k],
                                     j.at("young_modulus").get<double>(), j.at("poisson_ratio").get<double>(),
                                     j.at("ucs").get<double>())
                       : fmt::format("{},{},,,,{:.17g}\n", lab_test_name(sets[i]->cases.front().lab.test),
                                     sets[i]->seeds[k], j.at("tensile_strength").get<double>());
        }
    return out;
}

/// The mean of one summary key over the specimens, and the scatter: sample standard deviation / mean.
struct Statistic {
    double mean = 0, scatter = 0;
};

Statistic statistic(const std::vector<nlohmann::json>& summaries, const char* key) {
    Statistic s;
    const double n = static_cast<double>(summaries.size());
    for (const nlohmann::json& j : summaries) s.mean += j.at(key).get<double>() / n;
    if (summaries.size() > 1) {
        double ss = 0;
        for (const nlohmann::json& j : summaries) ss += (j.at(key).get<double>() - s.mean) * (j.at(key).get<double>() - s.mean);
        s.scatter = std::sqrt(ss / (n - 1)) / std::fabs(s.mean);
    }
    return s;
}

std::string fragment_text(const Case& ucs, const Micro& m, const Macro& target, const Macro& got,
                          const std::string& calibration_file) {
    std::string t = fmt::format(
        "# Micro parameters of the bonded rock, written by `topple calibrate {}`.\n"
        "# Targets: E {:.6g} Pa, nu {:.6g}, UCS {:.6g} Pa, tensile strength {:.6g} Pa.\n"
        "# Obtained: E {:.6g} Pa, nu {:.6g}, UCS {:.6g} Pa, tensile strength {:.6g} Pa.\n"
        "# A case fragment: lab and slope cases take it with include = [\"this file\"].\n\n",
        calibration_file, target.young_modulus, target.poisson_ratio, target.ucs, target.tensile_strength,
        got.young_modulus, got.poisson_ratio, got.ucs, got.tensile_strength);
    const ContactSection& k = ucs.contact;
    t += fmt::format("[contact]\nemod = {:.17g}\nkratio = {:.17g}\nfriction = {:.17g}\n", m.contact_emod,
                     m.contact_kratio, k.friction);
    if (k.damping_mode != DampingMode::none)
        t += fmt::format("damping_mode = \"{}\"\ndamping_normal = {:.17g}\ndamping_shear = {:.17g}\n",
                         k.damping_mode == DampingMode::critical ? "critical" : "gamma", k.damping_normal,
                         k.damping_shear);
    const BondsSection& b = ucs.bonds;
    t += fmt::format(
        "\n[bonds]\ngap_ratio = {:.17g}\nradius_multiplier = {:.17g}\nemod = {:.17g}\nkratio = {:.17g}\n"
        "tensile_strength = {:.17g}\ntensile_strength_sd = {:.17g}\ncohesion = {:.17g}\ncohesion_sd = {:.17g}\n"
        "friction_angle = {:.17g}\nmoment_contribution = {:.17g}\n",
        b.gap_ratio, b.radius_multiplier, m.bond_emod, m.bond_kratio, m.tensile_strength, b.tensile_strength_sd,
        m.cohesion, b.cohesion_sd, b.friction_angle * kDegrees, b.moment_contribution);
    return t;
}

/// The run directory's log (its first line names the calibration's cases) and case.resolved.toml, once the
/// cases are checked.
void start_calibration(const Case& c, const std::string& dir, const std::string& cases, Log& log) {
    fs::create_directories(dir);
    log.open(dir + "/log.txt");
    log.info("topple calibrate {} -> {}: {}", c.file, dir, cases);
    io::write_file_atomic(dir + "/case.resolved.toml", resolved_toml(c));
}

/// How the specimens of a round are run (run_round): `jobs` at a time by options.executable, the cores shared
/// among them unless the threads are given (one job: the run's own default), the packings from
/// options.packing_cache or else DIR/packings.
BatchOptions batch_options(const RunOptions& options, const std::string& dir, int jobs) {
    BatchOptions b;
    b.jobs = std::max(1, jobs);
    b.executable = options.executable;
    b.threads = options.threads > 0 ? options.threads
                : b.jobs > 1        ? std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / b.jobs)
                                    : 0;
    b.packing_cache = options.packing_cache.empty() ? dir + "/packings" : options.packing_cache;
    return b;
}

/// The last log line of a calibration, and its exit code.
int calibration_end(Log& log, bool met, std::size_t rounds, double worst, double tolerance) {
    if (!met) {
        log.info("not calibrated: after {} rounds the worst difference is {:.2f} % (tolerance {:.2f} %); the best "
                 "round is written",
                 rounds, 100 * worst, 100 * tolerance);
        return kExitNotCalibrated;
    }
    log.info("calibrated in {} rounds: every target within {:.2f} %", rounds, 100 * tolerance);
    return kExitOk;
}

/// The rock's calibration (calibrate.h): E, nu and the strength level from a UCS case and a Brazilian or direct
/// tension case.
int calibrate_rock(const Case& c, const RunOptions& options, const std::string& dir, int jobs) {
    const CalibrationSection& cal = c.calibration;
    Case ucs = load_case(cal.ucs_case_resolved);
    const bool direct = cal.direct_tension();
    const LabTest tensile_test = direct ? LabTest::tension : LabTest::brazilian;
    const std::string& tensile_case = direct ? cal.tension_case : cal.brazilian_case;
    const std::string tensile_key = direct ? "calibration.tension_case" : "calibration.brazilian_case";
    const char* tensile_name = direct ? "direct tension" : "Brazilian";
    const int tensile_specimens = direct ? cal.tension_specimens : cal.brazilian_specimens;
    Case tensile = load_case(direct ? cal.tension_case_resolved : cal.brazilian_case_resolved);
    if (ucs.lab.test != LabTest::ucs)
        throw InputError(c.file, 0, "calibration.ucs_case", cal.ucs_case + " is not a UCS lab case ([lab] test = \"ucs\")");
    if (tensile.lab.test != tensile_test)
        throw InputError(c.file, 0, tensile_key,
                         fmt::format("{} is not a {} lab case ([lab] test = \"{}\")", tensile_case, tensile_name,
                                     lab_test_name(tensile_test)));
    if (ucs.contact.stiffness != StiffnessMode::deformability)
        throw InputError(cal.ucs_case_resolved, 0, "contact.emod",
                         "calibration scales the deformability moduli: give [contact] as emod and kratio");
    Log log;
    start_calibration(c, dir, fmt::format("UCS case {}, {} case {}", cal.ucs_case, tensile_name, tensile_case), log);
    // The specimens' packings, once: geometric and deterministic (pack_lab_box), one per seed, into the packing
    // cache, where every round's runs find them.
    const BatchOptions batch = batch_options(options, dir, jobs);
    const Specimens ucs_set = pack_specimens(ucs, cal.ucs_specimens, batch.packing_cache);
    const Specimens tensile_set = pack_specimens(tensile, tensile_specimens, batch.packing_cache, &ucs_set);
    log.info("packed: {} UCS boxes of {} balls (porosity {:.4f}; seeds {} to {}), {} {} boxes of {} balls "
             "(porosity {:.4f}; seeds {} to {})",
             ucs_set.seeds.size(), ucs_set.mean_balls, ucs_set.mean_porosity, ucs_set.seeds.front(),
             ucs_set.seeds.back(), tensile_set.seeds.size(), tensile_name, tensile_set.mean_balls, tensile_set.mean_porosity,
             tensile_set.seeds.front(), tensile_set.seeds.back());
    const Micro start = micro_of(ucs);
    const Macro target{cal.young_modulus, cal.poisson_ratio, cal.ucs, cal.tensile_strength};
    const std::array<double, kPairs> goal = driven(target);
    // d log(measured) / d log(factor): exactly 1 for E (E ~ E*) and for the strength level (strengths ~ bond
    // strengths), so their range is [1, 1]; for nu a secant in [0.1, 3], 1 until two rounds tell; for the ratio
    // the slope measured on the dry rock, 0.67 against the direct pull (calibrate.h), fixed: a secant between
    // rounds close to the targets is mostly the specimens' noise. Against the Brazilian disc the cohesion is a
    // weak lever on the ratio (0.14: the disc's split follows it too) that turns over where the cohesion rules
    // both tests, so the ratio is not driven there (the factor stays 1).
    const std::array<double, kPairs> default_slope{1.0, 1.0, 1.0, 0.67};
    const std::array<double, kPairs> slope_lo{1.0, 0.1, 1.0, 0.67}, slope_hi{1.0, 3.0, 1.0, 0.67};
    const std::size_t driven_pairs = direct ? 4 : 3;
    std::array<double, kPairs> logf{}, prev_logf{}, prev_logm{};
    struct Round {
        Micro micro;
        Macro macro;          ///< the means over the specimens
        Macro scatter;        ///< their sample standard deviations over the means (0 with one specimen)
        double worst;         ///< the largest difference of the four macro values
        double driven_worst;  ///< the largest difference of E, nu, sqrt(UCS sigma_t) and UCS / sigma_t
    };
    std::vector<Round> rounds;
    std::string history =
        "round,contact_emod,contact_kratio,bond_emod,bond_kratio,bond_tensile_strength,bond_cohesion,"
        "young_modulus,poisson_ratio,ucs,tensile_strength,worst_difference,young_modulus_scatter,"
        "poisson_ratio_scatter,ucs_scatter,tensile_strength_scatter\n";
    bool met = false;
    for (int k = 1; k <= cal.max_iterations && !met; ++k) {
        const Micro m = scaled(start, logf);
        const std::string round_dir = fmt::format("{}/round_{:02}", dir, k);
        std::string specimens_csv = "test,seed,young_modulus,poisson_ratio,ucs,tensile_strength\n";
        int rc = kExitOk;
        const std::vector<std::vector<nlohmann::json>> summaries =
            run_round({&ucs_set, &tensile_set}, m, round_dir, batch, specimens_csv, rc, log);
        if (rc != kExitOk) {
            log.info("round {}: {} (exit code {}); see {}", k,
                     rc == kExitInterrupted ? "interrupted" : "a lab run failed", rc, round_dir);
            return rc;
        }
        io::write_file_atomic(round_dir + "/specimens.csv", specimens_csv);
        const std::vector<nlohmann::json>& su = summaries[0];
        const std::vector<nlohmann::json>& sb = summaries[1];
        const Statistic e = statistic(su, "young_modulus"), nu = statistic(su, "poisson_ratio"),
                        q = statistic(su, "ucs"), t = statistic(sb, "tensile_strength");
        const Macro got{e.mean, nu.mean, q.mean, t.mean};
        const Macro scatter{e.scatter, nu.scatter, q.scatter, t.scatter};
        const double worst = std::max({std::fabs(relative(got.young_modulus, target.young_modulus)),
                                       std::fabs(relative(got.poisson_ratio, target.poisson_ratio)),
                                       std::fabs(relative(got.ucs, target.ucs)),
                                       std::fabs(relative(got.tensile_strength, target.tensile_strength))});
        // How close the four driven quantities are: the round to keep, and when to stop trying.
        const std::array<double, kPairs> now = driven(got);
        double driven_worst = 0;
        for (std::size_t i = 0; i < driven_pairs; ++i)
            driven_worst = std::max(driven_worst, std::fabs(relative(now[i], goal[i])));
        rounds.push_back({m, got, scatter, worst, driven_worst});
        history += fmt::format(
            "{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.6g},{:.6g},{:.6g},"
            "{:.6g},{:.6g}\n",
            k, m.contact_emod, m.contact_kratio, m.bond_emod, m.bond_kratio, m.tensile_strength, m.cohesion,
            got.young_modulus, got.poisson_ratio, got.ucs, got.tensile_strength, worst, scatter.young_modulus,
            scatter.poisson_ratio, scatter.ucs, scatter.tensile_strength);
        io::write_file_atomic(dir + "/rounds.csv", history);
        log.info("round {:2} (means of {} UCS and {} {} specimens): E {:.4g} GPa  nu {:.4f}  UCS {:.4g} MPa "
                 "(scatter {:.1f} %)  sigma_t {:.4g} MPa (scatter {:.1f} %)  worst {:+.2f} %",
                 k, su.size(), sb.size(), tensile_name, got.young_modulus * 1e-9, got.poisson_ratio, got.ucs * 1e-6,
                 100 * scatter.ucs, got.tensile_strength * 1e-6, 100 * scatter.tensile_strength, 100 * worst);
        met = worst <= cal.tolerance;
        // Done when every target is met, or when the driven quantities (four; three against the Brazilian disc,
        // whose ratio UCS / sigma_t is left to the model) are within a third of the tolerance.
        if (met || driven_worst <= cal.tolerance / 3) break;
        // One secant step per pair, in log-log space.
        const std::array<double, kPairs> measured = driven(got);
        std::array<double, kPairs> next = logf;
        for (std::size_t i = 0; i < driven_pairs; ++i) {
            if (!(measured[i] > 0)) {  // e.g. a negative nu: move the parameter up by the largest step
                next[i] += std::log(2.0);
                continue;
            }
            const double logm = std::log(measured[i]);
            double slope = default_slope[i];
            if (k > 1 && std::fabs(logf[i] - prev_logf[i]) > 1e-3) {
                slope = std::clamp((logm - prev_logm[i]) / (logf[i] - prev_logf[i]), slope_lo[i], slope_hi[i]);
            }
            const double step = std::clamp((std::log(goal[i]) - logm) / slope, -std::log(2.0), std::log(2.0));
            next[i] += step;
            prev_logm[i] = logm;
        }
        prev_logf = logf;
        logf = next;
    }

    // The best round (all of them within the tolerance if met): Table 3's form, and the fragment.
    const Round& best =
        *std::min_element(rounds.begin(), rounds.end(), [](const Round& a, const Round& b) {
            return std::max(a.worst, a.driven_worst) < std::max(b.worst, b.driven_worst);
        });
    std::string table = "macro_parameter,target,obtained,difference_percent,specimens,scatter_percent\n";
    auto line = [&](const char* name, double t, double o, int specimens, double scatter) {
        table += fmt::format("{},{:.6g},{:.6g},{:.2f},{},{:.2f}\n", name, t, o, 100 * relative(o, t), specimens,
                             100 * scatter);
    };
    line("ucs_Pa", target.ucs, best.macro.ucs, cal.ucs_specimens, best.scatter.ucs);
    line("tensile_strength_Pa", target.tensile_strength, best.macro.tensile_strength, tensile_specimens,
         best.scatter.tensile_strength);
    line("poisson_ratio", target.poisson_ratio, best.macro.poisson_ratio, cal.ucs_specimens,
         best.scatter.poisson_ratio);
    line("young_modulus_Pa", target.young_modulus, best.macro.young_modulus, cal.ucs_specimens,
         best.scatter.young_modulus);
    io::write_file_atomic(dir + "/calibration.csv", table);
    io::write_file_atomic(dir + "/calibrated.toml", fragment_text(ucs, best.micro, target, best.macro, c.file));
    log.info("");
    log.info("{:<32}{:>14}{:>14}{:>12}{:>14}", "Macro parameter", "Target", "Obtained", "Diff. (%)", "Scatter (%)");
    auto row = [&](const char* name, double unit, double t, double o, double scatter) {
        log.info("{:<32}{:>14.4f}{:>14.4f}{:>12.2f}{:>14.1f}", name, t * unit, o * unit, 100 * relative(o, t),
                 100 * scatter);
    };
    row("Uniaxial compr. strength (MPa)", 1e-6, target.ucs, best.macro.ucs, best.scatter.ucs);
    row("Tensile strength (MPa)", 1e-6, target.tensile_strength, best.macro.tensile_strength,
        best.scatter.tensile_strength);
    row("Poisson's ratio", 1, target.poisson_ratio, best.macro.poisson_ratio, best.scatter.poisson_ratio);
    row("Young's modulus (GPa)", 1e-9, target.young_modulus, best.macro.young_modulus, best.scatter.young_modulus);
    log.info("(means over the specimens; scatter: their sample standard deviation over the mean)");
    log.info("");
    log.info("micro parameters: contact E* {:.4g} Pa, kratio {:.4g}; bond E* {:.4g} Pa, kratio {:.4g}, tensile "
             "strength {:.4g} Pa, cohesion {:.4g} Pa -> {}/calibrated.toml",
             best.micro.contact_emod, best.micro.contact_kratio, best.micro.bond_emod, best.micro.bond_kratio,
             best.micro.tensile_strength, best.micro.cohesion, dir);
    return calibration_end(log, met, rounds.size(), best.worst, cal.tolerance);
}

/// The joint's micro parameters a round runs with.
struct JointMicro {
    double cohesion = 0, tensile_strength = 0, bonded_friction_angle = 0;  ///< [Pa], [Pa], [rad]
};

/// The joint's macro values: the Mohr-Coulomb fit of the direct shear peaks, means over the specimens.
struct JointMacro {
    double friction_angle_deg = 0, cohesion = 0;
};

std::string joint_fragment_text(const JointSetSpec& j, const JointMicro& m, const JointMacro& target,
                                const JointMacro& got, const std::string& calibration_file) {
    return fmt::format(
        "# Micro parameters of the joint set '{}', written by `topple calibrate {}`.\n"
        "# Targets (direct shear, the peaks' Mohr-Coulomb fit): friction angle {:.6g} degrees, cohesion {:.6g} Pa.\n"
        "# Obtained: friction angle {:.6g} degrees, cohesion {:.6g} Pa.\n"
        "# The direct shear case's [[joints]] table with the calibrated strength (cohesion, tensile_strength,\n"
        "# bonded_friction_angle). Its geometry keys are the test's (the test makes the joint a horizontal plane): a\n"
        "# case with other joints copies the strength keys into its own [[joints]] table (an included array of\n"
        "# tables is replaced whole).\n\n"
        "[[joints]]\nname = \"{}\"\ndip = {:.17g}\ndip_direction = {:.17g}\nspacing = {:.17g}\noffset = {:.17g}\n"
        "kn = {:.17g}\nks = {:.17g}\nfriction_angle = {:.17g}\ndilation_angle = {:.17g}\nradius_multiplier = {:.17g}\n"
        "bonded = true\ncohesion = {:.17g}\ntensile_strength = {:.17g}\nbonded_friction_angle = {:.17g}\n",
        j.name, calibration_file, target.friction_angle_deg, target.cohesion, got.friction_angle_deg, got.cohesion,
        j.name, j.dip * kDegrees, j.dip_direction * kDegrees, j.spacing, j.offset, j.kn, j.ks, j.friction_angle * kDegrees,
        j.dilation_angle * kDegrees, j.radius_multiplier, m.cohesion, m.tensile_strength, m.bonded_friction_angle * kDegrees);
}

/// The joint's calibration (calibrate.h): its micro cohesion and bonded friction angle from a direct shear case.
int calibrate_joint(const Case& c, const RunOptions& options, const std::string& dir, int jobs) {
    const CalibrationSection& cal = c.calibration;
    const Case shear = load_case(cal.direct_shear_case_resolved);
    if (shear.lab.test != LabTest::direct_shear)
        throw InputError(c.file, 0, "calibration.direct_shear_case",
                         cal.direct_shear_case + " is not a direct shear case ([lab] test = \"direct_shear\")");
    if (!shear.joints.front().bonded)
        throw InputError(cal.direct_shear_case_resolved, 0, "joints[0].bonded",
                         "the joint's cohesion is calibrated through its bonds: set bonded = true");
    if (!(shear.joints.front().cohesion > 0))
        throw InputError(cal.direct_shear_case_resolved, 0, "joints[0].cohesion",
                         "the calibration scales the joint's micro cohesion: start from a value > 0");
    Log log;
    start_calibration(
        c, dir,
        fmt::format("the joint set '{}' of the direct shear case {}", shear.joints.front().name, cal.direct_shear_case),
        log);
    const BatchOptions batch = batch_options(options, dir, jobs);
    const Specimens set = pack_specimens(shear, cal.direct_shear_specimens, batch.packing_cache);
    log.info("packed: {} direct shear boxes of {} balls (porosity {:.4f}; seeds {} to {})", set.seeds.size(),
             set.mean_balls, set.mean_porosity, set.seeds.front(), set.seeds.back());

    const JointSetSpec& j0 = shear.joints.front();
    const double tension_over_cohesion = j0.tensile_strength / j0.cohesion;
    const JointMacro target{cal.joint_friction_angle_deg, cal.joint_cohesion};
    // The unknowns u = (c / c_target, tan phi_b) and the measures y = (c_macro / c_target, tan phi_macro). The
    // macro values depend on both micro ones, and not in proportion: a bonded row adds its cohesion only while it
    // holds, and the rows break one by one where their normal stresses scatter by more than c, so the plane's
    // peak gains less from c the higher the normal stress (docs/VALIDATION.md "Direct shear of a joint"). So:
    // round 1 at the case's values, rounds 2 and 3 each move one unknown (c x 1.5, tan phi_b + 0.1) for a
    // finite-difference Jacobian, then Newton steps on it, which Broyden's update corrects after each round. Steps
    // are limited to a factor 2 on c and 0.2 on tan phi_b. The micro tensile strength keeps its ratio to the micro
    // cohesion (the case's rule: a direct shear test under compression does not measure it).
    using V2 = std::array<double, 2>;
    const V2 u0{j0.cohesion / target.cohesion, std::tan(j0.bonded_friction_angle)};
    const V2 goal{1.0, std::tan(target.friction_angle_deg / kDegrees)};
    const V2 probe{0.5 * u0[0], 0.1};  // the finite differences of rounds 2 and 3
    std::array<V2, 2> jac{};           // jac[r][q] = d y_r / d u_q
    // Each unknown on its own measure (c on the macro cohesion, phi_b on the macro friction), each slope at least 0.1.
    auto own_measures = [&jac] { jac = {{{std::max(jac[0][0], 0.1), 0.0}, {0.0, std::max(jac[1][1], 0.1)}}}; };
    std::vector<V2> us, ys;
    V2 u = u0;
    struct Round {
        JointMicro micro;
        JointMacro macro, scatter;
        double worst;
    };
    std::vector<Round> rounds;
    std::string history =
        "round,joint_cohesion_micro,joint_tensile_strength_micro,joint_bonded_friction_angle_deg,"
        "joint_friction_angle_deg,joint_cohesion,worst_difference,joint_friction_angle_scatter,joint_cohesion_scatter,"
        "joint_residual_friction_angle_deg\n";
    bool met = false;
    for (int k = 1; k <= cal.max_iterations; ++k) {
        const double cohesion = u[0] * target.cohesion;
        const JointMicro m{cohesion, cohesion * tension_over_cohesion, std::atan(u[1])};
        const std::string round_dir = fmt::format("{}/round_{:02}", dir, k);
        std::string specimens_csv = "seed,joint_friction_angle_deg,joint_cohesion,joint_residual_friction_angle_deg,"
                                    "joint_bonded_area_fraction\n";
        // The joint's micro values as --set of the first joint set (its bonded friction angle in degrees, as a case
        // gives it).
        using config_detail::toml_float;
        std::vector<SpecimenRun> runs;
        for (std::size_t s = 0; s < set.seeds.size(); ++s)
            runs.push_back(specimen_run(set, s, round_dir,
                                        {"joints[0].cohesion=" + toml_float(m.cohesion),
                                         "joints[0].tensile_strength=" + toml_float(m.tensile_strength),
                                         "joints[0].bonded_friction_angle=" + toml_float(m.bonded_friction_angle * kDegrees)}));
        int rc = kExitOk;
        const std::vector<nlohmann::json> summaries = run_specimens(
            runs, batch,
            [](const nlohmann::json& j) {
                return fmt::format("{:.3f} degrees, {:.4g} kPa", j.at("joint_friction_angle").get<double>(),
                                   1e-3 * j.at("joint_cohesion").get<double>());
            },
            rc, log);
        if (rc != kExitOk) {
            log.info("round {}: {} (exit code {}); see {}", k, rc == kExitInterrupted ? "interrupted" : "the direct shear run failed",
                     rc, round_dir);
            return rc;
        }
        for (std::size_t s = 0; s < set.seeds.size(); ++s) {
            const nlohmann::json& js = summaries[s];
            specimens_csv += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.17g}\n", set.seeds[s],
                                         js.at("joint_friction_angle").get<double>(), js.at("joint_cohesion").get<double>(),
                                         js.at("joint_residual_friction_angle").get<double>(),
                                         js.at("joint_bonded_area_fraction").get<double>());
        }
        io::write_file_atomic(round_dir + "/specimens.csv", specimens_csv);
        const Statistic phi = statistic(summaries, "joint_friction_angle"), coh = statistic(summaries, "joint_cohesion"),
                        residual = statistic(summaries, "joint_residual_friction_angle");
        const JointMacro got{phi.mean, coh.mean};
        const double worst = std::max(std::fabs(relative(got.friction_angle_deg, target.friction_angle_deg)),
                                      std::fabs(relative(got.cohesion, target.cohesion)));
        rounds.push_back({m, got, {phi.scatter, coh.scatter}, worst});
        history += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.6g},{:.6g},{:.6g},{:.17g}\n", k, m.cohesion,
                               m.tensile_strength, m.bonded_friction_angle * kDegrees, got.friction_angle_deg, got.cohesion,
                               worst, phi.scatter, coh.scatter, residual.mean);
        io::write_file_atomic(dir + "/rounds.csv", history);
        log.info("round {:2} (micro c {:.4g} kPa, phi_b {:.3f} degrees; means of {} specimens): friction angle {:.3f} "
                 "degrees, cohesion {:.4g} kPa, residual friction {:.3f} degrees, worst {:+.2f} %",
                 k, 1e-3 * m.cohesion, m.bonded_friction_angle * kDegrees, summaries.size(), got.friction_angle_deg,
                 1e-3 * got.cohesion, residual.mean, 100 * worst);
        met = worst <= cal.tolerance;
        if (met || k == cal.max_iterations) break;
        us.push_back(u);
        ys.push_back({got.cohesion / target.cohesion, std::tan(got.friction_angle_deg / kDegrees)});
        if (k == 1) {
            u = {u0[0] + probe[0], u0[1]};
            continue;
        }
        if (k == 2) {
            u = {u0[0], u0[1] + probe[1]};
            continue;
        }
        V2 base_u = us.back(), base_y = ys.back();
        if (k == 3) {  // the finite differences, about round 1
            for (int r = 0; r < 2; ++r) {
                jac[r][0] = (ys[1][r] - ys[0][r]) / probe[0];
                jac[r][1] = (ys[2][r] - ys[0][r]) / probe[1];
            }
            base_u = us[0], base_y = ys[0];
            // Where the cross effects outweigh the direct ones (|J00 J11| < |J01 J10|), the finite differences
            // cannot be trusted to steer both unknowns together: with weak bonds the rows break before the peak,
            // phi_b barely moves the macro friction (J11 ~ 0: 0.0025 against J01 J10 = 0.093 in
            // results/calibrate_joint), and the full Newton step then halved the cohesion that had to rise. Each
            // unknown then moves on its own measure for the first step, as for a singular Jacobian below;
            // Broyden's updates bring the cross terms back from the steps taken.
            if (std::fabs(jac[0][0] * jac[1][1]) < std::fabs(jac[0][1] * jac[1][0])) own_measures();
        } else {  // Broyden: the Jacobian made to map the last step onto the change it caused
            const V2 du{us[k - 1][0] - us[k - 2][0], us[k - 1][1] - us[k - 2][1]};
            const double dd = du[0] * du[0] + du[1] * du[1];
            if (dd > 1e-12) {
                for (int r = 0; r < 2; ++r) {
                    const double miss = (ys[k - 1][r] - ys[k - 2][r]) - (jac[r][0] * du[0] + jac[r][1] * du[1]);
                    for (int q = 0; q < 2; ++q) jac[r][q] += miss * du[q] / dd;
                }
            }
        }
        double det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
        if (!(std::fabs(det) > 1e-6)) {  // a singular Jacobian
            own_measures();
            det = jac[0][0] * jac[1][1];
        }
        const V2 miss{goal[0] - base_y[0], goal[1] - base_y[1]};
        V2 next{base_u[0] + (jac[1][1] * miss[0] - jac[0][1] * miss[1]) / det,
                base_u[1] + (jac[0][0] * miss[1] - jac[1][0] * miss[0]) / det};
        next[0] = std::clamp(next[0], 0.5 * base_u[0], 2.0 * base_u[0]);
        next[1] = std::clamp(next[1], std::max(0.0, base_u[1] - 0.2), std::min(std::tan(80.0 / kDegrees), base_u[1] + 0.2));
        u = next;
    }

    const Round& best = *std::min_element(rounds.begin(), rounds.end(),
                                          [](const Round& a, const Round& b) { return a.worst < b.worst; });
    std::string table = "macro_parameter,target,obtained,difference_percent,specimens,scatter_percent\n";
    table += fmt::format("joint_friction_angle_deg,{:.6g},{:.6g},{:.2f},{},{:.2f}\n", target.friction_angle_deg,
                         best.macro.friction_angle_deg, 100 * relative(best.macro.friction_angle_deg, target.friction_angle_deg),
                         set.seeds.size(), 100 * best.scatter.friction_angle_deg);
    table += fmt::format("joint_cohesion_Pa,{:.6g},{:.6g},{:.2f},{},{:.2f}\n", target.cohesion, best.macro.cohesion,
                         100 * relative(best.macro.cohesion, target.cohesion), set.seeds.size(),
                         100 * best.scatter.cohesion);
    io::write_file_atomic(dir + "/calibration.csv", table);
    io::write_file_atomic(dir + "/calibrated.toml", joint_fragment_text(j0, best.micro, target, best.macro, c.file));
    log.info("");
    log.info("{:<32}{:>14}{:>14}{:>12}", "Joint macro parameter", "Target", "Obtained", "Diff. (%)");
    log.info("{:<32}{:>14.3f}{:>14.3f}{:>12.2f}", "Friction angle (degrees)", target.friction_angle_deg,
             best.macro.friction_angle_deg, 100 * relative(best.macro.friction_angle_deg, target.friction_angle_deg));
    log.info("{:<32}{:>14.3f}{:>14.3f}{:>12.2f}", "Cohesion (kPa)", 1e-3 * target.cohesion, 1e-3 * best.macro.cohesion,
             100 * relative(best.macro.cohesion, target.cohesion));
    log.info("micro parameters: cohesion {:.6g} Pa, tensile strength {:.6g} Pa, bonded friction angle {:.4f} degrees "
             "-> {}/calibrated.toml",
             best.micro.cohesion, best.micro.tensile_strength, best.micro.bonded_friction_angle * kDegrees, dir);
    return calibration_end(log, met, rounds.size(), best.worst, cal.tolerance);
}

}  // namespace

int calibrate_case(const Case& c, const RunOptions& options, int jobs) {
    const std::string dir = options.out_dir.empty() ? "runs/" + c.run.name : options.out_dir;
    if (fs::exists(dir) && !fs::is_empty(dir)) {
        if (!options.force) {
            std::fprintf(stderr,
                         "error: run directory %s exists and is not empty; use --force to overwrite it, or --out "
                         "to choose another\n",
                         dir.c_str());
            return kExitInputError;
        }
        for (const auto& entry : fs::directory_iterator(dir)) fs::remove_all(entry.path());
    }
    return c.calibration.target == CalibrationSection::Target::joint ? calibrate_joint(c, options, dir, jobs)
                                                                     : calibrate_rock(c, options, dir, jobs);
}

}  // namespace topple::scenario
