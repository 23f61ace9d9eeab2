// Output writers: particles CSV (bit-exact, sorted by id), VTK PolyData snapshots, the .pvd index,
// and the atomic write that they all go through.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "topple/dem/dem_system.h"
#include "topple/io/atomic_file.h"
#include "topple/io/particles_csv.h"
#include "topple/io/vtk.h"

namespace fs = std::filesystem;
using namespace topple;

namespace {

uint64_t bits(double x) {
    uint64_t b;
    std::memcpy(&b, &x, sizeof b);
    return b;
}

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::string cur;
    std::istringstream in(s);
    while (std::getline(in, cur, sep)) out.push_back(cur);
    return out;
}

double parse(const std::string& s) {
    char* end = nullptr;
    const double x = std::strtod(s.c_str(), &end);
    EXPECT_EQ(end, s.c_str() + s.size()) << "not a whole number: '" << s << "'";
    return x;
}

/// A fresh empty folder, removed at the end of the test.
struct TempDir {
    fs::path path;
    TempDir() {
        path = fs::temp_directory_path() /
               ("topple_test_io_writers_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    std::string file(const std::string& name) const { return (path / name).string(); }
    std::vector<std::string> listing() const {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(path)) names.push_back(e.path().filename().string());
        std::sort(names.begin(), names.end());
        return names;
    }
};

/// Balls with awkward values (thirds, subnormals, negative zero, huge and tiny), ids shuffled so that
/// array order != id order.
dem::Particles awkward_balls(std::size_t n, unsigned seed) {
    std::vector<long long> ids(n);
    std::iota(ids.begin(), ids.end(), 1000LL);
    std::mt19937_64 rng(seed);
    std::shuffle(ids.begin(), ids.end(), rng);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    dem::Particles b;
    const double specials[] = {1.0 / 3.0, -0.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
                               0.1 + 0.2, -1e-300, 123456789.123456789};
    for (std::size_t k = 0; k < n; ++k) {
        const double r = 1e-3 * (1.0 + std::abs(u(rng)));
        Vec3 x{u(rng), u(rng), u(rng)}, v{u(rng) * 1e-7, u(rng), u(rng)}, w{u(rng) * 1e5, u(rng), u(rng)};
        if (k < std::size(specials)) v.y = specials[k], w.z = specials[(k + 3) % std::size(specials)];
        b.add(ids[k], x, v, w, r, 2380.0 + u(rng));
        if (k % 7 == 3) b.fix(k);  // the fixed column
    }
    return b;
}

}  // namespace

TEST(ParticlesCsv, RoundTripIsBitExactAndSortedById) {
    const dem::Particles b = awkward_balls(200, 7);
    ASSERT_NE(b.id.front(), 1000);  // the shuffle did move ids

    const std::string csv = io::particles_csv(b);
    ASSERT_FALSE(csv.empty());
    ASSERT_EQ(csv.back(), '\n');
    const std::vector<std::string> lines = split(csv, '\n');
    ASSERT_EQ(lines.size(), b.size() + 1);
    EXPECT_EQ(lines[0], "id,x,y,z,radius,density,vx,vy,vz,wx,wy,wz,fixed");

    std::map<long long, std::size_t> index_of;
    for (std::size_t k = 0; k < b.size(); ++k) index_of[b.id[k]] = k;

    long long previous = std::numeric_limits<long long>::min();
    for (std::size_t row = 1; row < lines.size(); ++row) {
        const std::vector<std::string> f = split(lines[row], ',');
        ASSERT_EQ(f.size(), 13u) << lines[row];
        const long long id = std::stoll(f[0]);
        EXPECT_GT(id, previous) << "rows not sorted by id";
        previous = id;
        ASSERT_TRUE(index_of.count(id));
        const std::size_t k = index_of[id];
        const double expect[] = {b.x[k],  b.y[k],  b.z[k],  b.radius[k], b.density[k], b.vx[k],
                                 b.vy[k], b.vz[k], b.wx[k], b.wy[k],     b.wz[k]};
        for (int c = 0; c < 11; ++c) {
            EXPECT_EQ(bits(parse(f[c + 1])), bits(expect[c])) << "id " << id << " column " << c + 1 << ": " << f[c + 1];
            char printf_text[64];
            std::snprintf(printf_text, sizeof printf_text, "%.17g", expect[c]);
            EXPECT_EQ(f[c + 1], printf_text) << "not printf's %.17g";
        }
        EXPECT_EQ(f[12], b.is_fixed(k) ? "1" : "0");
    }
}

