// MCAP writer and reader: round trips with every compression, the CRC32
// check value, and corrupt input (random truncations, flipped bytes, unknown
// records, chunks whose lengths lie, a recorder killed mid-file). The
// independent reader of our files is the npm validator (test_mcap_npm.cpp).
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "common/mcap/crc32.hpp"
#include "common/mcap/reader.hpp"
#include "common/mcap/writer.hpp"

using namespace omnislam;
namespace fs = std::filesystem;

namespace {

std::string temp_path(const std::string& name) {
  return (fs::path(::testing::TempDir()) / ("omnislam_mcap_" + name)).string();
}

std::vector<std::uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}
void write_file(const std::string& path, std::span<const std::uint8_t> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::uint64_t le64(const std::vector<std::uint8_t>& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t(b[at + i]) << (8 * i);
  return v;
}
void put_le64(std::vector<std::uint8_t>& b, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// Message k: on channel k % 3, log time k * 10 ms, payload depends on k.
struct Expected {
  std::uint16_t channel;
  std::uint64_t log_time;
  std::vector<std::uint8_t> data;
};
Expected expected_message(std::uint32_t k) {
  Expected e;
  e.channel = static_cast<std::uint16_t>(k % 3);
  e.log_time = 1'700'000'000'000'000'000ull + k * 10'000'000ull;
  e.data.resize(100 + (k * 37) % 300);
  for (std::size_t i = 0; i < e.data.size(); ++i) e.data[i] = static_cast<std::uint8_t>(k * 31 + i * 7);
  return e;
}

struct Written {
  std::string path;
  std::vector<mcap::ChunkIndex> chunks;  // as the reader of the complete file sees them
};

void write_messages(mcap::Writer& w, std::uint32_t n) {
  auto s1 = w.add_schema("omnislam::msg::A", "omgidl", std::vector<std::uint8_t>{'x', ';'});
  auto s2 = w.add_schema("omnislam::msg::B", "omgidl", std::vector<std::uint8_t>{'y', ';'});
  ASSERT_TRUE(s1.ok() && s2.ok());
  ASSERT_EQ(*w.add_channel(*s1, "omnislam/a", "cdr", {{"k", "v"}}), 0);
  ASSERT_EQ(*w.add_channel(*s2, "omnislam/b", "cdr"), 1);
  ASSERT_EQ(*w.add_channel(*s1, "omnislam/c", "cdr"), 2);
  for (std::uint32_t k = 0; k < n; ++k) {
    const Expected e = expected_message(k);
    ASSERT_TRUE(w.write_message(e.channel, k, e.log_time, e.log_time + 5, e.data).ok());
  }
}

Written write_test_file(const std::string& name, mcap::Compression c, std::uint32_t n = 200,
                        std::uint64_t chunk_size = 4096) {
  Written out;
  out.path = temp_path(name);
  mcap::WriterOptions o;
  o.compression = c;
  o.chunk_size = chunk_size;
  auto w = mcap::Writer::open(out.path, o);
  EXPECT_TRUE(w.ok()) << w.message();
  write_messages(**w, n);
  EXPECT_TRUE((*w)->write_metadata({"rig", {{"name", "test-rig"}, {"cameras", "5"}}}).ok());
  mcap::Attachment a;
  a.name = "rig.yaml";
  a.media_type = "application/yaml";
  a.log_time = 3;
  a.data = {'a', 'b', 'c'};
  EXPECT_TRUE((*w)->write_attachment(a).ok());
  EXPECT_TRUE((*w)->close().ok());
  mcap::ReaderOptions ro;
  ro.on_warning = [](const std::string&) {};
  auto r = mcap::Reader::open(out.path, ro);
  EXPECT_TRUE(r.ok()) << r.message();
  out.chunks = (*r)->chunk_indexes();
  return out;
}

struct ReadBack {
  std::vector<mcap::Message> messages;
  std::vector<std::string> warnings;
  bool opened = false;
  bool summary = false;
  std::string open_error;
};

ReadBack read_all(const std::string& path, mcap::ReaderOptions o = {}) {
  ReadBack rb;
  o.on_warning = [&rb](const std::string& w) { rb.warnings.push_back(w); };
  auto r = mcap::Reader::open(path, o);
  if (!r) {
    rb.open_error = r.message();
    return rb;
  }
  rb.opened = true;
  rb.summary = (*r)->has_summary();
  while (true) {
    auto m = (*r)->next();
    EXPECT_TRUE(m.ok()) << m.message();
    if (!m.ok() || !*m) break;
    rb.messages.push_back(std::move(**m));
  }
  return rb;
}

// Every delivered message is one we wrote, in order, intact.
void expect_prefix_intact(const ReadBack& rb, std::size_t first = 0) {
  for (std::size_t i = 0; i < rb.messages.size(); ++i) {
    const auto& m = rb.messages[i];
    const Expected e = expected_message(m.sequence);
    EXPECT_EQ(m.channel_id, e.channel);
    EXPECT_EQ(m.log_time, e.log_time);
    EXPECT_EQ(m.publish_time, e.log_time + 5);
    EXPECT_EQ(m.data, e.data) << "message " << m.sequence;
  }
}

bool any_warning_has(const ReadBack& rb, const std::string& needle) {
  for (const auto& w : rb.warnings)
    if (w.find(needle) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(Crc32, StandardCheckValue) {
  // The CRC-32/ISO-HDLC check value of "123456789" (zlib, PNG, MCAP).
  const std::string s = "123456789";
  EXPECT_EQ(mcap::crc32(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size())),
            0xCBF43926u);
  // Incremental == one shot, also over the 8-byte fast path.
  std::vector<std::uint8_t> b(1000);
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(i * 13 + 1);
  const auto one = mcap::crc32(b);
  const auto two = mcap::crc32_update(mcap::crc32(std::span(b).first(333)), std::span(b).subspan(333));
  EXPECT_EQ(one, two);
}

class McapRoundTrip : public ::testing::TestWithParam<mcap::Compression> {};

TEST_P(McapRoundTrip, EveryMessageSchemaChannelAndSummaryComesBack) {
  const auto c = GetParam();
  const Written f = write_test_file(std::string("rt_") + mcap::to_string(c) + ".mcap", c);
  ReadBack rb = read_all(f.path);
  ASSERT_TRUE(rb.opened) << rb.open_error;
  EXPECT_TRUE(rb.summary);
  EXPECT_TRUE(rb.warnings.empty()) << rb.warnings.front();
  ASSERT_EQ(rb.messages.size(), 200u);
  for (std::uint32_t k = 0; k < 200; ++k) EXPECT_EQ(rb.messages[k].sequence, k);
  expect_prefix_intact(rb);
  EXPECT_GT(f.chunks.size(), 5u);  // 4 KiB chunks

  auto r = mcap::Reader::open(f.path);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ((*r)->schemas().size(), 2u);
  EXPECT_EQ((*r)->schemas().at(2).name, "omnislam::msg::B");
  ASSERT_EQ((*r)->channels().size(), 3u);
  EXPECT_EQ((*r)->channels().at(0).metadata.at("k"), "v");
  EXPECT_EQ((*r)->channels().at(1).topic, "omnislam/b");
  ASSERT_TRUE((*r)->statistics().has_value());
  const auto& st = *(*r)->statistics();
  EXPECT_EQ(st.message_count, 200u);
  EXPECT_EQ(st.channel_message_counts.at(0), 67u);
  EXPECT_EQ(st.channel_message_counts.at(2), 66u);
  EXPECT_EQ(st.message_start_time, expected_message(0).log_time);
  EXPECT_EQ(st.message_end_time, expected_message(199).log_time);
  EXPECT_EQ(st.chunk_count, f.chunks.size());
  EXPECT_EQ((*r)->chunk_compressions().size(), 0u);  // counted while reading
  ASSERT_EQ((*r)->metadata().size(), 1u);
  EXPECT_EQ((*r)->metadata()[0].metadata.at("name"), "test-rig");
  ASSERT_EQ((*r)->attachments().size(), 1u);
  EXPECT_EQ((*r)->attachments()[0].data, (std::vector<std::uint8_t>{'a', 'b', 'c'}));

  // The same content by a linear scan, which also checks the data CRC.
  mcap::ReaderOptions lin;
  lin.use_summary = false;
  ReadBack rl = read_all(f.path, lin);
  EXPECT_FALSE(rl.summary);
  EXPECT_TRUE(rl.warnings.empty()) << rl.warnings.front();
  ASSERT_EQ(rl.messages.size(), 200u);
  expect_prefix_intact(rl);
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapRoundTrip,
                         ::testing::Values(mcap::Compression::None, mcap::Compression::Zstd,
                                           mcap::Compression::Lz4),
                         [](const auto& info) { return std::string(mcap::to_string(info.param)); });

TEST(McapWriter, BadOptionsNameTheKey) {
  mcap::WriterOptions o;
  o.chunk_size = 0;
  auto w = mcap::Writer::open(temp_path("bad.mcap"), o);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.message().find("chunk_size"), std::string::npos) << w.message();
  EXPECT_FALSE(mcap::parse_compression("gzip").ok());
  EXPECT_NE(mcap::parse_compression("gzip").message().find("gzip"), std::string::npos);
}

TEST(McapReader, NotAnMcapFileIsAnErrorNamingTheFile) {
  const std::string p = temp_path("not.mcap");
  write_file(p, std::vector<std::uint8_t>(100, 'x'));
  auto r = mcap::Reader::open(p);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find(p), std::string::npos);
  EXPECT_NE(r.message().find("magic"), std::string::npos);
  EXPECT_FALSE(mcap::Reader::open(temp_path("does-not-exist.mcap")).ok());
}

TEST(McapReader, RandomTruncationsDeliverEveryCompleteChunkAndWarn) {
  for (auto c : {mcap::Compression::Zstd, mcap::Compression::None}) {
    const Written f = write_test_file(std::string("trunc_src_") + mcap::to_string(c) + ".mcap", c);
    const auto full = read_file(f.path);
    std::mt19937 rng(1234);
    std::uniform_int_distribution<std::size_t> cut_at(0, full.size() - 1);
    const std::string p = temp_path("trunc.mcap");
    for (int trial = 0; trial < 150; ++trial) {
      const std::size_t cut = trial == 0 ? full.size() - 1 : cut_at(rng);
      write_file(p, std::span(full).first(cut));
      ReadBack rb = read_all(p);
      // The messages of every chunk that ends before the cut, nothing else
      // (chunks are in time order, so they are those up to the last one's end time).
      std::uint64_t expected = 0;
      std::size_t complete = 0;
      for (const auto& ci : f.chunks) {
        if (ci.chunk_start_offset + ci.chunk_length > cut) break;
        ++complete;
      }
      if (complete > 0) {
        for (std::uint32_t k = 0; k < 200; ++k) {
          if (expected_message(k).log_time <= f.chunks[complete - 1].message_end_time) ++expected;
        }
      }
      if (cut < 8 + 9) {
        EXPECT_FALSE(rb.opened) << "cut " << cut;
        continue;
      }
      if (!rb.opened) {
        // Only a cut inside the Header record may fail to open.
        EXPECT_LT(cut, 64u) << rb.open_error;
        continue;
      }
      EXPECT_FALSE(rb.summary) << "cut " << cut;
      EXPECT_EQ(rb.messages.size(), expected) << "cut at " << cut << " of " << full.size();
      expect_prefix_intact(rb);
      ASSERT_FALSE(rb.warnings.empty()) << "cut " << cut;
      EXPECT_NE(rb.warnings.front().find(p), std::string::npos) << rb.warnings.front();
      EXPECT_TRUE(any_warning_has(rb, "offset")) << rb.warnings.front();
    }
  }
}

TEST(McapReader, ChunkWithBadCrcIsSkippedWithAWarningOthersDelivered) {
  const Written f = write_test_file("crc.mcap", mcap::Compression::None);
  auto bytes = read_file(f.path);
  const auto& ci = f.chunks[2];
  // Flip one byte in the middle of the chunk's records (uncompressed data).
  bytes[ci.chunk_start_offset + ci.chunk_length - 50] ^= 0x5A;
  const std::string p = temp_path("crc_bad.mcap");
  write_file(p, bytes);
  for (bool summary : {true, false}) {
    mcap::ReaderOptions o;
    o.use_summary = summary;
    ReadBack rb = read_all(p, o);
    ASSERT_TRUE(rb.opened);
    EXPECT_TRUE(any_warning_has(rb, "CRC mismatch")) << ::testing::PrintToString(rb.warnings);
    EXPECT_TRUE(any_warning_has(rb, "offset " + std::to_string(ci.chunk_start_offset)));
    std::size_t in_chunk = 0;
    for (std::uint32_t k = 0; k < 200; ++k) {
      const auto t = expected_message(k).log_time;
      if (t >= ci.message_start_time && t <= ci.message_end_time) ++in_chunk;
    }
    EXPECT_EQ(rb.messages.size(), 200u - in_chunk);
    expect_prefix_intact(rb);
  }
  // A flipped byte inside a zstd chunk: the codec or the CRC notices.
  const Written z = write_test_file("crc_z.mcap", mcap::Compression::Zstd);
  auto zb = read_file(z.path);
  zb[z.chunks[1].chunk_start_offset + z.chunks[1].chunk_length - 20] ^= 0xFF;
  write_file(p, zb);
  ReadBack rz = read_all(p);
  EXPECT_LT(rz.messages.size(), 200u);
  EXPECT_GT(rz.messages.size(), 150u);
  EXPECT_TRUE(any_warning_has(rz, "offset " + std::to_string(z.chunks[1].chunk_start_offset)));
  expect_prefix_intact(rz);
}

TEST(McapReader, DataCrcMismatchIsReportedOnLinearScan) {
  const Written f = write_test_file("dcrc.mcap", mcap::Compression::None);
  auto bytes = read_file(f.path);
  // Alter a MessageIndex byte (not covered by a chunk CRC): only the data CRC sees it.
  const auto& ci = f.chunks[0];
  bytes[ci.chunk_start_offset + ci.chunk_length + 9 + 2 + 4 + 3] ^= 1;
  const std::string p = temp_path("dcrc_bad.mcap");
  write_file(p, bytes);
  mcap::ReaderOptions o;
  o.use_summary = false;
  ReadBack rb = read_all(p, o);
  EXPECT_EQ(rb.messages.size(), 200u);
  EXPECT_TRUE(any_warning_has(rb, "data section CRC mismatch")) << ::testing::PrintToString(rb.warnings);
}

TEST(McapReader, UnknownRecordsAreSkippedWithAWarning) {
  const Written f = write_test_file("unknown.mcap", mcap::Compression::Lz4);
  const auto bytes = read_file(f.path);
  // Header ends where the first chunk starts (our writer puts nothing between).
  const std::size_t first_chunk = f.chunks[0].chunk_start_offset;
  const std::size_t second_chunk = f.chunks[1].chunk_start_offset;
  std::vector<std::uint8_t> out(bytes.begin(), bytes.begin() + first_chunk);
  auto add_record = [&](std::uint8_t op, std::size_t len) {
    out.push_back(op);
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(len >> (8 * i)));
    for (std::size_t i = 0; i < len; ++i) out.push_back(static_cast<std::uint8_t>(i));
  };
  add_record(0x80, 17);  // application extension
  out.insert(out.end(), bytes.begin() + first_chunk, bytes.begin() + second_chunk);
  add_record(0x42, 5);   // reserved, unknown to this reader
  // The rest of the data section up to (not including) the summary: no footer.
  const std::size_t data_end = f.chunks.back().chunk_start_offset + f.chunks.back().chunk_length;
  out.insert(out.end(), bytes.begin() + second_chunk, bytes.begin() + data_end);
  const std::string p = temp_path("unknown_mod.mcap");
  write_file(p, out);
  ReadBack rb = read_all(p);
  ASSERT_TRUE(rb.opened);
  EXPECT_TRUE(any_warning_has(rb, "unknown record extension (0x80)")) << ::testing::PrintToString(rb.warnings);
  EXPECT_TRUE(any_warning_has(rb, "unknown record unknown (0x42)")) << ::testing::PrintToString(rb.warnings);
  EXPECT_TRUE(any_warning_has(rb, "offset " + std::to_string(first_chunk)));
  // Only the last chunk's message indexes are missing: every message is there
  // except none (message indexes are not needed to read chunks).
  EXPECT_EQ(rb.messages.size(), 200u);
  expect_prefix_intact(rb);
}

