#include "topple/scenario/sweep.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "topple/config/load_case.h"
#include "topple/io/atomic_file.h"
#include "topple/scenario/batch.h"
#include "topple/scenario/run.h"

namespace topple::scenario {
namespace fs = std::filesystem;
namespace {

std::string point_dir(const std::string& out, int k) { return fmt::format("{}/point_{:03}", out, k); }

bool point_done(const std::string& dir) { return fs::exists(dir + "/summary.json"); }

/// The folder holding point k's summary.json: the run's own, else the results folder's copy (empty: neither).
std::string point_summary_dir(const std::string& out, const std::string& results, int k) {
    if (point_done(point_dir(out, k))) return point_dir(out, k);
    if (!results.empty() && point_done(point_dir(results, k))) return point_dir(results, k);
    return {};
}

/// Copies a finished point's small files into the results folder (atomically each).
void keep_point_results(const std::string& out, const std::string& results, int k) {
    const std::string from = point_dir(out, k), to = point_dir(results, k);
    fs::create_directories(to);
    for (const char* name : kSweepResultFiles) {
        const fs::path src = fs::path(from) / name;
        if (!fs::exists(src)) continue;
        std::ifstream in(src, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        io::write_file_atomic((fs::path(to) / name).string(), bytes);
    }
}
/// A CSV cell: quoted (quotes doubled) when it holds a comma or a quote.
std::string csv_cell(const std::string& text) {
    if (text.find_first_of(",\"") == std::string::npos) return text;
    std::string q = "\"";
    for (char c : text) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

/// A value given as TOML text, as JSON (numbers, booleans, strings and arrays of them read alike).
nlohmann::ordered_json value_json(const std::string& toml_text) {
    try {
        return nlohmann::ordered_json::parse(toml_text);
    } catch (const std::exception&) {
        return toml_text;
    }
}

nlohmann::json read_json(const std::string& path) {
    std::ifstream in(path);
    if (!in) return nullptr;
    try {
        return nlohmann::json::parse(in);
    } catch (const std::exception&) {
        return nullptr;
    }
}

std::string number_cell(const nlohmann::json& j, const char* key) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return "";
    return fmt::format("{:.10g}", j[key].get<double>());
}

struct Stats {
    std::vector<double> values;
    nlohmann::ordered_json json() const {
        const double n = static_cast<double>(values.size());
        if (values.empty()) return {{"mean", nullptr}, {"sd", nullptr}, {"count", 0}};
        double mean = 0;
        for (double v : values) mean += v / n;
        double ss = 0;
        for (double v : values) ss += (v - mean) * (v - mean);
        nlohmann::ordered_json sd = values.size() > 1 ? nlohmann::ordered_json(std::sqrt(ss / (n - 1))) : nullptr;
        return {{"mean", mean}, {"sd", sd}, {"count", values.size()}};
    }
};

/// sweep.csv and summary.json from the points' own summaries (and the exit codes seen in this session).
void write_tables(const std::string& out, const std::string& results, const SweepSpec& spec,
                  const std::vector<SweepPoint>& points, const std::map<int, int>& exit_codes) {
    std::string csv = "point";
    for (const std::string& k : spec.keys) csv += "," + csv_cell(k);
    csv += ",seed,status,collapse_g,failure_surface_angle_deg,failure_mode,wall_seconds,first_crack_g,"
           "damaged_zone_height,crack_band_angle_deg,displacement_collapse_g\n";
    struct Group {
        std::vector<std::string> values;
        Stats collapse, angle, wall, first_crack, damaged, band, moved;
        std::map<std::string, int> modes;
        int points = 0, done = 0;
    };
    std::vector<Group> groups;
    int done = 0;
    for (const SweepPoint& p : points) {
        const std::string dir = point_dir(out, p.index);
        const std::string done_dir = point_summary_dir(out, results, p.index);
        const nlohmann::json j = done_dir.empty() ? nlohmann::json() : read_json(done_dir + "/summary.json");
        std::string status = "pending";
        if (j.is_object()) {
            status = "done";
        } else if (auto it = exit_codes.find(p.index); it != exit_codes.end()) {
            status = it->second == kExitDiverged      ? "diverged"
                     : it->second == kExitInterrupted ? "interrupted"
                     : it->second == kExitInputError  ? "input_error"
                                                      : "failed";
        } else if (run_resumable(dir)) {
            status = "resumable";
        }
        csv += fmt::format("{}", p.index);
        for (const std::string& v : p.values) {
            csv += ',';
            csv += csv_cell(v);
        }
        const std::string seed = p.overrides.back().substr(p.overrides.back().find('=') + 1);
        csv += fmt::format(",{},{},{},{},{},{}\n", seed, status, number_cell(j, "collapse_g"),
                           number_cell(j, "failure_surface_angle_deg"),
                           j.is_object() && j.contains("failure_mode") && j["failure_mode"].is_string()
                               ? j["failure_mode"].get<std::string>()
                               : "",
                           number_cell(j, "wall_seconds"));
        csv.pop_back();  // the slope columns after wall_seconds (empty for other cases)
        csv += fmt::format(",{},{},{},{}\n", number_cell(j, "first_crack_g"),
                           j.is_object() && j.contains("damaged_zone") ? number_cell(j["damaged_zone"], "height_median") : "",
                           number_cell(j, "crack_band_angle_deg"), number_cell(j, "displacement_collapse_g"));
        if (static_cast<int>(groups.size()) <= p.group) groups.resize(p.group + 1);
        Group& g = groups[p.group];
        g.values = p.values;
        ++g.points;
        if (!j.is_object()) continue;
        ++done, ++g.done;
        auto take = [&](Stats& s, const char* key) {
            if (j.contains(key) && j[key].is_number()) s.values.push_back(j[key].get<double>());
        };
        take(g.collapse, "collapse_g");
        take(g.angle, "failure_surface_angle_deg");
        take(g.wall, "wall_seconds");
        take(g.first_crack, "first_crack_g");
        take(g.band, "crack_band_angle_deg");
        take(g.moved, "displacement_collapse_g");
        if (j.contains("damaged_zone") && j["damaged_zone"].is_object() && j["damaged_zone"].contains("height_median") &&
            j["damaged_zone"]["height_median"].is_number())
            g.damaged.values.push_back(j["damaged_zone"]["height_median"].get<double>());
        if (j.contains("failure_mode") && j["failure_mode"].is_string()) ++g.modes[j["failure_mode"].get<std::string>()];
    }
    io::write_file_atomic(out + "/sweep.csv", csv);
    if (!results.empty()) io::write_file_atomic(results + "/sweep.csv", csv);

    nlohmann::ordered_json s;
    s["sweep"] = spec.file;
    s["case"] = spec.case_resolved;
    s["keys"] = spec.keys;
    s["combine"] = spec.zip ? "zip" : "cross";
    s["seeds"] = spec.seeds;
    s["points"] = points.size();
    s["points_done"] = done;
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const Group& g : groups) {
        nlohmann::ordered_json values = nlohmann::ordered_json::object();
        for (std::size_t k = 0; k < spec.keys.size(); ++k) values[spec.keys[k]] = value_json(g.values[k]);
        list.push_back({{"values", values},
                        {"points", g.points},
                        {"points_done", g.done},
                        {"collapse_g", g.collapse.json()},
                        {"failure_surface_angle_deg", g.angle.json()},
                        {"failure_modes", g.modes},
                        {"first_crack_g", g.first_crack.json()},
                        {"damaged_zone_height", g.damaged.json()},
                        {"crack_band_angle_deg", g.band.json()},
                        {"displacement_collapse_g", g.moved.json()},
                        {"wall_seconds", g.wall.json()}});
    }
    s["groups"] = list;
    io::write_file_atomic(out + "/summary.json", s.dump(2) + "\n");
    if (!results.empty()) io::write_file_atomic(results + "/summary.json", s.dump(2) + "\n");
}

}  // namespace

int run_sweep(const SweepSpec& spec, const SweepOptions& o) {
    const Case base = load_case(spec.case_resolved);
    const std::vector<SweepPoint> points = sweep_points(spec, base.run.seed);
    if (o.point >= static_cast<int>(points.size())) {
        std::fprintf(stderr, "error: --point %d: the sweep has %zu points (0 to %zu)\n", o.point, points.size(),
                     points.size() - 1);
        return kExitInputError;
    }
    const std::string out = o.out_dir.empty() ? "runs/" + spec.stem : o.out_dir;
    fs::create_directories(out + "/logs");
    const int jobs = std::max(1, o.jobs);
    const int threads = o.threads > 0       ? o.threads
                        : spec.threads > 0 ? spec.threads
                                           : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / jobs);