TEST(ParticlesCsv, EmptyIsHeaderOnly) {
    EXPECT_EQ(io::particles_csv(dem::Particles{}), "id,x,y,z,radius,density,vx,vy,vz,wx,wy,wz,fixed\n");
}

TEST(ParticlesCsv, TwentyFiveThousandRowsWrittenAtomically) {
    // (Its speed is measured by bench/, not asserted here: tests never time themselves.)
    const dem::Particles b = awkward_balls(25000, 3);
    TempDir dir;
    io::write_particles_csv(dir.file("particles.csv"), b);
    EXPECT_EQ(io::read_file(dir.file("particles.csv")), io::particles_csv(b));
}

TEST(AtomicFile, LeavesNoTemporary) {
    TempDir dir;
    const dem::Particles b = awkward_balls(10, 1);
    io::write_particles_csv(dir.file("particles.csv"), b);
    io::write_particles_csv(dir.file("particles.csv"), b);  // overwrite
    dem::DemSystem sys;
    sys.balls = b;
    io::write_particles_vtp(dir.file("p.vtp"), sys);
    io::write_contacts_vtp(dir.file("c.vtp"), sys);
    io::PvdIndex pvd;
    pvd.add(0, "p.vtp");
    pvd.write(dir.file("p.pvd"));
    EXPECT_EQ(dir.listing(), (std::vector<std::string>{"c.vtp", "p.pvd", "p.vtp", "particles.csv"}));
    EXPECT_THROW(io::write_file_atomic(dir.file("no/such/folder/x"), "x"), std::runtime_error);
}

