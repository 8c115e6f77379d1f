// MCAP writer (https://mcap.dev/spec): chunked, indexed, with a summary.
//
//   auto w = mcap::Writer::open("run.mcap", {});           // zstd chunks
//   auto schema = w->add_schema("omnislam::msg::Image", "omgidl", idl_bytes);
//   auto ch = w->add_channel(*schema, "omnislam/cam/0/image", "cdr", {});
//   w->write_message(*ch, seq, log_time_ns, publish_time_ns, cdr_bytes);
//   w->close();                                            // summary + footer
//
// Crash safety: every chunk is written to the file (and flushed to the
// kernel) as soon as it is full (chunk_size bytes or chunk_duration_ns of
// log time), followed by its message indexes. A process killed mid-recording
// leaves every complete chunk readable; mcap::Reader recovers them without a
// summary. Layout: Magic Header [Chunk MessageIndex*]* DataEnd(data CRC)
// Schema* Channel* Statistics ChunkIndex* AttachmentIndex* MetadataIndex*
// SummaryOffset* Footer Magic. Schema and Channel records are written into the
// chunk that is open when they are added (and again in the summary).
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "common/mcap/records.hpp"

namespace omnislam::mcap {

struct WriterOptions {
  Compression compression = Compression::Zstd;
  int compression_level = 0;  ///< 0 = codec default (zstd 1, lz4 0); zstd 1..19, lz4 0..12
  std::uint64_t chunk_size = 4ull << 20;          ///< uncompressed bytes that close a chunk (>= 1)
  std::int64_t chunk_duration_ns = 1'000'000'000;  ///< log-time span that closes a chunk; 0 = no limit
  std::string profile;                             ///< Header.profile ("" for ours)
  std::string library = "omnislam";                ///< Header.library
  /// Names the first bad key: "chunk_size: must be >= 1".
  Status validate() const;
};

class Writer {
 public:
  static Result<std::unique_ptr<Writer>> open(const std::string& path, WriterOptions options = {});
  /// Closes the file (summary written) unless close() was called.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Returns the new schema id (>= 1).
  Result<std::uint16_t> add_schema(const std::string& name, const std::string& encoding,
                                   std::span<const std::uint8_t> data);
  /// `schema_id` 0 = no schema. Returns the new channel id.
  Result<std::uint16_t> add_channel(std::uint16_t schema_id, const std::string& topic,
                                    const std::string& message_encoding,
                                    const KeyValues& metadata = {});
  Status write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                       std::uint64_t publish_time, std::span<const std::uint8_t> data);
  Status write_metadata(const Metadata& metadata);
  Status write_attachment(const Attachment& attachment);
  /// Writes the open chunk now (no-op when empty).
  Status flush_chunk();
  /// Flushes the last chunk, writes DataEnd, the summary, the footer; closes.
  Status close();

  const std::string& path() const { return path_; }
  std::uint64_t message_count() const { return stats_.message_count; }
  std::uint64_t bytes_written() const { return offset_; }
  std::uint32_t chunk_count() const { return stats_.chunk_count; }

 private:
  Writer(std::string path, std::FILE* file, WriterOptions options);
  Status emit(std::span<const std::uint8_t> bytes);  // to the file, CRC and offset kept
  Status fail_io(const std::string& what);

  std::string path_;
  std::FILE* file_ = nullptr;
  WriterOptions options_;
  bool closed_ = false;
  std::uint64_t offset_ = 0;
  std::uint32_t crc_ = 0;  // running CRC of the section being written
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  Statistics stats_;
  std::vector<ChunkIndex> chunk_indexes_;
  struct IndexRecord {
    std::uint64_t offset;
    std::uint64_t length;
    std::string name;
    std::uint64_t log_time = 0, create_time = 0, data_size = 0;
    std::string media_type;
  };
  std::vector<IndexRecord> metadata_indexes_;
  std::vector<IndexRecord> attachment_indexes_;
  // The open chunk: uncompressed records and, per channel, (log_time, offset).
  std::vector<std::uint8_t> chunk_;
  std::vector<std::uint8_t> compressed_;  // reused: no fresh pages per chunk
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;
};

}  // namespace omnislam::mcap
