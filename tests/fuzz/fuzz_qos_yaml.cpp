// libFuzzer target: the QoS profiles reader (common/transport/qos.cpp
// QosLibrary::from_yaml_file, through an in-memory file), then every
// profile it returns looked up by name.
#include <cstddef>
#include <cstdint>

#include "common/transport/qos.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  static fuzz::MemFile file;
  auto lib = transport::QosLibrary::from_yaml_file(file.write({data, size}));
  if (lib)
    for (const auto& [name, profile] : lib->profiles()) (void)lib->get(name);
  return 0;
}