// The streamed writer (the checkpoint, particles.csv and snapshots go through it): pieces of every size
// around its buffer's, and a header overwritten at the end, give exactly the bytes written whole.
TEST(AtomicFile, StreamedPiecesAndALateHeaderGiveTheWholeText) {
    TempDir dir;
    std::string whole = "HEADER--";
    std::mt19937 rng(7);
    for (int k = 0; whole.size() < 3'000'000; ++k) {
        const std::size_t n = k % 5 == 0 ? 700'000 : std::uniform_int_distribution<std::size_t>(0, 5000)(rng);
        whole += std::string(n, static_cast<char>('a' + k % 26));
    }
    {
        io::AtomicFileWriter file(dir.file("streamed"));
        file.write("????????");
        for (std::size_t at = 8; at < whole.size();) {
            const std::size_t n = std::min<std::size_t>(whole.size() - at, at % 3 == 0 ? 300'000 : 17 + at % 4000);
            file.write(std::string_view(whole).substr(at, n));
            at += n;
        }
        EXPECT_EQ(file.size(), whole.size());
        file.write_at(0, "HEADER--");
        EXPECT_FALSE(std::filesystem::exists(dir.file("streamed")));  // not in place before commit
        file.commit();
    }
    EXPECT_EQ(io::read_file(dir.file("streamed")), whole);
    EXPECT_EQ(dir.listing(), (std::vector<std::string>{"streamed"}));
}

// A writer abandoned before commit (an exception on the way) leaves the old file as it was and no
// temporary.
TEST(AtomicFile, AbandonedWriterLeavesTheOldFile) {
    TempDir dir;
    io::write_file_atomic(dir.file("f"), "old");
    {
        io::AtomicFileWriter file(dir.file("f"));
        file.write(std::string(1'000'000, 'x'));
    }
    EXPECT_EQ(io::read_file(dir.file("f")), "old");
    EXPECT_EQ(dir.listing(), (std::vector<std::string>{"f"}));
}

// ---------------------------------------------------------------------------------------------
// VTK

namespace {

/// The XML header of a .vtp (before the appended data) and its appended data blocks.
struct Vtp {
    std::string header;
    const char* data = nullptr;  // first byte after the '_'
    std::size_t data_size = 0;
    std::string whole;

    explicit Vtp(std::string text) : whole(std::move(text)) {
        const std::size_t a = whole.find("<AppendedData encoding=\"raw\">");
        EXPECT_NE(a, std::string::npos);
        const std::size_t u = whole.find('_', a);
        header = whole.substr(0, a);
        data = whole.data() + u + 1;
        const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
        EXPECT_EQ(whole.substr(whole.size() - tail.size()), tail);
        data_size = whole.size() - tail.size() - (u + 1);
    }

    std::string attr(const std::string& tag_text, const std::string& name) const {
        const std::size_t p = tag_text.find(" " + name + "=\"");
        if (p == std::string::npos) return {};
        const std::size_t s = p + name.size() + 3;
        return tag_text.substr(s, tag_text.find('"', s) - s);
    }
    /// The text of the first tag `<element ...>` after `from`.
    std::string tag(const std::string& element, std::size_t from = 0) const {
        const std::size_t p = header.find("<" + element + " ", from);
        if (p == std::string::npos) return {};
        return header.substr(p, header.find('>', p) - p + 1);
    }
    /// DataArray tags between <section> and </section>.
    std::vector<std::string> arrays(const std::string& section) const {
        std::vector<std::string> out;
        const std::size_t s = header.find("<" + section);
        const std::size_t e = header.find("</" + section + ">");
        if (s == std::string::npos || e == std::string::npos) return out;
        for (std::size_t p = header.find("<DataArray", s); p < e; p = header.find("<DataArray", p + 1))
            out.push_back(header.substr(p, header.find('>', p) - p + 1));
        return out;
    }
    /// The values of an appended array, checking its byte count against `count` values of T.
    template <class T>
    std::vector<T> values(const std::string& tag_text, std::size_t count) const {
        const std::size_t off = std::stoull(attr(tag_text, "offset"));
        EXPECT_LE(off + 8, data_size);
        uint64_t bytes;
        std::memcpy(&bytes, data + off, 8);
        EXPECT_EQ(bytes, count * sizeof(T)) << tag_text;
        std::vector<T> v(count);
        if (bytes == count * sizeof(T) && off + 8 + bytes <= data_size && count > 0)
            std::memcpy(v.data(), data + off + 8, bytes);
        return v;
    }
    std::string find_array(const std::string& section, const std::string& name) const {
        for (const std::string& t : arrays(section))
            if (attr(t, "Name") == name) return t;
        return {};
    }
};

/// Five balls in shuffled id order, three touching ball-ball rows (and one apart), two wall rows.
dem::DemSystem small_system() {
    dem::DemSystem sys;
    sys.time = 0.125;
    sys.step_index = 42;
    const long long ids[] = {30, 10, 50, 20, 40};
    for (int k = 0; k < 5; ++k)
        sys.balls.add(ids[k], {0.01 * k, 0.5, -0.02 * k}, {1.0 * k, 2, 3}, {4, 5, 6.0 * k}, 0.001 * (k + 1), 2500);
    for (int k = 0; k < 5; ++k) {
        sys.balls.x[k] += 0.5;  // displacement 0.5 in x
        sys.balls.fz[k] = -static_cast<double>(k);
    }
    // rows (i, j) by array index, i < j
    const uint32_t ri[] = {0, 0, 1, 2}, rj[] = {1, 3, 2, 4};
    const double fn[] = {1.5, 0.0, 2.5, 3.5};  // (0,3) is in the Verlet list but apart
    sys.contacts.resize(4);
    for (int r = 0; r < 4; ++r) sys.contacts.i[r] = ri[r], sys.contacts.j[r] = rj[r], sys.contacts.normal_force[r] = fn[r];
    sys.wall_contacts.resize(3);
    const uint32_t wb[] = {1, 1, 4};
    const double wf[] = {7.0, 8.0, 0.0};
    for (int r = 0; r < 3; ++r)
        sys.wall_contacts.ball[r] = wb[r], sys.wall_contacts.wall[r] = static_cast<uint32_t>(r),
        sys.wall_contacts.normal_force[r] = wf[r];
    return sys;
}

}  // namespace

TEST(Vtk, ParticlesHeaderAndArrays) {
    const dem::DemSystem sys = small_system();
    TempDir dir;
    io::write_particles_vtp(dir.file("p.vtp"), sys);
    const Vtp v(io::read_file(dir.file("p.vtp")));

    const std::string root = v.tag("VTKFile");
    EXPECT_EQ(v.attr(root, "type"), "PolyData");
    EXPECT_EQ(v.attr(root, "byte_order"), "LittleEndian");
    EXPECT_EQ(v.attr(root, "header_type"), "UInt64");
    EXPECT_EQ(v.header.rfind("<?xml version=\"1.0\"?>\n", 0), 0u);
    const std::string piece = v.tag("Piece");
    EXPECT_EQ(v.attr(piece, "NumberOfPoints"), "5");
    EXPECT_EQ(v.attr(piece, "NumberOfVerts"), "5");

    const std::vector<std::string> pd = v.arrays("PointData");
    std::vector<std::string> names;
    for (const auto& t : pd) {
        names.push_back(v.attr(t, "Name"));
        EXPECT_EQ(v.attr(t, "format"), "appended");
    }
    EXPECT_EQ(names, (std::vector<std::string>{"id", "radius", "velocity", "angular_velocity", "displacement", "force",
                                               "contacts"}));
    EXPECT_EQ(v.attr(v.find_array("PointData", "id"), "type"), "Int64");
    EXPECT_EQ(v.attr(v.find_array("PointData", "contacts"), "type"), "Int32");
    EXPECT_EQ(v.attr(v.find_array("PointData", "velocity"), "NumberOfComponents"), "3");

    // the data: points sorted by id
    const auto id = v.values<int64_t>(v.find_array("PointData", "id"), 5);
    EXPECT_EQ(id, (std::vector<int64_t>{10, 20, 30, 40, 50}));
    // array index of ids 10..50: 1, 3, 0, 4, 2; touching rows: (0,1), (1,2), (2,4); walls: 1, 1
    const auto contacts = v.values<int32_t>(v.find_array("PointData", "contacts"), 5);
    EXPECT_EQ(contacts, (std::vector<int32_t>{4, 0, 1, 1, 2}));
    const auto radius = v.values<double>(v.find_array("PointData", "radius"), 5);
    EXPECT_EQ(radius[0], sys.balls.radius[1]);
    EXPECT_EQ(radius[4], sys.balls.radius[2]);
    const auto disp = v.values<double>(v.find_array("PointData", "displacement"), 15);
    for (int p = 0; p < 5; ++p) {
        EXPECT_DOUBLE_EQ(disp[3 * p], 0.5);
        EXPECT_EQ(disp[3 * p + 1], 0);
        EXPECT_EQ(disp[3 * p + 2], 0);
    }
    const auto force = v.values<double>(v.find_array("PointData", "force"), 15);
    EXPECT_EQ(force[3 * 1 + 2], -3.0);  // id 20 is array index 3
    const auto omega = v.values<double>(v.find_array("PointData", "angular_velocity"), 15);
    EXPECT_EQ(omega[3 * 4 + 2], 12.0);  // id 50 is array index 2
    const auto pts = v.values<double>(v.find_array("Points", "Points"), 15);
    EXPECT_EQ(pts[0], sys.balls.x[1]);
    EXPECT_EQ(pts[2], sys.balls.z[1]);
    const auto conn = v.values<int64_t>(v.find_array("Verts", "connectivity"), 5);
    const auto offs = v.values<int64_t>(v.find_array("Verts", "offsets"), 5);
    EXPECT_EQ(conn, (std::vector<int64_t>{0, 1, 2, 3, 4}));
    EXPECT_EQ(offs, (std::vector<int64_t>{1, 2, 3, 4, 5}));
    EXPECT_NE(v.header.find("Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">0.125<"), std::string::npos);
}

TEST(Vtk, ParticlesDoNotDependOnArrayOrder) {
    dem::DemSystem a = small_system();
    dem::DemSystem b;  // the same balls in reverse array order, no contacts
    b.time = a.time, b.step_index = a.step_index;
    for (int k = 4; k >= 0; --k)
        b.balls.add(a.balls.id[k], a.balls.position(k), a.balls.velocity(k), a.balls.angular_velocity(k),
                    a.balls.radius[k], 2500);
    a.contacts = {};
    a.wall_contacts = {};
    for (int k = 0; k < 5; ++k) a.balls.x0[k] = a.balls.x[k], a.balls.fz[k] = 0;
    EXPECT_EQ(io::particles_vtp(a), io::particles_vtp(b));
}

TEST(Vtk, EmptySystem) {
    const Vtp v(io::particles_vtp(dem::DemSystem{}));
    EXPECT_EQ(v.attr(v.tag("Piece"), "NumberOfPoints"), "0");
    EXPECT_TRUE(v.values<int64_t>(v.find_array("PointData", "id"), 0).empty());
    const Vtp c(io::contacts_vtp(dem::DemSystem{}));
    EXPECT_EQ(c.attr(c.tag("Piece"), "NumberOfLines"), "0");
}

TEST(Vtk, ContactsOneLinePerTouchingPair) {
    const dem::DemSystem sys = small_system();
    const Vtp v(io::contacts_vtp(sys));
    const std::string piece = v.tag("Piece");
    EXPECT_EQ(v.attr(piece, "NumberOfLines"), "3");
    EXPECT_EQ(v.attr(piece, "NumberOfPoints"), "6");
    EXPECT_EQ(v.attr(v.tag("VTKFile"), "byte_order"), "LittleEndian");
    const auto fn = v.values<double>(v.find_array("CellData", "normal_force"), 3);
    const auto ids = v.values<int64_t>(v.find_array("CellData", "ids"), 6);
    // rows by ids: (0,1) = (30,10) 1.5, (1,2) = (10,50) 2.5, (2,4) = (50,40) 3.5; sorted by smaller id
    EXPECT_EQ(ids, (std::vector<int64_t>{10, 30, 10, 50, 40, 50}));
    EXPECT_EQ(fn, (std::vector<double>{1.5, 2.5, 3.5}));
    const auto pts = v.values<double>(v.find_array("Points", "Points"), 18);
    EXPECT_EQ(pts[0], sys.balls.x[1]);  // line 0 starts at id 10 (index 1)
    EXPECT_EQ(pts[3], sys.balls.x[0]);  // and ends at id 30 (index 0)
    EXPECT_EQ(v.values<int64_t>(v.find_array("Lines", "offsets"), 3), (std::vector<int64_t>{2, 4, 6}));
    EXPECT_EQ(v.values<int64_t>(v.find_array("Lines", "connectivity"), 6), (std::vector<int64_t>{0, 1, 2, 3, 4, 5}));
}

// ---------------------------------------------------------------------------------------------
// PvdIndex

TEST(Pvd, AddTruncateReadRoundTrip) {
    TempDir dir;
    const std::string path = dir.file("particles.pvd");
    EXPECT_TRUE(io::PvdIndex::read(path).empty());  // missing file: empty

    io::PvdIndex pvd;
    const double t1 = 0.1 + 0.2;  // not 0.3: the bits must survive
    pvd.add(0.0, "vtk/particles_000000.vtp");
    pvd.add(t1, "vtk/particles_000100.vtp");
    pvd.add(0.5, "vtk/particles_000200.vtp");
    pvd.add(0.75, "vtk/a&b <\"odd\">.vtp");
    pvd.add(0.5, "vtk/particles_000200.vtp");  // rewritten: listed once
    ASSERT_EQ(pvd.size(), 4u);
    pvd.write(path);
    EXPECT_EQ(dir.listing(), std::vector<std::string>{"particles.pvd"});

    const std::string text = io::read_file(path);
    EXPECT_NE(text.find("<VTKFile type=\"Collection\""), std::string::npos);
    EXPECT_NE(text.find("timestep=\"0.30000000000000004\""), std::string::npos);

    io::PvdIndex back = io::PvdIndex::read(path);
    ASSERT_EQ(back.size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) {
        EXPECT_EQ(bits(back.entries()[k].time), bits(pvd.entries()[k].time));
        EXPECT_EQ(back.entries()[k].file, pvd.entries()[k].file);
    }
    EXPECT_EQ(back.text(), text);

    back.truncate_after(0.5);  // keeps the entry at exactly 0.5
    ASSERT_EQ(back.size(), 3u);
    EXPECT_EQ(back.entries().back().file, "vtk/particles_000200.vtp");
    back.truncate_after(t1);
    ASSERT_EQ(back.size(), 2u);
    back.add(0.4, "vtk/particles_000150.vtp");
    back.write(path);
    const io::PvdIndex again = io::PvdIndex::read(path);
    ASSERT_EQ(again.size(), 3u);
    EXPECT_EQ(again.entries()[2].time, 0.4);
    EXPECT_EQ(again.entries()[1].time, t1);
    back.truncate_after(-1);
    EXPECT_TRUE(back.empty());
}

TEST(Pvd, ReadsParaViewStyleFile) {
    TempDir dir;
    const std::string path = dir.file("x.pvd");
    io::write_file_atomic(path,
                          "<?xml version=\"1.0\"?>\n<VTKFile type='Collection' version='0.1'>\n<Collection>\n"
                          "  <DataSet part=\"0\" file='a.vtp' timestep = \"1e-3\" />\n"
                          "  <DataSet\n timestep=\"2\"\n file=\"b.vtp\"></DataSet>\n"
                          "</Collection>\n</VTKFile>\n");
    const io::PvdIndex p = io::PvdIndex::read(path);
    ASSERT_EQ(p.size(), 2u);
    EXPECT_EQ(p.entries()[0].time, 1e-3);
    EXPECT_EQ(p.entries()[0].file, "a.vtp");
    EXPECT_EQ(p.entries()[1].time, 2.0);
    EXPECT_EQ(p.entries()[1].file, "b.vtp");

    io::write_file_atomic(path, "not a pvd");
    EXPECT_THROW(io::PvdIndex::read(path), std::runtime_error);
}
