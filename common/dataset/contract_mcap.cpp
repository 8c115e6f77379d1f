#include "common/dataset/contract_mcap.hpp"

#include "common/msg/idl_text.hpp"

namespace omnislam::dataset {

Result<std::unique_ptr<ContractMcapWriter>> ContractMcapWriter::open(const std::string& path,
                                                                     mcap::WriterOptions options) {
  auto w = mcap::Writer::open(path, std::move(options));
  if (!w) return w.error();
  return std::unique_ptr<ContractMcapWriter>(new ContractMcapWriter(std::move(*w)));
}

Status ContractMcapWriter::write_cdr(const std::string& topic, const std::string& type_name,
                                     std::span<const std::uint8_t> cdr, std::uint64_t log_time_ns,
                                     std::uint64_t publish_time_ns) {
  auto it = channels_.find(topic);
  if (it == channels_.end()) {
    auto s = schemas_.find(type_name);
    if (s == schemas_.end()) {
      const std::string& idl = msg::idl_text();
      auto id = writer_->add_schema(
          type_name, kSchemaEncoding,
          std::span(reinterpret_cast<const std::uint8_t*>(idl.data()), idl.size()));
      if (!id) return id.error();
      s = schemas_.emplace(type_name, *id).first;
    }
    auto ch = writer_->add_channel(s->second, topic, kMessageEncoding);
    if (!ch) return ch.error();
    it = channels_.emplace(topic, Ch{*ch, type_name}).first;
  } else if (it->second.type != type_name) {
    return fail(topic + ": type " + type_name + " differs from the channel's " + it->second.type);
  }
  return writer_->write_message(it->second.id, it->second.sequence++, log_time_ns, publish_time_ns,
                                cdr);
}

}  // namespace omnislam::dataset
