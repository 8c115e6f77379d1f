#include "common/mcap/reader.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/core/log.hpp"
#include "common/mcap/compression.hpp"
#include "common/mcap/crc32.hpp"
#include "common/mcap/wire.hpp"

namespace omnislam::mcap {
namespace {

constexpr std::size_t kMaxWarnings = 200;
constexpr std::uint64_t kRecordHeader = 9;  // opcode + u64 length
constexpr std::uint64_t kFooterRecord = kRecordHeader + 20;

std::string hex(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}
std::string op_str(std::uint8_t op) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%02x", op);
  return std::string(opcode_name(op)) + " (" + b + ")";
}

}  // namespace

Result<std::unique_ptr<Reader>> Reader::open(const std::string& path, ReaderOptions options) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return fail(path + ": cannot open: " + std::strerror(errno));
  if (fseeko(f, 0, SEEK_END) != 0) {
    std::fclose(f);
    return fail(path + ": cannot seek: " + std::strerror(errno));
  }
  const auto size = static_cast<std::uint64_t>(ftello(f));
  auto r = std::unique_ptr<Reader>(new Reader(path, f, size, std::move(options)));
  std::vector<std::uint8_t> b;
  if (size < 8 + kRecordHeader || !r->read_at(0, 8, b) || !std::equal(b.begin(), b.end(), kMagic)) {
    return fail(path + ": not an MCAP file (it does not start with the MCAP magic \\x89MCAP0\\r\\n)");
  }
  std::vector<std::uint8_t> h;
  if (auto s = r->read_at(8, kRecordHeader, h); !s) return s.error();
  wire::In hin(h);
  std::uint8_t op = 0;
  std::uint64_t len = 0;
  hin.u8(op);
  hin.u64(len);
  if (op != static_cast<std::uint8_t>(Opcode::Header)) {
    return fail(path + ": offset 8: expected a Header record (0x01) after the magic, found " + op_str(op) +
                ": damaged file");
  }
  if (len > size - 8 - kRecordHeader) {
    return fail(path + ": offset 8: the Header record says it is " + std::to_string(len) +
                " bytes long, more than the " + std::to_string(size - 8 - kRecordHeader) +
                " bytes after it in the file: damaged header");
  }
  std::vector<std::uint8_t> content;
  if (auto s = r->read_at(8 + kRecordHeader, len, content); !s) return s.error();
  wire::In cin(content);
  if (!wire::get(cin, r->header_)) return fail(path + ": offset 8: malformed Header record");
  r->data_start_ = 8 + kRecordHeader + len;
  if (r->options_.use_summary) {
    if (auto s = r->load_summary(); !s) {
      r->schemas_.clear();
      r->channels_.clear();
      r->statistics_.reset();
      r->chunk_indexes_.clear();
      r->metadata_index_.clear();
      r->attachment_index_.clear();
      r->warn(path + ": no usable summary (" + s.message() +
              "); reading the records linearly from offset " + std::to_string(r->data_start_));
    } else {
      r->summary_ok_ = true;
      r->load_indexed_extras();
    }
  }
  r->rewind();
  return r;
}

Reader::Reader(std::string path, std::FILE* f, std::uint64_t size, ReaderOptions options)
    : path_(std::move(path)), file_(f), size_(size), options_(std::move(options)) {}

Reader::~Reader() {
  if (file_) std::fclose(file_);
}

Status Reader::read_at(std::uint64_t offset, std::uint64_t n, std::vector<std::uint8_t>& out) {
  if (offset > size_ || n > size_ - offset) {
    return fail(path_ + ": read of " + std::to_string(n) + " bytes at offset " +
                std::to_string(offset) + " is past the end of the file (" + std::to_string(size_) +
                " bytes)");
  }
  out.resize(n);
  if (fseeko(file_, static_cast<off_t>(offset), SEEK_SET) != 0 ||
      std::fread(out.data(), 1, n, file_) != n) {
    return fail(path_ + ": read failed at offset " + std::to_string(offset) + ": " +
                std::strerror(errno));
  }
  return {};
}

void Reader::warn(const std::string& message) {
  if (warnings_.size() > kMaxWarnings) return;
  if (warnings_.size() == kMaxWarnings) {
    warnings_.push_back(path_ + ": more than " + std::to_string(kMaxWarnings) +
                        " warnings; the rest are not reported");
  } else {
    warnings_.push_back(message);
  }
  if (options_.on_warning) {
    options_.on_warning(warnings_.back());
  } else {
    log().warn("{}", warnings_.back());
  }
}

