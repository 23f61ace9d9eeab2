#include "topple/io/particles_csv.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <numeric>
#include <vector>

#include "topple/io/atomic_file.h"

namespace topple::io {

namespace {

// Rows are formatted into a small buffer that goes to the sink whenever it holds this much: the text of a
// whole file is never in memory (docs/BENCHMARKS.md "Memory").
constexpr std::size_t kPieceBytes = std::size_t{64} << 10;

void flush_piece(fmt::memory_buffer& piece, ByteSink& out, bool last) {
    if (!last && piece.size() < kPieceBytes) return;
    out.write(std::string_view(piece.data(), piece.size()));
    piece.clear();
}

}  // namespace

void particles_csv(const dem::Particles& b, ByteSink& out) {
    const std::size_t n = b.size();
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return b.id[p] != b.id[q] ? b.id[p] < b.id[q] : p < q; });

    fmt::memory_buffer piece;
    auto it = std::back_inserter(piece);
    fmt::format_to(it, "{}\n", particles_csv_header);
    // {:.17g} is printf's %.17g: 17 significant digits are enough for every double to read back exactly
    for (const std::size_t k : order) {
        fmt::format_to(it, "{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{}\n",
                       b.id[k], b.x[k], b.y[k], b.z[k], b.radius[k], b.density[k], b.vx[k], b.vy[k], b.vz[k],
                       b.wx[k], b.wy[k], b.wz[k], b.is_fixed(k) ? 1 : 0);
        flush_piece(piece, out, false);
    }
    flush_piece(piece, out, true);
}

std::string particles_csv(const dem::Particles& balls) {
    StringSink text;
    particles_csv(balls, text);
    return std::move(text.text);
}

void write_particles_csv(const std::string& path, const dem::Particles& balls) {
    AtomicFileWriter file(path);
    particles_csv(balls, file);
    file.commit();
}

void cracks_csv(const std::vector<dem::Crack>& cracks, ByteSink& out) {
    fmt::memory_buffer piece;
    auto it = std::back_inserter(piece);
    fmt::format_to(it, "{}\n", cracks_csv_header);
    for (const dem::Crack& c : cracks) {
        fmt::format_to(it, "{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{},{},{:.17g}\n",
                       c.step, c.time, c.gravity / 9.81, c.x, c.y, c.z, c.nx, c.ny, c.nz, c.radius,
                       c.mode == dem::CrackMode::tension ? "tension" : "shear",
                       c.site == dem::CrackSite::matrix ? "matrix" : "joint", c.id1, c.id2, c.energy);
        flush_piece(piece, out, false);
    }
    flush_piece(piece, out, true);
}

std::string cracks_csv(const std::vector<dem::Crack>& cracks) {
    StringSink text;
    cracks_csv(cracks, text);
    return std::move(text.text);
}

void write_cracks_csv(const std::string& path, const std::vector<dem::Crack>& cracks) {
    AtomicFileWriter file(path);
    cracks_csv(cracks, file);
    file.commit();
}

}  // namespace topple::io
