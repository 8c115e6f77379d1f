#include "common/mcap/writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/mcap/compression.hpp"
#include "common/mcap/crc32.hpp"
#include "common/mcap/wire.hpp"

namespace omnislam::mcap {

Status WriterOptions::validate() const {
  if (chunk_size < 1) return fail("chunk_size: must be >= 1 byte");
  if (chunk_duration_ns < 0) return fail("chunk_duration_ns: must be >= 0 (0 = no limit)");
  if (compression == Compression::Zstd && (compression_level < 0 || compression_level > 19)) {
    return fail("compression_level: zstd levels are 1..19 (0 = default), got " +
                std::to_string(compression_level));
  }
  if (compression == Compression::Lz4 && (compression_level < 0 || compression_level > 12)) {
    return fail("compression_level: lz4 levels are 0..12, got " + std::to_string(compression_level));
  }
  return {};
}

Result<std::unique_ptr<Writer>> Writer::open(const std::string& path, WriterOptions options) {
  if (auto s = options.validate(); !s) return s.error().context(path);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return fail(path + ": cannot create: " + std::strerror(errno));
  auto w = std::unique_ptr<Writer>(new Writer(path, f, std::move(options)));
  if (auto s = w->emit(std::span<const std::uint8_t>(kMagic, 8)); !s) return s.error();
  wire::Out body, rec;
  wire::put(body, Header{w->options_.profile, w->options_.library});
  wire::record(rec, Opcode::Header, body.bytes);
  if (auto s = w->emit(rec.bytes); !s) return s.error();
  if (std::fflush(f) != 0) return w->fail_io("flush").error();
  return w;
}

Writer::Writer(std::string path, std::FILE* file, WriterOptions options)
    : path_(std::move(path)), file_(file), options_(std::move(options)) {}

Writer::~Writer() {
  if (!closed_) (void)close();
}

Status Writer::fail_io(const std::string& what) {
  return fail(path_ + ": " + what + " failed at offset " + std::to_string(offset_) + ": " +
              std::strerror(errno));
}

Status Writer::emit(std::span<const std::uint8_t> bytes) {
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) return fail_io("write");
  crc_ = crc32_update(crc_, bytes);
  offset_ += bytes.size();
  return {};
}

Result<std::uint16_t> Writer::add_schema(const std::string& name, const std::string& encoding,
                                         std::span<const std::uint8_t> data) {
  if (closed_) return fail(path_ + ": add_schema after close");
  if (schemas_.size() >= 65535) return fail(path_ + ": too many schemas (65535)");
  Schema s;
  s.id = static_cast<std::uint16_t>(schemas_.size() + 1);
  s.name = name;
  s.encoding = encoding;
  s.data.assign(data.begin(), data.end());
  wire::Out body, rec;
  wire::put(body, s);
  wire::record(rec, Opcode::Schema, body.bytes);
  chunk_.insert(chunk_.end(), rec.bytes.begin(), rec.bytes.end());
  schemas_.push_back(std::move(s));
  return schemas_.back().id;
}

Result<std::uint16_t> Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                          const std::string& message_encoding,
                                          const KeyValues& metadata) {
  if (closed_) return fail(path_ + ": add_channel after close");
  if (schema_id > schemas_.size()) {
    return fail(path_ + ": channel '" + topic + "': unknown schema id " + std::to_string(schema_id));
  }
  if (channels_.size() >= 65535) return fail(path_ + ": too many channels (65535)");
  Channel c;
  c.id = static_cast<std::uint16_t>(channels_.size());
  c.schema_id = schema_id;
  c.topic = topic;
  c.message_encoding = message_encoding;
  c.metadata = metadata;
  wire::Out body, rec;
  wire::put(body, c);
  wire::record(rec, Opcode::Channel, body.bytes);
  chunk_.insert(chunk_.end(), rec.bytes.begin(), rec.bytes.end());
  channels_.push_back(std::move(c));
  return channels_.back().id;
}

