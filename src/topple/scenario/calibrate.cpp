#include "topple/scenario/calibrate.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include "topple/config/load_case.h"
#include "topple/core/error.h"
#include "topple/core/log.h"
#include "topple/io/atomic_file.h"
#include "topple/scenario/lab_test.h"

namespace topple::scenario {
namespace fs = std::filesystem;
namespace {

constexpr std::size_t kPairs = 3;  // E, nu, the strength level sqrt(UCS sigma_t)

/// The micro parameters a round runs with.
struct Micro {
    double contact_emod, contact_kratio, bond_emod, bond_kratio, tensile_strength, cohesion;
};

Micro micro_of(const Case& c) {
    return {c.contact.emod,          c.contact.kratio, c.bonds.emod, c.bonds.kratio, c.bonds.tensile_strength,
            c.bonds.cohesion};
}

Micro scaled(const Micro& m0, const std::array<double, kPairs>& logf) {
    const double fe = std::exp(logf[0]), fk = std::exp(logf[1]), fs = std::exp(logf[2]);
    return {m0.contact_emod * fe, m0.contact_kratio * fk, m0.bond_emod * fe, m0.bond_kratio * fk,
            m0.tensile_strength * fs, m0.cohesion * fs};
}

void apply(Case& c, const Micro& m) {
    c.contact.emod = m.contact_emod, c.contact.kratio = m.contact_kratio;
    c.bonds.emod = m.bond_emod, c.bonds.kratio = m.bond_kratio;
    c.bonds.tensile_strength = m.tensile_strength, c.bonds.cohesion = m.cohesion;
}

struct Macro {
    double young_modulus = 0, poisson_ratio = 0, ucs = 0, tensile_strength = 0;
};

/// The macro values as the quantities the three factors drive: E, nu, and the strength level
/// sqrt(UCS sigma_t) (both strengths scale with the bond strengths; their ratio is the model's own).
std::array<double, kPairs> driven(const Macro& m) {
    return {m.young_modulus, m.poisson_ratio, std::sqrt(m.ucs * m.tensile_strength)};
}

nlohmann::json read_summary(const std::string& dir) {
    std::ifstream in(dir + "/summary.json");
    if (!in) throw std::runtime_error("the lab run in " + dir + " wrote no summary.json");
    return nlohmann::json::parse(in);
}

double relative(double obtained, double target) { return (obtained - target) / target; }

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
        m.cohesion, b.cohesion_sd, b.friction_angle * 180.0 / 3.14159265358979323846, b.moment_contribution);
    return t;
}

}  // namespace

