// Transparent huge pages for large scratch buffers (Linux; a hint only, elsewhere nothing).
// Faulting fresh memory in 4 KB pages cost a third of some planner passes on the development
// machine (a virtual machine, where a page fault is expensive); 2 MB pages cut the faults 512-fold.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <sys/mman.h>

namespace eigenpack {

// Asks for huge pages over the whole 2 MB pages of [data, data + bytes). Call it before the
// memory is first touched.
inline void adviseHugePages(void* data, size_t bytes) {
#ifdef MADV_HUGEPAGE
    constexpr uintptr_t kHuge = uintptr_t(2) << 20;
    const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) / kHuge * kHuge;
    const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) / kHuge * kHuge;
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
    (void)data;
    (void)bytes;
#endif
}

// std::allocator that advises huge pages for allocations of 4 MB and more (a std::vector's
// storage is advised before its elements are constructed).
template <class T> struct HugePageAllocator {
    using value_type = T;
    HugePageAllocator() = default;
    template <class U> HugePageAllocator(const HugePageAllocator<U>&) noexcept {}
    T* allocate(size_t n) {
        T* p = std::allocator<T>().allocate(n);
        if (n * sizeof(T) >= (size_t(4) << 20)) adviseHugePages(p, n * sizeof(T));
        return p;
    }
    void deallocate(T* p, size_t n) noexcept { std::allocator<T>().deallocate(p, n); }
    template <class U> bool operator==(const HugePageAllocator<U>&) const noexcept { return true; }
};

} // namespace eigenpack
