#include "topple/io/packing_file.h"

#include <xxhash.h>

#include <cstring>
#include <stdexcept>

#include "topple/io/atomic_file.h"

namespace topple::io {
namespace {

constexpr char kMagic[8] = {'T', 'O', 'P', 'P', 'L', 'E', 'P', 'K'};
constexpr std::size_t kHeaderSize = 8 + 4 + 8 + 8;

template <typename T>
void put(std::string& s, const T& v) {
    s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T, typename A>
void put_column(std::string& s, const std::vector<T, A>& v) {
    s.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

/// Reads the payload in order; any read past its end is a damaged file.
struct Cursor {
    const std::string& bytes;
    std::size_t at;
    const std::string& path;
    template <typename T>
    T get() {
        T v;
        take(&v, sizeof(T));
        return v;
    }
    template <typename T>
    void get_column(std::vector<T>& v, std::size_t n) {
        v.resize(n);
        take(v.data(), n * sizeof(T));
    }
    void take(void* out, std::size_t n) {
        if (n > bytes.size() - at) throw std::runtime_error(path + " is damaged: the payload ends early");
        std::memcpy(out, bytes.data() + at, n);
        at += n;
    }
};

}  // namespace

void write_packing_file(const std::string& path, const std::string& identity, const dem::Particles& balls,
                        double porosity, double coordination, long long steps) {
    std::string payload;
    put<uint64_t>(payload, identity.size());
    payload += identity;
    put(payload, porosity), put(payload, coordination), put(payload, steps);
    put<uint64_t>(payload, balls.size());
    put_column(payload, balls.id);
    for (const SoaVector<double>* v : {&balls.x, &balls.y, &balls.z, &balls.radius, &balls.density, &balls.mass,
                                       &balls.inv_mass, &balls.inv_inertia})
        put_column(payload, *v);
    std::string head(kMagic, 8);
    put(head, kPackingFileVersion);
    put<uint64_t>(head, payload.size());
    put<uint64_t>(head, XXH64(payload.data(), payload.size(), 0));
    write_file_atomic(path, {head, payload});
}

PackingFile read_packing_file(const std::string& path) {
    const std::string bytes = read_file(path);
    if (bytes.size() < kHeaderSize || std::memcmp(bytes.data(), kMagic, 8) != 0)
        throw std::runtime_error(path + " is not a Topple packing file (no TOPPLEPK header)");
    uint32_t version;
    uint64_t size, hash;
    std::memcpy(&version, bytes.data() + 8, 4);
    std::memcpy(&size, bytes.data() + 12, 8);
    std::memcpy(&hash, bytes.data() + 20, 8);
    if (version >= 1 && version < kPackingFileVersion)
        throw PackingFileOutdated(path + " is a packing file of format version " + std::to_string(version) +
                                  "; this topple writes version " + std::to_string(kPackingFileVersion));
    if (version != kPackingFileVersion)
        throw std::runtime_error(path + " is a packing file of format version " + std::to_string(version) +
                                 "; this topple reads version " + std::to_string(kPackingFileVersion));
    if (bytes.size() - kHeaderSize != size)
        throw std::runtime_error(path + " is truncated or padded: payload " + std::to_string(bytes.size() - kHeaderSize) +
                                 " bytes, header says " + std::to_string(size));
    if (XXH64(bytes.data() + kHeaderSize, size, 0) != hash) throw std::runtime_error(path + " is corrupt: checksum mismatch");
    Cursor r{bytes, kHeaderSize, path};
    PackingFile f;
    const uint64_t chars = r.get<uint64_t>();
    if (chars > size) throw std::runtime_error(path + " is damaged: implausible identity length");
    f.identity.resize(chars);
    r.take(f.identity.data(), chars);
    f.porosity = r.get<double>(), f.coordination = r.get<double>(), f.steps = r.get<long long>();
    const uint64_t n = r.get<uint64_t>();
    if (n > size / (9 * sizeof(double))) throw std::runtime_error(path + " is damaged: implausible ball count");
    std::vector<long long> id;
    std::vector<double> x, y, z, radius, density, mass, inv_mass, inv_inertia;
    r.get_column(id, n);
    for (std::vector<double>* v : {&x, &y, &z, &radius, &density, &mass, &inv_mass, &inv_inertia}) r.get_column(*v, n);
    if (r.at != bytes.size()) throw std::runtime_error(path + " is damaged: bytes after the balls");
    // The mass and inertia as the packing left them, not derived again: the overlap reduction
    // (scenario/packing.cpp) recomputes them with r*r*r grouped otherwise than Particles::add does, and a
    // consumer that sums the masses (the slope's bulk density scale) must see the same bits as without the
    // cache (format version 1 derived them again, and a slope from the cache differed from a fresh one).
    for (std::size_t b = 0; b < n; ++b) {
        f.balls.add(id[b], {x[b], y[b], z[b]}, {}, {}, radius[b], density[b]);
        f.balls.mass[b] = mass[b], f.balls.inv_mass[b] = inv_mass[b], f.balls.inv_inertia[b] = inv_inertia[b];
    }
    return f;
}

}  // namespace topple::io
