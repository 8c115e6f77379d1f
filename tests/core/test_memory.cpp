// common/core/memory.hpp against glibc's own accounting (mallinfo2): with
// the user's setting in the environment nothing changes (a large block is
// still mmap()ed); after keep_freed_memory() a block of the same size comes
// from the heap, and freed blocks stay in the process. Its own executable:
// the settings are process-wide and cannot be undone.
#include <malloc.h>
#include <sys/resource.h>

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

#include "common/core/memory.hpp"

namespace omnislam {
namespace {

constexpr std::size_t kBlock = 8u << 20;  // above glibc's default mmap threshold, below 32 MiB

void* touched(std::size_t n) {
  void* p = std::malloc(n);
  if (p) std::memset(p, 1, n);
  return p;
}

TEST(Memory, KeepFreedMemoryServesLargeBlocksFromTheHeapAndKeepsThem) {
  // The user's setting wins: nothing is changed, and an 8 MiB block is mmap()ed
  // (kept allocated: freeing it would raise glibc's dynamic threshold).
  ASSERT_EQ(setenv("MALLOC_TRIM_THRESHOLD_", "131072", 1), 0);
  EXPECT_TRUE(memory::keep_freed_memory());
  const auto before = mallinfo2().hblks;
  void* mapped = touched(kBlock);
  ASSERT_NE(mapped, nullptr);
  EXPECT_EQ(mallinfo2().hblks, before + 1) << "glibc's default: a block of 8 MiB is its own mapping";
  ASSERT_EQ(unsetenv("MALLOC_TRIM_THRESHOLD_"), 0);

  // Ours: the same size from the heap, and after free() the memory stays.
  ASSERT_TRUE(memory::keep_freed_memory());
  void* blocks[3];
  for (auto& b : blocks) {
    b = touched(kBlock);
    ASSERT_NE(b, nullptr);
  }
  EXPECT_EQ(mallinfo2().hblks, before + 1) << "the three new blocks are heap blocks, not mappings";
  const auto arena_with = mallinfo2().arena;
  for (auto& b : blocks) std::free(b);
  const auto after = mallinfo2();
  EXPECT_EQ(after.arena, arena_with) << "the heap was trimmed: freed memory went back to the kernel";
  EXPECT_GE(after.fordblks, 3 * kBlock) << "the freed blocks are free heap memory for the next frame";
  std::free(mapped);
}

// prefault_heap leaves that much touched, free heap memory, and the next
// image-sized allocations come out of it: the heap does not grow (no fresh
// pages), and the process's page-fault count stays flat while they are touched.
TEST(Memory, PrefaultHeapLeavesTouchedMemoryTheNextBuffersReuse) {
  ASSERT_TRUE(memory::keep_freed_memory());
  constexpr std::size_t kBytes = 64u << 20;  // more than any earlier test left free
  memory::prefault_heap(kBytes);
  const auto after_prefault = mallinfo2();
  EXPECT_GE(after_prefault.fordblks, kBytes);
  auto faults = [] {
    struct rusage u {};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_minflt;
  };
  const long faults_before = faults();
  void* blocks[6];
  for (auto& b : blocks) {
    b = touched(kBlock);
    ASSERT_NE(b, nullptr);
  }
  const long faults_after = faults();
  EXPECT_EQ(mallinfo2().arena, after_prefault.arena) << "the heap grew: the blocks did not reuse the touched memory";
  // Touching 48 MiB of fresh memory would be 12288 faults; a few stray ones are allowed.
  EXPECT_LT(faults_after - faults_before, 64) << "the blocks' pages were not resident";
  for (auto& b : blocks) std::free(b);
}

}  // namespace
}  // namespace omnislam
