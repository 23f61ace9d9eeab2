#include "topple/config/particle_csv.h"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "topple/config/toml_reader.h"
#include "topple/core/error.h"

namespace topple {

namespace {

using config_detail::did_you_mean;
using config_detail::format_number;
using config_detail::format_vec3;
using config_detail::join;

enum Column { id, x, y, z, radius, density, vx, vy, vz, wx, wy, wz, fixed, column_count };

const std::vector<std::string>& column_names() {
    static const std::vector<std::string> names = {"id", "x",  "y",  "z",  "radius", "density",
                                                   "vx", "vy", "vz", "wx", "wy",     "wz", "fixed"};
    return names;
}

std::string trim(const std::string& s) {
    const auto first = s.find_first_not_of(" \t");
    if (first == std::string::npos) return "";
    const auto last = s.find_last_not_of(" \t");
    return s.substr(first, last - first + 1);
}

std::vector<std::string> split_fields(const std::string& line) {
    std::vector<std::string> fields;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = line.find(',', start);
        fields.push_back(trim(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return fields;
}

/// Reads one CSV file line by line, keeping the 1-based line number for messages.
class CsvReader {
  public:
    CsvReader(std::string path, std::string text) : path_(std::move(path)), text_(std::move(text)) {
        // A UTF-8 byte order mark (spreadsheet exports) is not part of the first column's name.
        if (text_.rfind("\xEF\xBB\xBF", 0) == 0) pos_ = 3;
    }

    /// The next line that is not blank, or false at the end of the file.
    bool next(std::string& line) {
        while (pos_ < text_.size()) {
            const std::size_t end = std::min(text_.find('\n', pos_), text_.size());
            line = text_.substr(pos_, end - pos_);
            pos_ = end + 1;
            ++line_number_;
            if (!line.empty() && line.back() == '\r') line.pop_back();
            if (!trim(line).empty()) return true;
        }
        return false;
    }

    int line_number() const { return line_number_; }

    [[noreturn]] void fail(const std::string& message) const { throw InputError(path_, line_number_, "", message); }

  private:
    std::string path_;
    std::string text_;
    std::size_t pos_ = 0;
    int line_number_ = 0;
};

/// The column index of each header field; refuses unknown, duplicate and missing columns.
std::vector<Column> parse_header(CsvReader& reader, const std::string& header) {
    const auto& names = column_names();
    std::vector<Column> columns;
    std::array<bool, column_count> seen{};
    for (const std::string& field : split_fields(header)) {
        const auto it = std::find(names.begin(), names.end(), field);
        if (it == names.end()) {
            reader.fail("header: column '" + field + "' is unknown" + did_you_mean(field, names) +
                        "; allowed columns: " + join(names));
        }
        const auto c = static_cast<Column>(it - names.begin());
        if (seen[c]) reader.fail("header: column '" + field + "' appears twice");
        seen[c] = true;
        columns.push_back(c);
    }
    std::vector<std::string> missing;
    for (Column c : {x, y, z, radius}) {
        if (!seen[c]) missing.push_back(names[c]);
    }
    if (!missing.empty()) {
        reader.fail("header: required column" + std::string(missing.size() > 1 ? "s '" : " '") + join(missing, "', '") +
                    "' missing (the header must name at least x,y,z,radius; found '" + header + "')");
    }
    return columns;
}

double parse_real(const CsvReader& reader, const std::string& column, const std::string& field) {
    const char* first = field.data();
    const char* last = field.data() + field.size();
    if (first != last && *first == '+') ++first;  // from_chars refuses the sign that strtod accepts
    double value = 0;
    const auto [end, ec] = std::from_chars(first, last, value);
    if (field.empty() || ec == std::errc::invalid_argument || end != last) {
        reader.fail("column '" + column + "': '" + field + "' is not a number");
    }
    if (ec == std::errc::result_out_of_range || !std::isfinite(value)) {
        reader.fail("column '" + column + "': value " + field + " is not a finite number");
    }
    return value;
}

long long parse_id(const CsvReader& reader, const std::string& field) {
    long long value = 0;
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
    if (field.empty() || ec != std::errc() || end != field.data() + field.size()) {
        reader.fail("column 'id': '" + field + "' is not an integer");
    }
    if (value < 0) reader.fail(fmt::format("column 'id': value {} is out of range: allowed >= 0", value));
    return value;
}

bool inside(const Vec3& p, const DomainSection& d) { return inside_box(p, d.min, d.max); }

}  // namespace

std::vector<ParticleInit> load_particle_csv(const std::string& path, double material_density,
                                            const DomainSection& domain) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, 0, "", "cannot open the particle CSV file");
    std::stringstream buffer;
    buffer << in.rdbuf();
    CsvReader reader(path, buffer.str());

