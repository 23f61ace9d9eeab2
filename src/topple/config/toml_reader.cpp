#include "topple/config/toml_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "topple/core/error.h"

namespace topple::config_detail {

void Source::fail(const TomlValue* where, const std::string& key, const std::string& message) const {
    int line = 0;
    if (where != nullptr) {
        const toml::source_location loc = where->location();
        // Values given with --set were parsed under that name: they have no line in the case file.
        if (loc.file_name() == override_source) throw InputError(override_source, 0, key, message);
        // A value merged in from a fragment is reported where it was written.
        if (std::find(fragments_.begin(), fragments_.end(), loc.file_name()) != fragments_.end()) {
            throw InputError(loc.file_name(), static_cast<int>(loc.line()), key, message);
        }
        // Tables made up on the way to a --set key have no source at all: no line to show.
        if (loc.file_name() == case_file_) line = static_cast<int>(loc.line());
    }
    throw InputError(case_file_, line, key, message);
}

// ---------------------------------------------------------------------------------------------------------------
// Ranges and formatting

bool Range::contains(double x) const {
    const bool above = lo_open ? x > lo : x >= lo;
    const bool below = hi_open ? x < hi : x <= hi;
    return above && below;
}

namespace {

/// A limit for a message: exact when short, else 6 significant digits (a computed limit such as the
/// stability limit has 17, which hides the point of the message).
std::string format_limit(double x) {
    std::string s = format_number(x);
    return s.size() <= 10 ? s : fmt::format("{:.6g}", x);
}

}  // namespace

std::string Range::describe() const {
    std::string s;
    const bool lo_finite = std::isfinite(lo), hi_finite = std::isfinite(hi);
    if (lo_finite && hi_finite) {
        s = fmt::format("{}{}, {}{}", lo_open ? '(' : '[', format_limit(lo), format_limit(hi), hi_open ? ')' : ']');
    } else if (lo_finite) {
        s = (lo_open ? "> " : ">= ") + format_limit(lo);
    } else if (hi_finite) {
        s = (hi_open ? "< " : "<= ") + format_limit(hi);
    } else {
        s = "any finite number";
    }
    if (!unit.empty()) s += " " + unit;
    if (!note.empty()) s += " (" + note + ")";
    return s;
}

Range positive(std::string unit, std::string note) {
    return Range{0.0, std::numeric_limits<double>::infinity(), true, false, std::move(unit), std::move(note)};
}

Range non_negative(std::string unit, std::string note) { return at_least(0.0, std::move(unit), std::move(note)); }

Range at_least(double lo, std::string unit, std::string note) {
    return Range{lo, std::numeric_limits<double>::infinity(), false, false, std::move(unit), std::move(note)};
}

std::string IntRange::describe() const {
    if (hi == std::numeric_limits<long long>::max()) return fmt::format(">= {}", lo);
    return fmt::format("[{}, {}]", lo, hi);
}

std::string format_number(double x) { return fmt::format("{}", x); }

std::string toml_float(double x) {
    std::string s = format_number(x);
    if (s.find_first_of(".eEni") == std::string::npos) s += ".0";  // "nan"/"inf" never reach here
    return s;
}

std::string toml_string(const std::string& s) {
    std::string out = "\"";
    for (const char c : s) {
        const auto u = static_cast<unsigned char>(c);
        switch (c) {
            case '"':
                out += "\\\"";
                break;
            case '\\':
                out += "\\\\";
                break;
            case '\n':
                out += "\\n";
                break;
            case '\t':
                out += "\\t";
                break;
            case '\r':
                out += "\\r";
                break;
            default:
                if (u < 0x20 || u == 0x7f) {
                    out += fmt::format("\\u{:04X}", u);
                } else {
                    out += c;
                }
        }
    }
    return out + "\"";
}

bool is_bare_name(const std::string& s, bool dots) {
    if (s.empty()) return false;
    return std::all_of(s.begin(), s.end(), [dots](char c) {
        return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
               (dots && c == '.');
    });
}

std::string format_vec3(const Vec3& v) { return fmt::format("[{}, {}, {}]", v.x, v.y, v.z); }

std::string describe_value(const TomlValue& v) {
    switch (v.type()) {
        case toml::value_t::boolean:
            return std::string("boolean ") + (v.as_boolean() ? "true" : "false");
        case toml::value_t::integer:
            return fmt::format("integer {}", v.as_integer());
        case toml::value_t::floating:
            return "float " + toml_float(v.as_floating());
        case toml::value_t::string: {
            std::string s = v.as_string().str;
            if (s.size() > 40) s = s.substr(0, 37) + "...";
            return "string " + toml_string(s);
        }
        case toml::value_t::array: {
            const std::size_t n = v.as_array().size();
            return fmt::format("array of {} value{}", n, n == 1 ? "" : "s");
        }
        case toml::value_t::table:
            return "table";
        case toml::value_t::offset_datetime:
        case toml::value_t::local_datetime:
            return "date-time";
        case toml::value_t::local_date:
            return "date";
        case toml::value_t::local_time:
            return "time";
        default:
            return "empty value";
    }
}

namespace {
constexpr double degree = std::numbers::pi / 180.0;
}  // namespace

double radians_from_degrees(double degrees) { return degrees * degree; }

double degrees_for_radians(double radians) {
    if (!std::isfinite(radians)) return radians / degree;
    // The map d -> d * degree is monotonic: step from the nearest quotient toward the one that maps back.
    double d = radians / degree;
    for (int i = 0; i < 64 && radians_from_degrees(d) != radians; ++i) {
        d = std::nextafter(d, radians_from_degrees(d) < radians ? HUGE_VAL : -HUGE_VAL);
    }
    if (radians_from_degrees(d) != radians) return radians / degree;  // no exact preimage: the nearest
    // Prefer a short decimal ("30" rather than "29.999999999999996") when it maps to the same bits.
    for (int digits = 1; digits <= 16; ++digits) {
        const double shorter = std::strtod(fmt::format("{:.{}g}", d, digits).c_str(), nullptr);
        if (radians_from_degrees(shorter) == radians) return shorter;
    }
    return d;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t above = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diagonal = above;
        }
    }
    return row[b.size()];
}

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
    const std::string* best = nullptr;
    std::size_t best_distance = 4;  // suggest only within distance 3
    for (const std::string& c : candidates) {
        const std::size_t d = edit_distance(word, c);
        if (d < best_distance) {
            best_distance = d;
            best = &c;
        }
    }
    return best != nullptr ? " (did you mean '" + *best + "'?)" : "";
}

