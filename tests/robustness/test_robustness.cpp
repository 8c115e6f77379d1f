// Bad input of every kind issue #18 found, each handed to the executables
// (or the reader) the way a user would: the test asserts the message names
// the input and the problem, the exit code, that no signal ended the process,
// and that the rest of the data is still used. Every test here is a row of
// docs/robustness.md (test_catalogue.cpp checks the table).
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/camera/rig_io.hpp"
#include "common/core/limits.hpp"
#include "common/dataset/contract_mcap.hpp"
#include "common/dataset/dataset.hpp"
#include "common/mcap/crc32.hpp"
#include "common/mcap/reader.hpp"
#include "common/mcap/writer.hpp"
#include "services/sensor_replayer/image_wire.hpp"
#include "services/tracker/image_decode.hpp"
#include "tests/robustness/robustness_util.hpp"

using namespace omnislam;
using namespace omnislam::robustness;
using namespace std::chrono_literals;

namespace {

const std::string kInprocess = OMNISLAM_INPROCESS;
const std::string kReplayer = OMNISLAM_REPLAYER;
const std::string kRecord = OMNISLAM_RECORD;
const std::string kConvert = OMNISLAM_CONVERT;
const std::string kSimulate = OMNISLAM_SIMULATE;
const std::string kCli = OMNISLAM_CLI;
const std::string kDeploy = OMNISLAM_DEPLOY_DIR;
const std::string kCyclone = kDeploy + "/transport-loopback-cyclone.yaml";
constexpr uid_t kNobody = 65534;

/// A 2 s stereo sequence (20 frames, 188x120 at scale 0.5 = 376x240, LiDAR)
/// simulated once into the build tree; tests damage copies of it. Tracking
/// initialises on it at about frame 11.
const fs::path& base_dataset() {
  static const fs::path base = [] {
    const fs::path b = fs::path(OMNISLAM_ROBUSTNESS_WORK) / "base";
    if (!fs::exists(b / ".complete")) {
      fs::remove_all(b);
      fs::create_directories(b.parent_path());
      const auto o = run({kSimulate, "--preset", "stereo_pinhole", "--scale", "0.5", "--duration", "2", "--seed",
                          "1", "--out", b.string()},
                         RunLimits::with_timeout(300s));
      if (o.code() != 0) ADD_FAILURE() << "simulate: " << o.describe();
      write_text(b / ".complete", "");
    }
    return b;
  }();
  return base;
}

fs::path copy_base(const TempDir& dir) {
  const fs::path d = dir / "seq";
  fs::copy(base_dataset(), d, fs::copy_options::recursive);
  fs::remove(d / ".complete");
  return d;
}

/// The PNG file with its IHDR claiming w x h (CRC recomputed, so the claim
/// reaches the decoder rather than failing libpng's CRC check).
void claim_png_size(const fs::path& png, std::uint32_t w, std::uint32_t h) {
  auto b = read_bytes(png);
  ASSERT_GE(b.size(), 33u);
  ASSERT_EQ(std::memcmp(b.data() + 12, "IHDR", 4), 0);
  auto be32 = [&](std::size_t at, std::uint32_t v) {
    b[at] = v >> 24, b[at + 1] = v >> 16 & 0xFF, b[at + 2] = v >> 8 & 0xFF, b[at + 3] = v & 0xFF;
  };
  be32(16, w);
  be32(20, h);
  be32(29, mcap::crc32(std::span<const std::uint8_t>(b.data() + 12, 17)));
  write_bytes(png, b);
}

void expect_no_signal(const Outcome& o) {
  EXPECT_FALSE(o.signalled()) << o.describe();
  EXPECT_FALSE(o.timed_out) << o.describe();
}

void expect_has(const Outcome& o, const std::string& text) {
  EXPECT_NE(o.output.find(text), std::string::npos) << "missing '" << text << "' in " << o.describe();
}

}  // namespace

// ---- images -----------------------------------------------------------------

