#pragma once
// Typed, range-checked reads from a parsed TOML tree, with errors that name file, line and key.
// Internal to config/: the rest of Topple sees only the structs of case.h.
#include <array>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <toml.hpp>
#include <vector>

#include "topple/core/vec3.h"

namespace topple::config_detail {

/// The TOML tree. std::map tables (not unordered_map) so that iteration, and so which of several
/// errors is reported, does not depend on hashing.
using TomlValue = toml::basic_value<toml::discard_comments, std::map, std::vector>;

/// The name toml11 records as the source of values that came from a --set override.
inline constexpr const char* override_source = "--set";

/// Where a value came from: the case file or one of the fragments it includes (with its line), or a
/// --set override (no line). toml11 keeps each value's source through the merge of the fragments, so a
/// value read from a fragment is reported at the fragment's file and line.
class Source {
  public:
    explicit Source(std::string case_file, std::vector<std::string> fragments = {})
        : case_file_(std::move(case_file)), fragments_(std::move(fragments)) {}
    const std::string& case_file() const { return case_file_; }

    /// Throws InputError for key, located at where (nullptr or root: the case file without a line).
    [[noreturn]] void fail(const TomlValue* where, const std::string& key, const std::string& message) const;

  private:
    std::string case_file_;
    std::vector<std::string> fragments_;  ///< the names the fragments were parsed under
};

/// An allowed interval of a float: lo and hi may be infinite; each end open or closed.
struct Range {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool lo_open = false;
    bool hi_open = false;
    std::string unit;  ///< SI unit shown after the interval ("" for dimensionless)
    std::string note;  ///< why the range is what it is, shown in parentheses

    bool contains(double x) const;
    /// "(0, 0.00387] s (stability limit ...)" or "> 0 kg/m3".
    std::string describe() const;
};

Range positive(std::string unit, std::string note = "");             ///< (0, inf)
Range non_negative(std::string unit, std::string note = "");         ///< [0, inf)
Range at_least(double lo, std::string unit, std::string note = "");  ///< [lo, inf)

/// An allowed interval of an integer, both ends closed.
struct IntRange {
    long long lo = 0;
    long long hi = std::numeric_limits<long long>::max();
    std::string describe() const;
};

/// A short description of a TOML value for messages: "float 1.5", "string \"abc\"", "array of 2 values".
std::string describe_value(const TomlValue& v);

/// A number as the shortest text that reads back to the same double ("0.001", "1e-05", "100").
std::string format_number(double x);
/// The same as a TOML float: always with a decimal point or an exponent ("100.0").
std::string toml_float(double x);
/// A TOML basic string literal with quotes and escapes.
std::string toml_string(const std::string& s);
/// True for a non-empty string of [A-Za-z0-9_-] (a TOML bare key), plus '.' when dots is set.
bool is_bare_name(const std::string& s, bool dots = false);
/// A 3-vector as "[x, y, z]".
std::string format_vec3(const Vec3& v);

/// Degrees (as a case file gives angles) to radians (as the structs hold them): x * (pi / 180).
double radians_from_degrees(double degrees);
/// The degrees to write for an angle of the structs: a value that radians_from_degrees maps back to exactly
/// the same bits (the shortest such, when there is one), so that a resolved case loads to the same case.
double degrees_for_radians(double radians);

/// Levenshtein edit distance.
std::size_t edit_distance(const std::string& a, const std::string& b);
/// " (did you mean 'x'?)" for the closest candidate within distance 3, or "".
std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates);
/// "a, b, c".
std::string join(const std::vector<std::string>& words, const std::string& separator = ", ");

/// One TOML table of the case, with its dotted path, read key by key with type and range checks.
class TableReader {
  public:
    TableReader(const Source& source, const TomlValue& table, std::string path, bool is_root = false);

    const std::string& path() const { return path_; }
    const Source& source() const { return source_; }
    const TomlValue& value() const { return table_; }
    /// The dotted path of key in this table ("dem.timestep").
    std::string key_path(const std::string& key) const;

    bool has(const std::string& key) const;
    /// The value at key, or nullptr.
    const TomlValue* find(const std::string& key) const;

    /// Refuses every key not in known (did-you-mean against known). The first offending key in the
    /// file is reported.
    void refuse_unknown(const std::vector<std::string>& known) const;
    /// Refuses keys that are known but not used in this configuration (e.g. count with source = "csv");
    /// why says which configuration ("with source = \"csv\"").
    void refuse_unused(const std::vector<std::string>& used, const std::string& why) const;
    /// Refuses every key not in used (the first in the file) with the given message.
    void refuse_other_keys(const std::vector<std::string>& used, const std::string& message) const;

    /// Throws InputError for key (relative to this table; "" = the table itself), located at the key's
    /// value if present, else at this table.
    [[noreturn]] void fail(const std::string& key, const std::string& message) const;

    /// A float (an integer is accepted), finite and within range. Without a default the key is required.
    double real(const std::string& key, const Range& range, std::optional<double> fallback = std::nullopt) const;
    /// An integer (a float is refused) within range.
    long long integer(const std::string& key, const IntRange& range,
                      std::optional<long long> fallback = std::nullopt) const;
    bool boolean(const std::string& key, std::optional<bool> fallback = std::nullopt) const;
    std::string string(const std::string& key, std::optional<std::string> fallback = std::nullopt) const;
    /// A string that must be one of choices.
    std::string choice(const std::string& key, const std::vector<std::string>& choices,
                       std::optional<std::string> fallback = std::nullopt) const;
    /// An array of exactly 3 finite numbers.
    Vec3 vec3(const std::string& key, std::optional<Vec3> fallback = std::nullopt) const;
    /// A non-empty array of at most max_count finite numbers, each within range (an integer is accepted).
    std::vector<double> reals(const std::string& key, const Range& range, std::size_t max_count = 1000) const;
    /// An array of exactly 3 integers, each within range (a grid's cell counts).
    std::array<long long, 3> int3(const std::string& key, const IntRange& range) const;

    /// The sub-table at key; required.
    TableReader table(const std::string& key) const;
    /// The sub-table at key, or nothing when the key is absent.
    std::optional<TableReader> optional_table(const std::string& key) const;

    /// Checks that x (read from key) lies in range, else fails with "value x is out of range: allowed ...".
    void check_range(const std::string& key, double x, const Range& range) const;

  private:
    /// The value at key, or fails with "required key is missing" when there is no fallback.
    const TomlValue* required(const std::string& key, bool has_fallback) const;

    const Source& source_;
    const TomlValue& table_;
    std::string path_;
    bool is_root_;
};

/// The value as a table reader, failing with "expected a table" when it is something else.
TableReader as_table(const Source& source, const TomlValue& v, const std::string& path);

}  // namespace topple::config_detail
