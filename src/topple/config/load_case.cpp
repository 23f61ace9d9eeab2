#include "topple/config/load_case.h"

#include <fmt/format.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>

#include <unistd.h>

#include "topple/config/particle_csv.h"
#include "topple/config/toml_reader.h"
#include "topple/core/error.h"

namespace topple {

namespace {

using namespace config_detail;
namespace fs = std::filesystem;

// A case file is a few kilobytes; a much larger file is not a case file, and reading it whole would
// only waste memory.
constexpr std::uintmax_t max_case_bytes = 16u << 20;
// toml11 parses nested arrays and inline tables recursively: bound the depth so that no input can
// overflow the stack.
constexpr int max_nesting = 64;

// What a ball and a fluid cell hold in memory, so that a case this machine cannot hold is refused before
// its set-up runs for minutes into std::bad_alloc. Measured 2026-12-25: a paper-scale slope run (25,700
// bonded balls with their contacts, bonds and joint rows, and 780 fluid cells) held 72 MB, 2.8 kB a ball;
// cases/ergun.toml's peak memory grew by 705 bytes a cell from 50^3 to 100^3 cells (the velocities, fluxes,
// drag coefficients, the pressure system and its preconditioner).
constexpr double bytes_per_ball = 3000;
constexpr double bytes_per_fluid_cell = 700;

/// This machine's physical memory [bytes], or infinity where the system does not say (POSIX sysconf).
double machine_memory_bytes() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page)
                                 : std::numeric_limits<double>::infinity();
}

/// Refuses at `key` a case of `count` items (balls or cells) of `bytes_each` that this machine cannot hold.
void require_memory(const TableReader& t, const std::string& key, double count, double bytes_each,
                    const std::string& what) {
    const double memory = machine_memory_bytes();
    if (count * bytes_each <= memory) return;
    t.fail(key, fmt::format("about {:.3g} {} would need about {:.3g} GB ({:.0f} bytes each), more than this "
                            "machine's {:.3g} GB of memory: it holds at most about {:.3g}",
                            count, what, count * bytes_each * 1e-9, bytes_each, memory * 1e-9, memory / bytes_each));
}

// ---------------------------------------------------------------------------------------------------------------
// Reading and parsing the text

std::string read_case_text(const std::string& path) {
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (ec || !fs::exists(status)) throw InputError(path, 0, "", "cannot open the case file: no such file");
    if (fs::is_directory(status)) throw InputError(path, 0, "", "cannot read the case file: it is a folder");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, 0, "", "cannot open the case file");
    std::string text;
    char buffer[1 << 16];
    while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
        text.append(buffer, static_cast<std::size_t>(in.gcount()));
        if (text.size() > max_case_bytes) {
            throw InputError(path, 0, "", fmt::format("the case file is larger than {} MiB", max_case_bytes >> 20));
        }
    }
    return text;
}

/// Refuses brackets nested deeper than max_nesting (outside strings and comments).
void check_nesting(const std::string& text, const std::string& name) {
    int depth = 0, line = 1;
    const std::size_t n = text.size();
    for (std::size_t i = 0; i < n; ++i) {
        const char c = text[i];
        if (c == '\n') {
            ++line;
        } else if (c == '#') {
            while (i + 1 < n && text[i + 1] != '\n') ++i;
        } else if (c == '"' || c == '\'') {
            // Skip the string; a malformed one is toml11's to report, this only has to stay in bounds.
            const bool multiline = i + 2 < n && text[i + 1] == c && text[i + 2] == c;
            const std::string close(multiline ? 3 : 1, c);
            i += close.size();
            while (i < n && text.compare(i, close.size(), close) != 0) {
                if (text[i] == '\n' && !multiline) break;  // unterminated: toml11 will say so
                if (text[i] == '\n') ++line;
                if (c == '"' && text[i] == '\\') ++i;
                ++i;
            }
            if (i < n && text[i] == '\n') {
                --i;  // the newline ends the string: let the outer loop count it
            } else {
                i += close.size() - 1;
            }
        } else if (c == '[' || c == '{') {
            if (++depth > max_nesting) {
                throw InputError(name, line, "", fmt::format("brackets nested deeper than {} levels", max_nesting));
            }
        } else if ((c == ']' || c == '}') && depth > 0) {
            --depth;
        }
    }
}

/// "toml::parse_array: value having invalid format" -> "value having invalid format".
std::string syntax_message(const std::string& what) {
    std::string first = what.substr(0, what.find('\n'));
    std::string rest = what.size() > first.size() ? what.substr(first.size()) : "";
    if (first.rfind("[error] ", 0) == 0) first.erase(0, 8);
    if (first.rfind("toml::", 0) == 0 && first.find(": ") != std::string::npos) first.erase(0, first.find(": ") + 2);
    // Some toml11 messages say what is wrong only in the note under the source line ("^--- ...").
    const std::size_t note = rest.rfind("^--- ");
    if (first.find_first_not_of(' ') == std::string::npos && note != std::string::npos) {
        first = rest.substr(note + 5, rest.find('\n', note) - note - 5);
    }
    return "malformed TOML: " + first + rest;
}

TomlValue parse_toml(const std::string& text, const std::string& name) {
    check_nesting(text, name);
    std::istringstream in(text);
    try {
        return toml::parse<toml::discard_comments, std::map, std::vector>(in, name);
    } catch (const toml::syntax_error& e) {
        throw InputError(name, static_cast<int>(e.location().line()), "", syntax_message(e.what()));
    }
}

// ---------------------------------------------------------------------------------------------------------------
// --set overrides

struct KeyStep {
    std::string key;
    std::optional<std::size_t> index;  ///< "walls[2]": an element of an array of tables
};

[[noreturn]] void override_error(const std::string& key, const std::string& message) {
    throw InputError(override_source, 0, key, message);
}

std::vector<KeyStep> parse_key_path(const std::string& path) {
    std::vector<KeyStep> steps;
    std::size_t start = 0;
    while (true) {
        const std::size_t dot = path.find('.', start);
        std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
        KeyStep step;
        const std::size_t bracket = part.find('[');
        if (bracket != std::string::npos) {
            const std::string digits = part.substr(bracket + 1, part.size() - bracket - 2);
            if (part.back() != ']' || digits.empty() || digits.size() > 9 ||
                !std::all_of(digits.begin(), digits.end(), [](char d) { return d >= '0' && d <= '9'; })) {
                override_error(path, "malformed key path: '" + part + "' (an index is written walls[0])");
            }
            step.index = std::stoul(digits);
            part.erase(bracket);
        }
        if (!is_bare_name(part)) {
            override_error(path,
                           "malformed key path: each part must be a name of A-Z a-z 0-9 _ - (found '" + part + "')");
        }
        step.key = part;
        steps.push_back(step);
        if (dot == std::string::npos) break;
        start = dot + 1;
    }
    return steps;
}

/// Parses "v = TEXT" under the override source name, so that every value from --set says so.
std::optional<TomlValue> parse_override_toml(const std::string& text) {
    try {
        check_nesting(text, override_source);
        std::istringstream in("v = " + text + "\n");
        TomlValue doc = toml::parse<toml::discard_comments, std::map, std::vector>(in, override_source);
        if (doc.is_table() && doc.as_table().size() == 1 && doc.as_table().count("v") == 1) return doc.as_table()["v"];
    } catch (const std::exception&) {
        // Not a TOML value: the caller takes the text as a string.
    }
    return std::nullopt;
}

TomlValue override_value(const std::string& path, const std::string& text) {
    if (auto v = parse_override_toml(text)) return *v;
    if (auto v = parse_override_toml(toml_string(text))) return *v;
    override_error(path, "the value is neither a TOML value nor a valid UTF-8 string");
}