TEST(BadImage, HeaderGuardNamesClaimedSize) {
  TempDir dir;
  const cv::Mat grey(40, 60, CV_8UC1, cv::Scalar(90));
  std::vector<std::uint8_t> png, jpg;
  ASSERT_TRUE(cv::imencode(".png", grey, png));
  ASSERT_TRUE(cv::imencode(".jpg", grey, jpg));
  EXPECT_EQ(dataset::png_size(png), std::make_pair(60u, 40u));
  EXPECT_EQ(dataset::jpeg_size(jpg), std::make_pair(60u, 40u));
  EXPECT_TRUE(dataset::check_image_header(png, "png").ok());
  EXPECT_TRUE(dataset::check_image_header(jpg, "jpeg").ok());

  write_bytes(dir / "big.png", png);
  claim_png_size(dir / "big.png", 60000, 60000);
  const auto s = dataset::check_image_header(read_bytes(dir / "big.png"), "png");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("60000x60000"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("16384"), std::string::npos) << s.message();

  // A JPEG whose frame header claims 65535 rows.
  auto j = jpg;
  const std::uint8_t sof0[2] = {0xFF, 0xC0};  // baseline frame header: FF C0, length, precision, height, width
  const auto sof = std::search(j.begin(), j.end(), std::begin(sof0), std::end(sof0));
  ASSERT_NE(sof, j.end());
  sof[5] = 0xFF, sof[6] = 0xFF;
  const auto sj = dataset::check_image_header(j, "jpeg");
  ASSERT_FALSE(sj.ok());
  EXPECT_NE(sj.message().find("60x65535"), std::string::npos) << sj.message();

  const std::vector<std::uint8_t> cut(png.begin(), png.begin() + 10);
  const auto st = dataset::check_image_header(cut, "png");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("not a PNG"), std::string::npos) << st.message();
}

TEST(BadImage, HugePngOnTheWireRefusedByTracker) {
  // --image-encoding png: the tracker decodes the file bytes itself.
  TempDir dir;
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", cv::Mat(40, 60, CV_8UC1, cv::Scalar(90)), png));
  write_bytes(dir / "big.png", png);
  claim_png_size(dir / "big.png", 60000, 60000);
  msg::Image m;
  m.encoding("png");
  m.width(60000);
  m.height(60000);
  m.data(read_bytes(dir / "big.png"));
  const auto g = tracker_service::decode_gray(m, "omnislam/cam/0/image");
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.message().find("omnislam/cam/0/image: PNG header claims 60000x60000 px"), 0u) << g.message();
  m.data(png);
  m.width(60);
  m.height(40);
  const auto ok = tracker_service::decode_gray(m, "omnislam/cam/0/image");
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(ok->cols, 60);
}

TEST(BadImage, RawPixelsShorterThanClaimedRefused) {
  // An MCAP image whose width/height/step claim more than its bytes, encoded
  // as PNG (replayer --image-encoding png, convert MCAP -> folder): OpenCV
  // would wrap and read past the end of the data.
  dataset::ImageEvent im;
  im.encoding = "mono8";
  im.width = 100;
  im.height = 100;
  im.step = 100;
  im.data.assign(5000, 7);
  auto s = replay::encode_for_wire(im, "png");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("mono8 image of 100x100 px, step 100, 5000 bytes: the sizes do not fit the data"),
            std::string::npos)
      << s.message();
  im.height = 50;  // what the bytes hold
  s = replay::encode_for_wire(im, "png");
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(im.encoding, "png");
  EXPECT_EQ(dataset::png_size(im.data), std::make_pair(100u, 50u));
}

TEST(BadImage, HugePngSkippedByInprocess) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  const auto images = camera_images(seq, 0);
  ASSERT_EQ(images.size(), 20u);
  claim_png_size(images[3], 60000, 60000);
  const auto o = run({kInprocess, seq.string()});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 0) << o.describe();
  expect_has(o, images[3].string());
  expect_has(o, "60000x60000");
  expect_has(o, "images skipped (unreadable, warned above): 1");
  expect_has(o, "frames: 20 with a pose");  // every frame still runs (frame 3 with one camera)
  EXPECT_EQ(count(o.output, "60000x60000"), 1u) << o.output;
}

TEST(BadImage, HugePngSkippedByReplayer) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  const auto images = camera_images(seq, 1);
  claim_png_size(images[5], 60000, 60000);
  const auto o = run({kReplayer, seq.string(), "--speed", "20", "--progress", "0", "--config", kCyclone,
                      "--domain", "171"});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 0) << o.describe();
  expect_has(o, images[5].string() + ": PNG header claims 60000x60000 px");
  expect_has(o, "20 frames, 39 images");
  expect_has(o, "1 bad images");
}

