// The in-process pipeline with sensor dropouts on simulated ladybug5
// sequences (16 s loop, 10 Hz, 6 cameras + 32-beam LiDAR, seeds 1 and 2):
// each case against the same sequence without dropout and against the
// simulator's ground truth. Measured numbers are printed (docs/robustness.md
// "Sensor dropouts" lists them).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include "common/dataset/convert.hpp"
#include "common/dataset/dropout.hpp"
#include "common/eval/evaluate.hpp"
#include "common/eval/trajectory_io.hpp"
#include "common/msg/rig_calibration.hpp"
#include "services/pipeline/inprocess.hpp"
#include "services/sensor_replayer/image_wire.hpp"
#include "services/tracker/tracker_node.hpp"

namespace omnislam {
namespace {

const std::string kWork = OMNISLAM_DROPOUT_WORK;
constexpr double kStartS = 4.0;  // every outage starts 4 s after the first frame

struct PipelineRun {
  pipeline::RunResult result;
  eval::Trajectory est;              // tracked poses (not INITIALISING)
  std::vector<double> error_m;       // per frame: start-aligned position error vs the truth
  std::vector<double> sigma_m;       // per frame: 1-sigma position from the covariance
  std::vector<int> state;
};

int frame_count(const std::string& dataset) {
  std::ifstream in(dataset + "/mav0/cam0/data.csv");
  int n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty() && line[0] != '#';
  return n;
}

PipelineRun run_pipeline(const std::string& dataset, const eval::Trajectory& gt, std::vector<dataset::DropoutSpec> dropouts) {
  pipeline::PipelineOptions o;
  pipeline::RunOptions ro;
  ro.dropouts = std::move(dropouts);
  ro.on_warning = [](const std::string&) {};
  auto r = pipeline::run_dataset(dataset, o, ro);
  EXPECT_TRUE(r.ok()) << r.message();
  PipelineRun out;
  if (!r.ok()) return out;
  out.result = std::move(*r);
  out.est.source = "dropout run";
  out.est.has_stamps = true;
  std::optional<Eigen::Isometry3d> T_gt_est;
  for (const auto& f : out.result.frames) {
    auto T = msg::from_msg(f.pose.T_world_rig(), "pose");
    EXPECT_TRUE(T.ok());
    if (!T.ok()) continue;
    auto it = std::lower_bound(gt.poses.begin(), gt.poses.end(), f.stamp_ns,
                               [](const eval::StampedPose& p, TimeNs s) { return p.stamp < s; });
    if (it == gt.poses.end()) --it;
    EXPECT_LT(std::llabs(it->stamp - f.stamp_ns), 5'000'000) << "no ground truth at " << f.stamp_ns;
    if (!T_gt_est) T_gt_est = it->T_world_body * T->inverse();
    out.error_m.push_back(((*T_gt_est * *T).translation() - it->T_world_body.translation()).norm());
    const auto& c = f.pose.covariance();
    out.sigma_m.push_back(std::sqrt(std::max(0.0, c[0] + c[7] + c[14])));
    out.state.push_back(f.pose.state());
    if (f.pose.state() != msg::TRACKING_INITIALISING) out.est.poses.push_back({f.stamp_ns, *T});
  }
  return out;
}

double ate_rmse(const eval::Trajectory& gt, const eval::Trajectory& est) {
  eval::EvaluationConfig c;
  c.align = eval::AlignMode::se3;
  auto e = eval::evaluate(gt, est, c);
  EXPECT_TRUE(e.ok()) << e.message();
  return e.ok() ? e->stats.rmse : 1e9;
}

bool claimed(int state) { return state == msg::TRACKING_METRIC || state == msg::TRACKING_RELOCALISED; }

struct Sequence {
  std::string dir;
  eval::Trajectory gt;
  int frames = 0;
  PipelineRun base;
  double base_ate = 0, base_max_err = 0;
};

const Sequence& sequence(int seed) {
  static std::map<int, Sequence> cache;
  auto it = cache.find(seed);
  if (it != cache.end()) return it->second;
  Sequence s;
  s.dir = kWork + "/seed" + std::to_string(seed);
  s.frames = frame_count(s.dir);
  auto gt = eval::read_trajectory(s.dir + "/groundtruth_tum.txt");
  EXPECT_TRUE(gt.ok()) << gt.message() << " (made by the CTest fixture dropout.simulate_seed" << seed << ")";
  if (gt.ok()) s.gt = std::move(*gt);
  s.base = run_pipeline(s.dir, s.gt, {});
  s.base_ate = ate_rmse(s.gt, s.base.est);
  for (double e : s.base.error_m) s.base_max_err = std::max(s.base_max_err, e);
  std::printf("seed %d: %d frames; no dropout: ATE %.4f m, start-aligned error max %.4f m\n", seed, s.frames,
              s.base_ate, s.base_max_err);
  return cache.emplace(seed, std::move(s)).first->second;
}

struct Case {
  const char* spec;
  double duration_s;
  double max_ate_ratio;  ///< ATE / no-dropout ATE, where tracking is kept (about 2x the measured worst)
};

constexpr double kClaimFactor = 5.0;
constexpr std::size_t kResumeFrames = 3;
constexpr double kMaxScaleError = 0.02;  // measured 0.8 % / 0.05 %

class Dropout : public ::testing::TestWithParam<std::tuple<int, int>> {};

// Prints what a case did (states, ATE against the no-dropout run, the largest error of a claimed pose).
void report(const char* name, const Sequence& s, const PipelineRun& r, double ate) {
  std::size_t lost = 0, degraded = 0, metric = 0;
  double max_claimed = 0;
  for (std::size_t k = 0; k < r.state.size(); ++k) {
    lost += r.state[k] == msg::TRACKING_LOST;
    degraded += r.state[k] == msg::TRACKING_DEGRADED;
    metric += claimed(r.state[k]);
    if (claimed(r.state[k])) max_claimed = std::max(max_claimed, r.error_m[k]);
  }
  std::printf("  %-45s frames %zu+%zu of %d: %zu metric, %zu degraded, %zu lost; ATE %.4f m (x%.2f); "
              "max error of a METRIC pose %.4f m\n",
              name, r.result.frames.size(), r.result.frames_without_pose, s.frames, metric, degraded, lost, ate,
              ate / s.base_ate, max_claimed);
}

const Case kCases[] = {
    {"cameras=1,start=4,duration=5,mode=silent", 5, 3.0},
    {"cameras=1-3,start=4,duration=5,mode=black", 5, 5.5},
    {"cameras=1-5,start=4,duration=5,mode=silent", 5, 0},
    {"cameras=1-5,start=4,duration=5,mode=black", 5, 0},
    {"lidar,start=4,duration=10", 10, 5.5},
};

TEST_P(Dropout, EveryFrameHasAnHonestPoseAndTrackingRecovers) {
  const auto [seed, case_index] = GetParam();
  const Case& c = kCases[case_index];
  const Sequence& s = sequence(seed);
  ASSERT_GT(s.frames, 150);
  ASSERT_EQ(s.base.result.frames.size(), static_cast<std::size_t>(s.frames));
  auto spec = dataset::parse_dropout(c.spec);
  ASSERT_TRUE(spec.ok()) << spec.message();
  const PipelineRun r = run_pipeline(s.dir, s.gt, {*spec});
  const double ate = ate_rmse(s.gt, r.est);
  report(c.spec, s, r, ate);

  // Every frame processed and published with a pose (10 Hz: frames 40..89
  // are in a 5 s window from 4 s, 40..139 in a 10 s one).
  ASSERT_EQ(r.result.frames.size(), static_cast<std::size_t>(s.frames));
  EXPECT_EQ(r.result.frames_without_pose, 0u);
  const std::size_t first = 40, end = first + static_cast<std::size_t>(c.duration_s * 10 + 0.5);
  const std::size_t window = end - first;
  if (spec->sensor == dataset::DropoutSpec::Sensor::lidar) {
    EXPECT_EQ(r.result.dropouts.scans_withheld, window);
  } else if (spec->mode == dataset::DropoutSpec::Mode::silent) {
    EXPECT_EQ(r.result.dropouts.images_withheld, window * spec->cameras.size());
  } else {
    EXPECT_EQ(r.result.dropouts.images_blacked, window * spec->cameras.size());
  }

  // Honest states: a pose claimed METRIC/RELOCALISED is within kClaimFactor
  // x the no-dropout run's largest error of the truth (measured: 2.5x, three
  // cameras black); a LOST/DEGRADED pose's covariance covers its error (3 sigma).
  const double claim_bound_m = kClaimFactor * s.base_max_err;
  ASSERT_EQ(r.state.size(), r.error_m.size());
  std::optional<std::size_t> resumed, metric_again;
  for (std::size_t k = 0; k < r.state.size(); ++k) {
    if (claimed(r.state[k])) {
      EXPECT_LE(r.error_m[k], claim_bound_m) << "frame " << k << " claims state " << r.state[k] << " "
                                             << r.error_m[k] << " m from the truth";
    } else if (r.state[k] == msg::TRACKING_LOST || r.state[k] == msg::TRACKING_DEGRADED) {
      EXPECT_LE(r.error_m[k], 3 * r.sigma_m[k]) << "frame " << k << " state " << r.state[k] << ": "
                                                << r.error_m[k] << " m from the truth, sigma " << r.sigma_m[k];
    } else {
      ADD_FAILURE() << "frame " << k << " state " << r.state[k] << " (initialising after the start)";
    }
    if (k >= end && !resumed && r.state[k] != msg::TRACKING_LOST) resumed = k - end;
    if (k >= end && !metric_again && claimed(r.state[k])) metric_again = k - end;
  }
  std::printf("  -> tracking resumed %s frames after the sensors returned; METRIC again after %s frames\n",
              resumed ? std::to_string(*resumed).c_str() : "never", metric_again ? std::to_string(*metric_again).c_str() : "never (to the end)");
  // Recovery: tracking (not LOST) within kResumeFrames of the sensors' return.
  ASSERT_TRUE(resumed.has_value()) << "still LOST at the end";
  EXPECT_LE(*resumed, kResumeFrames);

  const bool kept = case_index == 0 || case_index == 1 || case_index == 4;
  if (kept) {
    // Enough sensors left: every pose stays METRIC and the error is bounded
    // against the no-dropout run (measured ratios: one camera silent 1.50 /
    // 0.99, three black 2.70 / 2.79, LiDAR silent 2.79 / 0.50).
    for (std::size_t k = 0; k < r.state.size(); ++k) EXPECT_EQ(r.state[k], msg::TRACKING_METRIC) << "frame " << k;
    EXPECT_LE(ate / s.base_ate, c.max_ate_ratio);
  }
  if (case_index == 4) {
    // LiDAR silent: the metric scale comes from the map. The Sim(3) scale of
    // the poses from the outage's start to 1.5 s after it against the truth.
    auto window_scale = [&](const eval::Trajectory& est) {
      eval::Trajectory w;
      w.source = "window";
      w.has_stamps = true;
      const TimeNs t0 = est.poses.front().stamp;
      for (const auto& p : est.poses)
        if (p.stamp >= t0 + s_to_ns(kStartS) && p.stamp < t0 + s_to_ns(kStartS + c.duration_s + 1.5)) w.poses.push_back(p);
      eval::EvaluationConfig ec;
      ec.align = eval::AlignMode::sim3;
      auto e = eval::evaluate(s.gt, w, ec);
      EXPECT_TRUE(e.ok()) << e.message();
      return e.ok() ? e->alignment.scale : 0.0;
    };
    const double scale = window_scale(r.est), base_scale = window_scale(s.base.est);
    std::printf("  -> scale over the outage: %.5f (no dropout: %.5f)\n", scale, base_scale);
    EXPECT_LE(std::abs(scale - 1), kMaxScaleError);
  }
}

const char* const kCaseNames[] = {"OneCameraSilent", "ThreeCamerasBlack", "FiveCamerasSilent", "FiveCamerasBlack",
                                  "LidarSilent10s"};

std::string case_name(const ::testing::TestParamInfo<std::tuple<int, int>>& info) {
  return std::string(kCaseNames[std::get<1>(info.param)]) + "_seed" + std::to_string(std::get<0>(info.param));
}

INSTANTIATE_TEST_SUITE_P(Sim, Dropout, ::testing::Combine(::testing::Values(1, 2), ::testing::Range(0, 5)), case_name);

// A camera black for 5 s is said once when it goes black and once when its
// images are usable again (it was one warning per image: 50 per camera);
// every black image is still counted in bad_images and answered with an
// empty FeatureSet.
TEST(DropoutTracker, ABlackCameraIsSaidOnceAndItsReturnOnce) {
  const std::string dir = kWork + "/seed1";
  auto reader = dataset::open_dataset(dir);
  ASSERT_TRUE(reader.ok()) << reader.message() << " (made by the CTest fixture dropout.simulate_seed1)";
  auto spec = dataset::parse_dropout("cameras=0,start=1,duration=2,mode=black");
  ASSERT_TRUE(spec.ok());
  auto in = dataset::with_dropouts(std::move(*reader), {*spec});
  ASSERT_TRUE(in.ok());
  std::vector<std::string> warnings, infos;
  NodeSink sink;
  sink.warn = [&](const std::string& w) { warnings.push_back(w); };
  sink.info = [&](const std::string& w) { infos.push_back(w); };
  tracker_service::TrackerNode node({.camera = 0, .tracker = {}, .stage = ""}, sink);
  std::uint64_t seq = 0;
  std::size_t empty_sets = 0;
  while (seq < 50) {  // 5 s of camera 0
    auto e = (*in)->next();
    ASSERT_TRUE(e.ok()) << e.message();
    ASSERT_TRUE(e->has_value());
    if (auto* c = std::get_if<dataset::CalibrationEvent>(&**e)) {
      ASSERT_TRUE(node.set_rig(c->rig).ok());
      continue;
    }
    auto* im = std::get_if<dataset::ImageEvent>(&**e);
    if (!im || im->camera_index != 0) continue;
    ASSERT_TRUE(replay::encode_for_wire(*im, "raw").ok());
    auto fs = node.on_image(dataset::to_msg(*im, seq, seq, "cam0"));
    ASSERT_TRUE(fs.has_value());
    empty_sets += fs->features().empty();
    ++seq;
  }
  int black = 0, again = 0;
  for (const auto& w : warnings) black += w.find("image is black") != std::string::npos;
  for (const auto& w : infos) again += w.find("images usable again after 20 bad ones") != std::string::npos;
  EXPECT_EQ(black, 1) << ::testing::PrintToString(warnings);
  EXPECT_EQ(warnings.size(), 1u) << "the return is news (info), not Health's last error: " << ::testing::PrintToString(warnings);
  EXPECT_EQ(again, 1) << ::testing::PrintToString(infos);
  EXPECT_EQ(node.counters().at("bad_images"), 20u);
  EXPECT_EQ(empty_sets, 20u);
}

}  // namespace
}  // namespace omnislam
