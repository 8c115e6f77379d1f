// Photometric robustness (TrackerConfig::gain_compensation): a simulated
// sequence (ladybug5 forward camera x 0.4, 6 Hz, 6 m/s) whose exposure steps
// by x0.6 or x1.4 at frame kStep and stays there. Against the same sequence
// without the step (the reference: plain KLT on unchanged images):
//  - tracks kept across the step: with compensation >= 90 % of the
//    reference's, without it visibly fewer (so the test can fail);
//  - the tracked positions at the step equal the reference's (same ids) and
//    agree with the ground truth (the feature's 3D point from the range map
//    at its detection, projected) as well as the reference's do;
//  - the fitted gain is the step's, and no compensation happens without one.
// Several seeds.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"
#include "fusion/tracking/tracker.hpp"

namespace omnislam::tracking {
namespace {

constexpr int kStep = 6;    // first frame with the new exposure
constexpr int kFrames = 9;  // 3 frames at the new exposure

struct Rendered {
  std::vector<sim::GrayImage> images;
  std::vector<sim::FloatImage> ranges;
  std::vector<Eigen::Isometry3d> T_world_cam;
};

// Frames 0..kFrames-1 of camera 0; from kStep on rendered with `gain`.
Rendered render(const sim::Sequence& seq, double gain, bool with_range) {
  Rendered r;
  for (int k = 0; k < kFrames; ++k) {
    sim::RenderOptions ro = seq.options().render;
    ro.seed = seq.options().seed;
    ro.camera_index = 0;
    ro.frame_index = k;
    if (k >= kStep) ro.exposure *= gain;
    const Eigen::Isometry3d T = seq.trajectory().T_world_rig(seq.frame_stamp_ns(k)) * seq.rig().rig.cameras[0].T_rig_cam;
    r.T_world_cam.push_back(T);
    r.ranges.emplace_back();
    r.images.push_back(sim::render(seq.world(), seq.rays(0), T, ro, with_range ? &r.ranges.back() : nullptr));
  }
  return r;
}

cv::Mat as_mat(const sim::GrayImage& img) {
  return cv::Mat(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()));
}

struct TrackRun {
  std::vector<TrackerFrame> frames;
  std::map<std::uint64_t, Feature> at_step;  ///< live features at frame kStep
};

TrackRun track(const Camera& camera, const Rendered& r, bool compensation) {
  TrackerConfig cfg;
  cfg.gain_compensation = compensation;
  cfg.default_quota = 100000;
  // KLT under the compensation: the anchored refinement (on by default) is
  // gain invariant by construction and has its exposure test in
  // test_anchor.cpp; with it, a track whose alignment passes in one run and
  // not in the other differs by up to anchor_max_shift_px between the runs.
  cfg.anchor_refinement = false;
  auto tr = Tracker::create(camera, 0, cfg);
  EXPECT_TRUE(tr) << tr.message();
  TrackRun run;
  for (int k = 0; k < kFrames; ++k) {
    auto out = tr->process(as_mat(r.images[k]), k);
    EXPECT_TRUE(out) << out.message();
    if (!out) return run;
    run.frames.push_back(*out);
    if (k == kStep)
      for (const auto& f : tr->live_features())
        if (f.age > 0) run.at_step[f.id] = f;
  }
  return run;
}

struct Errors {
  double rmse = 0, max = 0;
  int n = 0;
};

// Error of the step frame's tracks against the ground truth.
Errors gt_errors(const Camera& camera, const Rendered& truth, const TrackRun& run) {
  std::map<std::uint64_t, Eigen::Vector3d> p_world;
  for (int k = 0; k < kStep; ++k)
    for (const auto& f : run.frames[k].features) {
      if (f.age != 0) continue;
      const int u = static_cast<int>(f.u), v = static_cast<int>(f.v);
      const float c = truth.ranges[k].at(u, v);
      bool smooth = std::isfinite(c);
      for (int dv = -3; smooth && dv <= 3; ++dv)
        for (int du = -3; smooth && du <= 3; ++du) {
          const float q = truth.ranges[k].at(u + du, v + dv);
          smooth = std::isfinite(q) && std::fabs(q - c) < 0.03f * c;
        }
      if (smooth) p_world[f.id] = truth.T_world_cam[k] * (c * f.bearing_cam.cast<double>());
    }
  Errors e;
  double sum2 = 0;
  const Eigen::Isometry3d T_cam_world = truth.T_world_cam[kStep].inverse();
  for (const auto& [id, f] : run.at_step) {
    auto p = p_world.find(id);
    Eigen::Vector2d uv;
    if (p == p_world.end() || !camera.model().project(T_cam_world * p->second, &uv)) continue;
    const double d = std::hypot(uv.x() - f.u, uv.y() - f.v);
    if (d > 3.0) continue;  // a track that drifted off its point long before the step (both runs)
    sum2 += d * d;
    e.max = std::max(e.max, d);
    ++e.n;
  }
  e.rmse = e.n ? std::sqrt(sum2 / e.n) : 0;
  return e;
}

TEST(ExposureStep, CompensationKeepsTracksAndTheirPositions) {
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    sim::SequenceOptions o;
    o.rig = *sim::make_preset("ladybug5", 0.4);
    o.rig.rig.cameras.resize(1);
    o.rig.rig.lidar.reset();
    o.duration_s = 2.0;
    o.camera_rate_hz = 6.0;
    o.speed_mps = 6.0;
    o.seed = seed;
    o.render.noise_sigma = 2.0;
    auto seq = sim::Sequence::create(o);
    ASSERT_TRUE(seq) << seq.message();
    const Camera& cam = seq->rig().rig.cameras[0].camera;
    const Rendered plain = render(*seq, 1.0, true);
    const TrackRun ref = track(cam, plain, true);
    const TrackRun ref_off = track(cam, plain, false);
    ASSERT_EQ(ref.frames.size(), static_cast<std::size_t>(kFrames));
    const int ref_tracked = ref.frames[kStep].counts.tracked;
    ASSERT_GT(ref_tracked, 50);
    // Without a step, compensation changes nothing.
    for (int k = 0; k < kFrames; ++k) {
      EXPECT_FALSE(ref.frames[k].photometric.compensated) << "seed " << seed << " frame " << k;
      EXPECT_EQ(ref.frames[k].counts.tracked, ref_off.frames[k].counts.tracked);
      if (k > 0) {
        EXPECT_NEAR(ref.frames[k].photometric.gain, 1.0, 0.03);
      }
    }
    const Errors e_ref = gt_errors(cam, plain, ref);
    for (double gain : {0.6, 1.4}) {
      const Rendered stepped = render(*seq, gain, false);
      const TrackRun on = track(cam, stepped, true), off = track(cam, stepped, false);
      const auto& c_on = on.frames[kStep].counts;
      const auto& c_off = off.frames[kStep].counts;
      const PhotometricChange& ph = on.frames[kStep].photometric;
      // Share of the live tracks kept one frame later (at the new exposure;
      // counts differ since FAST's absolute threshold finds fewer new corners
      // in a darker image).
      auto kept = [](const TrackRun& r) {
        const auto& c = r.frames[kStep + 1].counts;
        return static_cast<double>(c.tracked) / std::max(1, c.tracked_in);
      };
      const double later_ref = kept(ref), later_on = kept(on);
      // Positions against the reference (same ids, same previous positions).
      double sum2 = 0, max_d = 0;
      int n = 0;
      for (const auto& [id, f] : on.at_step) {
        auto r = ref.at_step.find(id);
        if (r == ref.at_step.end()) continue;
        const double d = std::hypot(f.u - r->second.u, f.v - r->second.v);
        sum2 += d * d;
        max_d = std::max(max_d, d);
        ++n;
      }
      const double rmse_ref = n ? std::sqrt(sum2 / n) : 0;
      Errors e_on = gt_errors(cam, plain, on);
      std::printf("seed %llu gain %.1f: tracked at the step %d (compensated, fitted gain %.3f bias %.1f) / %d "
                  "(plain KLT: lost klt %d fb %d ransac %d) / %d without a step; next frame kept %.2f / %.2f; "
                  "vs the reference: %d common, RMSE %.4f px, max %.4f px; vs GT: RMSE %.3f max %.3f px (%d) "
                  "[reference %.3f / %.3f px (%d)]\n",
                  static_cast<unsigned long long>(seed), gain, c_on.tracked, ph.gain, ph.bias, c_off.tracked,
                  c_off.lost_klt, c_off.lost_fb, c_off.lost_ransac, ref_tracked, later_on, later_ref, n, rmse_ref,
                  max_d, e_on.rmse, e_on.max, e_on.n, e_ref.rmse, e_ref.max, e_ref.n);
      EXPECT_TRUE(ph.compensated);
      EXPECT_NEAR(ph.gain, gain, 0.03);
      // Measured (seeds 11-13, x0.6 / x1.4): kept 59-80 of 59-79 (>= 99 %) with
      // compensation, 0-13 (<= 17 %) without; next frame's share kept
      // 0.55-0.63 vs 0.53-0.57 (6 Hz: many tracks leave the view); vs the
      // reference RMSE 0.03-0.09 px, max 0.08-0.22 px; vs GT as the
      // reference within 0.04 px RMSE; estimated gain within 0.015.
      EXPECT_GE(c_on.tracked, 0.9 * ref_tracked) << "seed " << seed << " gain " << gain;
      EXPECT_GE(later_on, 0.9 * later_ref) << "seed " << seed << " gain " << gain;
      EXPECT_LE(c_off.tracked, 0.35 * ref_tracked) << "seed " << seed << " gain " << gain;
      EXPECT_GE(n, 0.9 * ref_tracked);
      EXPECT_LE(rmse_ref, 0.2);
      EXPECT_LE(max_d, 0.5);
      ASSERT_GT(e_on.n, 30);
      EXPECT_LE(e_on.rmse, 1.2 * e_ref.rmse + 0.05);
      EXPECT_LE(e_on.max, e_ref.max + 0.5);
    }
  }
}

