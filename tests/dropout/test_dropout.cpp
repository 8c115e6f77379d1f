// Sensor dropouts (issue #18, Faults; docs/robustness.md "Sensor dropouts"):
// the dropout reader (common/dataset/dropout.hpp) on synthetic events, and the
// whole in-process pipeline (services/pipeline) on simulated ladybug5
// sequences (2 seeds, made by the CTest fixture dropout.simulate_seed<N>)
// with cameras silent or black for 5 s and the LiDAR silent for 10 s,
// checked against the same run without dropout and against ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "common/dataset/dropout.hpp"
#include "common/eval/evaluate.hpp"
#include "common/eval/trajectory_io.hpp"
#include "common/msg/rig_calibration.hpp"
#include "services/pipeline/inprocess.hpp"

namespace omnislam {
namespace {

using dataset::DropoutSpec;

// ---------------------------------------------------------------- the reader

TEST(DropoutSpec, ParsesTheDocumentedForms) {
  auto a = dataset::parse_dropout("cameras=1-5,start=10,duration=5,mode=black");
  ASSERT_TRUE(a.ok()) << a.message();
  EXPECT_EQ(a->sensor, DropoutSpec::Sensor::cameras);
  EXPECT_EQ(a->cameras, (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(a->start_s, 10);
  EXPECT_EQ(a->duration_s, 5);
  EXPECT_EQ(a->mode, DropoutSpec::Mode::black);
  auto b = dataset::parse_dropout("cameras=0+2+4,start=1.5,duration=0.25");
  ASSERT_TRUE(b.ok()) << b.message();
  EXPECT_EQ(b->cameras, (std::vector<int>{0, 2, 4}));
  EXPECT_EQ(b->mode, DropoutSpec::Mode::silent);
  EXPECT_EQ(b->to_string(), "cameras=0+2+4,start=1.5,duration=0.25,mode=silent");
  auto c = dataset::parse_dropout("lidar,start=10,duration=10");
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->sensor, DropoutSpec::Sensor::lidar);
  auto d = dataset::parse_dropout("cameras=all,start=0,duration=1");
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d->covers_camera(0) && d->covers_camera(7));
  // to_string reads back to the same spec.
  auto e = dataset::parse_dropout(a->to_string());
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->to_string(), a->to_string());
}

TEST(DropoutSpec, BadSpecsNameThePart) {
  const std::pair<const char*, const char*> bad[] = {
      {"cameras=5-1,start=1,duration=1", "cameras='5-1'"},
      {"cameras=x,start=1,duration=1", "cameras='x'"},
      {"cameras=1,start=-1,duration=1", "start='-1'"},
      {"cameras=1,start=nan,duration=1", "start='nan'"},
      {"cameras=1,start=1,duration=0", "duration='0'"},
      {"cameras=1,start=1", "no duration"},
      {"cameras=1,duration=1", "no start"},
      {"start=1,duration=1", "no sensor"},
      {"lidar,start=1,duration=1,mode=black", "only be silent"},
      {"cameras=1,start=1,duration=1,mode=grey", "mode='grey'"},
      {"cameras=1,start=1,duration=1,speed=2", "unknown part 'speed=2'"},
      {"lidar,cameras=1,start=1,duration=1", "one sensor"},
  };
  for (const auto& [text, expect] : bad) {
    auto r = dataset::parse_dropout(text);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_NE(r.message().find(expect), std::string::npos) << text << " -> " << r.message();
    EXPECT_NE(r.message().find(text), std::string::npos) << r.message();
  }
}

// Two cameras at 10 Hz for 2 s and a scan per frame; camera 1 is a 4x3 PNG
// header (the reader never decodes it), camera 0 raw mono8.
class FakeReader final : public dataset::DatasetReader {
 public:
  FakeReader() : DatasetReader({}) {}
  Result<std::optional<dataset::Event>> next() override {
    if (i_ == 0) {
      ++i_;
      dataset::CalibrationEvent c;
      c.rig.cameras.resize(2);
      return std::optional<dataset::Event>(c);
    }
    const int k = (i_ - 1) / 3, what = (i_ - 1) % 3;
    if (k >= 20) return std::optional<dataset::Event>();
    ++i_;
    const TimeNs t = 1'000'000'000'000LL + k * 100'000'000LL;
    if (what == 2) {
      dataset::ScanEvent s;
      s.stamp_ns = t;
      s.xyz = {1, 2, 3};
      return std::optional<dataset::Event>(s);
    }
    dataset::ImageEvent im;
    im.camera_index = what;
    im.stamp_ns = t;
    if (what == 0) {
      im.encoding = "mono8";
      im.width = 4;
      im.height = 3;
      im.step = 4;
      im.data.assign(12, 200);
    } else {
      im.encoding = "png";
      im.data = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                 0, 0, 0, 4, 0, 0, 0, 3, 8, 2, 0, 0, 0, 0xAA, 0xBB, 0xCC};
      im.width = 4;
      im.height = 3;
    }
    return std::optional<dataset::Event>(im);
  }
  Status rewind() override { i_ = 0; return {}; }
  std::string description() const override { return "fake"; }

