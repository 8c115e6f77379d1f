// Encoding and decoding of contract messages as CDR bytes (XCDR1, the 4-byte
// encapsulation header included), the form both DDS backends carry.
//
// decode() never trusts its input: truncated or malformed bytes (bad
// encapsulation, lengths beyond the buffer, bounded sequences over their
// bound) give an Error naming `what` and the byte offset reached.
#pragma once

#include <cstdint>
#include <cstring>
#include <new>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include "common/core/result.hpp"

namespace omnislam::msg {

/// Size of the CDR encapsulation header at the start of every sample.
inline constexpr std::size_t kEncapsulationSize = 4;

/// Serialises `message` (header included). Fails only when a bounded field
/// (string<N>, sequence<T, N>) holds more than its bound.
template <class T>
Result<std::vector<std::uint8_t>> encode(const T& message) {
  std::vector<std::uint8_t> bytes(T::getCdrSerializedSize(message) + kEncapsulationSize);
  eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(bytes.data()), bytes.size());
  eprosima::fastcdr::Cdr ser(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                             eprosima::fastcdr::Cdr::DDS_CDR);
  try {
    ser.serialize_encapsulation();
    message.serialize(ser);
  } catch (const eprosima::fastcdr::exception::Exception& e) {
    return fail(std::string("cannot encode message: ") + e.what());
  }
  bytes.resize(ser.getSerializedDataLength());
  return bytes;
}

/// Deserialises CDR bytes into a message. `what` names the input in errors
/// (e.g. the topic). Accepts either endianness.
template <class T>
Result<T> decode(std::span<const std::uint8_t> bytes, std::string_view what = "sample") {
  if (bytes.size() < kEncapsulationSize) {
    return fail(std::string(what) + ": " + std::to_string(bytes.size()) +
                " bytes is shorter than the CDR encapsulation header");
  }
  if (bytes[0] != 0 || (bytes[1] != 0 && bytes[1] != 1)) {
    return fail(std::string(what) + ": unsupported CDR encapsulation 0x" +
                std::to_string(bytes[0]) + "/" + std::to_string(bytes[1]) +
                " (expected plain CDR, XCDR1 big or little endian)");
  }
  // Fast CDR reads from a mutable buffer but does not write to it.
  eprosima::fastcdr::FastBuffer buffer(
      const_cast<char*>(reinterpret_cast<const char*>(bytes.data())), bytes.size());
  eprosima::fastcdr::Cdr deser(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                               eprosima::fastcdr::Cdr::DDS_CDR);
  T message;
  try {
    deser.read_encapsulation();
    message.deserialize(deser);
  } catch (const eprosima::fastcdr::exception::Exception& e) {
    return fail(std::string(what) + ": malformed CDR (" + std::to_string(bytes.size()) +
                " bytes, failed at offset " + std::to_string(deser.getSerializedDataLength()) +
                "): " + e.what());
  } catch (const std::bad_alloc&) {
    return fail(std::string(what) + ": malformed CDR (" + std::to_string(bytes.size()) +
                " bytes): a length field asks for more memory than available");
  } catch (const std::length_error&) {
    return fail(std::string(what) + ": malformed CDR (" + std::to_string(bytes.size()) +
                " bytes): impossible length field");
  }
  return message;
}

}  // namespace omnislam::msg
