// dataset::PrefetchReader: the same events in the same order with the same
// bytes as reading and preparing them in the caller's thread, whatever the
// number of workers and the read-ahead; failures delivered where they
// happen; bounded read-ahead; rewind; stopping with events in flight.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/dataset/prefetch.hpp"
#include "services/sensor_replayer/image_wire.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

// A reader of `n` images (PNG-encoded noise, seeded) after a calibration,
// optionally failing at event `fail_at`; it counts how far it ran ahead.
class FakeReader : public dataset::DatasetReader {
 public:
  FakeReader(int n, int fail_at, std::atomic<int>* reads) : DatasetReader({}), n_(n), fail_at_(fail_at), reads_(reads) {
    cv::RNG rng(7);  // seeded: every reader has the same images
    for (int i = 0; i < n_; ++i) {
      cv::Mat m(48 + i % 5, 64, CV_8UC1);
      rng.fill(m, cv::RNG::UNIFORM, 0, 256);
      if (i % 3 == 0) cv::cvtColor(m, m, cv::COLOR_GRAY2BGR);
      std::vector<std::uint8_t> png;
      cv::imencode(".png", m, png);
      if (i == 4) png.resize(png.size() / 3);  // truncated: its decode fails
      pngs_.push_back(std::move(png));
    }
  }
  Result<std::optional<dataset::Event>> next() override {
    if (reads_) ++*reads_;
    const int k = pos_++;
    if (k == fail_at_) return fail("fake: read error at event " + std::to_string(k));
    if (k == 0) {
      dataset::CalibrationEvent c;
      c.rig_name = "fake";
      return std::optional<dataset::Event>(c);
    }
    if (k > n_) return std::optional<dataset::Event>{};
    dataset::ImageEvent im;
    im.camera_index = (k - 1) % 3;
    im.stamp_ns = 1'000'000'000LL * ((k - 1) / 3 + 1);
    im.encoding = "png";
    im.data = pngs_[static_cast<std::size_t>(k - 1)];
    im.source = "fake#" + std::to_string(k);
    return std::optional<dataset::Event>(im);
  }
  Status rewind() override {
    pos_ = 0;
    return {};
  }
  std::string description() const override { return "fake reader"; }

 private:
  int n_, fail_at_, pos_ = 0;
  std::atomic<int>* reads_;
  std::vector<std::vector<std::uint8_t>> pngs_;
};

struct Item {
  int kind = 0;  // 0 calibration, 1 image
  dataset::ImageEvent image;
  bool prepared_ok = true;
};

// The reference: read and decode in this thread.
std::vector<Item> serial(int n) {
  FakeReader r(n, -1, nullptr);
  std::vector<Item> out;
  while (true) {
    auto e = r.next();
    EXPECT_TRUE(e.ok());
    if (!e.ok() || !*e) break;
    Item it;
    if (auto* im = std::get_if<dataset::ImageEvent>(&**e)) {
      it.kind = 1;
      it.prepared_ok = replay::encode_for_wire(*im, "raw").ok();
      it.image = *im;
    }
    out.push_back(std::move(it));
  }
  return out;
}

dataset::PrefetchOptions decode_options(int workers, int max_events, bool jitter) {
  dataset::PrefetchOptions o;
  o.workers = workers;
  o.max_events = max_events;
  o.prepare = [jitter](dataset::Event& e) -> Status {
    auto* im = std::get_if<dataset::ImageEvent>(&e);
    if (!im) return {};
    // Uneven work so that workers finish out of order.
    if (jitter) std::this_thread::sleep_for(std::chrono::microseconds((im->data.size() * 7919) % 3000));
    return replay::encode_for_wire(*im, "raw");
  };
  return o;
}

std::vector<Item> drain(dataset::PrefetchReader& pf) {
  std::vector<Item> out;
  while (true) {
    auto e = pf.next();
    EXPECT_TRUE(e.ok()) << (e.ok() ? "" : e.message());
    if (!e.ok() || !*e) break;
    Item it;
    if (auto* im = std::get_if<dataset::ImageEvent>(&(*e)->event)) {
      it.kind = 1;
      it.image = *im;
      it.prepared_ok = (*e)->prepared.ok();
    }
    out.push_back(std::move(it));
  }
  return out;
}

void expect_same(const std::vector<Item>& a, const std::vector<Item>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].kind, b[i].kind) << i;
    EXPECT_EQ(a[i].prepared_ok, b[i].prepared_ok) << i;
    EXPECT_EQ(a[i].image.source, b[i].image.source) << i;
    EXPECT_EQ(a[i].image.encoding, b[i].image.encoding) << i;
    EXPECT_EQ(a[i].image.width, b[i].image.width) << i;
    EXPECT_EQ(a[i].image.step, b[i].image.step) << i;
    EXPECT_TRUE(a[i].image.data == b[i].image.data) << i;
  }
}