int calibrate_case(const Case& c, const RunOptions& options) {
    const CalibrationSection& cal = c.calibration;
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
    Case ucs = load_case(cal.ucs_case_resolved);
    Case braz = load_case(cal.brazilian_case_resolved);
    if (ucs.lab.test != LabTest::ucs)
        throw InputError(c.file, 0, "calibration.ucs_case", cal.ucs_case + " is not a UCS lab case ([lab] test = \"ucs\")");
    if (braz.lab.test != LabTest::brazilian)
        throw InputError(c.file, 0, "calibration.brazilian_case",
                         cal.brazilian_case + " is not a Brazilian lab case ([lab] test = \"brazilian\")");
    if (ucs.contact.stiffness != StiffnessMode::deformability)
        throw InputError(cal.ucs_case_resolved, 0, "contact.emod",
                         "calibration scales the deformability moduli: give [contact] as emod and kratio");
    fs::create_directories(dir);
    Log log;
    log.open(dir + "/log.txt");
    log.info("topple calibrate {} -> {}: UCS case {}, Brazilian case {}", c.file, dir, cal.ucs_case,
             cal.brazilian_case);
    io::write_file_atomic(dir + "/case.resolved.toml", resolved_toml(c));

    // The specimens' packings, once: geometric and deterministic (pack_lab_box).
    PackingReport pu, pb;
    RunOptions run_options;
    run_options.threads = options.threads;
    run_options.quiet = true;
    run_options.force = true;
    const auto ucs_box = std::make_shared<const dem::DemSystem>(pack_lab_box(ucs, pu));
    const auto braz_box = std::make_shared<const dem::DemSystem>(pack_lab_box(braz, pb));
    log.info("packed: UCS box {} balls (porosity {:.4f}), Brazilian box {} balls (porosity {:.4f})",
             ucs_box->balls.size(), pu.porosity, braz_box->balls.size(), pb.porosity);

    const Micro start = micro_of(ucs);
    const Macro target{cal.young_modulus, cal.poisson_ratio, cal.ucs, cal.tensile_strength};
    const std::array<double, kPairs> goal = driven(target);
    // d log(measured) / d log(factor) before two rounds tell: E ~ E*, nu grows with kappa, the strengths ~
    // the bond strengths.
    const std::array<double, kPairs> default_slope{1.0, 1.0, 1.0};
    const std::array<double, kPairs> slope_lo{0.1, 0.1, 0.1}, slope_hi{3.0, 3.0, 3.0};
    std::array<double, kPairs> logf{}, prev_logf{}, prev_logm{};
    struct Round {
        Micro micro;
        Macro macro;
        double worst;         ///< the largest difference of the four macro values
        double driven_worst;  ///< the largest difference of E, nu and sqrt(UCS sigma_t)
    };
    std::vector<Round> rounds;
    std::string history =
        "round,contact_emod,contact_kratio,bond_emod,bond_kratio,bond_tensile_strength,bond_cohesion,"
        "young_modulus,"
        "poisson_ratio,ucs,tensile_strength,worst_difference\n";
    bool met = false;
    for (int k = 1; k <= cal.max_iterations && !met; ++k) {
        const Micro m = scaled(start, logf);
        Case u = ucs, b = braz;
        apply(u, m);
        apply(b, m);
        const std::string round_dir = fmt::format("{}/round_{:02}", dir, k);
        run_options.out_dir = round_dir + "/ucs";
        run_options.lab_packing = ucs_box;
        const int ru = run_case(u, run_options);
        run_options.out_dir = round_dir + "/brazilian";
        run_options.lab_packing = braz_box;
        const int rb = run_case(b, run_options);
        if (ru != kExitOk || rb != kExitOk) {
            log.info("round {}: a lab run failed (exit codes UCS {}, Brazilian {}); see {}", k, ru, rb, round_dir);
            return ru != kExitOk ? ru : rb;
        }
        const nlohmann::json su = read_summary(round_dir + "/ucs"), sb = read_summary(round_dir + "/brazilian");
        Macro got{su.at("young_modulus").get<double>(), su.at("poisson_ratio").get<double>(),
                  su.at("ucs").get<double>(), sb.at("tensile_strength").get<double>()};
        const double worst = std::max({std::fabs(relative(got.young_modulus, target.young_modulus)),
                                       std::fabs(relative(got.poisson_ratio, target.poisson_ratio)),
                                       std::fabs(relative(got.ucs, target.ucs)),
                                       std::fabs(relative(got.tensile_strength, target.tensile_strength))});
        // How close the three driven quantities are: the round to keep, and when to stop trying.
        const std::array<double, kPairs> now = driven(got);
        double driven_worst = 0;
        for (std::size_t i = 0; i < kPairs; ++i)
            driven_worst = std::max(driven_worst, std::fabs(relative(now[i], goal[i])));
        rounds.push_back({m, got, worst, driven_worst});
        history += fmt::format(
            "{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.6g}\n", k,
            m.contact_emod, m.contact_kratio, m.bond_emod, m.bond_kratio, m.tensile_strength, m.cohesion,
            got.young_modulus, got.poisson_ratio, got.ucs, got.tensile_strength, worst);
        io::write_file_atomic(dir + "/rounds.csv", history);
        log.info("round {:2}: E {:.4g} GPa  nu {:.4f}  UCS {:.4g} MPa  sigma_t {:.4g} MPa  worst {:+.2f} %", k,
                 got.young_modulus * 1e-9, got.poisson_ratio, got.ucs * 1e-6, got.tensile_strength * 1e-6,
                 100 * worst);
        met = worst <= cal.tolerance;
        // Done when every target is met, or when the three driven quantities are within a third of the
        // tolerance: what is left then is the model's own UCS/sigma_t, which no factor here moves.
        if (met || driven_worst <= cal.tolerance / 3) break;
        // One secant step per pair, in log-log space.
        const std::array<double, kPairs> measured = driven(got);
        std::array<double, kPairs> next = logf;
        for (std::size_t i = 0; i < kPairs; ++i) {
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
    std::string table = "macro_parameter,target,obtained,difference_percent\n";
    auto line = [&](const char* name, double t, double o) {
        table += fmt::format("{},{:.6g},{:.6g},{:.2f}\n", name, t, o, 100 * relative(o, t));
    };
    line("ucs_Pa", target.ucs, best.macro.ucs);
    line("tensile_strength_Pa", target.tensile_strength, best.macro.tensile_strength);
    line("poisson_ratio", target.poisson_ratio, best.macro.poisson_ratio);
    line("young_modulus_Pa", target.young_modulus, best.macro.young_modulus);
    io::write_file_atomic(dir + "/calibration.csv", table);
    io::write_file_atomic(dir + "/calibrated.toml", fragment_text(ucs, best.micro, target, best.macro, c.file));
    log.info("");
    log.info("{:<32}{:>14}{:>14}{:>12}", "Macro parameter", "Target", "Obtained", "Diff. (%)");
    log.info("{:<32}{:>14.4f}{:>14.4f}{:>12.2f}", "Uniaxial compr. strength (MPa)", target.ucs * 1e-6,
             best.macro.ucs * 1e-6, 100 * relative(best.macro.ucs, target.ucs));
    log.info("{:<32}{:>14.4f}{:>14.4f}{:>12.2f}", "Tensile strength (MPa)", target.tensile_strength * 1e-6,
             best.macro.tensile_strength * 1e-6, 100 * relative(best.macro.tensile_strength, target.tensile_strength));
    log.info("{:<32}{:>14.4f}{:>14.4f}{:>12.2f}", "Poisson's ratio", target.poisson_ratio, best.macro.poisson_ratio,
             100 * relative(best.macro.poisson_ratio, target.poisson_ratio));
    log.info("{:<32}{:>14.4f}{:>14.4f}{:>12.2f}", "Young's modulus (GPa)", target.young_modulus * 1e-9,
             best.macro.young_modulus * 1e-9, 100 * relative(best.macro.young_modulus, target.young_modulus));
    log.info("");
    log.info("micro parameters: contact E* {:.4g} Pa, kratio {:.4g}; bond E* {:.4g} Pa, kratio {:.4g}, tensile "
             "strength {:.4g} Pa, cohesion {:.4g} Pa -> {}/calibrated.toml",
             best.micro.contact_emod, best.micro.contact_kratio, best.micro.bond_emod, best.micro.bond_kratio,
             best.micro.tensile_strength, best.micro.cohesion, dir);
    if (!met) {
        log.info("not calibrated: after {} rounds the worst difference is {:.2f} % (tolerance {:.2f} %); the best "
                 "round is written",
                 rounds.size(), 100 * best.worst, 100 * cal.tolerance);
        return kExitNotCalibrated;
    }
    log.info("calibrated in {} rounds: every target within {:.2f} %", rounds.size(), 100 * cal.tolerance);
    return kExitOk;
}

}  // namespace topple::scenario
