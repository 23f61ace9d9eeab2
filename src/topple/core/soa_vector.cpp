#include "topple/core/soa_vector.h"

#include <atomic>

namespace topple::detail {

std::size_t next_stagger_offset() noexcept {
    static std::atomic<std::size_t> count{0};
    const std::size_t k = count.fetch_add(1, std::memory_order_relaxed);
    return (5 * k % (kPage / kLine)) * kLine;
}

}  // namespace topple::detail