Status Reader::load_summary() {
  if (size_ < data_start_ + kFooterRecord + 8) return fail("the file is too short for a footer");
  std::vector<std::uint8_t> tail;
  if (auto s = read_at(size_ - 8 - kFooterRecord, kFooterRecord + 8, tail); !s) return s;
  if (!std::equal(tail.end() - 8, tail.end(), kMagic)) {
    return fail("the file does not end with the MCAP magic: not closed (killed recorder?) or cut short");
  }
  const std::uint64_t footer_at = size_ - 8 - kFooterRecord;
  wire::In fin(tail);
  std::uint8_t op = 0;
  std::uint64_t len = 0, summary_start = 0, summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
  fin.u8(op);
  fin.u64(len);
  fin.u64(summary_start);
  fin.u64(summary_offset_start);
  fin.u32(summary_crc);
  if (op != static_cast<std::uint8_t>(Opcode::Footer) || len != 20) {
    return fail("no Footer record at offset " + std::to_string(footer_at));
  }
  if (summary_start == 0) return fail("the footer says there is no summary section");
  if (summary_start < data_start_ || summary_start > footer_at ||
      (summary_offset_start != 0 &&
       (summary_offset_start < summary_start || summary_offset_start > footer_at))) {
    return fail("footer offsets (summary_start " + std::to_string(summary_start) +
                ", summary_offset_start " + std::to_string(summary_offset_start) +
                ") are outside the file");
  }
  std::vector<std::uint8_t> summary;
  if (auto s = read_at(summary_start, footer_at + kRecordHeader + 16 - summary_start, summary); !s)
    return s;
  if (options_.verify_crcs && summary_crc != 0 && crc32(summary) != summary_crc) {
    return fail("summary CRC mismatch (footer says " + hex(summary_crc) + ", computed " +
                hex(crc32(summary)) + ")");
  }
  const std::uint64_t end =
      (summary_offset_start ? summary_offset_start : footer_at) - summary_start;
  wire::In in(std::span<const std::uint8_t>(summary.data(), end));
  while (in.left() > 0) {
    const std::uint64_t at = summary_start + in.offset();
    std::uint8_t rop = 0;
    std::uint64_t rlen = 0;
    if (!in.u8(rop) || !in.u64(rlen) || rlen > in.left()) {
      return fail("summary record at offset " + std::to_string(at) + " runs past the summary");
    }
    const std::span<const std::uint8_t> body(summary.data() + in.offset(), rlen);
    wire::In rin(body);
    bool ok = true;
    switch (static_cast<Opcode>(rop)) {
      case Opcode::Schema: {
        Schema s;
        ok = wire::get(rin, s);
        if (ok && s.id != 0) schemas_[s.id] = std::move(s);
        break;
      }
      case Opcode::Channel: {
        Channel c;
        ok = wire::get(rin, c);
        if (ok) channels_[c.id] = std::move(c);
        break;
      }
      case Opcode::Statistics: {
        Statistics st;
        ok = wire::get(rin, st);
        if (ok) statistics_ = std::move(st);
        break;
      }
      case Opcode::ChunkIndex: {
        ChunkIndex ci;
        ok = wire::get(rin, ci);
        if (ok) chunk_indexes_.push_back(std::move(ci));
        break;
      }
      case Opcode::MetadataIndex: {
        std::uint64_t o = 0, l = 0;
        ok = rin.u64(o) && rin.u64(l);
        if (ok) metadata_index_.emplace_back(o, l);
        break;
      }
      case Opcode::AttachmentIndex: {
        std::uint64_t o = 0, l = 0;
        ok = rin.u64(o) && rin.u64(l);
        if (ok) attachment_index_.emplace_back(o, l);
        break;
      }
      default:
        break;  // unknown or not needed: skipped
    }
    if (!ok) return fail("malformed " + op_str(rop) + " record at offset " + std::to_string(at));
    in.skip(rlen);
  }
  if (statistics_ && statistics_->message_count > 0 && chunk_indexes_.empty()) {
    return fail("the summary has no chunk index (messages outside chunks)");
  }
  if (statistics_ && statistics_->chunk_count != chunk_indexes_.size()) {
    return fail("the summary lists " + std::to_string(chunk_indexes_.size()) +
                " chunk indexes but its statistics count " +
                std::to_string(statistics_->chunk_count) + " chunks");
  }
  for (const auto& ci : chunk_indexes_) {
    if (ci.chunk_start_offset < data_start_ || ci.chunk_length < kRecordHeader ||
        ci.chunk_start_offset + ci.chunk_length > summary_start) {
      return fail("chunk index for offset " + std::to_string(ci.chunk_start_offset) +
                  " points outside the data section");
    }
  }
  std::stable_sort(chunk_indexes_.begin(), chunk_indexes_.end(),
                   [](const ChunkIndex& a, const ChunkIndex& b) {
                     return a.chunk_start_offset < b.chunk_start_offset;
                   });
  return {};
}