std::string join(const std::vector<std::string>& words, const std::string& separator) {
    std::string s;
    for (std::size_t i = 0; i < words.size(); ++i) s += (i > 0 ? separator : "") + words[i];
    return s;
}

// ---------------------------------------------------------------------------------------------------------------
// TableReader

TableReader::TableReader(const Source& source, const TomlValue& table, std::string path, bool is_root)
    : source_(source), table_(table), path_(std::move(path)), is_root_(is_root) {}

std::string TableReader::key_path(const std::string& key) const {
    if (key.empty()) return path_;
    const std::string k = is_bare_name(key) ? key : toml_string(key);
    return path_.empty() ? k : path_ + "." + k;
}

const TomlValue* TableReader::find(const std::string& key) const {
    const auto& t = table_.as_table();
    const auto it = t.find(key);
    return it == t.end() ? nullptr : &it->second;
}

bool TableReader::has(const std::string& key) const { return find(key) != nullptr; }

void TableReader::fail(const std::string& key, const std::string& message) const {
    const TomlValue* where = key.empty() ? nullptr : find(key);
    if (where == nullptr && !is_root_) where = &table_;  // the root's "line" is the whole file: give none
    source_.fail(where, key_path(key), message);
}

namespace {

/// The line of a value for ordering errors; values from --set (line 1 of their own text) come first.
unsigned line_of(const TomlValue& v) { return v.location().line(); }

}  // namespace

void TableReader::refuse_unknown(const std::vector<std::string>& known) const {
    const std::pair<const std::string, TomlValue>* first = nullptr;
    for (const auto& entry : table_.as_table()) {
        if (std::find(known.begin(), known.end(), entry.first) != known.end()) continue;
        if (first == nullptr || line_of(entry.second) < line_of(first->second)) first = &entry;
    }
    if (first == nullptr) return;
    fail(first->first, "unknown key" + did_you_mean(first->first, known) + "; allowed here: " + join(known));
}

void TableReader::refuse_unused(const std::vector<std::string>& used, const std::string& why) const {
    refuse_other_keys(used, "key is not used " + why + "; keys used then: " + join(used));
}

void TableReader::refuse_other_keys(const std::vector<std::string>& used, const std::string& message) const {
    const std::pair<const std::string, TomlValue>* first = nullptr;
    for (const auto& entry : table_.as_table()) {
        if (std::find(used.begin(), used.end(), entry.first) != used.end()) continue;
        if (first == nullptr || line_of(entry.second) < line_of(first->second)) first = &entry;
    }
    if (first == nullptr) return;
    fail(first->first, message);
}

const TomlValue* TableReader::required(const std::string& key, bool has_fallback) const {
    const TomlValue* v = find(key);
    if (v == nullptr && !has_fallback) fail(key, "required key is missing");
    return v;
}

void TableReader::check_range(const std::string& key, double x, const Range& range) const {
    if (!range.contains(x)) fail(key, "value " + format_number(x) + " is out of range: allowed " + range.describe());
}

double TableReader::real(const std::string& key, const Range& range, std::optional<double> fallback) const {
    const TomlValue* v = required(key, fallback.has_value());
    if (v == nullptr) return *fallback;
    double x = 0;
    if (v->is_integer()) {
        x = static_cast<double>(v->as_integer());
    } else if (v->is_floating()) {
        x = v->as_floating();
    } else {
        fail(key, "expected a float (an integer is accepted), found " + describe_value(*v));
    }
    if (!std::isfinite(x)) fail(key, "value " + format_number(x) + " is not a finite number");
    check_range(key, x, range);
    return x;
}