// ---- rig.yaml ---------------------------------------------------------------

namespace {
fs::path huge_resolution_rig(const fs::path& seq) {
  std::string rig = read_text(seq / "rig.yaml");
  const auto at = rig.find("resolution: [376, 240]");
  EXPECT_NE(at, std::string::npos) << rig;
  if (at != std::string::npos) rig.replace(at, 22, "resolution: [2000000000, 2000000000]");
  write_text(seq / "rig.yaml", rig);
  return seq / "rig.yaml";
}
}  // namespace

TEST(BadRig, HugeResolutionNamedByReader) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  const fs::path rig = huge_resolution_rig(seq);
  const auto r = read_rig_yaml(rig.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find(rig.string()), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("cameras[0].resolution"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("2000000000x2000000000"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("16384"), std::string::npos) << r.message();
  // The bound itself is accepted.
  std::string ok = read_text(rig);
  ok.replace(ok.find("[2000000000, 2000000000]"), 24, "[16384, 16384]");
  EXPECT_TRUE(parse_rig_yaml(ok, "edge").ok());
}

TEST(BadRig, HugeResolutionInprocessExits) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  huge_resolution_rig(seq);
  const auto o = run({kInprocess, seq.string()});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 1) << o.describe();
  expect_has(o, (seq / "rig.yaml").string() + ": cameras[0].resolution: 2000000000x2000000000 px");
}

TEST(BadRig, HugeResolutionSimulateExits) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  const fs::path rig = huge_resolution_rig(seq);
  const auto o = run({kSimulate, "--rig", rig.string(), "--duration", "1", "--out", (dir / "out").string()});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 2) << o.describe();
  expect_has(o, "--rig: " + rig.string() + ": cameras[0].resolution");
  expect_has(o, "at most 16384");
  EXPECT_FALSE(fs::exists(dir / "out" / "mav0"));
}

// ---- MCAP -------------------------------------------------------------------

namespace {
/// A small zstd MCAP with one channel and 50 messages of 1000 bytes.
void write_small_mcap(const fs::path& p) {
  mcap::WriterOptions o;
  o.compression = mcap::Compression::Zstd;
  o.chunk_size = 20000;
  auto w = mcap::Writer::open(p.string(), o);
  ASSERT_TRUE(w.ok()) << w.message();
  const std::string schema = "struct X { octet a; };";
  auto sid = (*w)->add_schema("X", "omgidl",
                              std::span(reinterpret_cast<const std::uint8_t*>(schema.data()), schema.size()));
  ASSERT_TRUE(sid.ok());
  auto cid = (*w)->add_channel(*sid, "omnislam/test", "cdr");
  ASSERT_TRUE(cid.ok());
  std::vector<std::uint8_t> data(1000);
  for (std::uint32_t i = 0; i < 50; ++i) {
    std::fill(data.begin(), data.end(), static_cast<std::uint8_t>(i));
    ASSERT_TRUE((*w)->write_message(*cid, i, 1000 + i, 1000 + i, data).ok());
  }
  ASSERT_TRUE((*w)->close().ok());
}
}  // namespace

TEST(BadMcap, DamagedHeaderLengthSaysSo) {
  TempDir dir;
  const fs::path p = dir / "x.mcap";
  write_small_mcap(p);
  auto b = read_bytes(p);
  ASSERT_EQ(b[8], 0x01);             // the Header record's opcode
  for (int i = 0; i < 8; ++i) b[9 + i] = 0x7F;  // its length: far past the end
  write_bytes(p, b);
  auto r = mcap::Reader::open(p.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find(p.string() + ": offset 8: the Header record says it is"), std::string::npos)
      << r.message();
  EXPECT_NE(r.message().find("damaged header"), std::string::npos) << r.message();
  EXPECT_EQ(r.message().find("found Header"), std::string::npos) << r.message();
  // A wrong opcode is said as such.
  b[8] = 0x05;
  write_bytes(p, b);
  r = mcap::Reader::open(p.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("expected a Header record (0x01) after the magic, found"), std::string::npos)
      << r.message();
}