void Reader::load_indexed_extras() {
  auto read_record = [&](std::uint64_t o, std::uint64_t l, Opcode want,
                         std::vector<std::uint8_t>& body) {
    std::vector<std::uint8_t> rec;
    if (l < kRecordHeader || !read_at(o, l, rec) || rec[0] != static_cast<std::uint8_t>(want)) {
      warn(path_ + ": offset " + std::to_string(o) + ": the summary points to a " +
           opcode_name(static_cast<std::uint8_t>(want)) + " record that is not there; skipped");
      return false;
    }
    body.assign(rec.begin() + kRecordHeader, rec.end());
    return true;
  };
  for (const auto& [o, l] : metadata_index_) {
    std::vector<std::uint8_t> body;
    if (!read_record(o, l, Opcode::Metadata, body)) continue;
    wire::In in(body);
    Metadata m;
    if (wire::get(in, m)) {
      metadata_.push_back(std::move(m));
    } else {
      warn(path_ + ": offset " + std::to_string(o) + ": malformed Metadata record; skipped");
    }
  }
  for (const auto& [o, l] : attachment_index_) {
    std::vector<std::uint8_t> body;
    if (!read_record(o, l, Opcode::Attachment, body)) continue;
    wire::In in(body);
    Attachment a;
    std::uint32_t crc = 0;
    const bool ok = wire::get(in, a);
    const std::size_t crc_at = in.offset();
    if (!ok || !in.u32(crc)) {
      warn(path_ + ": offset " + std::to_string(o) + ": malformed Attachment record; skipped");
      continue;
    }
    if (options_.verify_crcs && crc != 0 &&
        crc32(std::span<const std::uint8_t>(body.data(), crc_at)) != crc) {
      warn(path_ + ": offset " + std::to_string(o) + ": attachment '" + a.name +
           "' CRC mismatch; skipped");
      continue;
    }
    attachments_.push_back(std::move(a));
  }
}

void Reader::rewind() {
  pending_.clear();
  done_ = false;
  next_chunk_ = 0;
  pos_ = data_start_;
  // The running data CRC restarts with the magic and the Header record.
  std::vector<std::uint8_t> head;
  crc_valid_ = static_cast<bool>(read_at(0, data_start_, head));
  running_crc_ = crc_valid_ ? crc32(head) : 0;
}

Result<std::optional<Message>> Reader::next() {
  while (pending_.empty()) {
    if (done_) {
      first_pass_ = false;
      return std::optional<Message>();
    }
    if (summary_ok_) {
      step_indexed();
    } else if (auto s = step_linear(); !s) {
      return s.error();
    }
  }
  Message m = std::move(pending_.front());
  pending_.pop_front();
  return std::optional<Message>(std::move(m));
}

void Reader::step_indexed() {
  if (next_chunk_ >= chunk_indexes_.size()) {
    done_ = true;
    return;
  }
  const ChunkIndex& ci = chunk_indexes_[next_chunk_++];
  std::vector<std::uint8_t>& rec = record_buf_;
  if (!read_at(ci.chunk_start_offset, ci.chunk_length, rec)) {
    warn(path_ + ": chunk at offset " + std::to_string(ci.chunk_start_offset) +
         " cannot be read; skipped");
    return;
  }
  wire::In in(rec);
  std::uint8_t op = 0;
  std::uint64_t len = 0;
  in.u8(op);
  in.u64(len);
  if (op != static_cast<std::uint8_t>(Opcode::Chunk) || len != ci.chunk_length - kRecordHeader) {
    warn(path_ + ": offset " + std::to_string(ci.chunk_start_offset) +
         ": the chunk index points to " + op_str(op) + " of " + std::to_string(len) +
         " bytes, not a Chunk of " + std::to_string(ci.chunk_length - kRecordHeader) +
         " bytes; skipped");
    return;
  }
  parse_chunk(std::span<const std::uint8_t>(rec).subspan(kRecordHeader), ci.chunk_start_offset);
}

