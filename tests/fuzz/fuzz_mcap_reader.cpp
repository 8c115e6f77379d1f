// libFuzzer target: the MCAP reader (common/mcap/reader.cpp) on any bytes,
// through the summary and chunk indexes (when they check out) and by the
// linear scan, CRCs checked and not; every message is read, then rewound
// and read again.
#include <cstddef>
#include <cstdint>

#include "common/mcap/reader.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static fuzz::MemFile file;
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  const std::string& path = file.write({data, size});
  for (const bool use_summary : {true, false}) {
    mcap::ReaderOptions options;
    options.use_summary = use_summary;
    options.verify_crcs = use_summary;
    options.on_warning = [](const std::string&) {};
    auto reader = mcap::Reader::open(path, options);
    if (!reader) continue;
    auto& r = **reader;
    for (int pass = 0; pass < 2; ++pass) {
      for (int n = 0; n < 100000; ++n) {
        auto m = r.next();
        if (!m || !*m) break;
        // What the readers of the messages look up.
        (void)r.channels().count((*m)->channel_id);
      }
      r.rewind();
    }
  }
  return 0;
}
