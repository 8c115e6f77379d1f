// libFuzzer target: the pose optimiser's resume state file reader
// (services/pose_optimiser/resume_state.cpp read_resume_state, through an
// in-memory file): what a restarted optimiser reads at start.
#include <cstddef>
#include <cstdint>

#include "services/pose_optimiser/resume_state.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  static fuzz::MemFile file;
  (void)optimiser::read_resume_state(file.write({data, size}));
  return 0;
}
