#include "common/transport/backends.hpp"

#include <malloc.h>

#include <cstdlib>
#include <mutex>
#include <string>

namespace omnislam::transport {

namespace {
// Large samples (6 MB images) are allocated and freed several times per frame
// on each side (encode, serdata, received bytes, decoded message). With
// glibc's defaults those blocks are mmapped or trimmed back to the kernel
// after every frame, and the next frame faults every page in again: on this
// class of (virtualised) host that cost ~100 ms per 6 MB sample, 30x the
// copy itself. Keep freed memory in the process instead: blocks up to 32 MB
// come from the heap and the heap is trimmed only above 256 MB free.
// Opt out with OMNISLAM_MALLOC_TUNING=0; glibc's own MALLOC_MMAP_THRESHOLD_ /
// MALLOC_TRIM_THRESHOLD_ environment settings are left as they are.
void tune_allocator_for_large_samples() {
  static std::once_flag once;
  std::call_once(once, [] {
    const char* opt = std::getenv("OMNISLAM_MALLOC_TUNING");
    if (opt && std::string(opt) == "0") return;
    if (std::getenv("MALLOC_MMAP_THRESHOLD_") || std::getenv("MALLOC_TRIM_THRESHOLD_")) return;
#if defined(__GLIBC__)
    mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
#endif
  });
}
}  // namespace


Result<std::unique_ptr<Participant>> create_participant(const TransportConfig& config) {
  if (auto s = config.validate(); !s) return s.error();
  QosLibrary qos = QosLibrary::builtin();
  if (!config.qos_profiles_file.empty()) {
    auto lib = QosLibrary::from_yaml_file(config.qos_profiles_file);
    if (!lib) return lib.error();
    qos = std::move(*lib);
  }
  tune_allocator_for_large_samples();
  switch (config.backend) {
    case Backend::FastDds:
      return create_fastdds_participant(config, std::move(qos));
    case Backend::Cyclone:
      return create_cyclone_participant(config, std::move(qos));
  }
  return fail("unknown backend");
}

}  // namespace omnislam::transport
