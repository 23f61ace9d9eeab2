#include "topple/io/particles_csv.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <numeric>
#include <vector>

#include "topple/io/atomic_file.h"

namespace topple::io {

std::string particles_csv(const dem::Particles& b) {
    const std::size_t n = b.size();
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return b.id[p] != b.id[q] ? b.id[p] < b.id[q] : p < q; });

    fmt::memory_buffer out;
    out.reserve(64 + n * 12 * 24);
    auto it = std::back_inserter(out);
    fmt::format_to(it, "{}\n", particles_csv_header);
    // {:.17g} is printf's %.17g: 17 significant digits are enough for every double to read back exactly
    for (const std::size_t k : order) {
        fmt::format_to(it, "{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{}\n",
                       b.id[k], b.x[k], b.y[k], b.z[k], b.radius[k], b.density[k], b.vx[k], b.vy[k], b.vz[k],
                       b.wx[k], b.wy[k], b.wz[k], b.is_fixed(k) ? 1 : 0);
    }
    return fmt::to_string(out);
}

void write_particles_csv(const std::string& path, const dem::Particles& balls) {
    write_file_atomic(path, particles_csv(balls));
}

std::string cracks_csv(const std::vector<dem::Crack>& cracks) {
    fmt::memory_buffer out;
    auto it = std::back_inserter(out);
    fmt::format_to(it, "{}\n", cracks_csv_header);
    for (const dem::Crack& c : cracks) {
        fmt::format_to(it, "{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{},{},{:.17g}\n",
                       c.step, c.time, c.gravity / 9.81, c.x, c.y, c.z, c.nx, c.ny, c.nz, c.radius,
                       c.mode == dem::CrackMode::tension ? "tension" : "shear",
                       c.site == dem::CrackSite::matrix ? "matrix" : "joint", c.id1, c.id2, c.energy);
    }
    return fmt::to_string(out);
}

void write_cracks_csv(const std::string& path, const std::vector<dem::Crack>& cracks) {
    write_file_atomic(path, cracks_csv(cracks));
}

}  // namespace topple::io