TEST(McapReader, ChunksWhoseLengthsLieAreSkippedWithAWarning) {
  const Written f = write_test_file("len.mcap", mcap::Compression::None);
  const auto bytes = read_file(f.path);
  const auto& ci = f.chunks[1];
  const std::size_t body = ci.chunk_start_offset + 9;  // start, end, usize, crc, compression "", records
  const std::size_t usize_at = body + 16, crc_at = body + 24, records_len_at = body + 32;
  const std::size_t records_at = records_len_at + 8;
  std::size_t in_chunk = 0;
  for (std::uint32_t k = 0; k < 200; ++k) {
    const auto t = expected_message(k).log_time;
    if (t >= ci.message_start_time && t <= ci.message_end_time) ++in_chunk;
  }
  const std::string p = temp_path("len_mod.mcap");
  struct Case {
    std::string name;
    std::function<void(std::vector<std::uint8_t>&)> edit;
    std::string warning;
    std::size_t lost;
  };
  std::vector<Case> cases = {
      {"uncompressed_size", [&](auto& b) { put_le64(b, usize_at, le64(b, usize_at) + 1); },
       "uncompressed_size", in_chunk},
      {"records length", [&](auto& b) { put_le64(b, records_len_at, 1ull << 40); },
       "malformed chunk header", in_chunk},
      {"inner message length",
       [&](auto& b) {
         // The CRC set to 0 (not checked) so the reader meets the bad length.
         for (int i = 0; i < 4; ++i) b[crc_at + i] = 0;
         put_le64(b, records_at + 1, 1ull << 33);
       },
       "rest of the chunk skipped", in_chunk},
      {"record length of the chunk", [&](auto& b) { put_le64(b, ci.chunk_start_offset + 1, 3); },
       "", 0},
  };
  for (const auto& c : cases) {
    auto b = bytes;
    c.edit(b);
    write_file(p, b);
    for (bool summary : {true, false}) {
      mcap::ReaderOptions o;
      o.use_summary = summary;
      ReadBack rb = read_all(p, o);
      ASSERT_TRUE(rb.opened) << c.name;
      ASSERT_FALSE(rb.warnings.empty()) << c.name;
      if (!c.warning.empty()) {
        EXPECT_TRUE(any_warning_has(rb, c.warning)) << c.name << ": " << ::testing::PrintToString(rb.warnings);
        EXPECT_TRUE(any_warning_has(rb, "offset " + std::to_string(ci.chunk_start_offset))) << c.name;
        EXPECT_EQ(rb.messages.size(), 200u - c.lost) << c.name << " summary " << summary;
      } else {
        // A lying record length derails a linear scan: it stops with a
        // warning; through the summary only that chunk is lost.
        EXPECT_LE(rb.messages.size(), 200u - in_chunk) << c.name;
      }
      expect_prefix_intact(rb);
    }
  }
}

