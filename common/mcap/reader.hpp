// MCAP reader (https://mcap.dev/spec) that never trusts its input.
//
//   auto r = mcap::Reader::open("run.mcap");
//   while (true) {
//     auto m = r->next();                 // Result<std::optional<Message>>
//     if (!m) ...                         // I/O error (the file went away)
//     if (!*m) break;                     // end
//     const auto& ch = r->channels().at((*m)->channel_id);
//   }
//
// With a valid footer and summary (CRC checked) the reader takes schemas,
// channels, statistics and chunk locations from the summary and reads the
// chunks through their ChunkIndex records. Otherwise (recording killed,
// file cut short, summary corrupt) it says so in a warning and scans the
// records linearly from the start, delivering every complete chunk.
// Problems inside the data — a chunk whose CRC does not match, a chunk
// that does not decompress, record lengths that run past their container,
// unknown opcodes, messages on unknown channels — become warnings naming the
// file, the byte offset and the problem; the reader skips what it cannot use
// and goes on. Messages are delivered in file order.
#pragma once

#include <cstdint>
#include <cstdio>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "common/mcap/records.hpp"

namespace omnislam::mcap {

struct ReaderOptions {
  bool verify_crcs = true;   ///< chunk CRCs (and the data CRC when scanning linearly)
  bool use_summary = true;   ///< false: always scan linearly (tools that check every record)
  /// Called for every warning (default: logged with omnislam::log()).
  std::function<void(const std::string&)> on_warning;
};

class Reader {
 public:
  /// Fails only when the file cannot be read or does not start with the MCAP
  /// magic and a Header record; everything else is a warning.
  static Result<std::unique_ptr<Reader>> open(const std::string& path, ReaderOptions options = {});
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// The next message, std::nullopt at the end. Errors are I/O failures only.
  Result<std::optional<Message>> next();
  /// Back to the first message (schemas and channels seen so far are kept).
  void rewind();

  const std::string& path() const { return path_; }
  std::uint64_t file_size() const { return size_; }
  const Header& header() const { return header_; }
  /// True when the summary was valid and is used (false: linear scan).
  bool has_summary() const { return summary_ok_; }
  /// From the summary; when scanning, those seen so far (complete after the
  /// last message was read).
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }
  const std::optional<Statistics>& statistics() const { return statistics_; }
  const std::vector<ChunkIndex>& chunk_indexes() const { return chunk_indexes_; }
  /// Metadata and attachments met in the data section (when scanning) or
  /// read through the summary indexes.
  const std::vector<Metadata>& metadata() const { return metadata_; }
  const std::vector<Attachment>& attachments() const { return attachments_; }
  /// Chunk compression names seen ("zstd": count of chunks).
  const std::map<std::string, std::uint64_t>& chunk_compressions() const { return compressions_; }
  /// True when a linear scan reached a DataEnd record (the file was closed).
  bool reached_data_end() const { return data_end_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  Reader(std::string path, std::FILE* f, std::uint64_t size, ReaderOptions options);
  Status read_at(std::uint64_t offset, std::uint64_t n, std::vector<std::uint8_t>& out);
  void warn(const std::string& message);
  Status load_summary();  // fails: reason the summary is unusable
  void load_indexed_extras();
  Status step_linear();   // one record of the data section
  void step_indexed();    // one chunk through the index
  void parse_chunk(std::span<const std::uint8_t> content, std::uint64_t offset);
  void add_schema(Schema s, std::uint64_t offset);
  void add_channel(Channel c, std::uint64_t offset);

  std::string path_;
  std::FILE* file_ = nullptr;
  std::uint64_t size_ = 0;
  ReaderOptions options_;
  Header header_;
  std::uint64_t data_start_ = 0;  // offset after the Header record
  bool summary_ok_ = false;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::optional<Statistics> statistics_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> metadata_index_, attachment_index_;
  std::vector<Metadata> metadata_;
  std::vector<Attachment> attachments_;
  std::map<std::string, std::uint64_t> compressions_;
  std::vector<std::string> warnings_;
  // Cursor.
  std::uint64_t pos_ = 0;       // linear: next record offset
  std::size_t next_chunk_ = 0;  // indexed: next chunk index
  bool done_ = false;
  bool data_end_ = false;
  bool first_pass_ = true;      // metadata/attachments collected once
  std::uint32_t running_crc_ = 0;
  bool crc_valid_ = true;       // running_crc_ covers [0, pos_)
  std::deque<Message> pending_;
  std::vector<std::uint8_t> record_buf_, chunk_buf_;  // reused across records
};

}  // namespace omnislam::mcap
