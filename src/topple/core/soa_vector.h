#pragma once
// The arrays of the structure-of-arrays stores (the balls' properties, the contact, bond and joint tables'
// columns): a std::vector whose large buffers start at staggered offsets within a 4 KiB page.
//
// Why. The hot loops read and write a dozen or more arrays at the same index (step()'s kick and drift
// touches 22 ball arrays, the gather 16). Buffers from malloc's mmap path all start at the same offset
// in their page, so element b of every array falls in the same L1 set (64 sets of 64 B, 8 ways: a 4 KiB
// stride per way) and its loads alias its stores at 4 KiB distance. With more streams than ways the
// lines evict each other on every ball. Measured on the paper-scale slope after a resume (every array
// allocated at once, all at page offset 16): the kick-drift pass took 112 ns per ball against 21 ns in a
// fresh run whose arrays had grown apart, and a stand-alone copy of the loop ran 10x faster with the
// offsets staggered (docs/BENCHMARKS.md "Staggered columns"). Offsets change where data lives, never
// what is computed: results keep their bits.
#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

namespace topple {

namespace detail {
inline constexpr std::size_t kPage = 4096;
inline constexpr std::size_t kLine = 64;
/// Buffers smaller than this are not staggered (only aligned to a cache line): their lines fit in L1 whatever
/// the offset.
inline constexpr std::size_t kStaggerMinBytes = 16 * 1024;
/// The next buffer's offset in its page: successive buffers step 5 cache lines (5 is coprime with the
/// page's 64 lines, so 64 successive buffers all start in different sets).
std::size_t next_stagger_offset() noexcept;
}  // namespace detail

template <class T>
struct StaggeredAllocator {
    using value_type = T;
    // Every buffer starts on a cache line: the staggered offsets are multiples of one, and a small buffer is
    // allocated so. That covers T's own alignment (BallKinematics wants 32 bytes, more than plain new's 16).
    static_assert(alignof(T) <= detail::kLine, "a column's element must not need more than a cache line's alignment");
    static constexpr std::align_val_t kSmallAlignment{detail::kLine};
    StaggeredAllocator() noexcept = default;
    template <class U>
    StaggeredAllocator(const StaggeredAllocator<U>&) noexcept {}

    T* allocate(std::size_t n) {
        const std::size_t bytes = n * sizeof(T);
        if (bytes < detail::kStaggerMinBytes) return static_cast<T*>(::operator new(bytes, kSmallAlignment));
        const std::size_t offset = detail::next_stagger_offset();
        char* page = static_cast<char*>(::operator new(bytes + offset, std::align_val_t{detail::kPage}));
        return reinterpret_cast<T*>(page + offset);
    }
    void deallocate(T* p, std::size_t n) noexcept {
        if (n * sizeof(T) < detail::kStaggerMinBytes) {
            ::operator delete(p, kSmallAlignment);
            return;
        }
        char* bytes = reinterpret_cast<char*>(p);
        const std::size_t offset = reinterpret_cast<std::uintptr_t>(bytes) % detail::kPage;
        ::operator delete(bytes - offset, std::align_val_t{detail::kPage});
    }
    template <class U>
    bool operator==(const StaggeredAllocator<U>&) const noexcept {
        return true;
    }
    template <class U>
    bool operator!=(const StaggeredAllocator<U>&) const noexcept {
        return false;
    }
};

/// A column of a structure-of-arrays store (see above).
template <class T>
using SoaVector = std::vector<T, StaggeredAllocator<T>>;

}  // namespace topple
