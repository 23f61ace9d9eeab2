#include "topple/io/checkpoint.h"

#include <xxhash.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <new>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "topple/io/atomic_file.h"

namespace topple::io {
namespace {

constexpr char kMagic[8] = {'T', 'O', 'P', 'P', 'L', 'E', 'C', 'K'};
constexpr std::size_t kHeaderSize = 8 + 4 + 8 + 8;

/// The payload, streamed to the file with its running XXH64 (the same hash as over the whole payload at
/// once), so that the checkpoint is never held in memory: its size and hash go into the header at the end.
class Writer {
public:
    explicit Writer(AtomicFileWriter& file) : file_(file), hash_(XXH64_createState()) {
        if (hash_ == nullptr) throw std::bad_alloc();
        XXH64_reset(hash_, 0);
    }
    ~Writer() { XXH64_freeState(hash_); }
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;

    template <typename T>
    void put(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        bytes(&v, sizeof(T));
    }
    template <typename T, typename A>
    void put_vec(const std::vector<T, A>& v) {
        put<uint64_t>(v.size());
        if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
    }
    void put_str(const std::string& s) {
        put<uint64_t>(s.size());
        bytes(s.data(), s.size());
    }
    uint64_t size() const { return size_; }
    uint64_t hash() const { return XXH64_digest(hash_); }

private:
    void bytes(const void* p, std::size_t n) {
        file_.write(std::string_view(static_cast<const char*>(p), n));
        XXH64_update(hash_, p, n);
        size_ += n;
    }
    AtomicFileWriter& file_;
    XXH64_state_t* hash_;
    uint64_t size_ = 0;
};

/// The payload read from the file as it is parsed (never held whole in memory beside the state it
/// becomes). `remaining` bytes are left; a length that exceeds them is refused before anything is
/// allocated for it.
class Reader {
public:
    Reader(std::FILE* file, uint64_t size, std::string path) : file_(file), remaining_(size), path_(std::move(path)) {}
    template <typename T>
    T get() {
        T v;
        bytes(&v, sizeof(T));
        return v;
    }
    template <typename T, typename A>
    void get_vec(std::vector<T, A>& v) {
        const uint64_t n = get<uint64_t>();
        if (n > remaining_ / sizeof(T)) fail("an array is longer than the file");
        v.resize(n);
        if (n) bytes(v.data(), n * sizeof(T));
    }
    std::string get_str() {
        const uint64_t n = get<uint64_t>();
        need(n);
        std::string s(n, '\0');
        bytes(s.data(), n);
        return s;
    }
    bool done() const { return remaining_ == 0; }
    [[noreturn]] void fail(const std::string& why) const {
        throw std::runtime_error("checkpoint " + path_ + " is corrupt: " + why);
    }

private:
    void need(uint64_t n) const {
        if (remaining_ < n) fail("it ends early");
    }
    void bytes(void* p, std::size_t n) {
        need(n);
        if (std::fread(p, 1, n, file_) != n) fail("it ends early");
        remaining_ -= n;
    }
    std::FILE* file_;
    uint64_t remaining_;
    std::string path_;
};

/// An open file, closed on every way out.
struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// One list of the state's columns, used by both directions, so writer and reader cannot drift apart.
template <typename Io, typename Sys>
void particle_columns(Io&& io, Sys& s) {
    auto& p = s.balls;
    io(p.id), io(p.x), io(p.y), io(p.z), io(p.vx), io(p.vy), io(p.vz), io(p.wx), io(p.wy), io(p.wz);
    io(p.fx), io(p.fy), io(p.fz), io(p.tx), io(p.ty), io(p.tz), io(p.radius), io(p.density), io(p.mass), io(p.inv_mass);
    io(p.inv_inertia), io(p.x0), io(p.y0), io(p.z0);
    io(p.joint_slab);  // the balls' slabs of the joint sets: which law a new pair gets (PHYSICS.md 4.4)
    io(s.contacts.i), io(s.contacts.j), io(s.contacts.sx), io(s.contacts.sy), io(s.contacts.sz);
    io(s.wall_contacts.ball), io(s.wall_contacts.wall), io(s.wall_contacts.sx), io(s.wall_contacts.sy);
    io(s.wall_contacts.sz);
    io(s.ref_x), io(s.ref_y), io(s.ref_z), io(s.wall_travel);
    // The output of the last force evaluation: the next step does not need it (it recomputes every
    // force), but a summary or a series row written before that step does.
    io(s.contacts.normal_force), io(s.contacts.second_force), io(s.first_side);
    io(s.wall_contacts.fx), io(s.wall_contacts.fy), io(s.wall_contacts.fz), io(s.wall_contacts.mx);
    io(s.wall_contacts.my), io(s.wall_contacts.mz), io(s.wall_contacts.normal_force);
    // Bonds, joint rows (state and the last evaluation's j sides) and the cracks so far.
    io(s.bonds.i), io(s.bonds.j);
    for (auto* column : s.bonds.load_columns()) io(*column);
    io(s.bonds.tensile_strength), io(s.bonds.cohesion);
    io(s.bonds.second_force);
    io(s.joints.i), io(s.joints.j), io(s.joints.set), io(s.joints.active), io(s.joints.state);
    io(s.joints.njx), io(s.joints.njy), io(s.joints.njz), io(s.joints.area), io(s.joints.reach2);
    io(s.joints.second_force);
    io(s.cracks);
    // Rolling moments (empty columns without rolling resistance).
    io(s.contacts.mrx), io(s.contacts.mry), io(s.contacts.mrz);
    io(s.wall_contacts.mrx), io(s.wall_contacts.mry), io(s.wall_contacts.mrz);
    // The fluid's loads per ball, frozen since the last exchange (empty columns without a fluid).
    for (auto* column : s.external.columns()) io(*column);
}

}  // namespace

void write_checkpoint(const std::string& path, const std::string& case_toml, const RunCounters& counters,
                      const std::string& scenario_state, const dem::DemSystem& s,
                      const std::vector<double>& fluid_state) {
    AtomicFileWriter file(path);
    file.write(std::string(kHeaderSize, '\0'));  // filled in below, once the payload's size and hash are known
    Writer w(file);
    w.put_str(case_toml);
    w.put(counters);
    w.put_str(scenario_state);
    w.put_vec(fluid_state);
    w.put(s.step_index), w.put(s.time), w.put(s.dt), w.put(s.rebuilds), w.put(s.energy_ledger);
    w.put(s.settings.gravity);
    particle_columns([&](const auto& v) { w.put_vec(v); }, s);
    w.put<uint64_t>(s.walls.size());
    for (const dem::Wall& wall : s.walls) {
        w.put_str(wall.name);
        w.put(wall.point), w.put(wall.velocity), w.put(wall.force), w.put(wall.work);
    }
    std::string header(kMagic, 8);
    const uint32_t version = kCheckpointVersion;
    const uint64_t size = w.size();
    const uint64_t hash = w.hash();
    header.append(reinterpret_cast<const char*>(&version), 4);
    header.append(reinterpret_cast<const char*>(&size), 8);
    header.append(reinterpret_cast<const char*>(&hash), 8);
    file.write_at(0, header);
    file.commit();
}

Checkpoint read_checkpoint(const std::string& path) {
    File file(std::fopen(path.c_str(), "rb"));
    if (!file) throw std::runtime_error("cannot read " + path);
    char head[kHeaderSize];
    const std::size_t got = std::fread(head, 1, kHeaderSize, file.get());
    if (got < kHeaderSize || std::memcmp(head, kMagic, 8) != 0)
        throw std::runtime_error(path + " is not a Topple checkpoint (no TOPPLECK header)");
    uint32_t version;
    uint64_t size, hash;
    std::memcpy(&version, head + 8, 4);
    std::memcpy(&size, head + 12, 8);
    std::memcpy(&hash, head + 20, 8);
    if (version != kCheckpointVersion)
        throw std::runtime_error(path + " is a checkpoint of format version " + std::to_string(version) +
                                 "; this topple reads version " + std::to_string(kCheckpointVersion));
    // The checksum over the whole payload first, in pieces, so that a damaged file is refused for what it
    // is before any of it is parsed; then the payload again from the start, parsed as it is read.
    std::vector<char> piece(std::size_t{1} << 20);
    XXH64_state_t* state = XXH64_createState();
    if (state == nullptr) throw std::bad_alloc();
    XXH64_reset(state, 0);
    uint64_t payload = 0;
    for (std::size_t n; (n = std::fread(piece.data(), 1, piece.size(), file.get())) > 0; payload += n)
        XXH64_update(state, piece.data(), n);
    const uint64_t digest = XXH64_digest(state);
    XXH64_freeState(state);
    if (payload != size)
        throw std::runtime_error(path + " is truncated or padded: payload " + std::to_string(payload) +
                                 " bytes, header says " + std::to_string(size));
    if (digest != hash) throw std::runtime_error(path + " is corrupt: checksum mismatch");
    piece = {};
    if (std::fseek(file.get(), static_cast<long>(kHeaderSize), SEEK_SET) != 0)
        throw std::runtime_error("cannot read " + path);

    Reader r(file.get(), size, path);
    Checkpoint c;
    c.case_toml = r.get_str();
    c.counters = r.get<RunCounters>();
    c.scenario_state = r.get_str();
    r.get_vec(c.fluid_state);
    dem::DemSystem& s = c.system;
    s.step_index = r.get<long long>();
    s.time = r.get<double>();
    s.dt = r.get<double>();
    s.rebuilds = r.get<long long>();
    s.energy_ledger = r.get<dem::EnergyLedger>();
    s.settings.gravity = r.get<Vec3>();
    particle_columns([&](auto& v) { r.get_vec(v); }, s);
    const uint64_t nwalls = r.get<uint64_t>();
    if (nwalls > 1000000) r.fail("implausible wall count");
    s.walls.resize(nwalls);
    for (dem::Wall& wall : s.walls) {
        wall.name = r.get_str();
        wall.point = r.get<Vec3>(), wall.velocity = r.get<Vec3>(), wall.force = r.get<Vec3>();
        wall.work = r.get<double>();
    }
    if (!r.done()) r.fail("trailing bytes");
    // Consistency of the columns: every per-ball array has the same length, pair indices are in range.
    const std::size_t n = s.balls.id.size();
    for (const auto* v : {&s.balls.x, &s.balls.vz, &s.balls.radius, &s.balls.inv_inertia, &s.ref_z})
        if (v->size() != n) r.fail("ball arrays of different lengths");
    for (const auto* column : s.external.columns())
        if (column->size() != (s.external.active() ? n : 0)) r.fail("external load columns of the wrong length");
    if (n == 0 ? !s.balls.joint_slab.empty() : s.balls.joint_slab.size() % n != 0)
        r.fail("joint slab indices that are not a whole number per ball");
    for (uint32_t k : s.contacts.i)
        if (k >= n) r.fail("contact index out of range");
    for (uint32_t k : s.contacts.j)
        if (k >= n) r.fail("contact index out of range");
    const std::size_t rows = s.contacts.i.size();
    if (s.contacts.j.size() != rows || s.contacts.sx.size() != rows || s.contacts.normal_force.size() != rows ||
        s.contacts.second_force.size() != rows || s.first_side.size() != n)
        r.fail("contact arrays of different lengths");
    for (uint32_t k : s.wall_contacts.ball)
        if (k >= n) r.fail("wall contact index out of range");
    for (uint32_t k : s.wall_contacts.wall)
        if (k >= nwalls) r.fail("wall contact index out of range");
    const std::size_t wrows = s.wall_contacts.ball.size();
    for (const auto* v : {&s.wall_contacts.sx, &s.wall_contacts.fx, &s.wall_contacts.mz, &s.wall_contacts.normal_force})
        if (v->size() != wrows) r.fail("wall contact arrays of different lengths");
    if (s.wall_contacts.wall.size() != wrows) r.fail("wall contact arrays of different lengths");
    const std::size_t bonds = s.bonds.i.size();
    for (const SoaVector<uint32_t>* v : {&s.bonds.i, &s.bonds.j})
        for (uint32_t k : *v)
            if (k >= n) r.fail("bond index out of range");
    bool columns_ok = true;
    for (const SoaVector<double>* v : s.bonds.load_columns()) columns_ok = columns_ok && v->size() == bonds;
    if (s.bonds.j.size() != bonds || !columns_ok || s.bonds.tensile_strength.size() != bonds ||
        s.bonds.cohesion.size() != bonds || s.bonds.second_force.size() != bonds)
        r.fail("bond arrays of different lengths");
    const std::size_t jrows = s.joints.i.size();
    for (const SoaVector<uint32_t>* v : {&s.joints.i, &s.joints.j})
        for (uint32_t k : *v)
            if (k >= n) r.fail("joint contact index out of range");
    for (const auto* v : {&s.joints.njx, &s.joints.njy, &s.joints.njz, &s.joints.area, &s.joints.reach2})
        if (v->size() != jrows) r.fail("joint contact arrays of different lengths");
    if (s.joints.j.size() != jrows || s.joints.set.size() != jrows || s.joints.active.size() != jrows ||
        s.joints.state.size() != jrows || s.joints.second_force.size() != jrows)
        r.fail("joint contact arrays of different lengths");
    return c;
}

}  // namespace topple::io
