// Contract messages to and from MCAP: every omnislam topic is a channel with
// message encoding "cdr" (the bytes DDS carries, encapsulation header
// included) and an "omgidl" schema named after the type
// ("omnislam::msg::Image") whose data is the whole contract's IDL text
// (msg::idl_text()). Foxglove and @foxglove/omgidl-serialization decode it.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "common/mcap/writer.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::dataset {

inline constexpr const char* kSchemaEncoding = "omgidl";
inline constexpr const char* kMessageEncoding = "cdr";

class ContractMcapWriter {
 public:
  static Result<std::unique_ptr<ContractMcapWriter>> open(const std::string& path,
                                                          mcap::WriterOptions options = {});
  /// `cdr` as DDS delivers it; `type_name` "omnislam::msg::Image". The first
  /// message of a topic creates its channel (and the type's schema).
  Status write_cdr(const std::string& topic, const std::string& type_name,
                   std::span<const std::uint8_t> cdr, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns);
  template <class T>
  Status write(const std::string& topic, const T& message, std::uint64_t log_time_ns,
               std::uint64_t publish_time_ns = 0) {
    auto bytes = msg::encode(message);
    if (!bytes) return bytes.error().context(topic);
    return write_cdr(topic, msg::type_name_v<T>, *bytes, log_time_ns,
                     publish_time_ns ? publish_time_ns : log_time_ns);
  }
  Status close() { return writer_->close(); }
  mcap::Writer& raw() { return *writer_; }

 private:
  explicit ContractMcapWriter(std::unique_ptr<mcap::Writer> w) : writer_(std::move(w)) {}
  std::unique_ptr<mcap::Writer> writer_;
  std::map<std::string, std::uint16_t> schemas_;   // type -> id
  struct Ch {
    std::uint16_t id;
    std::string type;
    std::uint32_t sequence = 0;
  };
  std::map<std::string, Ch> channels_;             // topic -> channel
};

}  // namespace omnislam::dataset