    std::string line;
    if (!reader.next(line)) {
        throw InputError(path, 1, "", "empty file: expected a header line naming at least x,y,z,radius");
    }
    const std::vector<Column> columns = parse_header(reader, line);
    const bool has_density = std::find(columns.begin(), columns.end(), density) != columns.end();
    const auto& names = column_names();

    std::vector<ParticleInit> balls;
    std::unordered_map<long long, int> line_of_id;  // to name the first use of a repeated id
    while (reader.next(line)) {
        const std::vector<std::string> fields = split_fields(line);
        if (fields.size() != columns.size()) {
            reader.fail(fmt::format("{} field{} but the header has {} columns", fields.size(),
                                    fields.size() == 1 ? "" : "s", columns.size()));
        }
        ParticleInit b;
        b.id = static_cast<long long>(balls.size());
        b.density = material_density;
        for (std::size_t i = 0; i < columns.size(); ++i) {
            const Column c = columns[i];
            if (c == id) {
                b.id = parse_id(reader, fields[i]);
                continue;
            }
            const double value = parse_real(reader, names[c], fields[i]);
            switch (c) {
                case x:
                    b.x.x = value;
                    break;
                case y:
                    b.x.y = value;
                    break;
                case z:
                    b.x.z = value;
                    break;
                case radius:
                    b.radius = value;
                    break;
                case density:
                    b.density = value;
                    break;
                case vx:
                    b.v.x = value;
                    break;
                case vy:
                    b.v.y = value;
                    break;
                case vz:
                    b.v.z = value;
                    break;
                case wx:
                    b.w.x = value;
                    break;
                case wy:
                    b.w.y = value;
                    break;
                case wz:
                    b.w.z = value;
                    break;
                case fixed:
                    // 1: the ball is not integrated (a support, a rough base): it keeps the velocity and spin of
                    // its row, zero by default, for the whole run.
                    if (value != 0 && value != 1)
                        reader.fail(fmt::format("column 'fixed' (particle id {}): value {} is not allowed: give 0 "
                                                "(free) or 1 (fixed)",
                                                b.id, fields[i]));
                    b.fixed = value == 1;
                    break;
                default:
                    break;
            }
        }
        if (!(b.radius > 0)) {
            reader.fail(fmt::format("column 'radius' (particle id {}): value {} is out of range: allowed > 0 m", b.id,
                                    format_number(b.radius)));
        }
        if (has_density && !(b.density > 0)) {
            reader.fail(fmt::format("column 'density' (particle id {}): value {} is out of range: allowed > 0 kg/m3",
                                    b.id, format_number(b.density)));
        }
        const auto [it, fresh] = line_of_id.emplace(b.id, reader.line_number());
        if (!fresh) {
            reader.fail(fmt::format("column 'id': id {} is used twice (first on line {}); ids must be unique", b.id,
                                    it->second));
        }
        if (!inside(b.x, domain)) {
            reader.fail(fmt::format("particle id {}: centre {} is outside the domain (min {}, max {})", b.id,
                                    format_vec3(b.x), format_vec3(domain.min), format_vec3(domain.max)));
        }
        balls.push_back(b);
    }
    if (balls.empty()) {
        throw InputError(path, reader.line_number(), "", "the file has a header but no particle rows");
    }
    return balls;
}

}  // namespace topple