Status Writer::write_message(std::uint16_t channel_id, std::uint32_t sequence,
                             std::uint64_t log_time, std::uint64_t publish_time,
                             std::span<const std::uint8_t> data) {
  if (closed_) return fail(path_ + ": write_message after close");
  if (channel_id >= channels_.size()) {
    return fail(path_ + ": message on unknown channel id " + std::to_string(channel_id));
  }
  // A message that would stretch the chunk beyond its time span closes it first.
  if (chunk_has_messages_ && options_.chunk_duration_ns > 0) {
    const std::uint64_t lo = std::min(chunk_start_, log_time), hi = std::max(chunk_end_, log_time);
    if (hi - lo > static_cast<std::uint64_t>(options_.chunk_duration_ns)) {
      if (auto s = flush_chunk(); !s) return s;
    }
  }
  const std::uint64_t at = chunk_.size();
  wire::Out rec;
  rec.u8(static_cast<std::uint8_t>(Opcode::Message));
  rec.u64(2 + 4 + 8 + 8 + data.size());
  rec.u16(channel_id);
  rec.u32(sequence);
  rec.u64(log_time);
  rec.u64(publish_time);
  chunk_.insert(chunk_.end(), rec.bytes.begin(), rec.bytes.end());
  chunk_.insert(chunk_.end(), data.begin(), data.end());
  chunk_index_[channel_id].emplace_back(log_time, at);
  if (!chunk_has_messages_) {
    chunk_start_ = chunk_end_ = log_time;
    chunk_has_messages_ = true;
  } else {
    chunk_start_ = std::min(chunk_start_, log_time);
    chunk_end_ = std::max(chunk_end_, log_time);
  }
  if (stats_.message_count == 0) {
    stats_.message_start_time = stats_.message_end_time = log_time;
  } else {
    stats_.message_start_time = std::min(stats_.message_start_time, log_time);
    stats_.message_end_time = std::max(stats_.message_end_time, log_time);
  }
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_size) return flush_chunk();
  return {};
}

Status Writer::flush_chunk() {
  if (chunk_.empty()) return {};
  const bool raw = options_.compression == Compression::None;
  if (!raw) {
    if (auto s = compress(options_.compression, chunk_, options_.compression_level, compressed_); !s)
      return s.error().context(path_);
  }
  const std::vector<std::uint8_t>* compressed = raw ? &chunk_ : &compressed_;
  const std::string_view cname = mcap_name(options_.compression);
  ChunkIndex ci;
  ci.message_start_time = chunk_has_messages_ ? chunk_start_ : 0;
  ci.message_end_time = chunk_has_messages_ ? chunk_end_ : 0;
  ci.chunk_start_offset = offset_;
  ci.compression = std::string(cname);
  ci.compressed_size = compressed->size();
  ci.uncompressed_size = chunk_.size();

  wire::Out rec;
  rec.u8(static_cast<std::uint8_t>(Opcode::Chunk));
  rec.u64(8 + 8 + 8 + 4 + 4 + cname.size() + 8 + compressed->size());
  rec.u64(ci.message_start_time);
  rec.u64(ci.message_end_time);
  rec.u64(chunk_.size());
  rec.u32(crc32(chunk_));
  rec.str(cname);
  rec.u64(compressed->size());
  if (auto s = emit(rec.bytes); !s) return s;
  if (auto s = emit(*compressed); !s) return s;
  ci.chunk_length = offset_ - ci.chunk_start_offset;

  const std::uint64_t index_start = offset_;
  for (auto& [channel, entries] : chunk_index_) {
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    ci.message_index_offsets[channel] = offset_;
    wire::Out body, mi;
    body.u16(channel);
    body.u32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, at] : entries) {
      body.u64(t);
      body.u64(at);
    }
    wire::record(mi, Opcode::MessageIndex, body.bytes);
    if (auto s = emit(mi.bytes); !s) return s;
  }
  ci.message_index_length = offset_ - index_start;
  chunk_indexes_.push_back(std::move(ci));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
  if (std::fflush(file_) != 0) return fail_io("flush");
  return {};
}

Status Writer::write_metadata(const Metadata& metadata) {
  if (closed_) return fail(path_ + ": write_metadata after close");
  if (auto s = flush_chunk(); !s) return s;  // keep records in file order
  wire::Out body, rec;
  wire::put(body, metadata);
  wire::record(rec, Opcode::Metadata, body.bytes);
  metadata_indexes_.push_back({offset_, rec.bytes.size(), metadata.name, 0, 0, 0, ""});
  ++stats_.metadata_count;
  if (auto s = emit(rec.bytes); !s) return s;
  if (std::fflush(file_) != 0) return fail_io("flush");
  return {};
}