void apply_override(TomlValue& root, const std::string& assignment) {
    const std::size_t eq = assignment.find('=');
    if (eq == std::string::npos) {
        override_error("", "'" + assignment + "' is not of the form key.path=value");
    }
    auto trim = [](const std::string& s) {
        const auto a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
        return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    };
    const std::string path = trim(assignment.substr(0, eq));
    const std::vector<KeyStep> steps = parse_key_path(path);

    TomlValue* node = &root;
    std::string walked;
    for (std::size_t i = 0; i < steps.size(); ++i) {
        const KeyStep& s = steps[i];
        if (!node->is_table()) {
            // A [[joints]]-style array of tables is indexed: say how, since "joints.0.spacing" is a natural guess.
            const bool array_of_tables = node->is_array() && !node->as_array().empty() && node->as_array()[0].is_table();
            if (!array_of_tables) override_error(path, "'" + walked + "' is not a table");
            const bool numeric = s.key.find_first_not_of("0123456789") == std::string::npos;
            std::string hint = walked + "[" + (numeric ? s.key : "0") + "]" + (numeric ? "" : "." + s.key);
            for (std::size_t k = i + 1; k < steps.size(); ++k)
                hint += "." + steps[k].key + (steps[k].index ? fmt::format("[{}]", *steps[k].index) : "");
            override_error(path, fmt::format("'{}' is an array of tables: index it, e.g. {}", walked, hint));
        }
        walked += (walked.empty() ? "" : ".") + s.key;
        auto& table = node->as_table();
        const bool last = i + 1 == steps.size();
        if (last && !s.index) {
            table[s.key] = override_value(path, trim(assignment.substr(eq + 1)));
            return;
        }
        if (table.count(s.key) == 0) {
            if (s.index) override_error(path, "there is no '" + walked + "' array to index");
            table[s.key] = *parse_override_toml("{}");  // a new table, located at --set
        }
        node = &table[s.key];
        if (s.index) {
            if (!node->is_array()) override_error(path, "'" + walked + "' is not an array");
            const std::size_t size = node->as_array().size();
            if (*s.index >= size) {
                override_error(path, fmt::format("'{}' has {} element{}: index {} does not exist", walked, size,
                                                 size == 1 ? "" : "s", *s.index));
            }
            node = &node->as_array()[*s.index];
            walked += fmt::format("[{}]", *s.index);
            if (last) {
                *node = override_value(path, trim(assignment.substr(eq + 1)));
                return;
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Sections

const char* const axis_names[3] = {"x", "y", "z"};

/// Refuses max unless max > min in every component (a box of positive volume).
void require_increasing(const TableReader& t, const std::string& max_key, const Vec3& min, const Vec3& max) {
    for (int k = 0; k < 3; ++k) {
        if (!(max[k] > min[k])) {
            t.fail(max_key, fmt::format("max {} must exceed min {} in every component ({}: {} <= {})", format_vec3(max),
                                        format_vec3(min), axis_names[k], format_number(max[k]), format_number(min[k])));
        }
    }
}

/// Refuses the point at key unless it lies inside the domain (boundary included).
void require_inside(const TableReader& t, const std::string& key, const Vec3& p, const DomainSection& domain) {
    for (int k = 0; k < 3; ++k) {
        if (p[k] < domain.min[k] || p[k] > domain.max[k]) {
            t.fail(key, fmt::format("{} is outside the domain (min {}, max {}) in {}", format_vec3(p),
                                    format_vec3(domain.min), format_vec3(domain.max), axis_names[k]));
        }
    }
}

/// What a case file describes: a run of its own, a lab test (the specimen box comes from [lab]), or a
/// calibration (only [run] and [calibration]).
enum class CaseKind { plain, lab, calibration };

RunSection read_run(const TableReader& t, const std::string& stem, CaseKind kind) {
    t.refuse_unknown({"name", "steps", "seed", "threads"});
    RunSection run;
    const bool named = t.has("name");
    run.name = t.string("name", stem);
    // The name becomes a folder below runs/: no separators, no "..", nothing a shell would mangle.
    if (!is_bare_name(run.name, true) || run.name == "." || run.name == "..") {
        t.fail("name", named ? "value " + toml_string(run.name) +
                                   " is not allowed: a run name uses only A-Z a-z 0-9 _ . - (and is not . or ..)"
                             : "the default run name, the case file's stem " + toml_string(run.name) +
                                   ", has characters other than A-Z a-z 0-9 _ . -: set run.name");
    }
    if (kind == CaseKind::calibration) {
        if (t.has("steps")) {
            t.fail("steps", "not applicable in a calibration case: each lab test runs until its own stop criterion");
        }
    } else if (kind == CaseKind::lab) {
        // 0: until the lab test's stop criterion; > 0: at most that many steps.
        run.steps = t.integer("steps", IntRange{0}, 0);
    } else {
        run.steps = t.integer("steps", IntRange{0});
    }
    run.seed = static_cast<uint64_t>(t.integer("seed", IntRange{0}, 1));
    run.threads = static_cast<int>(t.integer("threads", IntRange{0, INT_MAX}, 0));
    return run;
}

DomainSection read_domain(const TableReader& t) {
    t.refuse_unknown({"min", "max"});
    DomainSection d;
    d.min = t.vec3("min");
    d.max = t.vec3("max");
    require_increasing(t, "max", d.min, d.max);
    return d;
}

std::vector<Material> read_materials(const Source& source, const TableReader& root) {
    const TableReader t = root.table("materials");
    if (t.value().as_table().empty()) {
        t.fail("", "at least one material is required: add a table [materials.NAME] with density = ...");
    }
    std::vector<Material> materials;
    for (const auto& [name, v] : t.value().as_table()) {
        if (!is_bare_name(name)) t.fail(name, "a material name uses only A-Z a-z 0-9 _ -");
        if (!v.is_table()) {
            t.fail(name,
                   "expected a table [materials." + name + "] with the material's keys, found " + describe_value(v));
        }
        const TableReader m = as_table(source, v, t.key_path(name));
        m.refuse_unknown({"density"});
        materials.push_back(Material{name, m.real("density", positive("kg/m3"))});
    }
    return materials;
}

const Material& find_material(const std::vector<Material>& materials, const std::string& name) {
    for (const Material& m : materials) {
        if (m.name == name) return m;
    }
    throw std::logic_error("material checked on load");
}

/// In a lab or slope case the loader makes the box the balls are packed in from [lab] or [slope]: the
/// particles' region and the domain.
struct LabBox {
    const TableReader& table;  ///< [lab] or [slope], where errors about the box are reported
    const LabSection* lab;     ///< the lab test whose width/height make the box; nullptr for a slope
    Vec3 region_min, region_max;
    const char* set_by;        ///< why the region keys may not be given
    const char* kind;          ///< "a lab case", "a slope case"
};

const char* const set_by_lab = "set by the lab test: the specimen box is made from [lab] width/height";
const char* const set_by_slope =
    "set by the slope: the block is made from [slope] height, face_angle, crest_length, toe_apron, base_thickness "
    "and thickness";

ParticlesSection read_particles(const TableReader& t, const std::vector<Material>& materials,
                                const DomainSection& domain, const fs::path& case_dir, const LabBox* lab) {
    t.refuse_unknown({"source", "material", "file", "method", "count", "porosity", "radius_min", "radius_max",
                      "region_min", "region_max"});
    ParticlesSection p;
    const std::string source = t.choice("source", {"csv", "generate"});
    p.material = t.string("material");
    std::vector<std::string> names;
    for (const Material& m : materials) names.push_back(m.name);
    if (std::find(names.begin(), names.end(), p.material) == names.end()) {
        t.fail("material", "value " + toml_string(p.material) + " names no material" + did_you_mean(p.material, names) +
                               "; materials defined: " + join(names));
    }
    if (lab != nullptr) {
        if (source != "generate") {
            t.fail("source", "value " + toml_string(source) + " is not allowed in " + lab->kind +
                                 ": the balls are generated (source = \"generate\", method = \"radius_expansion\")");
        }
        for (const char* k : {"region_min", "region_max"}) {
            if (t.has(k)) t.fail(k, lab->set_by);
        }
    }

    if (source == "csv") {
        p.source = ParticleSource::csv;
        t.refuse_unused({"source", "material", "file"}, "with source = \"csv\"");
        p.file = t.string("file");
        if (p.file.empty()) t.fail("file", "the path is empty");
        p.file_resolved = fs::absolute(case_dir / p.file).lexically_normal().string();
        return p;
    }

    p.source = ParticleSource::generate;
    // A lab specimen is packed by radius expansion to a porosity: the only method there, and its default.
    const std::string method =
        t.choice("method", {"deposition", "radius_expansion"}, lab != nullptr ? "radius_expansion" : "deposition");
    p.method = method == "deposition" ? PackingMethod::deposition : PackingMethod::radius_expansion;
    if (lab != nullptr && p.method != PackingMethod::radius_expansion) {
        t.fail("method", "value " + toml_string(method) + " is not allowed in " + lab->kind +
                             ": the balls are packed with method = \"radius_expansion\"");
    }
    std::vector<std::string> used = {"source", "material", "method", "radius_min", "radius_max"};
    if (lab == nullptr) {
        used.push_back("region_min");
        used.push_back("region_max");
    }
    used.push_back(p.method == PackingMethod::deposition ? "count" : "porosity");
    t.refuse_unused(used, "with source = \"generate\" and method = " + toml_string(method));

    p.radius_min = t.real("radius_min", positive("m"));
    p.radius_max = t.real("radius_max", at_least(p.radius_min, "m", "must be >= radius_min"));
    if (lab != nullptr) {
        p.region_min = lab->region_min;
        p.region_max = lab->region_max;
        // The specimen must hold more than one ball across: report it at the [lab] key that sets the size.
        for (const char* k : {"width", "height"}) {
            if (lab->lab == nullptr) break;  // a slope checks its own sizes against the radii (read_slope)
            const double size = std::string(k) == "width" ? lab->lab->width : lab->lab->height;
            if (!(size > 2 * p.radius_max)) {
                lab->table.fail(k, fmt::format("value {} is out of range: allowed > {} m (the specimen must be wider "
                                               "than 2 * particles.radius_max)",
                                               format_number(size), format_number(2 * p.radius_max)));
            }
        }
    } else {
        p.region_min = t.vec3("region_min");
        p.region_max = t.vec3("region_max");
    }
    require_inside(t, "region_min", p.region_min, domain);
    require_inside(t, "region_max", p.region_max, domain);
    // A slope's block is checked against the balls by its own keys (check_slope), where the user wrote them.
    for (int k = 0; k < 3 && !(lab != nullptr && lab->lab == nullptr); ++k) {
        const double extent = p.region_max[k] - p.region_min[k];
        if (!(extent > 2 * p.radius_max)) {
            t.fail("region_max", fmt::format("the region must be wider than 2*radius_max = {} m in every component, "
                                             "but in {} it spans {} m (region_min {}, region_max {})",
                                             format_number(2 * p.radius_max), axis_names[k], format_number(extent),
                                             format_vec3(p.region_min), format_vec3(p.region_max)));
        }
    }
    if (p.method == PackingMethod::deposition) {
        p.count = t.integer("count", IntRange{1});
    } else {
        p.porosity = t.real("porosity", Range{0.2, 0.95, false, false, "", ""}, 0.4);
    }
    // The number of balls the packing will make: the region's solid volume over a ball's mean volume, with
    // the radius uniform in [radius_min, radius_max] (so E[r^3] = (b^4 - a^4) / (4 (b - a))).
    const double a = p.radius_min, b = p.radius_max;
    const double mean_r3 = b > a ? (b * b * b * b - a * a * a * a) / (4 * (b - a)) : a * a * a;
    const Vec3 extent = p.region_max - p.region_min;
    const double count = p.method == PackingMethod::deposition
                             ? static_cast<double>(p.count)
                             : (1 - p.porosity) * extent.x * extent.y * extent.z /
                                   (4.0 / 3.0 * std::numbers::pi * mean_r3);
    require_memory(t, p.method == PackingMethod::deposition ? "count" : "radius_min", count, bytes_per_ball, "balls");
    return p;
}

ContactSection read_contact(const TableReader& t) {
    const std::vector<std::string> known = {
        "model",          "kn", "ks", "emod", "kratio", "friction", "damping_mode", "damping_normal", "damping_shear",
        "dashpot_tension", "rolling_friction"};
    t.refuse_unknown(known);
    ContactSection c;
    c.model = t.choice("model", {"linear"}, "linear");

    // Stiffness: exactly one of the pairs (kn, ks) and (emod, kratio), both keys of it.
    const bool direct = t.has("kn") || t.has("ks");
    const bool deform = t.has("emod") || t.has("kratio");
    if (direct && deform) {
        const std::string d = t.has("kn") ? "kn" : "ks";
        const std::string e = t.has("emod") ? "emod" : "kratio";
        t.fail(e, "give either kn and ks (direct stiffness) or emod and kratio (deformability), not both: found " + d +
                      " and " + e);
    }
    if (!direct && !deform) {
        t.fail("kn", "required key is missing: give the stiffness as kn and ks [N/m], or as emod [Pa] and kratio");
    }
    if (direct) {
        c.stiffness = StiffnessMode::direct;
        for (const char* k : {"kn", "ks"}) {
            if (!t.has(k)) t.fail(k, "required key is missing: direct stiffness needs both kn and ks");
        }
        c.kn = t.real("kn", positive("N/m"));
        c.ks = t.real("ks", positive("N/m"));
    } else {
        c.stiffness = StiffnessMode::deformability;
        for (const char* k : {"emod", "kratio"}) {
            if (!t.has(k)) t.fail(k, "required key is missing: deformability needs both emod and kratio");
        }
        c.emod = t.real("emod", positive("Pa"));
        c.kratio = t.real("kratio", positive("", "kn/ks"));
    }

    c.friction = t.real("friction", non_negative(""), 0.0);
    const std::string mode = t.choice("damping_mode", {"none", "critical", "gamma"}, "none");
    if (mode == "none") {
        c.damping_mode = DampingMode::none;
        std::vector<std::string> used = known;
        std::erase(used, "damping_normal");
        std::erase(used, "damping_shear");
        t.refuse_unused(used, "with damping_mode = \"none\"");
    } else if (mode == "critical") {
        c.damping_mode = DampingMode::critical;
        const Range ratio{0.0, 1.0, false, true, "", "ratio of critical damping"};
        c.damping_normal = t.real("damping_normal", ratio, 0.0);
        c.damping_shear = t.real("damping_shear", ratio, 0.0);
    } else {
        c.damping_mode = DampingMode::gamma;
        c.damping_normal = t.real("damping_normal", non_negative("1/s"), 0.0);
        c.damping_shear = t.real("damping_shear", non_negative("1/s"), 0.0);
    }
    c.dashpot_tension = t.boolean("dashpot_tension", true);
    // PFC rrlinear rr_fric: the rolling moment is capped at mu_r R_eff F_n. Published DEM values for
    // sands and glass beads are 0.01-0.3 (Ai et al. 2011); 1 is far beyond any grain.
    c.rolling_friction =
        t.real("rolling_friction", Range{0.0, 1.0, false, false, "", "0 = no rolling resistance"}, 0.0);
    return c;
}

/// The unit vector along v. A vector already of unit length (within rounding) is kept as it is, so that
/// loading a resolved case again gives the same bits.
Vec3 unit_normal(const TableReader& t, const std::string& key, Vec3 v) {
    const double biggest = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    if (!(biggest > 0)) t.fail(key, "the normal " + format_vec3(v) + " has zero length");
    if (std::abs(norm(v) - 1.0) <= 4 * std::numeric_limits<double>::epsilon()) return v;
    const Vec3 scaled{v.x / biggest, v.y / biggest, v.z / biggest};  // no overflow or underflow in norm()
    return normalized(scaled);
}

std::vector<WallSpec> read_walls(const Source& source, const TableReader& root) {
    const TomlValue* list = root.find("walls");
    if (list == nullptr) return {};
    if (!list->is_array()) root.fail("walls", "expected an array of tables [[walls]], found " + describe_value(*list));
    std::vector<WallSpec> walls;
    std::map<std::string, std::size_t> index_of_name;
    for (std::size_t i = 0; i < list->as_array().size(); ++i) {
        const TableReader t = as_table(source, list->as_array()[i], fmt::format("walls[{}]", i));
        t.refuse_unknown({"name", "type", "point", "normal", "min", "max", "velocity", "friction", "rolling_friction",
                          "servo_stress", "servo_area", "servo_gain", "servo_max_speed"});
        WallSpec w;
        w.name = t.string("name");
        if (w.name.empty()) t.fail("name", "the name is empty");
        const auto [it, fresh] = index_of_name.emplace(w.name, i);
        if (!fresh) {
            t.fail("name", fmt::format("value {} is used by walls[{}] too: wall names must be unique",
                                       toml_string(w.name), it->second));
        }
        const std::string type = t.choice("type", {"plane", "box"});
        if (type == "plane") {
            w.type = WallType::plane;
            t.refuse_unused({"name", "type", "point", "normal", "velocity", "friction", "rolling_friction",
                             "servo_stress", "servo_area", "servo_gain", "servo_max_speed"},
                            "with type = \"plane\"");
            w.point = t.vec3("point");
            w.normal = unit_normal(t, "normal", t.vec3("normal"));
            if (t.has("servo_stress") || t.has("servo_area")) {
                // A servo wall (dem/walls.h): the velocity is its own, along its normal.
                if (t.has("velocity"))
                    t.fail("velocity", "not applicable to a servo wall: its velocity follows servo_stress");
                w.servo_stress = t.real("servo_stress", non_negative("Pa", "compression positive"));
                w.servo_area = t.real("servo_area", positive("m2", "the area the stress acts on"));
                w.servo_gain = t.real("servo_gain", Range{0.0, 1.0, true, false, "", "of the force error per step"}, 0.5);
                w.servo_max_speed = t.real("servo_max_speed", non_negative("m/s", "0 = no limit"), 0.0);
            } else {
                for (const char* k : {"servo_gain", "servo_max_speed"})
                    if (t.has(k)) t.fail(k, "applies only to a servo wall (with servo_stress and servo_area)");
            }
        } else {
            w.type = WallType::box;
            t.refuse_unused({"name", "type", "min", "max", "velocity", "friction", "rolling_friction"},
                            "with type = \"box\"");
            w.min = t.vec3("min");
            w.max = t.vec3("max");
            require_increasing(t, "max", w.min, w.max);
        }
        w.velocity = t.vec3("velocity", Vec3{});
        w.friction = t.real("friction", non_negative("", "0 makes the wall smooth"), -1.0);
        w.rolling_friction =
            t.real("rolling_friction", Range{0.0, 1.0, false, false, "", "0 = no rolling resistance"}, -1.0);
        walls.push_back(w);
    }
    return walls;
}

/// [[fixed]] boxes: the balls whose centres lie in one at step 0 (after any packing) do not move.
std::vector<FixedRegion> read_fixed(const Source& source, const TableReader& root, const DomainSection& domain) {
    const TomlValue* list = root.find("fixed");
    if (list == nullptr) return {};
    if (!list->is_array()) root.fail("fixed", "expected an array of tables [[fixed]], found " + describe_value(*list));
    std::vector<FixedRegion> regions;
    for (std::size_t i = 0; i < list->as_array().size(); ++i) {
        const TableReader t = as_table(source, list->as_array()[i], fmt::format("fixed[{}]", i));
        t.refuse_unknown({"min", "max"});
        FixedRegion r;
        r.min = t.vec3("min");
        r.max = t.vec3("max");
        require_increasing(t, "max", r.min, r.max);
        if (r.max.x < domain.min.x || r.max.y < domain.min.y || r.max.z < domain.min.z || r.min.x > domain.max.x ||
            r.min.y > domain.max.y || r.min.z > domain.max.z) {
            t.fail("min", "the box " + format_vec3(r.min) + " to " + format_vec3(r.max) +
                              " does not meet the domain (min " + format_vec3(domain.min) + ", max " +
                              format_vec3(domain.max) + "): it would fix no ball");
        }
        regions.push_back(r);
    }
    return regions;
}

/// [repose]: fit the angle of repose to the free surface of the heap at the end of the run
/// (scenario/heap.h).
ReposeSection read_repose(const TableReader& t) {
    t.refuse_unknown({"bin_width", "fit_low", "fit_high", "sectors"});
    ReposeSection r;
    r.enabled = true;
    r.bin_width = t.real("bin_width", Range{0.0, 1e30, false, true, "m", "0 = twice the mean ball diameter"}, 0.0);
    r.fit_low = t.real("fit_low", Range{0.0, 1.0, false, true, "", "fraction of the heap height"}, 0.2);
    r.fit_high = t.real("fit_high", Range{r.fit_low, 1.0, true, false, "", "fraction of the heap height, > fit_low"}, 0.8);
    r.sectors = static_cast<int>(t.integer("sectors", IntRange{1, 64}, 8));
    return r;
}

DemSection read_dem(const TableReader& t) {
    t.refuse_unknown({"timestep", "safety_factor", "local_damping", "gravity", "skin", "max_overlap"});
    DemSection d;
    if (const TomlValue* v = t.find("timestep")) {
        if (v->is_string()) {
            if (v->as_string().str != "auto") {
                t.fail("timestep",
                       "value " + toml_string(v->as_string().str) + " is not allowed: give \"auto\" or a float > 0 s");
            }
        } else if (!v->is_integer() && !v->is_floating()) {
            t.fail("timestep", "expected \"auto\" or a float > 0 s, found " + describe_value(*v));
        } else {
            d.timestep_auto = false;
            d.timestep = t.real("timestep", positive("s"));  // the stability limit is checked with the particles
        }
    }
    d.safety_factor = t.real("safety_factor", Range{0.0, 1.0, true, false, "", ""}, 0.8);
    d.local_damping = t.real("local_damping", Range{0.0, 1.0, false, true, "", ""}, 0.0);
    d.gravity = t.vec3("gravity", Vec3{0, 0, -9.81});
    d.skin = t.real("skin", non_negative("m", "0 = 0.1 * mean radius"), 0.0);
    d.max_overlap = t.real("max_overlap", Range{0.0, 1.0, true, false, "", "fraction of the smaller radius"}, 0.5);
    return d;
}

OutputSection read_output(const TableReader& t) {
    t.refuse_unknown({"series_every", "snapshot_every", "checkpoint_every", "progress_seconds", "plots"});
    OutputSection o;
    o.series_every = t.integer("series_every", IntRange{1}, 100);
    o.snapshot_every = t.integer("snapshot_every", IntRange{0}, 0);
    o.checkpoint_every = t.integer("checkpoint_every", IntRange{0}, 0);
    o.progress_seconds = t.real("progress_seconds", positive("s"), 10.0);
    o.plots = t.boolean("plots", true);
    return o;
}

/// An angle: degrees in the case file, radians in the structs. The range is given in degrees and checked on
/// the radians, so that every degree value that maps to the same radians is judged alike (the resolved case
/// may write another such value).
double angle(const TableReader& t, const std::string& key, const Range& degrees,
             std::optional<double> fallback_radians = std::nullopt) {
    if (!t.has(key) && fallback_radians) return *fallback_radians;
    const double d = t.real(key, Range{});
    const double r = radians_from_degrees(d);
    const Range in_radians{
        radians_from_degrees(degrees.lo), radians_from_degrees(degrees.hi), degrees.lo_open, degrees.hi_open, "", ""};
    if (!in_radians.contains(r)) {
        t.fail(key, "value " + format_number(d) + " is out of range: allowed " + degrees.describe());
    }
    return r;
}

Range degrees_range(double lo, double hi, bool hi_open) { return Range{lo, hi, false, hi_open, "degrees", ""}; }

BondsSection read_bonds(const TableReader& t) {
    t.refuse_unknown({"gap_ratio", "radius_multiplier", "emod", "kratio", "tensile_strength", "tensile_strength_sd",
                      "cohesion", "cohesion_sd", "friction_angle", "moment_contribution"});
    BondsSection b;
    b.enabled = true;
    b.gap_ratio = t.real("gap_ratio", Range{0.0, 1.0, false, false, "", "of min(R1, R2)"}, 0.1);
    b.radius_multiplier = t.real("radius_multiplier", Range{0.0, 2.0, true, false, "", ""}, 1.0);
    b.emod = t.real("emod", positive("Pa"));
    b.kratio = t.real("kratio", positive("", "kn/ks of the bond"), 1.0);
    b.tensile_strength = t.real("tensile_strength", positive("Pa"));
    b.tensile_strength_sd = t.real("tensile_strength_sd", non_negative("Pa"), 0.0);
    b.cohesion = t.real("cohesion", positive("Pa"));
    b.cohesion_sd = t.real("cohesion_sd", non_negative("Pa"), 0.0);
    b.friction_angle = angle(t, "friction_angle", degrees_range(0, 90, true), 0.0);
    b.moment_contribution = t.real("moment_contribution", Range{0.0, 1.0, false, false, "", ""}, 1.0);
    return b;
}

std::vector<JointSetSpec> read_joints(const Source& source, const TableReader& root) {
    const TomlValue* list = root.find("joints");
    if (list == nullptr) return {};
    if (!list->is_array()) {
        root.fail("joints", "expected an array of tables [[joints]], found " + describe_value(*list));
    }
    std::vector<JointSetSpec> joints;
    std::map<std::string, std::size_t> index_of_name;
    for (std::size_t i = 0; i < list->as_array().size(); ++i) {
        const TableReader t = as_table(source, list->as_array()[i], fmt::format("joints[{}]", i));
        t.refuse_unknown({"name", "dip", "dip_direction", "spacing", "offset", "kn", "ks", "friction_angle",
                          "dilation_angle", "radius_multiplier", "bonded", "tensile_strength", "cohesion",
                          "bonded_friction_angle"});
        JointSetSpec j;
        j.name = t.string("name");
        if (j.name.empty()) t.fail("name", "the name is empty");
        const auto [it, fresh] = index_of_name.emplace(j.name, i);
        if (!fresh) {
            t.fail("name", fmt::format("value {} is used by joints[{}] too: joint set names must be unique",
                                       toml_string(j.name), it->second));
        }
        j.dip = angle(t, "dip", degrees_range(0, 180, false));
        j.dip_direction = angle(t, "dip_direction", degrees_range(0, 360, true), 0.0);
        j.spacing = t.real("spacing", non_negative("m", "0 = a single plane"), 0.0);
        j.offset = t.real("offset", Range{.unit = "m", .note = ""}, 0.0);
        j.kn = t.real("kn", positive("Pa/m"));
        j.ks = t.real("ks", positive("Pa/m"));
        j.friction_angle = angle(t, "friction_angle", degrees_range(0, 90, true));
        j.dilation_angle = angle(t, "dilation_angle", degrees_range(0, 90, true), 0.0);
        j.radius_multiplier = t.real("radius_multiplier", Range{0.0, 2.0, true, false, "", ""}, 1.0);
        j.bonded = t.boolean("bonded", false);
        if (j.bonded) {
            j.tensile_strength = t.real("tensile_strength", non_negative("Pa"), 0.0);
            j.cohesion = t.real("cohesion", non_negative("Pa"), 0.0);
            j.bonded_friction_angle = angle(t, "bonded_friction_angle", degrees_range(0, 90, true), j.friction_angle);
        } else {
            for (const char* k : {"tensile_strength", "cohesion", "bonded_friction_angle"}) {
                if (t.has(k)) t.fail(k, "applies only when bonded = true (this joint set is unbonded)");
            }
            j.bonded_friction_angle = j.friction_angle;
        }
        joints.push_back(j);
    }
    return joints;
}

/// [lab] of a direct shear test (scenario/direct_shear.h): a prism width x width x height with one joint
/// through its mid-height, its end layers held as grips, sheared along x under each normal stress in turn.
void read_direct_shear(const TableReader& t, LabSection& l) {
    for (const char* k : {"shape", "stop_fraction", "max_strain"}) {
        if (t.has(k))
            t.fail(k, "not applicable to test = \"direct_shear\": the specimen is a prism, each test runs for "
                      "shear_travel");
    }
    l.width = t.real("width", positive("m", "prism side along the shear (x), and across it unless depth is given"));
    l.height = t.real("height", positive("m", "specimen height, the joint at its middle"));
    l.depth = t.real("depth", Range{0.0, l.width, true, false, "m", "the prism's size across the shear (y)"}, l.width);
    // Each grip at most a third of the height, so that each half keeps free rock between its grip and the joint.
    l.grip_length = t.real("grip_length", Range{0.0, l.height / 3, true, false, "m", "each end layer held"},
                           0.2 * l.height);
    l.platen_velocity = t.real("platen_velocity", Range{0.0, 10.0, true, false, "m/s", "the upper grip's shear speed"});
    l.normal_stresses = t.reals("normal_stresses", Range{0.0, 1e9, true, false, "Pa", "one test each"}, 20);
    for (std::size_t k = 0; k < l.normal_stresses.size(); ++k)
        for (std::size_t m = 0; m < k; ++m)
            if (l.normal_stresses[k] == l.normal_stresses[m])
                t.fail("normal_stresses", fmt::format("repeats the value {}: each test needs its own normal stress (the "
                                                      "Mohr-Coulomb fit needs distinct ones)",
                                                      format_number(l.normal_stresses[k])));
    if (l.normal_stresses.size() < 2) {
        t.fail("normal_stresses", fmt::format("has {} value(s): a Mohr-Coulomb fit needs at least 2 (3 or more: "
                                              "the issue's and ISRM's)", l.normal_stresses.size()));
    }
    // At most a tenth of the width: the stresses are on the nominal area, which the travel shrinks by u / width.
    l.shear_travel = t.real("shear_travel", Range{0.0, 0.1 * l.width, true, false, "m", "at most a tenth of the width"});
}

LabSection read_lab(const TableReader& t) {
    t.refuse_unknown({"test", "shape", "width", "height", "grip_length", "platen_velocity", "stop_fraction",
                      "max_strain", "normal_stresses", "shear_travel", "depth", "platen_friction"});
    LabSection l;
    const std::string test = t.choice("test", {"ucs", "brazilian", "tension", "direct_shear"});
    l.test = test == "ucs"         ? LabTest::ucs
             : test == "brazilian" ? LabTest::brazilian
             : test == "tension"   ? LabTest::tension
                                   : LabTest::direct_shear;
    const bool prism_like = l.test != LabTest::brazilian;  // axis z, width x width x height
    if (l.test == LabTest::direct_shear || l.test == LabTest::tension) {
        if (t.has("platen_friction"))
            t.fail("platen_friction", "applies only to test = \"ucs\" or \"brazilian\": this test loads by grips, "
                                      "its platens never touch the specimen");
    }
    if (l.test == LabTest::direct_shear) {
        read_direct_shear(t, l);
        return l;
    }
    for (const char* k : {"normal_stresses", "shear_travel"}) {
        if (t.has(k)) t.fail(k, "applies only to test = \"direct_shear\"");
    }
    if (prism_like) {
        l.shape = t.choice("shape", {"prism", "cylinder"}, "prism") == "prism" ? SpecimenShape::prism
                                                                               : SpecimenShape::cylinder;
    } else if (t.has("shape")) {
        t.fail("shape",
               "applies only to test = \"ucs\" or \"tension\": the Brazilian specimen is a disc (diameter width, "
               "thickness height)");
    }
    l.width = t.real("width", positive("m", prism_like ? "prism side or cylinder diameter" : "disc diameter"));
    l.height = t.real("height", positive("m", prism_like ? "specimen height" : "disc thickness"));
    // A prism's size across x (y): the width by default (a square section). A slab as thin as the slope's block (its
    // wall gap, 2-3 balls) is packed as that block is, between walls, so that it measures the rock the slope is made
    // of (docs/VALIDATION.md "The slope's rock in the lab").
    if (l.is_prism()) {
        l.depth = t.real("depth", Range{0.0, l.width, true, false, "m", "the prism's size in y, at most its width"},
                         l.width);
    } else if (t.has("depth")) {
        t.fail("depth", "applies only to a prism (test = \"ucs\", \"tension\" or \"direct_shear\", shape = "
                        "\"prism\"): a cylinder and a disc are round");
    } else {
        l.depth = l.width;
    }
    if (l.test == LabTest::tension) {
        // Each grip at most a third of the height, so that the free length between them is at least a third.
        l.grip_length = t.real("grip_length", Range{0.0, l.height / 3, true, false, "m", "each end layer held"},
                               0.1 * l.height);
    } else if (t.has("grip_length")) {
        t.fail("grip_length", "applies only to test = \"tension\": the other tests load by platens");
    }
    l.platen_velocity = t.real("platen_velocity", Range{0.0, 10.0, true, false, "m/s", ""});
    if (l.test != LabTest::tension)
        l.platen_friction = t.real("platen_friction", Range{0.0, 10.0, false, false, "", "Coulomb coefficient"}, 0.2);
    l.stop_fraction = t.real("stop_fraction", Range{0.0, 1.0, true, true, "", "fraction of the peak stress"}, 0.7);
    l.max_strain = t.real("max_strain", Range{0.0, 0.5, true, false, "", ""}, 0.05);
    return l;
}

/// [slope]: the geometry of the dry centrifuge slope (seed 3.1, Table 2, Figure 4) and its set-up.
SlopeSection read_slope(const TableReader& t) {
    t.refuse_unknown({"height", "face_angle", "crest_length", "toe_apron", "base_thickness", "base",
                      "fixed_thickness", "thickness", "bulk_density", "joints_through_toe", "gauge_radius",
                      "equilibrium_ratio", "equilibrium_cycles", "flow_steady_tolerance", "flow_max_time"});
    SlopeSection s;
    s.enabled = true;
    s.height = t.real("height", positive("m", "crest above toe"), 0.33);
    s.face_angle = angle(t, "face_angle", Range{10, 90, false, true, "degrees", ""}, radians_from_degrees(61));
    s.crest_length = t.real("crest_length", positive("m", "crest behind the crest edge"));
    s.toe_apron = t.real("toe_apron", non_negative("m", "base in front of the toe"), 0.1);
    s.base_thickness = t.real("base_thickness", non_negative("m", "rock below the toe's level"), 0.05);
    s.base = t.choice("base", {"bonded", "rigid"}, "bonded") == "bonded" ? SlopeBase::bonded : SlopeBase::rigid;
    if (s.base == SlopeBase::rigid && !(s.base_thickness > 0)) {
        t.fail("base", "value \"rigid\" needs a base: base_thickness > 0 (its balls are all fixed)");
    }
    s.fixed_thickness = t.real("fixed_thickness", non_negative("m", "0 = 2 * particles.radius_max"), 0.0);
    if (s.base == SlopeBase::rigid && t.has("fixed_thickness")) {
        t.fail("fixed_thickness", "applies only to base = \"bonded\": a rigid base is fixed whole");
    }
    s.thickness = t.real("thickness", positive("m", "gap between the side walls"));
    s.bulk_density = t.real("bulk_density", non_negative("kg/m3", "0 = the material's ball density as given"), 0.0);
    s.joints_through_toe = t.boolean("joints_through_toe", true);
    s.gauge_radius = t.real("gauge_radius", non_negative("m", "0 = 2 * particles.radius_max"), 0.0);
    s.equilibrium_ratio = t.real("equilibrium_ratio", Range{0.0, 1.0, true, false, "", ""}, 1e-4);
    s.equilibrium_cycles = t.integer("equilibrium_cycles", IntRange{100}, 200000);
    s.flow_steady_tolerance =
        t.real("flow_steady_tolerance", positive("1/s", "relative velocity change per second"), 1e-2);
    s.flow_max_time = t.real("flow_max_time", non_negative("s", "fluid time around the frozen slope"), 10.0);
    return s;
}

/// The slope's sizes against the balls' (after [particles] is read): what cannot be built is refused.
void check_slope(const TableReader& t, const SlopeSection& s, const ParticlesSection& p,
                 const std::vector<JointSetSpec>& joints) {
    const double d = 2 * p.radius_max;
    auto at_least_ball = [&](const char* key, double value, double lo, const std::string& why) {
        if (!(value >= lo)) {
            t.fail(key, fmt::format("value {} is out of range: allowed >= {} m ({})", format_number(value),
                                    format_number(lo), why));
        }
    };
    at_least_ball("thickness", s.thickness, d, "one ball diameter 2 * particles.radius_max: the side walls' gap");
    double column = d;
    for (const JointSetSpec& j : joints) column = std::max(column, j.spacing);
    at_least_ball("crest_length", s.crest_length, column,
                  "a column: the largest joint spacing, at least one ball diameter");
    at_least_ball("height", s.height, 2 * d, "two ball diameters");
    if (s.base == SlopeBase::bonded && s.base_thickness > 0 && s.fixed_thickness > s.base_thickness) {
        t.fail("fixed_thickness", fmt::format("value {} is out of range: allowed <= base_thickness = {} m (the fixed "
                                              "layer is the bottom of the base)",
                                              format_number(s.fixed_thickness), format_number(s.base_thickness)));
    }
}

/// A warning at `key` of `t`: the refusal's words and place (file:line: key), kept in `warnings` instead of
/// thrown.
void warn_at(const TableReader& t, const char* key, const std::string& message, std::vector<std::string>& warnings) {
    try {
        t.fail(key, "warning: " + message);
    } catch (const InputError& e) {
        warnings.push_back(e.what());
    }
}

/// Warnings about a slope that can be built but may not do what its name says: a joint set that cannot
/// topple by interlayer slip (Goodman & Bray 1976: slip between the columns needs
/// (90 - dip) + phi_j <= face angle, i.e. dip >= 90 - face angle + phi_j), and a set that is not anti-dip.
void warn_slope(const Source& source, const TomlValue& tree, const SlopeSection& s,
                const std::vector<JointSetSpec>& joints, std::vector<std::string>& warnings) {
    const TomlValue* list = TableReader(source, tree, "", true).find("joints");
    for (std::size_t i = 0; i < joints.size(); ++i) {
        const JointSetSpec& j = joints[i];
        const TableReader t = as_table(source, list->as_array()[i], fmt::format("joints[{}]", i));
        auto warn = [&](const char* key, const std::string& message) { warn_at(t, key, message, warnings); };
        const double deg = 180 / std::numbers::pi;
        if (std::fabs(j.dip_direction * deg - 270) > 1e-9) {
            warn("dip_direction", fmt::format("value {} is not 270: the slope's face looks toward +x (dip direction "
                                              "90), so only a set dipping toward -x (270) is anti-dip",
                                              format_number(j.dip_direction * deg)));
            continue;
        }
        const double need = 90 - s.face_angle * deg + j.friction_angle * deg;
        if (j.dip * deg < need) {
            warn("dip", fmt::format("value {} cannot topple by interlayer slip on this slope (Goodman & Bray: dip >= "
                                    "90 - face_angle + friction_angle = {} degrees)",
                                    format_number(j.dip * deg), format_number(need)));
        }
    }
}

/// A warning where a fluid cell is narrower than a ball across a direction with more than one cell: the
/// closures (drag, the pressure gradient on a ball) are volume averages over cells holding several balls
/// (PHYSICS.md 8: cells of about 3-5 diameters for the slope's coarse grid). The void fraction itself stays
/// exact (sphere-cell overlap), but a cell smaller than a ball averages over less than one ball.
void warn_fluid_cells(const TableReader& fluid, Case& c) {
    double radius_max = c.particles.radius_max;
    for (const ParticleInit& b : c.particles.initial) radius_max = std::max(radius_max, b.radius);
    if (!(radius_max > 0)) return;
    const char* axis = "xyz";
    for (int d = 0; d < 3; ++d) {
        if (c.fluid.cells[d] < 2) continue;
        const double edge = (c.fluid.max[d] - c.fluid.min[d]) / static_cast<double>(c.fluid.cells[d]);
        if (edge >= 2 * radius_max) continue;
        warn_at(fluid, "cells",
                fmt::format("the cells are {:.4g} m across {}, less than one ball diameter ({:.4g} m): the drag and "
                            "buoyancy closures average over cells holding several balls (PHYSICS.md 8: 3-5 diameters)",
                            edge, axis[d], 2 * radius_max),
                c.warnings);
    }
}

/// [gravity_increase]: the centrifuge-style loading (seed 3.1.3; DESIGN.md "The gravity-increase protocol").
GravityIncreaseSection read_gravity_increase(const TableReader& t) {
    t.refuse_unknown({"g0", "g_start", "g_step", "g_max", "stage_cycles", "cycle_cap", "early_stop",
                      "early_stop_cycles", "early_stop_crest_fraction"});
    GravityIncreaseSection g;
    g.g0 = t.real("g0", positive("m/s2", "one g"), 9.81);
    g.g_start = t.real("g_start", positive("g"), 1.0);
    g.g_step = t.real("g_step", positive("g"), 1.0);
    g.g_max = t.real("g_max", at_least(g.g_start, "g", "must be >= g_start"), 1000.0);
    g.stage_cycles = t.integer("stage_cycles", IntRange{1}, 5000);
    g.cycle_cap = t.integer("cycle_cap", IntRange{g.stage_cycles}, 2000000);
    // The early stop's settings are read (and range-checked) even when it is off, so that a case that sets
    // them can be run with the paper's rule alone by --set gravity_increase.early_stop=false.
    g.early_stop = t.boolean("early_stop", false);
    g.early_stop_cycles = t.integer("early_stop_cycles", IntRange{g.stage_cycles}, 100000);
    g.early_stop_crest_fraction =
        t.real("early_stop_crest_fraction", Range{0.0, 1.0, true, false, "", "of the slope height"}, 0.05);
    return g;
}

/// Two heights [z_low, z_high] inside the fluid box [z_min, z_max], z_high > z_low (pressure planes).
std::pair<double, double> read_z_planes(const TableReader& t, const std::string& key, double z_min, double z_max) {
    const std::vector<double> planes = t.reals(key, Range{z_min, z_max, false, false, "m", "inside the fluid box in z"}, 2);
    if (planes.size() != 2 || !(planes[1] > planes[0])) {
        t.fail(key, "expected two heights [z_low, z_high] with z_high > z_low");
    }
    return {planes[0], planes[1]};
}

/// A fluid box with no face that lets water out (no pressure_outlet, no zero_gradient) is closed: the
/// incompressible mixture's continuity (PHYSICS.md 6.1, d(eps)/dt + div(eps u) = 0, and d(eps)/dt sums to
/// zero over a box whose balls stay inside) then has a solution only if the inlets' fluxes cancel at every
/// instant. Otherwise the pressure solve would quietly drop the imbalance (it makes a singular system's
/// right-hand side mean-free), so an unbalanced closed box is refused at its first inlet.
void check_closed_box_inflow(const TableReader& inlet, const FluidSection& f) {
    double net = 0, gross = 0;  // the inlets' flux into the box [m^3/s]
    double ramp = -1;
    bool ramps_differ = false;
    for (int k = 0; k < 6; ++k) {
        const FluidBoundarySpec& b = f.boundary[static_cast<std::size_t>(k)];
        if (b.type == FluidBoundaryType::pressure_outlet || b.type == FluidBoundaryType::zero_gradient) return;
        if (b.type != FluidBoundaryType::velocity_inlet || b.velocity == 0) continue;
        const int a = k / 2, a1 = (a + 1) % 3, a2 = (a + 2) % 3;
        const double flux = b.velocity * (f.max[a1] - f.min[a1]) * (f.max[a2] - f.min[a2]);
        net += flux, gross += std::abs(flux);
        if (ramp >= 0 && b.ramp_time != ramp) ramps_differ = true;
        ramp = b.ramp_time;
    }
    if (std::abs(net) > 1e-9 * gross) {
        inlet.fail("velocity",
                   fmt::format("the fluid box has no pressure_outlet or zero_gradient face, so its inlets' net "
                               "inflow must be zero; it is {:.4g} m3/s (into the box): make a face a "
                               "pressure_outlet or zero_gradient, or balance the inlets",
                               net));
    }
    if (ramps_differ) {
        inlet.fail("ramp_time", "the fluid box has no pressure_outlet or zero_gradient face, so its inlets must "
                                "ramp together (the same ramp_time) for their inflows to cancel while they rise");
    }
}

/// [fluid] and its [fluid.boundary.<face>] tables (issue 12; PHYSICS.md 6-9).
FluidSection read_fluid(const TableReader& t, const DomainSection& domain) {
    t.refuse_unknown({"density", "viscosity", "formulation", "drag", "advection", "min", "max", "cells", "coupling_interval",
                      "max_courant", "void_fraction_min", "pressure_planes", "pressure_tolerance",
                      "pressure_max_iterations", "pressure_preconditioner", "boundary"});
    FluidSection f;
    f.enabled = true;
    f.density = t.real("density", positive("kg/m3", "rho_f"), 1000.0);
    f.viscosity = t.real("viscosity", positive("Pa s", "mu; water 1e-3"), 1e-3);
    f.formulation = t.choice("formulation", {"A", "B"}, "A") == "A" ? FluidFormulation::model_a
                                                                     : FluidFormulation::model_b;
    const std::string drag = t.choice("drag", {"di_felice", "gidaspow", "koch_hill", "beetstra"}, "di_felice");
    f.drag = drag == "di_felice" ? DragLaw::di_felice
             : drag == "gidaspow" ? DragLaw::gidaspow
             : drag == "koch_hill" ? DragLaw::koch_hill
                                   : DragLaw::beetstra;
    const std::string advection = t.choice("advection", {"hybrid", "central", "upwind"}, "hybrid");
    f.advection = advection == "hybrid"    ? FluidAdvection::hybrid
                  : advection == "central" ? FluidAdvection::central
                                           : FluidAdvection::upwind;
    f.min = t.vec3("min", domain.min);
    f.max = t.vec3("max", domain.max);
    static const char* const axis[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
        if (!(f.max[k] > f.min[k])) {
            t.fail(t.has("max") ? "max" : "min",
                   fmt::format("component {}: max {} must be above min {}", axis[k], format_number(f.max[k]),
                               format_number(f.min[k])));
        }
    }
    f.cells = t.int3("cells", IntRange{1, 4096});
    require_memory(t, "cells", static_cast<double>(f.cells[0]) * f.cells[1] * f.cells[2], bytes_per_fluid_cell,
                   "cells");
    f.coupling_interval = t.integer("coupling_interval", IntRange{1, 1000000}, 100);
    f.max_courant = t.real("max_courant", Range{0.0, 1.0, true, false, "", "|u| dt / dx of a fluid step"}, 0.5);
    f.void_fraction_min = t.real("void_fraction_min", Range{0.0, 1.0, true, true, "", "floor on eps"}, 0.1);
    f.pressure_plane_low = f.min.z, f.pressure_plane_high = f.max.z;
    if (t.has("pressure_planes")) {
        std::tie(f.pressure_plane_low, f.pressure_plane_high) = read_z_planes(t, "pressure_planes", f.min.z, f.max.z);
    }
    f.pressure_tolerance = t.real("pressure_tolerance", Range{0.0, 1.0, true, true, "", "relative residual"}, 1e-8);
    f.pressure_max_iterations = t.integer("pressure_max_iterations", IntRange{1, 1000000}, 2000);
    f.pressure_jacobi =
        t.choice("pressure_preconditioner", {"incomplete_cholesky", "jacobi"}, "incomplete_cholesky") == "jacobi";
    const TomlValue empty(TomlValue::table_type{});
    const TableReader faces =
        t.optional_table("boundary").value_or(TableReader(t.source(), empty, t.key_path("boundary")));
    faces.refuse_unknown({"x_min", "x_max", "y_min", "y_max", "z_min", "z_max"});
    int first_inlet = -1;  // the face where a closed box's unbalanced inlets are reported
    for (int k = 0; k < 6; ++k) {
        const auto face = faces.optional_table(kFluidFaceNames[k]);
        if (!face) continue;
        FluidBoundarySpec& b = f.boundary[static_cast<std::size_t>(k)];
        const std::string type =
            face->choice("type", {"wall", "slip", "velocity_inlet", "pressure_outlet", "zero_gradient"});
        b.type = type == "wall"              ? FluidBoundaryType::wall
                 : type == "slip"            ? FluidBoundaryType::slip
                 : type == "velocity_inlet"  ? FluidBoundaryType::velocity_inlet
                 : type == "pressure_outlet" ? FluidBoundaryType::pressure_outlet
                                             : FluidBoundaryType::zero_gradient;
        if (b.type == FluidBoundaryType::velocity_inlet) {
            face->refuse_unknown({"type", "velocity", "ramp_time"});
            b.velocity = face->real("velocity", Range{-1e3, 1e3, false, false, "m/s", "superficial, into the box"});
            b.ramp_time = face->real("ramp_time", non_negative("s", "0 = at once"), 0.0);
            if (first_inlet < 0) first_inlet = k;
        } else if (b.type == FluidBoundaryType::pressure_outlet) {
            face->refuse_unknown({"type", "pressure"});
            b.pressure = face->real("pressure", Range{-1e9, 1e9, false, false, "Pa", "dynamic pressure"}, 0.0);
        } else {
            face->refuse_unknown({"type"});
        }
    }
    if (first_inlet >= 0) check_closed_box_inflow(*faces.optional_table(kFluidFaceNames[first_inlet]), f);
    return f;
}

/// A submerged slope's fluid box (seed 3.2, Table 5): the rock must lie in the water. In y the box holds the
/// side walls' gap (one cell of the gap's width by default, or wider, as the seed's 40 mm cell); in x and z
/// it holds the block from the back wall to the apron's end and from the floor to the crest.
void check_submerged_slope(const TableReader& t, const FluidSection& f, const SlopeSection& s) {
    const double length = s.crest_length + s.height / std::tan(s.face_angle) + s.toe_apron;
    const Vec3 lo{0, 0, 0}, hi{length, s.thickness, s.base_thickness + s.height};
    static const char* const axis[3] = {"x", "y", "z"};
    static const char* const what[3] = {"the block from the back wall (x = 0) to the apron's end",
                                        "the side walls' gap (y from 0 to slope.thickness)",
                                        "the block from the floor (z = 0) to the crest"};
    const double tol = 1e-12 * std::max(1.0, length);
    for (int k = 0; k < 3; ++k) {
        if (f.min[k] > lo[k] + tol) {
            t.fail("min", fmt::format("component {}: value {} is out of range: allowed <= {} m (the fluid box must hold {})",
                                      axis[k], format_number(f.min[k]), format_number(lo[k]), what[k]));
        }
        if (f.max[k] < hi[k] - tol) {
            t.fail("max", fmt::format("component {}: value {} is out of range: allowed >= {} m (the fluid box must hold {})",
                                      axis[k], format_number(f.max[k]), format_number(hi[k]), what[k]));
        }
    }
}

/// [ergun] (after [fluid]): the Ergun test's velocities and pressure planes.
ErgunSection read_ergun(const TableReader& t, const FluidSection& f) {
    t.refuse_unknown({"velocities", "planes", "steady_tolerance", "max_time"});
    ErgunSection e;
    e.enabled = true;
    e.velocities = t.reals("velocities", Range{0.0, 100.0, true, false, "m/s", "superficial, through the z_min inlet"});
    std::tie(e.plane_low, e.plane_high) = read_z_planes(t, "planes", f.min.z, f.max.z);
    e.steady_tolerance = t.real("steady_tolerance", positive("1/s", "relative velocity change per second"), 1e-3);
    e.max_time = t.real("max_time", positive("s", "fluid time per velocity"), 10.0);
    return e;
}

/// A case file that the calibration refers to: the path resolved against the case file's folder, and there.
std::string resolve_case_path(const TableReader& t, const std::string& key, const std::string& written,
                              const fs::path& case_dir) {
    if (written.empty()) t.fail(key, "the path is empty");
    const std::string resolved = fs::absolute(case_dir / written).lexically_normal().string();
    std::error_code ec;
    if (!fs::is_regular_file(resolved, ec)) {
        t.fail(key, "cannot open the case file " + resolved +
                        (fs::exists(resolved, ec) ? ": not a file" : ": no such file"));
    }
    return resolved;
}

CalibrationSection read_calibration(const TableReader& t, const fs::path& case_dir) {
    const std::vector<std::string> rock_keys{"ucs_case",         "brazilian_case", "young_modulus", "poisson_ratio",
                                             "ucs",              "tensile_strength", "ucs_specimens",
                                             "brazilian_specimens", "tension_case", "tension_specimens"};
    const std::vector<std::string> joint_keys{"direct_shear_case", "joint_friction_angle", "joint_cohesion",
                                              "direct_shear_specimens"};
    std::vector<std::string> known{"tolerance", "max_iterations"};
    known.insert(known.end(), rock_keys.begin(), rock_keys.end());
    known.insert(known.end(), joint_keys.begin(), joint_keys.end());
    t.refuse_unknown(known);
    CalibrationSection c;
    c.enabled = true;
    if (t.has("direct_shear_case")) {
        // One joint set: its micro cohesion and bonded friction angle against the macro friction angle and
        // cohesion of a direct shear test (scenario/calibrate.h).
        c.target = CalibrationSection::Target::joint;
        std::vector<std::string> used = joint_keys;
        used.insert(used.end(), {"tolerance", "max_iterations"});
        t.refuse_unused(used, "with direct_shear_case (a joint's calibration; the rock's is a case of its own)");
        c.direct_shear_case = t.string("direct_shear_case");
        c.direct_shear_case_resolved = resolve_case_path(t, "direct_shear_case", c.direct_shear_case, case_dir);
        c.joint_friction_angle_deg = t.real("joint_friction_angle", Range{0.0, 90.0, true, true, "degrees", ""});
        c.joint_cohesion = t.real("joint_cohesion", positive("Pa"));
        c.direct_shear_specimens = static_cast<int>(t.integer("direct_shear_specimens", IntRange{1, 50}, 1));
    } else {
        c.ucs_case = t.string("ucs_case");
        c.ucs_case_resolved = resolve_case_path(t, "ucs_case", c.ucs_case, case_dir);
        // The tensile strength's test: a Brazilian case or a direct tension case, one of them.
        if (t.has("tension_case")) {
            for (const char* k : {"brazilian_case", "brazilian_specimens"})
                if (t.has(k)) t.fail(k, "not applicable with tension_case: the tensile strength is the direct pull's");
            c.tension_case = t.string("tension_case");
            c.tension_case_resolved = resolve_case_path(t, "tension_case", c.tension_case, case_dir);
            c.tension_specimens = static_cast<int>(t.integer("tension_specimens", IntRange{1, 50}, 3));
        } else {
            if (t.has("tension_specimens")) t.fail("tension_specimens", "applies only with tension_case");
            c.brazilian_case = t.string("brazilian_case");
            c.brazilian_case_resolved = resolve_case_path(t, "brazilian_case", c.brazilian_case, case_dir);
            c.brazilian_specimens = static_cast<int>(t.integer("brazilian_specimens", IntRange{1, 50}, 10));
        }
        c.young_modulus = t.real("young_modulus", positive("Pa"));
        c.poisson_ratio = t.real("poisson_ratio", Range{0.0, 0.5, true, true, "", ""});
        c.ucs = t.real("ucs", positive("Pa"));
        c.tensile_strength = t.real("tensile_strength", positive("Pa"));
        c.ucs_specimens = static_cast<int>(t.integer("ucs_specimens", IntRange{1, 50}, 5));
        for (const std::string& k : joint_keys)
            if (t.has(k)) t.fail(k, "not applicable without direct_shear_case (this is the rock's calibration)");
    }
    c.tolerance = t.real("tolerance", Range{0.0, 0.5, true, false, "", "relative"}, 0.03);
    c.max_iterations = static_cast<int>(t.integer("max_iterations", IntRange{1, 100}, 12));
    return c;
}

// ---------------------------------------------------------------------------------------------------------------
// Checks across sections

/// The balls the timestep limit and the skin are judged on: the CSV rows, or the generator's smallest ball.
struct BallSizes {
    double min_mass_over_k = 0;  ///< min over balls of m / k (k: one contact with an equal ball)
    double mass_at_min = 0;      ///< m of that ball
    double radius_at_min = 0;    ///< r of that ball
    double mean_radius = 0;
};

/// kn + ks of one contact of a ball of radius r with an equal ball. The linear part is constant for direct
/// stiffness; for deformability kn = A E / L with A = pi r^2 and L = 2 r, so kn = pi r E / 2, and
/// ks = kn / kratio. A parallel bond acts in parallel with it: A-bar (kn-bar + ks-bar) with
/// A-bar = pi (lambda-bar r)^2 and kn-bar = E-bar / (2 r), ks-bar = kn-bar / kratio-bar (PHYSICS.md 1.4, 3.2).
/// A smooth joint replaces both (no bond is installed across a joint): A_j (kn_j + ks_j), A_j = pi (lambda_j r)^2.
double ball_stiffness(const Case& c, double r) {
    double k = 0;
    if (c.contact.stiffness == StiffnessMode::direct) {
        k = c.contact.kn + c.contact.ks;
    } else {
        const double kn = std::numbers::pi * r * c.contact.emod / 2;
        k = kn + kn / c.contact.kratio;
    }
    if (c.bonds.enabled) {
        const double rb = c.bonds.radius_multiplier * r;
        const double kn_bar = c.bonds.emod / (2 * r);
        k += std::numbers::pi * rb * rb * (kn_bar + kn_bar / c.bonds.kratio);
    }
    for (const JointSetSpec& j : c.joints) {
        const double rj = j.radius_multiplier * r;
        k = std::max(k, std::numbers::pi * rj * rj * (j.kn + j.ks));
    }
    return k;
}

BallSizes ball_sizes(const Case& c, double material_density) {
    const ParticlesSection& p = c.particles;
    BallSizes s;
    auto consider = [&](double r, double density) {
        const double m = 4.0 / 3.0 * std::numbers::pi * r * r * r * density;
        const double ratio = m / ball_stiffness(c, r);
        if (s.radius_at_min == 0 || ratio < s.min_mass_over_k) {
            s.min_mass_over_k = ratio;
            s.mass_at_min = m;
            s.radius_at_min = r;
        }
    };
    if (p.source == ParticleSource::csv) {
        double sum = 0;
        for (const ParticleInit& b : p.initial) {
            consider(b.radius, b.density);
            sum += b.radius;
        }
        s.mean_radius = sum / static_cast<double>(p.initial.size());
    } else {
        // Every term of ball_stiffness grows at most linearly with r, and m as r^3: the smallest ball decides.
        consider(p.radius_min, material_density);
        s.mean_radius = 0.5 * (p.radius_min + p.radius_max);
    }
    return s;
}

void check_dem_limits(const TableReader& t, const Case& c, double material_density) {
    const BallSizes s = ball_sizes(c, material_density);
    if (!c.dem.timestep_auto) {
        const double limit = std::sqrt(s.min_mass_over_k);
        std::string note;
        if (c.contact.stiffness == StiffnessMode::direct) {
            note = fmt::format("stability limit sqrt(m_min/(kn+ks)), m_min = {:.6g} kg", s.mass_at_min);
        } else {
            note = fmt::format(
                "stability limit sqrt(m/(kn+ks)) of the ball of radius {:.6g} m and mass {:.6g} kg, "
                "kn = pi*r*emod/2, ks = kn/kratio",
                s.radius_at_min, s.mass_at_min);
        }
        if (c.bonds.enabled) note += "; bonds add pi*(radius_multiplier*r)^2*(emod/(2r))*(1 + 1/kratio)";
        if (!c.joints.empty()) note += "; or a joint's pi*(radius_multiplier*r)^2*(kn+ks) if larger";
        t.check_range("timestep", c.dem.timestep, Range{0.0, limit, true, false, "s", note});
    }
    if (c.dem.skin > 0) {
        const std::string note =
            fmt::format("must be below the mean radius {:.6g} m; 0 = 0.1 * mean radius", s.mean_radius);
        t.check_range("skin", c.dem.skin, Range{0.0, s.mean_radius, false, true, "m", note});
    }
}

// ---------------------------------------------------------------------------------------------------------------
// include: case fragments merged into the case before anything is read

constexpr std::size_t max_include_depth = 16;
constexpr std::size_t max_fragments = 256;

/// Merges low into high: a key only low has is copied (with its source location); a table both have is
/// merged recursively; any other key high has keeps high's value. Arrays (of tables too) are never
/// concatenated: the higher one replaces the lower whole.
void merge_into(TomlValue& high, const TomlValue& low) {
    auto& table = high.as_table();
    for (const auto& [key, value] : low.as_table()) {
        const auto it = table.find(key);
        if (it == table.end()) {
            table.emplace(key, value);
        } else if (it->second.is_table() && value.is_table()) {
            merge_into(it->second, value);
        }
    }
}

struct IncludeState {
    std::vector<std::string> chain;        ///< identities (canonical paths) of the files being read, outermost first
    std::vector<std::string> chain_names;  ///< the same, as shown in messages
    std::vector<std::string> fragments;    ///< names of the fragments merged, in merge order
};

std::string file_identity(const fs::path& p) {
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(p, ec);
    return ec ? fs::absolute(p).lexically_normal().string() : canonical.string();
}

/// Removes the include key of tree (read from the file name), reads its fragments (each with its own
/// fragments first), and merges them under tree: tree overrides its fragments, a later fragment an earlier one.
void resolve_includes(TomlValue& tree, const std::string& name, IncludeState& st) {
    if (!tree.is_table()) return;
    const auto at = tree.as_table().find("include");
    if (at == tree.as_table().end()) return;
    const TomlValue include = at->second;
    tree.as_table().erase(at);
    const int line = static_cast<int>(include.location().line());
    auto fail = [&](const std::string& message) { throw InputError(name, line, "include", message); };
    if (!include.is_array()) {
        fail("expected an array of strings (paths of case fragments), found " + describe_value(include));
    }
    TomlValue merged(TomlValue::table_type{});
    for (const TomlValue& entry : include.as_array()) {
        if (!entry.is_string()) {
            fail("expected an array of strings (paths of case fragments), found " + describe_value(entry));
        }
        const std::string written = entry.as_string().str;
        if (written.empty()) fail("a fragment path is empty");
        const fs::path file = fs::absolute(fs::path(name).parent_path() / written).lexically_normal();
        const std::string shown = toml_string(written) + (written == file.string() ? "" : " (" + file.string() + ")");
        std::error_code ec;
        if (!fs::is_regular_file(file, ec)) {
            fail("cannot open the fragment " + shown + (fs::exists(file, ec) ? ": not a file" : ": no such file"));
        }
        const std::string identity = file_identity(file);
        const auto loop = std::find(st.chain.begin(), st.chain.end(), identity);
        if (loop != st.chain.end()) {
            std::vector<std::string> cycle(st.chain_names.begin() + (loop - st.chain.begin()), st.chain_names.end());
            cycle.push_back(file.string());
            fail("the fragment " + shown + " is already being read: include cycle " + join(cycle, " -> "));
        }
        if (st.chain.size() > max_include_depth) {
            fail(fmt::format("the fragment {} is nested deeper than {} includes", shown, max_include_depth));
        }
        if (st.fragments.size() >= max_fragments) {
            fail(fmt::format("the fragment {} would be more than {} fragments in one case", shown, max_fragments));
        }
        TomlValue fragment = parse_toml(read_case_text(file.string()), file.string());
        st.chain.push_back(identity);
        st.chain_names.push_back(file.string());
        resolve_includes(fragment, file.string(), st);
        st.chain.pop_back();
        st.chain_names.pop_back();
        st.fragments.push_back(file.string());
        merge_into(fragment, merged);  // this fragment overrides the ones before it
        merged = std::move(fragment);
    }
    merge_into(tree, merged);  // the including file overrides its fragments
}

// ---------------------------------------------------------------------------------------------------------------
// The case

/// The sections a case file may have; which of them apply depends on the kind of case.
const std::vector<std::string> root_keys = {"run",   "domain", "materials", "particles", "contact", "walls",
                                            "bonds", "joints", "dem",       "output",    "lab",     "calibration",
                                            "fixed", "repose", "slope", "gravity_increase", "fluid", "ergun"};

Case load_calibration_case(Case c, const TableReader& root, const fs::path& case_dir) {
    root.refuse_other_keys({"run", "calibration"},
                           "not applicable in a calibration case: it holds only [run] and [calibration] (the lab "
                           "cases it names hold the rest)");
    c.run = read_run(root.table("run"), c.stem, CaseKind::calibration);
    c.calibration = read_calibration(root.table("calibration"), case_dir);
    return c;
}

Case load_case_unguarded(const std::string& path, const std::vector<std::string>& overrides, CaseUse use) {
    TomlValue tree = parse_toml(read_case_text(path), path);
    IncludeState includes;
    includes.chain.push_back(file_identity(path));
    includes.chain_names.push_back(path);
    resolve_includes(tree, path, includes);
    for (const std::string& o : overrides) apply_override(tree, o);

    const Source source(path, includes.fragments);
    const TableReader root(source, tree, "", true);
    if (root.has("include")) {
        root.fail("include", "fragments cannot be included with --set: overrides apply after the fragments are merged");
    }
    root.refuse_unknown(root_keys);

    Case c;
    c.file = path;
    c.stem = fs::path(path).stem().string();
    c.includes = includes.fragments;
    const fs::path case_dir = fs::path(path).parent_path();
    if (root.has("calibration")) return load_calibration_case(std::move(c), root, case_dir);

    const bool lab = root.has("lab");
    const bool slope = root.has("slope");
    if (lab && slope) root.fail("slope", "not applicable in a lab test: a case is a lab test or a slope, not both");
    if (!slope && root.has("gravity_increase")) {
        root.fail("gravity_increase", "applies only to a slope case: add a [slope] table");
    }
    // A lab test and a slope run until their own stop criterion: run.steps is then at most that many.
    // An Ergun test runs until each velocity is steady: like a lab test, run.steps is optional there.
    c.run = read_run(root.table("run"), c.stem, lab || slope || root.has("ergun") ? CaseKind::lab : CaseKind::plain);
    std::optional<TableReader> lab_table;
    std::optional<LabBox> lab_box;
    if (slope) {
        for (const char* k : {"domain", "walls", "fixed"}) {
            if (root.has(k)) root.fail(k, set_by_slope);
        }
        if (root.has("repose")) root.fail("repose", "not applicable in a slope case: it has no heap");
        lab_table.emplace(root.table("slope"));
        c.slope = read_slope(*lab_table);
        const TomlValue empty_protocol(TomlValue::table_type{});
        c.gravity_increase = read_gravity_increase(
            root.optional_table("gravity_increase").value_or(TableReader(source, empty_protocol, "gravity_increase")));
        // The block the balls are packed in: x from the back wall (0) past the toe to the end of the apron,
        // y between the side walls, z from the floor (0) to the crest. The domain leaves room for the debris:
        // two heights in front of the block, half a height above it.
        const SlopeSection& sl = c.slope;
        const double length = sl.crest_length + sl.height / std::tan(sl.face_angle) + sl.toe_apron;
        const Vec3 region_min{0, 0, 0}, region_max{length, sl.thickness, sl.base_thickness + sl.height};
        const double room = sl.height;
        c.domain.min = Vec3{-0.1 * room, -0.1 * room, -0.1 * room};
        c.domain.max = region_max + Vec3{2 * room, 0.1 * room, 0.5 * room};
        lab_box.emplace(LabBox{*lab_table, nullptr, region_min, region_max, set_by_slope, "a slope case"});
    } else if (lab) {
        for (const char* k : {"domain", "walls"}) {
            if (root.has(k)) root.fail(k, set_by_lab);
        }
        for (const char* k : {"fixed", "repose"}) {
            if (root.has(k)) root.fail(k, "not applicable in a lab test: its specimen has no fixed balls and no heap");
        }
        lab_table.emplace(root.table("lab"));
        c.lab = read_lab(*lab_table);
        // The specimen box: UCS and tension axis along z; the Brazilian disc's axis along y (diameter width in x-z,
        // thickness height in y). The domain leaves L = max(width, height) of room on every side.
        const double w = c.lab.width, h = c.lab.height, room = std::max(w, h);
        const Vec3 region_min{0, 0, 0};
        const Vec3 region_max = c.lab.test == LabTest::brazilian      ? Vec3{w, h, w}
                                                                      : Vec3{w, c.lab.depth, h};
        c.domain.min = region_min - Vec3{room, room, room};
        c.domain.max = region_max + Vec3{room, room, room};
        lab_box.emplace(LabBox{*lab_table, &c.lab, region_min, region_max, set_by_lab, "a lab case"});
    } else {
        c.domain = read_domain(root.table("domain"));
    }
    c.materials = read_materials(source, root);
    const TableReader particles = root.table("particles");
    c.particles = read_particles(particles, c.materials, c.domain, case_dir, lab_box ? &*lab_box : nullptr);
    c.contact = read_contact(root.table("contact"));
    if (!lab && !slope) c.walls = read_walls(source, root);
    if (!lab && !slope) c.fixed = read_fixed(source, root, c.domain);
    if (const auto repose = root.optional_table("repose")) c.repose = read_repose(*repose);
    if (const auto bonds = root.optional_table("bonds")) {
        c.bonds = read_bonds(*bonds);
    } else if (lab) {
        root.fail("bonds", "required key is missing: a lab test bonds its specimen: add a [bonds] table");
    } else if (slope) {
        root.fail("bonds", "required key is missing: a slope is bonded rock: add a [bonds] table (or include the "
                           "rock's fragment, e.g. rock_dry.toml)");
    }
    c.joints = read_joints(source, root);
    if (c.lab.test == LabTest::direct_shear && c.joints.size() != 1) {
        root.fail("joints", fmt::format("has {} set(s): a direct shear test needs exactly one [[joints]] set, the "
                                        "joint it shears (its plane is put through the specimen's mid-height: dip, "
                                        "dip_direction, spacing and offset are not used)",
                                        c.joints.size()));
    }
    if (slope) {
        check_slope(*lab_table, c.slope, c.particles, c.joints);
        warn_slope(source, tree, c.slope, c.joints, c.warnings);
    }
    // [dem] and [output] may be left out: read an empty table (no source, so no line), which gives every default.
    const TomlValue empty(TomlValue::table_type{});
    const TableReader dem = root.optional_table("dem").value_or(TableReader(source, empty, "dem"));
    if (slope && dem.has("gravity")) {
        dem.fail("gravity", "set by the gravity-increase protocol in a slope case: [gravity_increase] g0 and g_start");
    }
    c.dem = read_dem(dem);
    if (slope) c.dem.gravity = Vec3{0, 0, -c.gravity_increase.g_start * c.gravity_increase.g0};
    c.output = read_output(root.optional_table("output").value_or(TableReader(source, empty, "output")));
    if (const auto fluid = root.optional_table("fluid")) {
        if (lab) root.fail("fluid", "not applicable in a lab test: the lab tests are dry");
        c.fluid = read_fluid(*fluid, c.domain);
        if (slope) check_submerged_slope(*fluid, c.fluid, c.slope);
    }
    if (slope && !c.fluid.enabled) {
        for (const char* k : {"flow_steady_tolerance", "flow_max_time"}) {
            if (lab_table->has(k)) lab_table->fail(k, "applies only to a submerged slope: add a [fluid] table");
        }
    }
    if (const auto ergun = root.optional_table("ergun")) {
        if (!c.fluid.enabled) root.fail("ergun", "needs a [fluid] table: the Ergun test is a flow through the bed");
        if (slope) root.fail("ergun", "not applicable in a slope case");
        if (c.fluid.boundary[4].type != FluidBoundaryType::velocity_inlet) {
            ergun->fail("", "needs [fluid.boundary.z_min] type = \"velocity_inlet\": the flow enters there (its velocity "
                            "is replaced by each of ergun.velocities in turn)");
        }
        c.ergun = read_ergun(*ergun, c.fluid);
    }

    // A resumed run takes its balls from the checkpoint and was checked when it started.
    if (use == CaseUse::resume) return c;
    const double material_density = find_material(c.materials, c.particles.material).density;
    if (c.particles.source == ParticleSource::csv) {
        std::error_code ec;
        if (!fs::is_regular_file(c.particles.file_resolved, ec)) {
            particles.fail("file", "cannot open the particle CSV file " + c.particles.file_resolved +
                                       (fs::exists(c.particles.file_resolved, ec) ? ": not a file" : ": no such file"));
        }
        c.particles.initial = load_particle_csv(c.particles.file_resolved, material_density, c.domain);
    }
    check_dem_limits(dem, c, material_density);
    if (c.fluid.enabled) warn_fluid_cells(*root.optional_table("fluid"), c);
    return c;
}

}  // namespace

Case load_case(const std::string& path, const std::vector<std::string>& overrides, CaseUse use) {
    // Whatever the input, the caller gets an InputError: toml11 and the standard library throw their
    // own types on inputs the checks above did not foresee.
    try {
        return load_case_unguarded(path, overrides, use);
    } catch (const InputError&) {
        throw;
    } catch (const toml::syntax_error& e) {
        throw InputError(path, static_cast<int>(e.location().line()), "", syntax_message(e.what()));
    } catch (const std::exception& e) {
        throw InputError(path, 0, "", std::string("cannot read the case: ") + e.what());
    } catch (...) {
        throw InputError(path, 0, "", "cannot read the case: unknown error");
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Sweeps

namespace {

/// A TOML value as the text --set reads back to the same value.
std::string value_text(const TableReader& t, const std::string& key, const TomlValue& v) {
    if (v.is_boolean()) return v.as_boolean() ? "true" : "false";
    if (v.is_integer()) return fmt::format("{}", v.as_integer());
    if (v.is_floating()) {
        if (!std::isfinite(v.as_floating())) t.fail(key, "the values must be finite");
        return toml_float(v.as_floating());
    }
    if (v.is_string()) return toml_string(v.as_string().str);
    if (v.is_array()) {
        std::string text = "[";
        for (const TomlValue& e : v.as_array()) text += (text.size() > 1 ? ", " : "") + value_text(t, key, e);
        return text + "]";
    }
    t.fail(key, "expected a list of numbers, strings, booleans or arrays of them, found " + describe_value(v));
}

}  // namespace

SweepSpec load_sweep(const std::string& path) {
    try {
        const TomlValue tree = parse_toml(read_case_text(path), path);
        const Source source(path);
        const TableReader root(source, tree, "", true);
        root.refuse_unknown({"sweep"});
        const TableReader t = root.table("sweep");
        t.refuse_unknown({"case", "seeds", "combine", "threads", "vary"});
        SweepSpec s;
        s.file = path;
        s.stem = fs::path(path).stem().string();
        s.case_file = t.string("case");
        s.case_resolved = resolve_case_path(t, "case", s.case_file, fs::path(path).parent_path());
        s.seeds = static_cast<int>(t.integer("seeds", IntRange{1, 10000}, 1));
        s.zip = t.choice("combine", {"cross", "zip"}, "cross") == "zip";
        s.threads = static_cast<int>(t.integer("threads", IntRange{0, 4096}, 0));
        const std::optional<TableReader> vary = t.optional_table("vary");
        if (vary) {
            std::size_t length = 0;
            for (const auto& [key, list] : vary->value().as_table()) {
                if (!list.is_array() || list.as_array().empty()) {
                    vary->fail(key, "expected a non-empty list of values, found " + describe_value(list));
                }
                if (key.rfind("run.seed", 0) == 0) vary->fail(key, "the seeds are set by sweep.seeds");
                std::vector<std::string> values;
                for (const TomlValue& v : list.as_array()) values.push_back(value_text(*vary, key, v));
                if (s.zip && length != 0 && values.size() != length) {
                    vary->fail(key, fmt::format("has {} values, the keys before it {}: zipped lists must be of one "
                                                "length (or combine = \"cross\")",
                                                values.size(), length));
                }
                length = values.size();
                s.keys.push_back(key);
                s.values.push_back(std::move(values));
            }
        }
        // Every point's case, loaded as its run will load it: a bad value is refused before anything runs.
        const Case base = load_case(s.case_resolved);
        for (const SweepPoint& p : sweep_points(s, base.run.seed)) {
            if (p.seed_offset != 0) continue;  // the seed changes no key's validity
            try {
                load_case(s.case_resolved, p.overrides);
            } catch (const InputError& e) {
                const std::string point = fmt::format("point {} ({}) does not give a valid case: ", p.index,
                                                      join(p.overrides, " "));
                // A value refused as such is reported at its own list's line, with the refusal's own words; a
                // refusal of a combination (or of the case's own keys under it) whole, at [sweep.vary].
                const bool own_value =
                    e.file() == override_source && std::find(s.keys.begin(), s.keys.end(), e.key()) != s.keys.end();
                const std::string set_prefix = std::string(override_source) + ": key '" + e.key() + "': ";
                const std::string what = e.what();
                if (vary && own_value && what.rfind(set_prefix, 0) == 0)
                    vary->fail(e.key(), point + what.substr(set_prefix.size()));
                throw InputError(path, 0, "sweep.vary", point + what);
            }
        }
        return s;
    } catch (const InputError&) {
        throw;
    } catch (const toml::syntax_error& e) {
        throw InputError(path, static_cast<int>(e.location().line()), "", syntax_message(e.what()));
    } catch (const std::exception& e) {
        throw InputError(path, 0, "", std::string("cannot read the sweep: ") + e.what());
    }
}

std::vector<SweepPoint> sweep_points(const SweepSpec& spec, uint64_t base_seed) {
    // The combinations of values, as index vectors into spec.values: zipped, the k-th of every key;
    // crossed, every combination, the last key changing fastest.
    std::vector<std::vector<std::size_t>> combos;
    if (spec.zip) {
        const std::size_t n = spec.keys.empty() ? 1 : spec.values.front().size();
        for (std::size_t k = 0; k < n; ++k) combos.emplace_back(spec.keys.size(), k);
    } else {
        std::size_t n = 1;
        for (const auto& v : spec.values) n *= v.size();
        for (std::size_t c = 0; c < n; ++c) {
            std::vector<std::size_t> at(spec.keys.size());
            std::size_t rest = c;
            for (std::size_t d = spec.keys.size(); d-- > 0;) {
                at[d] = rest % spec.values[d].size();
                rest /= spec.values[d].size();
            }
            combos.push_back(std::move(at));
        }
    }
    std::vector<SweepPoint> points;
    for (std::size_t g = 0; g < combos.size(); ++g)
        for (int seed = 0; seed < spec.seeds; ++seed) {
            SweepPoint p;
            p.index = static_cast<int>(points.size());
            p.group = static_cast<int>(g);
            p.seed_offset = seed;
            for (std::size_t k = 0; k < spec.keys.size(); ++k) {
                p.values.push_back(spec.values[k][combos[g][k]]);
                p.overrides.push_back(spec.keys[k] + "=" + p.values.back());
            }
            p.overrides.push_back(fmt::format("run.seed={}", base_seed + static_cast<uint64_t>(seed)));
            points.push_back(std::move(p));
        }
    return points;
}

}  // namespace topple
