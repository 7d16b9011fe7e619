#include "memory_advice.h"

#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace poise::stage_internal {

void prefault(double* data, Index count) {
#if defined(__linux__)
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t end = begin + static_cast<std::uintptr_t>(count) * sizeof(double);
#if defined(MADV_HUGEPAGE)
  {
    constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
    const std::uintptr_t a = (begin + kHuge - 1) & ~(kHuge - 1), b = end & ~(kHuge - 1);
    if (b > a) madvise(reinterpret_cast<void*>(a), b - a, MADV_HUGEPAGE);
  }
#endif
#if defined(MADV_POPULATE_WRITE)
  {
    const long page = sysconf(_SC_PAGESIZE);
    if (page > 0 && (page & (page - 1)) == 0) {
      const auto kPage = static_cast<std::uintptr_t>(page);
      const std::uintptr_t a = (begin + kPage - 1) & ~(kPage - 1), b = end & ~(kPage - 1);
      if (b > a + 16 * kPage) madvise(reinterpret_cast<void*>(a), b - a, MADV_POPULATE_WRITE);
    }
  }
#endif
#else
  (void)data;
  (void)count;
#endif
}

}  // namespace poise::stage_internal