    std::vector<int> todo;
    for (const SweepPoint& p : points) {
        if (o.point >= 0 && p.index != o.point) continue;
        if (!point_summary_dir(out, o.results_dir, p.index).empty()) continue;
        todo.push_back(p.index);
    }
    std::printf("sweep %s: %zu points (%zu to run now), %d at a time, %d threads each -> %s\n", spec.file.c_str(),
                points.size(), todo.size(), jobs, threads, out.c_str());
    std::fflush(stdout);

    std::vector<BatchRun> runs;
    for (int k : todo) {
        const SweepPoint& p = points[k];
        runs.push_back({spec.case_resolved, p.overrides, point_dir(out, k), fmt::format("{}/logs/point_{:03}.txt", out, k)});
    }
    BatchOptions batch;
    batch.jobs = jobs;
    batch.threads = threads;
    // The points of a sweep over keys that do not change the packing (a dip, a spacing, a flow speed) share one
    // packing per seed: each is packed once, by the first point that needs it.
    batch.packing_cache = o.packing_cache.empty() ? out + "/packings" : o.packing_cache;
    batch.on_start = [&](std::size_t i, const std::vector<std::string>& args) {
        const SweepPoint& p = points[todo[i]];
        std::printf("point %d/%zu: %s %s\n", p.index, points.size(), args[1].c_str(),
                    fmt::format("{}", fmt::join(p.overrides, " ")).c_str());
        std::fflush(stdout);
    };
    batch.on_end = [&](std::size_t i, int code, double seconds) {
        const int k = todo[i];
        const nlohmann::json j = read_json(point_dir(out, k) + "/summary.json");
        if (!o.results_dir.empty() && j.is_object()) keep_point_results(out, o.results_dir, k);
        std::printf("point %d/%zu: exit %d after %.0f s%s\n", k, points.size(), code, seconds,
                    j.is_object() && j.contains("collapse_g")
                        ? fmt::format(": collapse_g {}, failure_surface_angle_deg {}, failure_mode {}",
                                      j["collapse_g"].dump(), j.value("failure_surface_angle_deg", nlohmann::json()).dump(),
                                      j.value("failure_mode", nlohmann::json()).dump())
                              .c_str()
                        : "");
        std::fflush(stdout);
    };
    const BatchResult done = run_batch(runs, batch);
    std::map<int, int> exit_codes;
    for (const auto& [i, code] : done.exit_codes) exit_codes[todo[i]] = code;
    // Points done in DIR before (by another command, or by hand) join the results folder too.
    if (!o.results_dir.empty())
        for (const SweepPoint& p : points)
            if (point_done(point_dir(out, p.index)) && !point_done(point_dir(o.results_dir, p.index)))
                keep_point_results(out, o.results_dir, p.index);
    write_tables(out, o.results_dir, spec, points, exit_codes);
    std::printf("sweep: %s/sweep.csv and %s/summary.json written%s\n", out.c_str(), out.c_str(),
                o.results_dir.empty() ? "" : fmt::format(" (and in {})", o.results_dir).c_str());
    if (done.interrupted) return kExitInterrupted;
    for (const auto& [k, code] : exit_codes)
        if (code != 0) return 1;
    return kExitOk;
}

}  // namespace topple::scenario