Status Reader::step_linear() {
  const std::uint64_t at = pos_;
  if (size_ - at < kRecordHeader) {
    if (size_ == at) {
      warn(path_ + ": the file ends at offset " + std::to_string(at) +
           " without a DataEnd record (recording not closed: killed or still running?); "
           "every complete record before it was read");
    } else {
      warn(path_ + ": truncated at offset " + std::to_string(at) + ": " +
           std::to_string(size_ - at) + " bytes left, a record header needs 9; "
           "every complete record before it was read");
    }
    done_ = true;
    return {};
  }
  std::vector<std::uint8_t> head;
  if (auto s = read_at(at, kRecordHeader, head); !s) return s;
  wire::In hin(head);
  std::uint8_t op = 0;
  std::uint64_t len = 0;
  hin.u8(op);
  hin.u64(len);
  if (op == 0) {
    warn(path_ + ": offset " + std::to_string(at) +
         ": invalid opcode 0x00 (corrupt data); stopped reading, " + std::to_string(size_ - at) +
         " bytes not read");
    done_ = true;
    return {};
  }
  if (len > size_ - at - kRecordHeader) {
    warn(path_ + ": truncated at offset " + std::to_string(at) + ": " + op_str(op) +
         " record needs " + std::to_string(len) + " bytes, the file has " +
         std::to_string(size_ - at - kRecordHeader) +
         " left; stopped there, every complete record before it was read");
    done_ = true;
    return {};
  }
  std::vector<std::uint8_t>& content = record_buf_;
  if (auto s = read_at(at + kRecordHeader, len, content); !s) return s;
  pos_ = at + kRecordHeader + len;
  if (op != static_cast<std::uint8_t>(Opcode::DataEnd) && crc_valid_) {
    running_crc_ = crc32_update(crc32_update(running_crc_, head), content);
  }
  wire::In in(content);
  auto malformed = [&] {
    warn(path_ + ": offset " + std::to_string(at) + ": malformed " + op_str(op) +
         " record; skipped");
  };
  switch (static_cast<Opcode>(op)) {
    case Opcode::Schema: {
      Schema s;
      if (wire::get(in, s)) add_schema(std::move(s), at); else malformed();
      break;
    }
    case Opcode::Channel: {
      Channel c;
      if (wire::get(in, c)) add_channel(std::move(c), at); else malformed();
      break;
    }
    case Opcode::Message: {
      Message m;
      if (!wire::get(in, m)) {
        malformed();
      } else if (!channels_.count(m.channel_id)) {
        warn(path_ + ": offset " + std::to_string(at) + ": message on channel " +
             std::to_string(m.channel_id) + " that no earlier Channel record defines; skipped");
      } else {
        pending_.push_back(std::move(m));
      }
      break;
    }
    case Opcode::Chunk:
      parse_chunk(content, at);
      break;
    case Opcode::MessageIndex:
      break;  // chunks are read whole
    case Opcode::Metadata: {
      Metadata m;
      if (!wire::get(in, m)) malformed();
      else if (first_pass_) metadata_.push_back(std::move(m));
      break;
    }
    case Opcode::Attachment: {
      Attachment a;
      std::uint32_t crc = 0;
      const bool ok = wire::get(in, a);
      const std::size_t crc_at = in.offset();
      if (!ok || !in.u32(crc)) {
        malformed();
      } else if (options_.verify_crcs && crc != 0 &&
                 crc32(std::span<const std::uint8_t>(content.data(), crc_at)) != crc) {
        warn(path_ + ": offset " + std::to_string(at) + ": attachment '" + a.name +
             "' CRC mismatch; skipped");
      } else if (first_pass_) {
        attachments_.push_back(std::move(a));
      }
      break;
    }
    case Opcode::DataEnd: {
      std::uint32_t crc = 0;
      if (!in.u32(crc)) {
        malformed();
      } else if (options_.verify_crcs && crc != 0 && crc_valid_ && crc != running_crc_) {
        warn(path_ + ": data section CRC mismatch (DataEnd at offset " + std::to_string(at) +
             " says " + hex(crc) + ", the bytes before it give " + hex(running_crc_) +
             "): some record was altered");
      }
      data_end_ = true;
      done_ = true;
      break;
    }
    case Opcode::Footer:
      warn(path_ + ": offset " + std::to_string(at) + ": Footer without a DataEnd record before it");
      done_ = true;
      break;
    case Opcode::Header:
    case Opcode::ChunkIndex:
    case Opcode::AttachmentIndex:
    case Opcode::Statistics:
    case Opcode::MetadataIndex:
    case Opcode::SummaryOffset:
      warn(path_ + ": offset " + std::to_string(at) + ": " + op_str(op) +
           " record does not belong in the data section; skipped");
      break;
    default:
      warn(path_ + ": offset " + std::to_string(at) + ": unknown record " + op_str(op) + " of " +
           std::to_string(len) + " bytes; skipped");
      break;
  }
  return {};
}