TEST(McapWriter, KilledRecorderKeepsEveryCompleteChunk) {
  const std::string p = temp_path("killed.mcap");
  // Chunks close on time: messages are 10 ms apart and a chunk spans at most
  // 95 ms, so every chunk holds 10 messages and the 57th message sits in an
  // open chunk when the process dies: 50 messages are recoverable.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    mcap::WriterOptions o;
    o.chunk_size = 1ull << 30;
    o.chunk_duration_ns = 95'000'000;
    auto w = mcap::Writer::open(p, o);
    if (!w) _exit(3);
    auto s = (*w)->add_schema("omnislam::msg::A", "omgidl", std::vector<std::uint8_t>{'x'});
    for (int ch = 0; ch < 3; ++ch) (void)(*w)->add_channel(*s, "omnislam/" + std::to_string(ch), "cdr");
    for (std::uint32_t k = 0; k < 57; ++k) {
      const Expected e = expected_message(k);
      (void)(*w)->write_message(e.channel, k, e.log_time, e.log_time + 5, e.data);
    }
    kill(getpid(), SIGKILL);
    _exit(4);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ReadBack rb = read_all(p);
  ASSERT_TRUE(rb.opened) << rb.open_error;
  EXPECT_FALSE(rb.summary);
  EXPECT_EQ(rb.messages.size(), 50u);
  expect_prefix_intact(rb);
  EXPECT_TRUE(any_warning_has(rb, "no usable summary")) << ::testing::PrintToString(rb.warnings);
  EXPECT_TRUE(any_warning_has(rb, "without a DataEnd record")) << ::testing::PrintToString(rb.warnings);
}
