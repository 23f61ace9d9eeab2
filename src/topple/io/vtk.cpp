#include "topple/io/vtk.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iterator>
#include <numeric>
#include <stdexcept>
#include <string_view>
#include <tuple>

#include "topple/io/atomic_file.h"

namespace topple::io {

// The raw appended data is written as the machine holds it; the header says LittleEndian.
static_assert(std::endian::native == std::endian::little, "VTK writer assumes a little-endian host");

namespace {

/// One VTK XML file with appended raw data: each data_array() call writes the XML tag now and its block
/// (UInt64 byte count, then the bytes) when the file is written. A block is made when it is written, so a
/// snapshot holds one array at a time, never the whole file (docs/BENCHMARKS.md "Memory").
class AppendedXml {
public:
    std::string xml;

    /// An array whose values are in `values`, which must outlive write().
    template <class T>
    void data_array(std::string_view indent, std::string_view type, std::string_view name, int components,
                    const std::vector<T>& values) {
        tag(indent, type, name, components, values.size() * sizeof(T));
        blocks_.push_back([&values](ByteSink& out) { block(out, values); });
    }

    /// An array of `count` values of T made by fill(std::vector<T>&) (sized already) when it is written.
    template <class T, class Fill>
    void data_array_made(std::string_view indent, std::string_view type, std::string_view name, int components,
                         std::size_t count, Fill fill) {
        tag(indent, type, name, components, count * sizeof(T));
        blocks_.push_back([count, fill](ByteSink& out) {
            std::vector<T> values(count);
            fill(values);
            block(out, values);
        });
    }