TEST(BadMcap, HugeChunkSizeSkippedRestRead) {
  TempDir dir;
  const fs::path p = dir / "x.mcap";
  write_small_mcap(p);
  std::uint64_t first_chunk = 0;
  std::size_t chunks = 0;
  {
    auto r = mcap::Reader::open(p.string());
    ASSERT_TRUE(r.ok()) << r.message();
    chunks = (*r)->chunk_indexes().size();
    ASSERT_GE(chunks, 2u);
    first_chunk = (*r)->chunk_indexes()[0].chunk_start_offset;
  }
  auto b = read_bytes(p);
  ASSERT_EQ(b[first_chunk], 0x06);  // Chunk: opcode, length, start, end, uncompressed_size
  const std::uint64_t huge = 1ull << 40;
  std::memcpy(b.data() + first_chunk + 25, &huge, 8);
  write_bytes(p, b);
  std::vector<std::string> warnings;
  mcap::ReaderOptions o;
  o.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  auto r = mcap::Reader::open(p.string(), o);
  ASSERT_TRUE(r.ok()) << r.message();
  std::size_t n = 0;
  while (true) {
    auto m = (*r)->next();
    ASSERT_TRUE(m.ok()) << m.message();
    if (!*m) break;
    ++n;
  }
  EXPECT_GT(n, 0u);   // the other chunks are read
  EXPECT_LT(n, 50u);  // the damaged one is not
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings[0].find(p.string() + ": chunk at offset " + std::to_string(first_chunk)), std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[0].find("uncompressed_size 1099511627776 is more than the 1073741824 bytes"), std::string::npos)
      << warnings[0];
}

// ---- omnislam-record output ---------------------------------------------------

TEST(BadRecordOutput, MissingDirectory) {
  TempDir dir;
  const std::string out = (dir / "no/such/dir/x.mcap").string();
  const auto o = run({kRecord, out, "--duration", "1", "--config", kCyclone, "--domain", "172"});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 2) << o.describe();
  expect_has(o, out + ": cannot create: No such file or directory");
}

TEST(BadRecordOutput, ReadOnlyDirectory) {
  TempDir dir;
  fs::create_directories(dir / "ro");
  fs::permissions(dir / "ro", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                                  fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  fs::permissions(dir.path(), fs::perms::others_read | fs::perms::others_exec, fs::perm_options::add);
  RunLimits lim;
  if (geteuid() == 0) lim.as_user = kNobody;  // root writes anywhere
  const std::string out = (dir / "ro/x.mcap").string();
  const auto o = run({kRecord, out, "--duration", "1", "--config", kCyclone, "--domain", "172"}, lim);
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 2) << o.describe();
  expect_has(o, out + ": cannot create: Permission denied");
}

TEST(BadRecordOutput, DevFull) {
  const auto o = run({kRecord, "/dev/full", "--duration", "1", "--config", kCyclone, "--domain", "172"});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 2) << o.describe();
  expect_has(o, "/dev/full: flush failed at offset");
  expect_has(o, "No space left on device");
}

TEST(BadRecordOutput, WriteFailureMidRunKeepsWhatWasWritten) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  const fs::path out = dir / "rec.mcap";
  // The recorder may write 300 kB (RLIMIT_FSIZE; SIGXFSZ ignored, so writes
  // past it fail with EFBIG as on a full disk); 40 PNG images are ~ 2 MB.
  RunLimits lim;
  lim.max_file_bytes = 300'000;
  lim.timeout = 90s;
  Outcome rec_o, rep_o;
  std::thread recorder([&] {
    rec_o = run({kRecord, out.string(), "--duration", "6", "--chunk-size", "0.02", "--compression", "none",
                 "--config", kCyclone, "--domain", "173"},
                lim, dir / "record.log");
  });
  std::this_thread::sleep_for(1s);
  rep_o = run({kReplayer, seq.string(), "--image-encoding", "png", "--speed", "2", "--wait-readers", "1",
               "--wait-timeout", "20", "--progress", "0", "--config", kCyclone, "--domain", "173"},
              RunLimits::with_timeout(60s), dir / "replay.log");
  recorder.join();
  EXPECT_EQ(rep_o.code(), 0) << rep_o.describe();
  expect_no_signal(rec_o);
  EXPECT_EQ(rec_o.code(), 1) << rec_o.describe();
  expect_has(rec_o, out.string() + ": write failed at offset");
  expect_has(rec_o, "File too large");
  expect_has(rec_o, "further write errors are only counted");
  expect_has(rec_o, "message(s) could not be written to " + out.string());
  EXPECT_LE(count(rec_o.output, "write failed at offset"), 3u) << rec_o.output;  // not once per sample
  // What was written before the failure is readable.
  ASSERT_TRUE(fs::exists(out));
  EXPECT_LE(fs::file_size(out), 300'000u);
  auto ds = dataset::open_dataset(out.string());
  ASSERT_TRUE(ds.ok()) << ds.message();
  std::size_t images = 0;
  while (true) {
    auto e = (*ds)->next();
    ASSERT_TRUE(e.ok()) << e.message();
    if (!*e) break;
    images += std::holds_alternative<dataset::ImageEvent>(**e);
  }
  EXPECT_GE(images, 1u);
}