TEST(PrefetchReader, SameEventsAndBytesAsReadingInThisThread) {
  const std::vector<Item> ref = serial(40);
  ASSERT_EQ(ref.size(), 41u);
  // The reference decodes to mono8 and rgb8 (every third image is colour),
  // and event 4's truncated PNG fails: the test sees all three cases.
  EXPECT_EQ(ref[1].image.encoding, "rgb8");
  EXPECT_EQ(ref[2].image.encoding, "mono8");
  EXPECT_FALSE(ref[5].prepared_ok);
  for (int workers : {1, 2, 4})
    for (int max_events : {1, 3, 16}) {
      SCOPED_TRACE("workers " + std::to_string(workers) + ", max_events " + std::to_string(max_events));
      auto pf = dataset::PrefetchReader::create(std::make_unique<FakeReader>(40, -1, nullptr),
                                                decode_options(workers, max_events, true));
      ASSERT_TRUE(pf.ok()) << pf.message();
      expect_same(drain(**pf), ref);
      // After the end: the end again, no hang.
      auto again = (*pf)->next();
      ASSERT_TRUE(again.ok());
      EXPECT_FALSE(again->has_value());
    }
}

TEST(PrefetchReader, ReadErrorComesWhereItHappenedAndStays) {
  const std::vector<Item> ref = serial(40);
  auto pf = dataset::PrefetchReader::create(std::make_unique<FakeReader>(40, 9, nullptr), decode_options(2, 4, false));
  ASSERT_TRUE(pf.ok());
  for (int k = 0; k < 9; ++k) {
    auto e = (*pf)->next();
    ASSERT_TRUE(e.ok() && e->has_value()) << k;
  }
  for (int k = 0; k < 2; ++k) {
    auto e = (*pf)->next();
    ASSERT_FALSE(e.ok());
    EXPECT_NE(e.message().find("read error at event 9"), std::string::npos) << e.message();
  }
}

TEST(PrefetchReader, ReadAheadIsBounded) {
  std::atomic<int> reads{0};
  auto pf = dataset::PrefetchReader::create(std::make_unique<FakeReader>(40, -1, &reads), decode_options(2, 5, false));
  ASSERT_TRUE(pf.ok());
  // Let it run ahead as far as it may, then check it stopped there.
  auto settle = [&](int expected) {
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (reads.load() < expected && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(1ms);
    std::this_thread::sleep_for(100ms);
    return reads.load();
  };
  EXPECT_EQ(settle(5), 5);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE((*pf)->next().ok());
  EXPECT_EQ(settle(8), 8);  // 3 consumed, 5 ahead again
}

TEST(PrefetchReader, RewindStartsAgainFromTheCalibration) {
  const std::vector<Item> ref = serial(40);
  auto pf = dataset::PrefetchReader::create(std::make_unique<FakeReader>(40, -1, nullptr), decode_options(3, 8, true));
  ASSERT_TRUE(pf.ok());
  for (int k = 0; k < 13; ++k) ASSERT_TRUE((*pf)->next().ok());
  ASSERT_TRUE((*pf)->rewind().ok());
  expect_same(drain(**pf), ref);
  ASSERT_TRUE((*pf)->rewind().ok());  // also after the end
  expect_same(drain(**pf), ref);
}

TEST(PrefetchReader, StopsWithEventsInFlight) {
  // Destroyed while workers are busy and the reader waits for room: joins, no hang, no crash.
  for (int k = 0; k < 20; ++k) {
    auto pf = dataset::PrefetchReader::create(std::make_unique<FakeReader>(40, -1, nullptr), decode_options(2, 3, true));
    ASSERT_TRUE(pf.ok());
    if (k % 2) {
      ASSERT_TRUE((*pf)->next().ok());
    }
  }
}

TEST(PrefetchReader, BadOptionsNameTheKey) {
  dataset::PrefetchOptions o;
  o.max_events = 0;
  auto a = dataset::PrefetchReader::create(std::make_unique<FakeReader>(3, -1, nullptr), o);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.message().find("prefetch.max_events"), std::string::npos) << a.message();
  o.max_events = 4;
  o.workers = 0;
  auto b = dataset::PrefetchReader::create(std::make_unique<FakeReader>(3, -1, nullptr), o);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.message().find("prefetch.workers"), std::string::npos) << b.message();
  auto c = dataset::PrefetchReader::create(nullptr, {});
  ASSERT_FALSE(c.ok());
}

}  // namespace