    /// The header, then the AppendedData section, then the closing tag.
    void write(ByteSink& out) const {
        out.write(xml);
        out.write("  <AppendedData encoding=\"raw\">\n   _");
        for (const auto& make : blocks_) make(out);
        out.write("\n  </AppendedData>\n</VTKFile>\n");
    }

private:
    void tag(std::string_view indent, std::string_view type, std::string_view name, int components, uint64_t bytes) {
        fmt::format_to(std::back_inserter(xml), "{}<DataArray type=\"{}\"", indent, type);
        if (!name.empty()) fmt::format_to(std::back_inserter(xml), " Name=\"{}\"", name);
        if (components != 1) fmt::format_to(std::back_inserter(xml), " NumberOfComponents=\"{}\"", components);
        fmt::format_to(std::back_inserter(xml), " format=\"appended\" offset=\"{}\"/>\n", offset_);
        offset_ += sizeof(uint64_t) + bytes;
    }
    template <class T>
    static void block(ByteSink& out, const std::vector<T>& values) {
        const uint64_t bytes = values.size() * sizeof(T);
        out.write_bytes(&bytes, 1);
        if (bytes > 0) out.write_bytes(values.data(), values.size());
    }
    uint64_t offset_ = 0;
    std::vector<std::function<void(ByteSink&)>> blocks_;
};

/// A file's text (the string forms of the writers, for tests).
std::string text_of(const AppendedXml& f) {
    StringSink text;
    f.write(text);
    return std::move(text.text);
}

/// A file written atomically.
void write_atomic(const std::string& path, const AppendedXml& f) {
    AtomicFileWriter file(path);
    f.write(file);
    file.commit();
}

void open_polydata(AppendedXml& f, const dem::DemSystem& sys) {
    f.xml +=
        "<?xml version=\"1.0\"?>\n"
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
        "  <PolyData>\n";
    // ParaView takes TimeValue as the time of the data set
    fmt::format_to(std::back_inserter(f.xml),
                   "    <FieldData>\n"
                   "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">"
                   "{:.17g}</DataArray>\n"
                   "      <DataArray type=\"Int64\" Name=\"Step\" NumberOfTuples=\"1\" format=\"ascii\">"
                   "{}</DataArray>\n"
                   "    </FieldData>\n",
                   sys.time, sys.step_index);
}

/// A file of `points` points, one vertex cell each (the balls, the cracks): the header up to the Piece.
void open_vertex_piece(AppendedXml& f, const dem::DemSystem& sys, std::size_t points) {
    open_polydata(f, sys);
    fmt::format_to(std::back_inserter(f.xml),
                   "    <Piece NumberOfPoints=\"{0}\" NumberOfVerts=\"{0}\" NumberOfLines=\"0\" "
                   "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                   points);
}

/// Ball array indices sorted by id (ties by index, so the order is total).
std::vector<std::size_t> order_by_id(const dem::Particles& b) {
    std::vector<std::size_t> order(b.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(),
              [&](std::size_t p, std::size_t q) { return b.id[p] != b.id[q] ? b.id[p] < b.id[q] : p < q; });
    return order;
}

/// values[3p..3p+2] = get(order[p]) (a vector per ball, in id order).
template <class Get>
void gather3(const std::vector<std::size_t>& order, std::vector<double>& values, Get get) {
    for (std::size_t p = 0; p < order.size(); ++p) {
        const Vec3 a = get(order[p]);
        values[3 * p] = a.x, values[3 * p + 1] = a.y, values[3 * p + 2] = a.z;
    }
}

}  // namespace

namespace {

AppendedXml particles_file(const dem::DemSystem& sys, const std::vector<std::size_t>& order,
                           const std::vector<int32_t>& count) {
    const dem::Particles& b = sys.balls;
    const std::size_t n = b.size();
    AppendedXml f;
    open_vertex_piece(f, sys, n);
    f.xml += "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
    const std::string_view in = "        ";
    const auto per_ball = [&order](auto get) {
        return [&order, get](auto& v) {
            for (std::size_t p = 0; p < order.size(); ++p) v[p] = get(order[p]);
        };
    };
    const auto per_ball3 = [&order](auto get) { return [&order, get](std::vector<double>& v) { gather3(order, v, get); }; };
    f.data_array_made<int64_t>(in, "Int64", "id", 1, n, per_ball([&b](std::size_t k) { return b.id[k]; }));
    f.data_array_made<double>(in, "Float64", "radius", 1, n, per_ball([&b](std::size_t k) { return b.radius[k]; }));
    f.data_array_made<double>(in, "Float64", "velocity", 3, 3 * n,
                              per_ball3([&b](std::size_t k) { return b.velocity(k); }));
    f.data_array_made<double>(in, "Float64", "angular_velocity", 3, 3 * n,
                              per_ball3([&b](std::size_t k) { return b.angular_velocity(k); }));
    f.data_array_made<double>(in, "Float64", "displacement", 3, 3 * n, per_ball3([&b](std::size_t k) {
                                  return Vec3{b.x[k] - b.x0[k], b.y[k] - b.y0[k], b.z[k] - b.z0[k]};
                              }));
    f.data_array_made<double>(in, "Float64", "force", 3, 3 * n, per_ball3([&b](std::size_t k) { return b.force(k); }));
    f.data_array_made<int32_t>(in, "Int32", "contacts", 1, n, per_ball([&count](std::size_t k) { return count[k]; }));
    f.xml += "      </PointData>\n      <CellData>\n      </CellData>\n      <Points>\n";
    f.data_array_made<double>(in, "Float64", "Points", 3, 3 * n,
                              per_ball3([&b](std::size_t k) { return b.position(k); }));
    f.xml += "      </Points>\n      <Verts>\n";
    const auto sequence = [](int64_t from) {
        return [from](std::vector<int64_t>& v) { std::iota(v.begin(), v.end(), from); };
    };
    f.data_array_made<int64_t>(in, "Int64", "connectivity", 1, n, sequence(0));
    f.data_array_made<int64_t>(in, "Int64", "offsets", 1, n, sequence(1));
    f.xml += "      </Verts>\n    </Piece>\n  </PolyData>\n";
    return f;
}

/// Touching rows per ball (array index); ball-ball rows count for both balls.
std::vector<int32_t> touching_rows(const dem::DemSystem& sys) {
    const std::size_t n = sys.balls.size();
    std::vector<int32_t> count(n, 0);
    const dem::ContactTable& c = sys.contacts;
    const std::size_t rows = std::min({c.i.size(), c.j.size(), c.normal_force.size()});
    for (std::size_t r = 0; r < rows; ++r) {
        if (!(c.normal_force[r] > 0)) continue;
        if (c.i[r] < n) ++count[c.i[r]];
        if (c.j[r] < n) ++count[c.j[r]];
    }
    const dem::WallContactTable& w = sys.wall_contacts;
    const std::size_t wrows = std::min(w.ball.size(), w.normal_force.size());
    for (std::size_t r = 0; r < wrows; ++r)
        if (w.normal_force[r] > 0 && w.ball[r] < n) ++count[w.ball[r]];
    return count;
}

}  // namespace

std::string particles_vtp(const dem::DemSystem& sys) {
    const std::vector<std::size_t> order = order_by_id(sys.balls);
    const std::vector<int32_t> count = touching_rows(sys);
    return text_of(particles_file(sys, order, count));
}

void write_particles_vtp(const std::string& path, const dem::DemSystem& sys) {
    const std::vector<std::size_t> order = order_by_id(sys.balls);
    const std::vector<int32_t> count = touching_rows(sys);
    write_atomic(path, particles_file(sys, order, count));
}

std::string contacts_vtp(const dem::DemSystem& sys) {
    const dem::Particles& b = sys.balls;
    const std::size_t n = b.size();
    const dem::ContactTable& c = sys.contacts;
    const std::size_t rows = std::min({c.i.size(), c.j.size(), c.normal_force.size()});

    struct Line {
        long long id_a, id_b;        // id_a <= id_b
        std::size_t a, b, row;       // array indices of the balls, table row
    };
    std::vector<Line> lines;
    for (std::size_t r = 0; r < rows; ++r) {
        if (!(c.normal_force[r] > 0) || c.i[r] >= n || c.j[r] >= n) continue;
        std::size_t a = c.i[r], bb = c.j[r];
        if (b.id[bb] < b.id[a]) std::swap(a, bb);
        lines.push_back({b.id[a], b.id[bb], a, bb, r});
    }
    std::sort(lines.begin(), lines.end(), [](const Line& p, const Line& q) {
        return std::tie(p.id_a, p.id_b, p.row) < std::tie(q.id_a, q.id_b, q.row);
    });

    const std::size_t m = lines.size();
    std::vector<double> points(6 * m), normal_force(m);
    std::vector<int64_t> ids(2 * m), conn(2 * m), offsets(m);
    for (std::size_t l = 0; l < m; ++l) {
        const Line& L = lines[l];
        points[6 * l + 0] = b.x[L.a], points[6 * l + 1] = b.y[L.a], points[6 * l + 2] = b.z[L.a];
        points[6 * l + 3] = b.x[L.b], points[6 * l + 4] = b.y[L.b], points[6 * l + 5] = b.z[L.b];
        normal_force[l] = c.normal_force[L.row];
        ids[2 * l] = L.id_a, ids[2 * l + 1] = L.id_b;
        conn[2 * l] = static_cast<int64_t>(2 * l), conn[2 * l + 1] = static_cast<int64_t>(2 * l + 1);
        offsets[l] = static_cast<int64_t>(2 * l + 2);
    }

    AppendedXml f;
    open_polydata(f, sys);
    fmt::format_to(std::back_inserter(f.xml),
                   "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" "
                   "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                   2 * m, m);
    const std::string_view in = "        ";
    f.xml += "      <PointData>\n      </PointData>\n      <CellData Scalars=\"normal_force\">\n";
    f.data_array(in, "Float64", "normal_force", 1, normal_force);
    f.data_array(in, "Int64", "ids", 2, ids);
    f.xml += "      </CellData>\n      <Points>\n";
    f.data_array(in, "Float64", "Points", 3, points);
    f.xml += "      </Points>\n      <Lines>\n";
    f.data_array(in, "Int64", "connectivity", 1, conn);
    f.data_array(in, "Int64", "offsets", 1, offsets);
    f.xml += "      </Lines>\n    </Piece>\n  </PolyData>\n";
    return text_of(f);
}

void write_contacts_vtp(const std::string& path, const dem::DemSystem& sys) {
    write_file_atomic(path, contacts_vtp(sys));
}

std::string cracks_vtp(const dem::DemSystem& sys) {
    const std::vector<dem::Crack>& cracks = sys.cracks;
    const std::size_t m = cracks.size();
    std::vector<double> points(3 * m), normal(3 * m), radius(m), energy(m);
    std::vector<int32_t> mode(m), site(m);
    std::vector<int64_t> step(m), conn(m), offsets(m);
    for (std::size_t k = 0; k < m; ++k) {
        const dem::Crack& c = cracks[k];
        points[3 * k] = c.x, points[3 * k + 1] = c.y, points[3 * k + 2] = c.z;
        normal[3 * k] = c.nx, normal[3 * k + 1] = c.ny, normal[3 * k + 2] = c.nz;
        radius[k] = c.radius, energy[k] = c.energy;
        mode[k] = c.mode == dem::CrackMode::tension ? 0 : 1;
        site[k] = c.site == dem::CrackSite::matrix ? 0 : 1;
        step[k] = c.step;
        conn[k] = static_cast<int64_t>(k), offsets[k] = static_cast<int64_t>(k + 1);
    }
    AppendedXml f;
    open_vertex_piece(f, sys, m);
    f.xml += "      <PointData Scalars=\"mode\" Normals=\"normal\">\n";
    const std::string_view in = "        ";
    f.data_array(in, "Float64", "normal", 3, normal);
    f.data_array(in, "Float64", "radius", 1, radius);
    f.data_array(in, "Int32", "mode", 1, mode);
    f.data_array(in, "Int32", "site", 1, site);
    f.data_array(in, "Int64", "step", 1, step);
    f.data_array(in, "Float64", "energy", 1, energy);
    f.xml += "      </PointData>\n      <CellData>\n      </CellData>\n      <Points>\n";
    f.data_array(in, "Float64", "Points", 3, points);
    f.xml += "      </Points>\n      <Verts>\n";
    f.data_array(in, "Int64", "connectivity", 1, conn);
    f.data_array(in, "Int64", "offsets", 1, offsets);
    f.xml += "      </Verts>\n    </Piece>\n  </PolyData>\n";
    return text_of(f);
}

void write_cracks_vtp(const std::string& path, const dem::DemSystem& sys) { write_file_atomic(path, cracks_vtp(sys)); }

// ---------------------------------------------------------------------------------------------
// PvdIndex

namespace {

std::string xml_escape(std::string_view s) {
    std::string out;
    for (const char ch : s) {
        switch (ch) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&apos;"; break;
            default: out += ch;
        }
    }
    return out;
}

std::string xml_unescape(std::string_view s) {
    static constexpr std::pair<std::string_view, char> entities[] = {
        {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
    std::string out;
    for (std::size_t k = 0; k < s.size();) {
        bool done = false;
        if (s[k] == '&') {
            for (const auto& [ent, ch] : entities) {
                if (s.substr(k, ent.size()) == ent) {
                    out += ch;
                    k += ent.size();
                    done = true;
                    break;
                }
            }
        }
        if (!done) out += s[k++];
    }
    return out;
}

/// Finds attribute `name` in the text of a tag (after its element name); false when it is absent.
bool attribute(std::string_view tag, std::string_view name, std::string& value) {
    std::size_t pos = 0;
    while ((pos = tag.find(name, pos)) != std::string_view::npos) {
        const bool starts = pos > 0 && (tag[pos - 1] == ' ' || tag[pos - 1] == '\t' || tag[pos - 1] == '\n' ||
                                         tag[pos - 1] == '\r');
        std::size_t k = pos + name.size();
        while (k < tag.size() && (tag[k] == ' ' || tag[k] == '\t' || tag[k] == '\n' || tag[k] == '\r')) ++k;
        if (starts && k < tag.size() && tag[k] == '=') {
            ++k;
            while (k < tag.size() && (tag[k] == ' ' || tag[k] == '\t' || tag[k] == '\n' || tag[k] == '\r')) ++k;
            if (k < tag.size() && (tag[k] == '"' || tag[k] == '\'')) {
                const char q = tag[k];
                const std::size_t end = tag.find(q, k + 1);
                if (end == std::string_view::npos) return false;
                value = xml_unescape(tag.substr(k + 1, end - k - 1));
                return true;
            }
            return false;
        }
        pos += name.size();
    }
    return false;
}

}  // namespace

void PvdIndex::add(double time, const std::string& file_relative, int part) {
    for (Entry& e : entries_) {
        if (e.file == file_relative) {
            e.time = time;
            e.part = part;
            return;
        }
    }
    entries_.push_back({time, file_relative, part});
}

void PvdIndex::truncate_after(double time) {
    std::erase_if(entries_, [&](const Entry& e) { return e.time > time; });
}

std::string PvdIndex::text() const {
    fmt::memory_buffer out;
    auto it = std::back_inserter(out);
    fmt::format_to(it,
                   "<?xml version=\"1.0\"?>\n"
                   "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                   "  <Collection>\n");
    for (const Entry& e : entries_)
        fmt::format_to(it, "    <DataSet timestep=\"{:.17g}\" group=\"\" part=\"{}\" file=\"{}\"/>\n", e.time,
                       e.part, xml_escape(e.file));
    fmt::format_to(it, "  </Collection>\n</VTKFile>\n");
    return fmt::to_string(out);
}

std::string cells_vti(const CellGrid& grid, const std::vector<CellArray>& arrays, double time, long long step) {
    AppendedXml f;
    const auto& n = grid.cells;
    fmt::format_to(std::back_inserter(f.xml),
                   "<?xml version=\"1.0\"?>\n"
                   "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
                   "  <ImageData WholeExtent=\"0 {} 0 {} 0 {}\" Origin=\"{:.17g} {:.17g} {:.17g}\" "
                   "Spacing=\"{:.17g} {:.17g} {:.17g}\">\n"
                   "    <FieldData>\n"
                   "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">"
                   "{:.17g}</DataArray>\n"
                   "      <DataArray type=\"Int64\" Name=\"Step\" NumberOfTuples=\"1\" format=\"ascii\">"
                   "{}</DataArray>\n"
                   "    </FieldData>\n"
                   "    <Piece Extent=\"0 {} 0 {} 0 {}\">\n"
                   "      <CellData>\n",
                   n[0], n[1], n[2], grid.origin.x, grid.origin.y, grid.origin.z, grid.spacing.x, grid.spacing.y,
                   grid.spacing.z, time, step, n[0], n[1], n[2]);
    for (const CellArray& a : arrays) f.data_array("        ", "Float64", a.name, a.components, a.values);
    f.xml += "      </CellData>\n    </Piece>\n  </ImageData>\n";
    return text_of(f);
}

void write_cells_vti(const std::string& path, const CellGrid& grid, const std::vector<CellArray>& arrays, double time,
                     long long step) {
    write_file_atomic(path, cells_vti(grid, arrays, time, step));
}

void PvdIndex::write(const std::string& path) const { write_file_atomic(path, text()); }

PvdIndex PvdIndex::read(const std::string& path) {
    PvdIndex index;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return index;
    const std::string s = read_file(path);
    if (s.find("<Collection") == std::string::npos)
        throw std::runtime_error(path + ": not a ParaView collection (.pvd) file: no <Collection> element");
    std::size_t pos = 0;
    while ((pos = s.find("<DataSet", pos)) != std::string::npos) {
        const std::size_t end = s.find('>', pos);
        if (end == std::string::npos) throw std::runtime_error(path + ": unterminated <DataSet> element");
        const std::string_view tag(s.data() + pos + 8, end - pos - 8);
        std::string t, file;
        if (!attribute(tag, "timestep", t) || !attribute(tag, "file", file))
            throw std::runtime_error(path + ": <DataSet> element without timestep or file attribute");
        char* stop = nullptr;
        const double time = std::strtod(t.c_str(), &stop);
        if (t.empty() || stop != t.c_str() + t.size())
            throw std::runtime_error(path + ": <DataSet> timestep \"" + t + "\" is not a number");
        std::string part_text;
        int part = 0;
        if (attribute(tag, "part", part_text)) part = std::atoi(part_text.c_str());
        index.entries_.push_back({time, file, part});
        pos = end + 1;
    }
    return index;
}

}  // namespace topple::io