// ---- omnislam-convert ---------------------------------------------------------

namespace {
fs::path convert_base_to_mcap(const TempDir& dir) {
  const fs::path seq = copy_base(dir);
  const fs::path m = dir / "x.mcap";
  const auto o = run({kConvert, seq.string(), m.string()});
  EXPECT_EQ(o.code(), 0) << o.describe();
  return m;
}
}  // namespace

TEST(BadConvert, OutputIsInputRefused) {
  TempDir dir;
  const fs::path m = convert_base_to_mcap(dir);
  const auto before = read_bytes(m);
  ASSERT_GT(before.size(), 1'000'000u);
  const auto o = run({kConvert, m.string(), (dir.path() / "." / "x.mcap").string()});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 2) << o.describe();
  expect_has(o, "is the input " + m.string() + " (the same file); nothing written");
  EXPECT_TRUE(read_bytes(m) == before);
}

TEST(BadConvert, OutputSymlinkToInputRefused) {
  TempDir dir;
  const fs::path m = convert_base_to_mcap(dir);
  const auto before = read_bytes(m);
  fs::create_symlink(m, dir / "link.mcap");
  const auto o = run({kConvert, m.string(), (dir / "link.mcap").string()});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 2) << o.describe();
  expect_has(o, "error: output " + (dir / "link.mcap").string() + " is the input");
  EXPECT_TRUE(read_bytes(m) == before);
}

TEST(BadConvert, FailedConvertKeepsExistingOutput) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  const auto images = camera_images(seq, 0);
  claim_png_size(images[7], 60000, 60000);  // --image-encoding raw decodes it: the convert fails there
  const fs::path out = dir / "out.mcap";
  write_text(out, "an earlier recording");
  const auto o = run({kConvert, seq.string(), out.string(), "--image-encoding", "raw"});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 1) << o.describe();
  expect_has(o, images[7].string() + ": PNG header claims 60000x60000 px");
  expect_has(o, out.string() + " is unchanged");
  EXPECT_EQ(read_text(out), "an earlier recording");
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
}

// ---- omnislam-simulate ----------------------------------------------------------

TEST(BadSimulateOption, StartPlusDurationOverflow) {
  TempDir dir;
  const auto o = run({kSimulate, "--preset", "stereo_pinhole", "--scale", "0.25", "--duration", "1", "--start-ns",
                      "9223372036854775000", "--out", (dir / "out").string()});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 2) << o.describe();
  expect_has(o, "--start-ns: sequence.start_ns: must be in [0, ");
  expect_has(o, "fits in int64 ns, got 9223372036854775000");
  EXPECT_FALSE(fs::exists(dir / "out" / "mav0"));
}

// ---- omnislam-inprocess results -------------------------------------------------

TEST(BadRunResult, NeverInitialisedSaysSoWithoutAte) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  // The first 5 frames: tracking initialises only at about frame 11.
  const auto o = run({kInprocess, seq.string(), "--max-frames", "5", "--ground-truth",
                      (seq / "groundtruth_tum.txt").string()});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 3) << o.describe();
  expect_has(o, "frames: 5 with a pose (0 tracked, 0 degraded, 0 lost, 5 initialising)");
  expect_has(o, "tracking never initialised: no frame of the 5 has a tracked pose");
  expect_has(o, "ATE: not computed: tracking never initialised");
  EXPECT_EQ(o.output.find("ATE ("), std::string::npos) << o.output;
  // The whole sequence does initialise: counted as tracked, an ATE, exit 0.
  const auto full = run({kInprocess, seq.string(), "--ground-truth", (seq / "groundtruth_tum.txt").string()});
  EXPECT_EQ(full.code(), 0) << full.describe();
  expect_has(full, "ATE (");
  EXPECT_EQ(full.output.find("never initialised"), std::string::npos) << full.output;
}

