#include "common/mcap/records.hpp"

#include "common/mcap/wire.hpp"

namespace omnislam::mcap {

const char* opcode_name(std::uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::Header: return "Header";
    case Opcode::Footer: return "Footer";
    case Opcode::Schema: return "Schema";
    case Opcode::Channel: return "Channel";
    case Opcode::Message: return "Message";
    case Opcode::Chunk: return "Chunk";
    case Opcode::MessageIndex: return "MessageIndex";
    case Opcode::ChunkIndex: return "ChunkIndex";
    case Opcode::Attachment: return "Attachment";
    case Opcode::AttachmentIndex: return "AttachmentIndex";
    case Opcode::Statistics: return "Statistics";
    case Opcode::Metadata: return "Metadata";
    case Opcode::MetadataIndex: return "MetadataIndex";
    case Opcode::SummaryOffset: return "SummaryOffset";
    case Opcode::DataEnd: return "DataEnd";
  }
  return opcode >= 0x80 ? "extension" : "unknown";
}

const char* to_string(Compression c) {
  switch (c) {
    case Compression::None: return "none";
    case Compression::Zstd: return "zstd";
    case Compression::Lz4: return "lz4";
  }
  return "none";
}

std::string_view mcap_name(Compression c) {
  return c == Compression::None ? std::string_view() : std::string_view(to_string(c));
}

Result<Compression> parse_compression(std::string_view name) {
  if (name.empty() || name == "none") return Compression::None;
  if (name == "zstd") return Compression::Zstd;
  if (name == "lz4") return Compression::Lz4;
  return fail("compression '" + std::string(name) + "' is not one of none, zstd, lz4");
}

namespace wire {

void put(Out& o, const Header& r) {
  o.str(r.profile);
  o.str(r.library);
}
void put(Out& o, const Schema& r) {
  o.u16(r.id);
  o.str(r.name);
  o.str(r.encoding);
  o.u32(static_cast<std::uint32_t>(r.data.size()));
  o.raw(r.data);
}
void put(Out& o, const Channel& r) {
  o.u16(r.id);
  o.u16(r.schema_id);
  o.str(r.topic);
  o.str(r.message_encoding);
  o.kv(r.metadata);
}
void put(Out& o, const ChunkIndex& r) {
  o.u64(r.message_start_time);
  o.u64(r.message_end_time);
  o.u64(r.chunk_start_offset);
  o.u64(r.chunk_length);
  o.map16_64(r.message_index_offsets);
  o.u64(r.message_index_length);
  o.str(r.compression);
  o.u64(r.compressed_size);
  o.u64(r.uncompressed_size);
}
void put(Out& o, const Statistics& r) {
  o.u64(r.message_count);
  o.u16(r.schema_count);
  o.u32(r.channel_count);
  o.u32(r.attachment_count);
  o.u32(r.metadata_count);
  o.u32(r.chunk_count);
  o.u64(r.message_start_time);
  o.u64(r.message_end_time);
  o.map16_64(r.channel_message_counts);
}
void put(Out& o, const Metadata& r) {
  o.str(r.name);
  o.kv(r.metadata);
}

bool get(In& in, Header& r) { return in.str(r.profile) && in.str(r.library); }
bool get(In& in, Schema& r) {
  return in.u16(r.id) && in.str(r.name) && in.str(r.encoding) && in.bytes32(r.data);
}
bool get(In& in, Channel& r) {
  return in.u16(r.id) && in.u16(r.schema_id) && in.str(r.topic) && in.str(r.message_encoding) &&
         in.kv(r.metadata);
}
bool get(In& in, Message& r) {
  return in.u16(r.channel_id) && in.u32(r.sequence) && in.u64(r.log_time) &&
         in.u64(r.publish_time) && in.rest(r.data);
}
bool get(In& in, ChunkIndex& r) {
  return in.u64(r.message_start_time) && in.u64(r.message_end_time) &&
         in.u64(r.chunk_start_offset) && in.u64(r.chunk_length) &&
         in.map16_64(r.message_index_offsets) && in.u64(r.message_index_length) &&
         in.str(r.compression) && in.u64(r.compressed_size) && in.u64(r.uncompressed_size);
}
bool get(In& in, Statistics& r) {
  return in.u64(r.message_count) && in.u16(r.schema_count) && in.u32(r.channel_count) &&
         in.u32(r.attachment_count) && in.u32(r.metadata_count) && in.u32(r.chunk_count) &&
         in.u64(r.message_start_time) && in.u64(r.message_end_time) &&
         in.map16_64(r.channel_message_counts);
}
bool get(In& in, Metadata& r) { return in.str(r.name) && in.kv(r.metadata); }
bool get(In& in, Attachment& r) {
  std::span<const std::uint8_t> data;
  if (!(in.u64(r.log_time) && in.u64(r.create_time) && in.str(r.name) && in.str(r.media_type) &&
        in.span64(data)))
    return false;
  r.data.assign(data.begin(), data.end());
  return true;
}

}  // namespace wire
}  // namespace omnislam::mcap