void Reader::parse_chunk(std::span<const std::uint8_t> content, std::uint64_t offset) {
  const std::string where = path_ + ": chunk at offset " + std::to_string(offset);
  wire::In in(content);
  std::uint64_t start = 0, end = 0, usize = 0;
  std::uint32_t crc = 0;
  std::string cname;
  std::span<const std::uint8_t> records;
  if (!(in.u64(start) && in.u64(end) && in.u64(usize) && in.u32(crc) && in.str(cname) &&
        in.span64(records))) {
    warn(where + ": malformed chunk header (lengths do not fit the record); skipped");
    return;
  }
  auto c = parse_compression(cname);
  if (!c) {
    warn(where + ": " + c.message() + "; skipped");
    return;
  }
  if (first_pass_) ++compressions_[cname.empty() ? "none" : cname];
  std::span<const std::uint8_t> data_span = records;
  if (*c != Compression::None || records.size() != usize) {
    if (auto s = decompress(*c, records, usize, chunk_buf_); !s) {
      warn(where + ": " + s.message() + "; skipped");
      return;
    }
    data_span = chunk_buf_;
  }
  const auto* data = &data_span;
  if (options_.verify_crcs && crc != 0 && crc32(*data) != crc) {
    warn(where + ": CRC mismatch (chunk says " + hex(crc) + ", its " + std::to_string(usize) +
         " uncompressed bytes give " + hex(crc32(*data)) + "); skipped");
    return;
  }
  wire::In rin(*data);
  while (rin.left() > 0) {
    const std::size_t at = rin.offset();
    std::uint8_t op = 0;
    std::uint64_t len = 0;
    if (!rin.u8(op) || !rin.u64(len) || len > rin.left()) {
      warn(where + ": record " + op_str(op) + " at chunk offset " + std::to_string(at) +
           " claims " + std::to_string(len) + " bytes, the chunk has " +
           std::to_string(data->size() - std::min<std::size_t>(data->size(), at + 9)) +
           " left; rest of the chunk skipped");
      return;
    }
    const std::span<const std::uint8_t> body(data->data() + rin.offset(), len);
    wire::In bin(body);
    auto bad = [&] {
      warn(where + ": malformed " + op_str(op) + " record at chunk offset " + std::to_string(at) +
           "; skipped");
    };
    switch (static_cast<Opcode>(op)) {
      case Opcode::Schema: {
        Schema s;
        if (wire::get(bin, s)) add_schema(std::move(s), offset); else bad();
        break;
      }
      case Opcode::Channel: {
        Channel ch;
        if (wire::get(bin, ch)) add_channel(std::move(ch), offset); else bad();
        break;
      }
      case Opcode::Message: {
        Message m;
        if (!wire::get(bin, m)) {
          bad();
        } else if (!channels_.count(m.channel_id)) {
          warn(where + ": message at chunk offset " + std::to_string(at) + " on channel " +
               std::to_string(m.channel_id) + " that no earlier Channel record defines; skipped");
        } else {
          pending_.push_back(std::move(m));
        }
        break;
      }
      default:
        warn(where + ": unexpected record " + op_str(op) + " at chunk offset " +
             std::to_string(at) + "; skipped");
        break;
    }
    rin.skip(len);
  }
}

void Reader::add_schema(Schema s, std::uint64_t offset) {
  if (s.id == 0) return;  // invalid by the spec: ignored
  auto it = schemas_.find(s.id);
  if (it != schemas_.end() && (it->second.name != s.name || it->second.data != s.data)) {
    warn(path_ + ": offset " + std::to_string(offset) + ": schema " + std::to_string(s.id) +
         " redefined differently ('" + it->second.name + "' then '" + s.name + "'); kept the first");
    return;
  }
  schemas_[s.id] = std::move(s);
}

void Reader::add_channel(Channel c, std::uint64_t offset) {
  if (c.schema_id != 0 && !schemas_.count(c.schema_id)) {
    warn(path_ + ": offset " + std::to_string(offset) + ": channel " + std::to_string(c.id) +
         " ('" + c.topic + "') refers to schema " + std::to_string(c.schema_id) +
         " that no earlier Schema record defines");
  }
  auto it = channels_.find(c.id);
  if (it != channels_.end() && it->second.topic != c.topic) {
    warn(path_ + ": offset " + std::to_string(offset) + ": channel " + std::to_string(c.id) +
         " redefined with another topic; kept the first");
    return;
  }
  channels_[c.id] = std::move(c);
}

}  // namespace omnislam::mcap