// The simulator's own auto-exposure steps (sim::ExposureStepOptions) on three
// ladybug5 cameras x 0.25 at 6 Hz: every step frame is compensated with the
// ratio of the true gains, no other frame is, and the same sequence without
// steps is never compensated (its estimates stay near 1).
TEST(ExposureStep, SimulatorStepsAreFoundAndNothingElse) {
  sim::SequenceOptions o;
  o.rig = *sim::make_preset("ladybug5", 0.25);
  o.rig.rig.cameras.resize(3);
  o.rig.rig.lidar.reset();
  o.duration_s = 3.0;
  o.camera_rate_hz = 6.0;
  o.speed_mps = 6.0;
  o.seed = 17;
  o.render.noise_sigma = 2.0;
  for (bool steps : {false, true}) {
    o.exposure_steps.mean_interval_s = steps ? 0.8 : 0.0;
    auto seq = sim::Sequence::create(o);
    ASSERT_TRUE(seq) << seq.message();
    std::vector<Tracker> trackers;
    for (int c = 0; c < 3; ++c) trackers.push_back(*Tracker::create(seq->rig().rig.cameras[c].camera, c, TrackerConfig{}));
    std::vector<double> prev_gain(3, 1.0);
    int step_frames = 0, compensated = 0;
    double worst_estimate = 0, worst_still = 0;
    for (std::int64_t k = 0; k < seq->frame_count(); ++k) {
      const sim::Frame f = seq->frame(k);
      for (int c = 0; c < 3; ++c) {
        auto out = trackers[c].process(as_mat(f.images[c]), f.stamp_ns);
        ASSERT_TRUE(out) << out.message();
        const double ratio = f.exposure_gain[c] / prev_gain[c];
        prev_gain[c] = f.exposure_gain[c];
        if (k == 0) continue;
        const bool step = std::fabs(ratio - 1.0) > 1e-9;
        step_frames += step;
        compensated += out->photometric.compensated;
        if (step && std::fabs(ratio - 1.0) > 0.1) {
          EXPECT_TRUE(out->photometric.compensated) << "frame " << k << " camera " << c << " step x" << ratio;
          worst_estimate = std::max(worst_estimate, std::fabs(out->photometric.gain / ratio - 1.0));
        }
        if (!step) {
          EXPECT_FALSE(out->photometric.compensated) << "frame " << k << " camera " << c;
          if (out->photometric.fitted) worst_still = std::max(worst_still, std::fabs(out->photometric.gain - 1.0));
        }
      }
    }
    std::printf("%s: %d step frames, %d compensated; worst relative gain error at a step %.4f, "
                "worst |gain - 1| without a step %.4f\n",
                steps ? "with steps" : "without steps", step_frames, compensated, worst_estimate, worst_still);
    if (steps) {
      EXPECT_GE(step_frames, 5);
      EXPECT_LE(worst_estimate, 0.03);  // measured 0.016 (10 step frames)
    } else {
      EXPECT_EQ(compensated, 0);
    }
    EXPECT_LE(worst_still, 0.05);  // measured 0.026 / 0.024; the threshold is 0.08
  }
}

TEST(ExposureStep, ConfigKeysAreReadAndValidated) {
  auto c = TrackerConfig::from_yaml("tracker: {gain_compensation: false, gain_compensation_min_change: 0.2, fb_levels: 1}",
                                    "test");
  ASSERT_TRUE(c) << c.message();
  EXPECT_FALSE(c->gain_compensation);
  EXPECT_EQ(c->gain_compensation_min_change, 0.2);
  EXPECT_EQ(c->fb_levels, 1);
  TrackerConfig bad;
  bad.gain_compensation_min_change = -1;
  EXPECT_NE(bad.validate().message().find("tracker.gain_compensation_min_change"), std::string::npos);
  bad = TrackerConfig{};
  bad.fb_levels = bad.pyramid_levels + 1;
  EXPECT_NE(bad.validate().message().find("tracker.fb_levels"), std::string::npos);
}

}  // namespace
}  // namespace omnislam::tracking
