#include "common/core/memory.hpp"

#include <malloc.h>

#include <cstdlib>
#include <algorithm>
#include <initializer_list>
#include <vector>

namespace omnislam::memory {

bool keep_freed_memory() {
  for (const char* v : {"MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_ARENA_MAX", "GLIBC_TUNABLES"})
    if (std::getenv(v) != nullptr) return true;
  constexpr int kMmapThreshold = 32 << 20;  // glibc's largest (HEAP_MAX_SIZE / 2 on 64-bit)
  constexpr int kTrimThreshold = 256 << 20;
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, kMmapThreshold) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, kTrimThreshold) == 1;
  const bool arena_ok = mallopt(M_ARENA_MAX, 1) == 1;
  return mmap_ok && trim_ok && arena_ok;
}

void prefault_heap(std::size_t bytes) {
  constexpr std::size_t kBlock = 8u << 20;  // below the mmap threshold of keep_freed_memory()
  std::vector<void*> blocks;
  for (std::size_t done = 0; done < bytes; done += kBlock) {
    const std::size_t n = std::min(kBlock, bytes - done);
    auto* p = static_cast<volatile unsigned char*>(std::malloc(n));
    if (p == nullptr) break;
    for (std::size_t i = 0; i < n; i += 4096) p[i] = 0;
    p[n - 1] = 0;
    blocks.push_back(const_cast<unsigned char*>(p));
  }
  for (auto it = blocks.rbegin(); it != blocks.rend(); ++it) std::free(*it);
}

}  // namespace omnislam::memory