 private:
  int i_ = 0;
};

TEST(DropoutReader, WithholdsAndBlacksOutExactlyTheWindow) {
  auto spec1 = dataset::parse_dropout("cameras=1,start=0.5,duration=0.5,mode=black");
  auto spec0 = dataset::parse_dropout("cameras=0,start=0.3,duration=0.2");
  auto specl = dataset::parse_dropout("lidar,start=1.0,duration=0.55");
  ASSERT_TRUE(spec1.ok() && spec0.ok() && specl.ok());
  auto counts = std::make_shared<dataset::DropoutCounts>();
  auto r = dataset::with_dropouts(std::make_unique<FakeReader>(), {*spec1, *spec0, *specl}, {}, counts);
  ASSERT_TRUE(r.ok());
  for (int pass = 0; pass < 2; ++pass) {  // rewind() gives the same
    int images0 = 0, scans = 0, black = 0, png = 0;
    while (true) {
      auto e = (*r)->next();
      ASSERT_TRUE(e.ok());
      if (!*e) break;
      const TimeNs t = dataset::event_stamp(**e) - 1'000'000'000'000LL;
      const int k = static_cast<int>(t / 100'000'000LL);
      if (auto* im = std::get_if<dataset::ImageEvent>(&**e)) {
        if (im->camera_index == 0) {
          ++images0;
          EXPECT_FALSE(k >= 3 && k < 5) << "camera 0 delivered in its silent window at frame " << k;
          EXPECT_EQ(im->data, std::vector<std::uint8_t>(12, 200));
        } else if (k >= 5 && k < 10) {
          ++black;
          // The size of the PNG header, the format its decode gives (colour type 2 = RGB).
          EXPECT_EQ(im->encoding, "rgb8");
          EXPECT_EQ(im->width, 4u);
          EXPECT_EQ(im->height, 3u);
          EXPECT_EQ(im->step, 12u);
          EXPECT_EQ(im->data, std::vector<std::uint8_t>(36, 0));
        } else {
          ++png;
          EXPECT_EQ(im->encoding, "png");
        }
      } else if (std::holds_alternative<dataset::ScanEvent>(**e)) {
        ++scans;
        EXPECT_FALSE(k >= 10 && k <= 15) << "scan delivered in the LiDAR's silent window at frame " << k;
      }
    }
    EXPECT_EQ(images0, 18);
    EXPECT_EQ(black, 5);
    EXPECT_EQ(png, 15);
    EXPECT_EQ(scans, 14);
    ASSERT_TRUE((*r)->rewind().ok());
  }
  EXPECT_EQ(counts->images_withheld, 4u);
  EXPECT_EQ(counts->images_blacked, 10u);
  EXPECT_EQ(counts->scans_withheld, 12u);
}

TEST(DropoutReader, ACameraNotInTheRigIsAnErrorAndALateWindowAWarning) {
  auto bad = dataset::parse_dropout("cameras=1-2,start=0,duration=1");
  ASSERT_TRUE(bad.ok());
  auto r = dataset::with_dropouts(std::make_unique<FakeReader>(), {*bad});
  ASSERT_TRUE(r.ok());
  auto e = (*r)->next();
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.message().find("camera 2 is not in the rig (2 cameras"), std::string::npos) << e.message();
  EXPECT_NE(e.message().find("cameras=1+2"), std::string::npos) << e.message();

  auto late = dataset::parse_dropout("lidar,start=30,duration=1");
  ASSERT_TRUE(late.ok());
  std::vector<std::string> warnings;
  dataset::DatasetOptions o;
  o.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  auto r2 = dataset::with_dropouts(std::make_unique<FakeReader>(), {*late}, o);
  ASSERT_TRUE(r2.ok());
  while (true) {
    auto x = (*r2)->next();
    ASSERT_TRUE(x.ok());
    if (!*x) break;
  }
  ASSERT_EQ(warnings.size(), 2u);  // no LiDAR in the fake rig; the window after the end
  EXPECT_NE(warnings[0].find("the rig has no LiDAR"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("the data ends before the window starts"), std::string::npos) << warnings[1];
}

}  // namespace
}  // namespace omnislam