// The same input and config give the same messages between the stages, run
// after run (the in-process pipeline is the services' reference): every
// stage is in the digests, and a changed budget changes them.
TEST(InprocessDigests, TwoRunsGiveTheSameMessagesAtEveryStage) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  auto digests = [&](const std::string& name, std::vector<std::string> extra) {
    const fs::path f = dir / name;
    std::vector<std::string> args = {kInprocess, seq.string(), "--stage-digests", f.string(), "--progress", "0"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto o = run(args);
    expect_no_signal(o);
    // 0, or 3 when tracking never initialises (a small budget does not).
    EXPECT_TRUE(o.code() == 0 || (o.code() == 3 && !extra.empty())) << o.describe();
    return read_text(f);
  };
  const std::string a = digests("a.dig", {}), b = digests("b.dig", {});
  EXPECT_EQ(a, b) << "two runs of the same input differ";
  std::istringstream in(a);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frame_seq stage camera digest");
  std::map<std::string, int> per_stage;
  std::set<std::string> distinct;
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::uint64_t seq_no = 0;
    std::string stage, digest;
    long camera = -2;
    ASSERT_TRUE(l >> seq_no >> stage >> camera >> digest) << line;
    EXPECT_EQ(digest.size(), 16u) << line;
    EXPECT_EQ(digest.find_first_not_of("0123456789abcdef"), std::string::npos) << line;
    ++per_stage[stage];
    distinct.insert(digest);
  }
  // 20 frames of 2 cameras: a FeatureSet and a DepthSet each; a quota, a
  // selection and feedback per posed frame.
  EXPECT_EQ(per_stage["features"], 40);
  EXPECT_EQ(per_stage["depth"], 40);
  EXPECT_GE(per_stage["selected"], 19);
  EXPECT_GE(per_stage["quota"], 19);
  EXPECT_GE(per_stage["feedback"], 19);
  EXPECT_GT(distinct.size(), 100u) << "the digests do not depend on the content";
  EXPECT_NE(a, digests("c.dig", {"--budget", "40"})) << "a different budget gave the same messages";
}

TEST(InprocessDigests, UnwritableFileIsNamed) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  const std::string bad = (dir / "no-such-dir" / "x.dig").string();
  const auto o = run({kInprocess, seq.string(), "--stage-digests", bad});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 2) << o.describe();
  expect_has(o, bad + ": cannot write");
}

TEST(BadRunResult, StartPastEndSaysSo) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  const auto o = run({kInprocess, seq.string(), "--start", "1000"});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 1) << o.describe();
  expect_has(o, "--start 1000 s is past the end of the data (" + seq.string() + " spans 1.9");
  const auto r = run({kReplayer, seq.string(), "--start", "1000", "--speed", "20", "--progress", "0", "--config",
                      kCyclone, "--domain", "171"});
  expect_no_signal(r);
  EXPECT_EQ(r.code(), 1) << r.describe();
  expect_has(r, seq.string() + ": no frame published (--start 1000 s is past the end of the data?)");
}

// ---- command-line values ----------------------------------------------------------

TEST(BadOption, NegativeBudget) {
  const auto o = run({kInprocess, "/nonexistent", "--budget", "-5"});
  expect_no_signal(o);
  EXPECT_NE(o.code(), 0) << o.describe();
  expect_has(o, "--budget: must be in [0, 1000000], got -5");
}

TEST(BadOption, NanStart) {
  for (const std::string& tool : {kInprocess, kReplayer}) {
    const auto o = run({tool, "/nonexistent", "--start", "nan"});
    expect_no_signal(o);
    EXPECT_NE(o.code(), 0) << o.describe();
    expect_has(o, "--start: must be a finite number, got 'nan'");
  }
}

