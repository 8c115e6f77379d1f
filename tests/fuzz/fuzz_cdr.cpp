// libFuzzer target: the CDR decoder of every contract type (common/msg/cdr.hpp
// msg::decode<T>, what both transports and the MCAP readers run on received
// bytes), then what a node runs next on a decoded message: msg::validate
// (where the type has one) and, for RigCalibration, msg::from_msg (the rig).
// The first input byte picks the type (msg::TopicTypes, in order), the rest
// is the sample (encapsulation header included).
// Oracle besides the sanitizers: a sample that decodes re-encodes, and that
// encoding decodes and re-encodes to the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <tuple>
#include <utility>

#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/msg/validate.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace omnislam;

namespace {

template <class T>
void check(std::span<const std::uint8_t> bytes) {
  auto m = msg::decode<T>(bytes, "fuzz");
  if (!m) return;
  if constexpr (requires { msg::validate(*m, "fuzz"); }) (void)msg::validate(*m, "fuzz");
  if constexpr (std::is_same_v<T, msg::RigCalibration>) (void)msg::from_msg(*m, "fuzz");
  auto once = msg::encode(*m);
  if (!once) {
    std::fprintf(stderr, "fuzz_cdr: %s decoded but does not encode: %s\n", msg::type_name_v<T>,
                 once.message().c_str());
    std::abort();
  }
  auto again = msg::decode<T>(*once, "fuzz re-encoded");
  if (!again) {
    std::fprintf(stderr, "fuzz_cdr: %s re-encoded does not decode: %s\n", msg::type_name_v<T>,
                 again.message().c_str());
    std::abort();
  }
  auto twice = msg::encode(*again);
  if (!twice || *twice != *once) {
    std::fprintf(stderr, "fuzz_cdr: %s: decode/encode is not stable\n", msg::type_name_v<T>);
    std::abort();
  }
}

template <std::size_t... I>
void dispatch(std::size_t which, std::span<const std::uint8_t> bytes, std::index_sequence<I...>) {
  ((which == I ? check<std::tuple_element_t<I, msg::TopicTypes>>(bytes) : void()), ...);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (fuzz::quiet(), true);
  (void)quiet;
  if (size < 1) return 0;
  constexpr std::size_t n = std::tuple_size_v<msg::TopicTypes>;
  dispatch(data[0] % n, {data + 1, size - 1}, std::make_index_sequence<n>{});
  return 0;
}
