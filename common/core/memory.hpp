// Heap settings for the processes that handle large per-frame buffers
// (images, LiDAR scans, image pyramids, OpenCV's scratch).
//
// glibc's malloc serves a block of 128 KiB or more with its own mmap() (the
// threshold rises only after such a block is freed) and gives freed memory
// at the top of a heap back to the kernel once more than twice that is free
// there. A tracker of a 1616x1232 camera allocates and frees megabytes per
// frame (the received image, ORB's scale pyramid, FAST's and KLT's scratch):
// each time the kernel hands out fresh pages, and every first touch of a
// page is a page fault: ~10.5 us each on the 2-core VM of the benchmarks
// (a 256 MiB anonymous mapping touched page by page). Measured live on the
// full-size ladybug5 at 6 Hz (`tools/bench-pipeline --modes live --config
// deploy/tracker-realtime.yaml`, page faults of the services in the first
// 0.5 s after the replay started, `perf record -e page-faults`): glibc's
// defaults 13 400-22 300 (the trackers 8 900-18 800, ~150 ms of CPU across
// six), with keep_freed_memory() and prefault_heap() in the services
// 1 310-1 320; frame 0 publish -> pose 133-414 ms vs 59-70 ms, the p99 of
// the 30 frames 133-414 ms vs 76-80 ms
// (docs/bench-pipeline.md, "Start-up without page faults").
#pragma once

#include <cstddef>

namespace omnislam::memory {

/// Keeps freed memory in the process for reuse: blocks below 32 MiB come
/// from the heap instead of mmap(), a heap is trimmed only when 256 MiB are
/// free at its top, and every thread allocates from one arena (glibc gives
/// each new thread its own; DDS receive and decode threads would then fault
/// in memory of their own instead of reusing what prefault_heap() touched;
/// the services allocate little concurrently). The process's resident
/// memory then stays at its working set's peak instead of shrinking and
/// being faulted in again. Call once at the start of main(), before large
/// allocations. A setting the user made for glibc in the environment
/// (MALLOC_MMAP_THRESHOLD_, MALLOC_TRIM_THRESHOLD_, MALLOC_ARENA_MAX, or
/// any GLIBC_TUNABLES) wins: then none is changed. Returns false when glibc
/// refused a setting.
bool keep_freed_memory();

/// Touches `bytes` of heap memory (in blocks below the mmap threshold) and
/// frees it again: after keep_freed_memory() the pages stay in the process,
/// so the first image-sized buffers of a run reuse them instead of
/// faulting. A page fault costs ~10 us on the 2-core VM of the benchmarks
/// (`tools/bench-pipeline`), and a full-size tracker faulted in ~2900
/// pages (11 MiB) during its first three frames: ~30 ms of CPU each, six
/// trackers on two cores, when the replayer's and the trackers' first
/// frames arrive at once. A service calls it once it knows its sizes, before
/// it reports ready.
void prefault_heap(std::size_t bytes);

}  // namespace omnislam::memory
