// Heap settings for the processes that handle large per-frame buffers
// (images, LiDAR scans, image pyramids, OpenCV's scratch).
//
// glibc's malloc serves a block of 128 KiB or more with its own mmap() (the
// threshold rises only after such a block is freed) and gives freed memory
// at the top of a heap back to the kernel once more than twice that is free
// there. A tracker of a 1616x1232 camera allocates and frees megabytes per
// frame (the received image, ORB's scale pyramid, FAST's and KLT's scratch):
// each time the kernel hands out fresh pages, and every first touch of a
// page is a page fault. Measured (`omnislam-tracker-reference` on the 5 s
// ladybug5 x1 sequence, camera 0, deploy/tracker-realtime.yaml, thread CPU,
// three alternating pairs of runs, off = GLIBC_TUNABLES set): frame 0 21-22
// vs 16-19 ms, frame 1 36-38 vs 33-34 ms, later frames unchanged (15.1-15.5
// ms); the live bench's peak RSS unchanged (docs/tracker.md, "Start-up").
#pragma once

namespace omnislam::memory {

/// Keeps freed memory in the process for reuse: blocks below 32 MiB come
/// from the heap instead of mmap(), and a heap is trimmed only when 256 MiB
/// are free at its top. The process's resident memory then stays at its
/// working set's peak instead of shrinking and being faulted in again.
/// Call once at the start of main(), before large allocations. Does nothing
/// when the user set either setting for glibc (MALLOC_MMAP_THRESHOLD_,
/// MALLOC_TRIM_THRESHOLD_ or GLIBC_TUNABLES in the environment): theirs
/// wins. Returns false when glibc refused a setting.
bool keep_freed_memory();

}  // namespace omnislam::memory