long long TableReader::integer(const std::string& key, const IntRange& range, std::optional<long long> fallback) const {
    const TomlValue* v = required(key, fallback.has_value());
    if (v == nullptr) return *fallback;
    if (!v->is_integer()) fail(key, "expected an integer, found " + describe_value(*v));
    const long long n = v->as_integer();
    if (n < range.lo || n > range.hi)
        fail(key, fmt::format("value {} is out of range: allowed {}", n, range.describe()));
    return n;
}

bool TableReader::boolean(const std::string& key, std::optional<bool> fallback) const {
    const TomlValue* v = required(key, fallback.has_value());
    if (v == nullptr) return *fallback;
    if (!v->is_boolean()) fail(key, "expected a boolean (true or false), found " + describe_value(*v));
    return v->as_boolean();
}

std::string TableReader::string(const std::string& key, std::optional<std::string> fallback) const {
    const TomlValue* v = required(key, fallback.has_value());
    if (v == nullptr) return *fallback;
    if (!v->is_string()) fail(key, "expected a string, found " + describe_value(*v));
    return v->as_string().str;
}

std::string TableReader::choice(const std::string& key, const std::vector<std::string>& choices,
                                std::optional<std::string> fallback) const {
    const std::string s = string(key, std::move(fallback));
    if (std::find(choices.begin(), choices.end(), s) != choices.end()) return s;
    std::vector<std::string> quoted;
    for (const auto& c : choices) quoted.push_back(toml_string(c));
    fail(key, "value " + toml_string(s) + " is not allowed" + did_you_mean(s, choices) + ": allowed " + join(quoted));
}

Vec3 TableReader::vec3(const std::string& key, std::optional<Vec3> fallback) const {
    const TomlValue* v = required(key, fallback.has_value());
    if (v == nullptr) return *fallback;
    if (!v->is_array() || v->as_array().size() != 3) {
        fail(key, "expected an array of 3 numbers [x, y, z], found " + describe_value(*v));
    }
    Vec3 out;
    static const char* const names[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
        const TomlValue& e = v->as_array()[static_cast<std::size_t>(k)];
        if (e.is_integer()) {
            out[k] = static_cast<double>(e.as_integer());
        } else if (e.is_floating()) {
            out[k] = e.as_floating();
        } else {
            fail(key, std::string("component ") + names[k] + ": expected a number, found " + describe_value(e));
        }
        if (!std::isfinite(out[k])) {
            fail(key,
                 std::string("component ") + names[k] + ": value " + format_number(out[k]) + " is not a finite number");
        }
    }
    return out;
}

std::vector<double> TableReader::reals(const std::string& key, const Range& range, std::size_t max_count) const {
    const TomlValue* v = required(key, false);
    if (!v->is_array() || v->as_array().empty() || v->as_array().size() > max_count) {
        fail(key, fmt::format("expected an array of 1 to {} numbers, found {}", max_count, describe_value(*v)));
    }
    std::vector<double> out;
    for (std::size_t k = 0; k < v->as_array().size(); ++k) {
        const TomlValue& e = v->as_array()[k];
        double x = 0;
        if (e.is_integer()) {
            x = static_cast<double>(e.as_integer());
        } else if (e.is_floating()) {
            x = e.as_floating();
        } else {
            fail(key, fmt::format("element {}: expected a number, found {}", k, describe_value(e)));
        }
        if (!std::isfinite(x) || !range.contains(x)) {
            fail(key, fmt::format("element {}: value {} is out of range: allowed {}", k, format_number(x), range.describe()));
        }
        out.push_back(x);
    }
    return out;
}

std::array<long long, 3> TableReader::int3(const std::string& key, const IntRange& range) const {
    const TomlValue* v = required(key, false);
    if (!v->is_array() || v->as_array().size() != 3) {
        fail(key, "expected an array of 3 integers [nx, ny, nz], found " + describe_value(*v));
    }
    std::array<long long, 3> out{};
    static const char* const names[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
        const TomlValue& e = v->as_array()[static_cast<std::size_t>(k)];
        if (!e.is_integer()) {
            fail(key, std::string("component ") + names[k] + ": expected an integer, found " + describe_value(e));
        }
        out[k] = e.as_integer();
        if (out[k] < range.lo || out[k] > range.hi) {
            fail(key, std::string("component ") + names[k] + ": value " + std::to_string(out[k]) +
                          " is out of range: allowed " + range.describe());
        }
    }
    return out;
}

TableReader as_table(const Source& source, const TomlValue& v, const std::string& path) {
    if (!v.is_table()) source.fail(&v, path, "expected a table, found " + describe_value(v));
    return TableReader(source, v, path);
}

TableReader TableReader::table(const std::string& key) const {
    return as_table(source_, *required(key, false), key_path(key));
}

std::optional<TableReader> TableReader::optional_table(const std::string& key) const {
    const TomlValue* v = find(key);
    if (v == nullptr) return std::nullopt;
    return as_table(source_, *v, key_path(key));
}

}  // namespace topple::config_detail