TEST(BadOption, UnknownLogLevel) {
  for (const std::string& tool : {kInprocess, kRecord, kReplayer}) {
    const auto o = run({tool, "/nonexistent", "--log-level", "shouty"});
    expect_no_signal(o);
    EXPECT_NE(o.code(), 0) << o.describe();
    expect_has(o, "--log-level: shouty not in {trace,debug,info,warn,error,off}");
  }
}

TEST(BadOption, NegativeRecordDuration) {
  const auto o = run({kRecord, "/tmp/x.mcap", "--duration", "-1"});
  expect_no_signal(o);
  EXPECT_NE(o.code(), 0) << o.describe();
  expect_has(o, "--duration: must be >= 0, got -1");
}

TEST(BadOption, MistypedFlagSuggestsNearest) {
  const auto o = run({kInprocess, "/nonexistent", "--budgte", "5"});
  expect_no_signal(o);
  EXPECT_NE(o.code(), 0) << o.describe();
  expect_has(o, "unknown option '--budgte' (did you mean --budget?)");
  const auto r = run({kRecord, "x.mcap", "--duraton=3"});
  expect_has(r, "unknown option '--duraton=3' (did you mean --duration?)");
  const auto far = run({kInprocess, "/nonexistent", "--zzzzzzzzzzzz"});
  expect_has(far, "unknown option '--zzzzzzzzzzzz'\n");
}

TEST(BadOption, ZeroWindowShortMessage) {
  const auto o = run({kCli, "topic", "hz", "omnislam/rig/pose", "--window", "0"});
  expect_no_signal(o);
  EXPECT_NE(o.code(), 0) << o.describe();
  expect_has(o, "--window: must be > 0, got 0");
  EXPECT_LT(o.output.size(), 300u) << o.output;  // was a 300-digit number
}

TEST(BadOption, MissingConfigFileNamed) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  const auto o = run({kInprocess, seq.string(), "--config", "/nonexistent/pipeline.yaml"});
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 2) << o.describe();
  expect_has(o, "/nonexistent/pipeline.yaml: cannot open the pipeline config file: no such file");
  EXPECT_EQ(o.output.find("bad file"), std::string::npos) << o.output;
  const auto r = run({kRecord, (dir / "x.mcap").string(), "--config", "/nonexistent/transport.yaml"});
  EXPECT_EQ(r.code(), 2) << r.describe();
  expect_has(r, "/nonexistent/transport.yaml: cannot open the config file: no such file");
}

// ---- dataset folders ------------------------------------------------------------

TEST(BadDataset, HeaderOnlyCsvWarnsAndUsesTheRest) {
  TempDir dir;
  const fs::path seq = copy_base(dir);
  write_text(seq / "mav0/cam1/data.csv", "#timestamp [ns],filename\n");
  auto ds = dataset::open_dataset(seq.string());
  ASSERT_TRUE(ds.ok()) << ds.message();
  std::size_t cam0 = 0, cam1 = 0, scans = 0;
  while (true) {
    auto e = (*ds)->next();
    ASSERT_TRUE(e.ok()) << e.message();
    if (!*e) break;
    if (auto* im = std::get_if<dataset::ImageEvent>(&**e)) (im->camera_index == 0 ? cam0 : cam1)++;
    scans += std::holds_alternative<dataset::ScanEvent>(**e);
  }
  EXPECT_EQ(cam0, 20u);
  EXPECT_EQ(cam1, 0u);
  EXPECT_EQ(scans, 20u);
  const auto& w = (*ds)->warnings();
  EXPECT_TRUE(std::any_of(w.begin(), w.end(), [&](const std::string& s) {
    return s == (seq / "mav0/cam1/data.csv").string() + ": no data lines (only a header or comments); no data from cam1";
  })) << ::testing::PrintToString(w);
}

TEST(BadDataset, UnreadableFolderSaysPermission) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root to run the reader as another user";
  TempDir dir;
  const fs::path seq = copy_base(dir);
  fs::permissions(dir.path(), fs::perms::others_exec, fs::perm_options::add);
  fs::permissions(seq, fs::perms::owner_all);  // 0700, owned by root
  RunLimits lim;
  lim.as_user = kNobody;
  const auto o = run({kInprocess, seq.string()}, lim);
  expect_no_signal(o);
  EXPECT_EQ(o.code(), 1) << o.describe();
  expect_has(o, seq.string() + ": cannot read the folder: Permission denied");
}