Status Writer::write_attachment(const Attachment& a) {
  if (closed_) return fail(path_ + ": write_attachment after close");
  if (auto s = flush_chunk(); !s) return s;
  wire::Out body;
  body.u64(a.log_time);
  body.u64(a.create_time);
  body.str(a.name);
  body.str(a.media_type);
  body.u64(a.data.size());
  body.raw(a.data);
  body.u32(crc32(body.bytes));
  wire::Out rec;
  wire::record(rec, Opcode::Attachment, body.bytes);
  attachment_indexes_.push_back(
      {offset_, rec.bytes.size(), a.name, a.log_time, a.create_time, a.data.size(), a.media_type});
  ++stats_.attachment_count;
  if (auto s = emit(rec.bytes); !s) return s;
  if (std::fflush(file_) != 0) return fail_io("flush");
  return {};
}

Status Writer::close() {
  if (closed_) return {};
  Status result = flush_chunk();
  auto step = [&](const std::vector<std::uint8_t>& bytes) {
    if (result) result = emit(bytes);
  };
  // DataEnd carries the CRC of everything before it.
  {
    wire::Out body, rec;
    body.u32(crc_);
    wire::record(rec, Opcode::DataEnd, body.bytes);
    step(rec.bytes);
  }
  const std::uint64_t summary_start = offset_;
  crc_ = 0;  // from here on: the summary CRC
  struct Group {
    Opcode op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Opcode op, const std::vector<std::vector<std::uint8_t>>& records) {
    if (records.empty()) return;
    const std::uint64_t start = offset_;
    for (const auto& r : records) step(r);
    groups.push_back({op, start, offset_ - start});
  };
  auto as_record = [](Opcode op, const wire::Out& body) {
    wire::Out rec;
    wire::record(rec, op, body.bytes);
    return rec.bytes;
  };
  std::vector<std::vector<std::uint8_t>> recs;
  for (const auto& s : schemas_) {
    wire::Out b;
    wire::put(b, s);
    recs.push_back(as_record(Opcode::Schema, b));
  }
  group(Opcode::Schema, recs);
  recs.clear();
  for (const auto& c : channels_) {
    wire::Out b;
    wire::put(b, c);
    recs.push_back(as_record(Opcode::Channel, b));
  }
  group(Opcode::Channel, recs);
  recs.clear();
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  {
    wire::Out b;
    wire::put(b, stats_);
    recs.push_back(as_record(Opcode::Statistics, b));
  }
  group(Opcode::Statistics, recs);
  recs.clear();
  for (const auto& ci : chunk_indexes_) {
    wire::Out b;
    wire::put(b, ci);
    recs.push_back(as_record(Opcode::ChunkIndex, b));
  }
  group(Opcode::ChunkIndex, recs);
  recs.clear();
  for (const auto& ai : attachment_indexes_) {
    wire::Out b;
    b.u64(ai.offset);
    b.u64(ai.length);
    b.u64(ai.log_time);
    b.u64(ai.create_time);
    b.u64(ai.data_size);
    b.str(ai.name);
    b.str(ai.media_type);
    recs.push_back(as_record(Opcode::AttachmentIndex, b));
  }
  group(Opcode::AttachmentIndex, recs);
  recs.clear();
  for (const auto& mi : metadata_indexes_) {
    wire::Out b;
    b.u64(mi.offset);
    b.u64(mi.length);
    b.str(mi.name);
    recs.push_back(as_record(Opcode::MetadataIndex, b));
  }
  group(Opcode::MetadataIndex, recs);
  const std::uint64_t summary_offset_start = offset_;
  for (const auto& g : groups) {
    wire::Out b;
    b.u8(static_cast<std::uint8_t>(g.op));
    b.u64(g.start);
    b.u64(g.length);
    step(as_record(Opcode::SummaryOffset, b));
  }
  {
    wire::Out rec;
    rec.u8(static_cast<std::uint8_t>(Opcode::Footer));
    rec.u64(20);
    rec.u64(summary_start);
    rec.u64(summary_offset_start);
    const std::uint32_t crc = crc32_update(crc_, rec.bytes);
    rec.u32(crc);
    rec.raw(std::span<const std::uint8_t>(kMagic, 8));
    step(rec.bytes);
  }
  closed_ = true;
  if (std::fclose(file_) != 0 && result) result = fail_io("close");
  file_ = nullptr;
  return result;
}

}  // namespace omnislam::mcap
