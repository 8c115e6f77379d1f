// bench_tracking: per-stage cost of the tracker per frame (pyramid, KLT,
// RANSAC, detection, ORB, quota selection) on one core (cv::setNumThreads(1)),
// at 1616x1232 (a nuScenes image scaled up, turned a little every frame by a
// pinhole homography) and 640x640 (the 33 real Theta S front frames, played
// forwards and backwards). Times are the thread's CPU time (preemption by the
// other processes on a shared machine is not counted; cache and memory
// contention still are). Prints a markdown table [ms]: per stage the median
// over the frames after the first (which only detects), the smallest over
// --repeats runs (the machine is shared); counts are means.
//
//   build/bench/tracking/bench_tracking [--frames N] [--repeats R] [--data DIR]
//                                       [--sim-scale S [--sim-frames F] [--sim-seed N] [--sim-camera C] [--sim-only]]
// [K] also compares cheaper KLT configurations (cost and accuracy against the
// exact warp; with --sim-scale against a simulated ladybug5's ground truth).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/camera/rig_io.hpp"
#include "fusion/sim/presets.hpp"
#include "fusion/sim/sequence.hpp"
#include "fusion/tracking/tracker.hpp"
#include "tests/support/test_data.hpp"

using namespace omnislam;
using namespace omnislam::tracking;

namespace {

std::string fmt_levels(const char* what, int l) { return std::string(what) + std::to_string(l); }

struct Row {
  std::string name;
  StageTimings t;  ///< per stage: the smallest of the per-repeat medians
  double total_p90 = 0;
  double features = 0, tracked = 0, detected = 0;
  // Frame-to-frame error of the tracks against the exact warp (when known):
  // |x_k - H_k H_{k-1}^-1 x_{k-1}| of every track of age >= 1, both ends
  // inside the source image (not its reflected border) [px].
  std::vector<double> errors;
};

// Exact warps of the synthetic frames: frame i = src warped by H[i].
using Warps = std::vector<Eigen::Matrix3d>;

// Median: the machine is shared, and a preempted frame should not move the figure.
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
double p90(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(0.9 * v.size()))];
}

constexpr double StageTimings::*kStages[] = {&StageTimings::pyramid_ms, &StageTimings::klt_ms,
                                            &StageTimings::anchor_ms,  &StageTimings::ransac_ms,  &StageTimings::detect_ms,
                                            &StageTimings::orb_ms,     &StageTimings::select_ms,
                                            &StageTimings::total_ms};

Row run(const std::string& name, const Camera& cam, const std::vector<cv::Mat>& frames, int n,
        TrackerConfig cfg, int repeats, const Warps* warps = nullptr) {
  Row row{name, {}, 0, 0, 0, 0, {}};
  for (auto m : kStages) row.t.*m = 1e300;
  row.total_p90 = 1e300;
  for (int rep = 0; rep < repeats; ++rep) {
    auto tr = Tracker::create(cam, 0, cfg);
    if (!tr) {
      std::fprintf(stderr, "%s\n", tr.message().c_str());
      std::exit(1);
    }
    tr->set_timing_clock(TimingClock::ThreadCpu);
    std::vector<StageTimings> t;
    double features = 0, tracked = 0, detected = 0;
    std::vector<Feature> prev;
    for (int k = 0; k < n; ++k) {
      auto f = tr->process(frames[k % frames.size()], k);
      if (!f) {
        std::fprintf(stderr, "%s\n", f.message().c_str());
        std::exit(1);
      }
      if (warps && rep == 0 && k > 0) {
        const Eigen::Matrix3d& Hc = (*warps)[k % frames.size()];
        const Eigen::Matrix3d& Hp = (*warps)[(k - 1) % frames.size()];
        const Eigen::Matrix3d H = Hc * Hp.inverse();
        const int w = frames[0].cols, h = frames[0].rows;
        auto inside_src = [&](const Eigen::Matrix3d& Hi, const Eigen::Vector2d& x) {
          const Eigen::Vector3d s = Hi.inverse() * x.homogeneous();
          return s.x() / s.z() > 16 && s.y() / s.z() > 16 && s.x() / s.z() < w - 16 && s.y() / s.z() < h - 16;
        };
        std::size_t j = 0;
        for (const auto& x : tr->live_features()) {  // both sorted by id
          if (x.age == 0) continue;
          while (j < prev.size() && prev[j].id < x.id) ++j;
          if (j == prev.size() || prev[j].id != x.id) continue;
          const Eigen::Vector2d p(prev[j].u, prev[j].v);
          const Eigen::Vector3d q = H * p.homogeneous();
          const Eigen::Vector2d truth = q.hnormalized();
          if (!inside_src(Hp, p) || !inside_src(Hc, truth)) continue;
          row.errors.push_back((truth - Eigen::Vector2d(x.u, x.v)).norm());
        }
      }
      prev = tr->live_features();
      if (k == 0) continue;
      t.push_back(f->timings);
      features += f->num_candidates;
      tracked += f->counts.tracked;
      detected += f->counts.detected;
    }
    for (auto m : kStages) {
      std::vector<double> v;
      for (const auto& x : t) v.push_back(x.*m);
      row.t.*m = std::min(row.t.*m, median(v));
      if (m == &StageTimings::total_ms) row.total_p90 = std::min(row.total_p90, p90(v));
    }
    row.features = features / t.size();
    row.tracked = tracked / t.size();
    row.detected = detected / t.size();
  }
  return row;
}

// Cost and accuracy of KLT configurations against the first row (the
// reference, measured in the same run): ratios of the KLT and total medians.
void print_accuracy(const std::vector<Row>& rows) {
  std::printf("\n| case | tracked | KLT ms | KLT ratio | total ms | total ratio | error RMSE px | p99 px | max px | > 1 px |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    std::vector<double> e = r.errors;
    std::sort(e.begin(), e.end());
    double s2 = 0;
    for (double x : e) s2 += x * x;
    const std::size_t big = e.end() - std::upper_bound(e.begin(), e.end(), 1.0);
    std::printf("| %s | %.0f | %.2f | %.2f | %.2f | %.2f | %.3f | %.3f | %.3f | %zu / %zu |\n", r.name.c_str(), r.tracked,
                r.t.klt_ms, r.t.klt_ms / rows[0].t.klt_ms, r.t.total_ms, r.t.total_ms / rows[0].t.total_ms,
                e.empty() ? 0.0 : std::sqrt(s2 / e.size()), e.empty() ? 0.0 : e[std::min(e.size() - 1, e.size() * 99 / 100)],
                e.empty() ? 0.0 : e.back(), big, e.size());
  }
}

// [K] A simulated ladybug5 forward camera (6 Hz, 6 m/s on a 240 m loop,
// noise 2): real parallax and occlusions, so some tracks go wrong and the
// forward-backward check has work. Ground truth as in
// tests/tracking/test_sim_sequences.cpp: a feature's 3D point from the range
// map at its detection (range continuous around it), projected into every
// later frame.
struct SimFrames {
  Camera camera;
  std::vector<cv::Mat> images;
  std::vector<sim::FloatImage> ranges;
  std::vector<Eigen::Isometry3d> T_world_cam;
};

SimFrames render_sim(double scale, int frames, std::uint64_t seed, int camera) {
  sim::SequenceOptions o;
  o.rig = *sim::make_preset("ladybug5", scale);
  if (camera < 0 || camera >= static_cast<int>(o.rig.rig.cameras.size())) {
    std::fprintf(stderr, "--sim-camera %d: the ladybug5 preset has %zu cameras\n", camera, o.rig.rig.cameras.size());
    std::exit(2);
  }
  o.rig.rig.cameras = {o.rig.rig.cameras[static_cast<std::size_t>(camera)]};
  o.rig.rig.lidar.reset();
  o.path_length_m = 240;
  o.speed_mps = 6;
  o.camera_rate_hz = 6;
  o.duration_s = frames / 6.0 + 0.1;
  o.seed = seed;
  o.render.noise_sigma = 2;
  auto seq = sim::Sequence::create(o);
  if (!seq) {
    std::fprintf(stderr, "%s\n", seq.message().c_str());
    std::exit(1);
  }
  SimFrames out{seq->rig().rig.cameras[0].camera, {}, {}, {}};
  for (int k = 0; k < frames; ++k) {
    sim::Frame f = seq->frame(k, true);
    out.images.push_back(cv::Mat(f.images[0].height, f.images[0].width, CV_8UC1, f.images[0].pixels.data()).clone());
    out.ranges.push_back(std::move(f.ranges[0]));
    out.T_world_cam.push_back(f.T_world_cam[0]);
  }
  return out;
}

struct SimRow {
  std::string name;
  double klt_ms = 0, total_ms = 0, tracked = 0;
  std::size_t checked = 0, within_1px = 0, over_3px = 0;
  std::vector<double> errors;
};

SimRow run_sim(const std::string& name, const SimFrames& s, TrackerConfig cfg, int repeats) {
  SimRow row{name, 1e300, 1e300, 0, 0, 0, 0, {}};
  cfg.default_quota = 100000;
  for (int rep = 0; rep < repeats; ++rep) {
    auto tr = Tracker::create(s.camera, 0, cfg);
    tr->set_timing_clock(TimingClock::ThreadCpu);
    std::vector<double> klt, total;
    std::map<std::uint64_t, Eigen::Vector3d> p_world;
    double tracked = 0;
    for (std::size_t k = 0; k < s.images.size(); ++k) {
      auto f = tr->process(s.images[k], static_cast<TimeNs>(k));
      if (!f) std::exit(1);
      if (k > 0) klt.push_back(f->timings.klt_ms), total.push_back(f->timings.total_ms), tracked += f->counts.tracked;
      if (rep > 0) continue;
      const Eigen::Isometry3d T_cam_world = s.T_world_cam[k].inverse();
      for (const auto& x : tr->live_features()) {
        if (x.age == 0) {
          const int u = static_cast<int>(x.u), v = static_cast<int>(x.v);
          const float c = s.ranges[k].at(u, v);
          bool smooth = std::isfinite(c);
          for (int dv = -3; smooth && dv <= 3; ++dv)
            for (int du = -3; smooth && du <= 3; ++du) {
              const float q = s.ranges[k].at(std::clamp(u + du, 0, s.ranges[k].width - 1),
                                             std::clamp(v + dv, 0, s.ranges[k].height - 1));
              smooth = std::isfinite(q) && std::fabs(q - c) < 0.03f * c;
            }
          if (smooth) p_world[x.id] = s.T_world_cam[k] * (c * x.bearing_cam.cast<double>());
          continue;
        }
        auto p = p_world.find(x.id);
        Eigen::Vector2d uv;
        if (p == p_world.end() || !s.camera.model().project(T_cam_world * p->second, &uv)) continue;
        const double e = std::hypot(uv.x() - x.u, uv.y() - x.v);
        row.errors.push_back(e);
        ++row.checked;
        row.within_1px += e <= 1.0;
        row.over_3px += e > 3.0;
      }
    }
    row.klt_ms = std::min(row.klt_ms, median(klt));
    row.total_ms = std::min(row.total_ms, median(total));
    row.tracked = tracked / (s.images.size() - 1);
  }
  return row;
}

void print_sim(const std::vector<SimRow>& rows) {
  std::printf("\n| case | tracked | KLT ms | KLT ratio | total ms | total ratio | (track, frame) checks | within 1 px | > 3 px | error median px | p90 px | max px |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    std::vector<double> e = r.errors;
    std::sort(e.begin(), e.end());
    auto q = [&](double f) { return e.empty() ? 0.0 : e[std::min(e.size() - 1, static_cast<std::size_t>(f * e.size()))]; };
    std::printf("| %s | %.0f | %.2f | %.2f | %.2f | %.2f | %zu | %.1f %% | %zu | %.3f | %.3f | %.2f |\n", r.name.c_str(),
                r.tracked, r.klt_ms, r.klt_ms / rows[0].klt_ms, r.total_ms, r.total_ms / rows[0].total_ms, r.checked,
                100.0 * r.within_1px / std::max<std::size_t>(1, r.checked), r.over_3px, q(0.5), q(0.9),
                e.empty() ? 0.0 : e.back());
  }
}

void print(const std::vector<Row>& rows) {
  std::printf("| case | live | tracked | new | pyramid | KLT | anchor | RANSAC | detect | ORB | select | total | total p90 |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    std::printf("| %s | %.0f | %.0f | %.0f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n",
                r.name.c_str(), r.features, r.tracked, r.detected, r.t.pyramid_ms, r.t.klt_ms, r.t.anchor_ms,
                r.t.ransac_ms, r.t.detect_ms, r.t.orb_ms, r.t.select_ms, r.t.total_ms, r.total_p90);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int n = 60, repeats = 3;
  double sim_scale = 0;  // [K] > 0: also the simulated ladybug5 case at this scale (1 = 1616x1232)
  int sim_frames = 20;
  std::uint64_t sim_seed = 21;
  int sim_camera = 0;  // [K] --sim-camera: which ladybug5 camera (0 = forward)
  std::string data = omnislam::test::test_data_dir();
  bool sim_only = false;  // [K] --sim-only: only the simulated case (with --sim-scale)
  for (int i = 1; i < argc; i += 2) {
    if (!std::strcmp(argv[i], "--sim-only")) {
      sim_only = true;
      --i;
      continue;
    }
    if (i + 1 >= argc) break;
    if (!std::strcmp(argv[i], "--frames")) n = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--data")) data = argv[i + 1];
    else if (!std::strcmp(argv[i], "--sim-scale")) sim_scale = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--sim-frames")) sim_frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--sim-camera")) sim_camera = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--sim-seed")) sim_seed = std::strtoull(argv[i + 1], nullptr, 10);
  }
  cv::setNumThreads(1);
  std::vector<Row> rows;
  if (sim_scale > 0) {
    const SimFrames s = render_sim(sim_scale, sim_frames, sim_seed, sim_camera);
    std::vector<std::pair<std::string, TrackerConfig>> cases;
    {
      TrackerConfig c;
      c.flow_prior = false;
      cases.emplace_back("flow_prior false (from scratch, 3 levels, fb from scratch)", c);
      c.fb_levels = 0;
      cases.emplace_back("flow_prior false, fb_levels 0", c);
      c.fb_levels = -1;
      c.klt_window_px = 11;
      cases.emplace_back("flow_prior false, klt_window_px 11", c);
    }
    for (int l : {0, 1, 2}) {
      TrackerConfig c;
      c.flow_prior = true;
      c.flow_prior_levels = l;
      cases.emplace_back(fmt_levels("flow_prior, flow_prior_levels ", l), c);
    }
    {
      TrackerConfig c;
      c.flow_prior = false;
      c.fb_threshold_px = 0;
      cases.emplace_back("flow_prior false, no forward-backward check", c);
      c.flow_prior = true;
      cases.emplace_back("flow_prior, no forward-backward check", c);
    }
    std::vector<SimRow> sim_rows;
    for (const auto& [label, c] : cases) sim_rows.push_back(run_sim(label, s, c, repeats));
    std::printf("[K] simulated ladybug5 cam %d at %dx%d, 6 Hz, 6 m/s, %d frames, seed %llu, one core, ratios against the first row (same run):\n",
                sim_camera, s.camera.width(), s.camera.height(), sim_frames, static_cast<unsigned long long>(sim_seed));
    print_sim(sim_rows);
    std::printf("\n");
    if (sim_only) return 0;
  }

  // 1616x1232 pinhole: nuScenes CAM_FRONT scaled (K scaled alike), turned by
  // 0.2 deg per frame about a slanted axis (a few px of motion per frame).
  {
    std::ifstream in(data + "/nuscenes_frame/frame.json");
    const auto j = nlohmann::json::parse(in);
    const auto& c = j["cameras"]["CAM_FRONT"];
    cv::Mat src = cv::imread(data + "/nuscenes_frame/" + c["img_path"].get<std::string>(), cv::IMREAD_GRAYSCALE);
    const double sx = 1616.0 / src.cols, sy = 1232.0 / src.rows;
    cv::resize(src, src, cv::Size(1616, 1232), 0, 0, cv::INTER_LINEAR);
    Eigen::Matrix3d K;
    K << c["cam2img"][0][0].get<double>() * sx, 0, c["cam2img"][0][2].get<double>() * sx, 0,
        c["cam2img"][1][1].get<double>() * sy, c["cam2img"][1][2].get<double>() * sy, 0, 0, 1;
    auto model = make_camera_model("pinhole-radtan", {K(0, 0), K(1, 1), K(0, 2), K(1, 2), 0, 0, 0, 0});
    const Camera cam(*model, 1616, 1232);
    std::vector<cv::Mat> frames;
    Warps warps;
    for (int k = 0; k < 30; ++k) {
      const double a = 0.0035 * (k < 15 ? k : 30 - k);  // there and back
      const Eigen::Matrix3d R = Eigen::AngleAxisd(a, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix();
      const Eigen::Matrix3d H = K * R * K.inverse();
      warps.push_back(H);
      cv::Mat Hc(3, 3, CV_64F);
      for (int r = 0; r < 3; ++r)
        for (int q = 0; q < 3; ++q) Hc.at<double>(r, q) = H(r, q);
      cv::Mat f;
      cv::warpPerspective(src, f, Hc, src.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
      frames.push_back(f);
    }
    TrackerConfig cfg;
    rows.push_back(run("1616x1232 default (80 px cells x4, 3 levels, win 15, 10 it.)", cam, frames, n, cfg, repeats));
    cfg.orb_enabled = false;
    rows.push_back(run("1616x1232 without ORB", cam, frames, n, cfg, repeats));
    cfg.orb_enabled = true;
    cfg.fb_threshold_px = 0;
    rows.push_back(run("1616x1232 without forward-backward", cam, frames, n, cfg, repeats));
    cfg = TrackerConfig{};
    cfg.klt_window_px = 21;
    rows.push_back(run("1616x1232 win 21", cam, frames, n, cfg, repeats));
    cfg = TrackerConfig{};
    cfg.anchor_refinement = false;
    rows.push_back(run("1616x1232 without anchor_refinement", cam, frames, n, cfg, repeats));
    cfg = TrackerConfig{};
    cfg.klt_iterations = 30;
    cfg.klt_epsilon_px = 0.01;
    rows.push_back(run("1616x1232 30 iterations, eps 0.01 px", cam, frames, n, cfg, repeats));
    cfg = TrackerConfig{};
    cfg.pyramid_levels = 2;
    rows.push_back(run("1616x1232 2 levels", cam, frames, n, cfg, repeats));
    cfg = TrackerConfig{};
    cfg.fast_threshold = 7;
    cfg.cell_size_px = 50;
    rows.push_back(run("1616x1232 dense: FAST 7, 50 px cells (x4)", cam, frames, n, cfg, repeats));

    // [K] Cheaper KLT configurations, cost and accuracy against the exact
    // warp, all in this run (ratios against the default, the first row).
    std::vector<Row> klt;
    std::vector<std::pair<std::string, TrackerConfig>> cases;
    cases.emplace_back("default (fb from scratch, 3 levels, 10 it.)", TrackerConfig{});
    for (int l : {0, 1}) {
      TrackerConfig c;
      c.fb_levels = l;
      cases.emplace_back(fmt_levels("fb_levels ", l), c);
    }
    {
      TrackerConfig c;
      c.klt_iterations = 5;
      cases.emplace_back("klt_iterations 5", c);
      c.fb_levels = 1;
      cases.emplace_back("klt_iterations 5 + fb_levels 1", c);
    }
    {
      TrackerConfig c;
      c.pyramid_levels = 2;
      cases.emplace_back("pyramid_levels 2", c);
      c.fb_levels = 1;
      cases.emplace_back("pyramid_levels 2 + fb_levels 1", c);
    }
    for (int w : {11, 13}) {
      TrackerConfig c;
      c.klt_window_px = w;
      cases.emplace_back(fmt_levels("klt_window_px ", w), c);
    }
    {
      TrackerConfig c;
      c.fb_threshold_px = 0;
      cases.emplace_back("no forward-backward check", c);
    }
    {
      TrackerConfig c;
      c.anchor_refinement = false;
      cases.emplace_back("without anchor_refinement", c);
    }
    for (const auto& [label, c] : cases) klt.push_back(run(label, cam, frames, n, c, repeats, &warps));
    std::printf("[K] KLT configurations at 1616x1232, one core, ratios against the first row (same run):\n");
    print_accuracy(klt);
    std::printf("\n");
  }
  // 640x640 Theta S front lens (Mei), real frames 0, 3, ..., 96 and back.
  {
    auto rc = read_camodocal_yaml(data + "/theta_s/calibration/camodocal_mei_front.yaml");
    if (!rc) {
      std::fprintf(stderr, "%s\n", rc.message().c_str());
      return 1;
    }
    const auto p = rc->camera.model().params_vector();
    ValidArea area;
    area.circle_cx = p[2];
    area.circle_cy = p[3];
    area.circle_radius = 300;
    const Camera cam(rc->camera.model(), 640, 640, area);
    std::vector<cv::Mat> frames;
    char name[64];
    for (int k = 0; k <= 96; k += 3) {
      std::snprintf(name, sizeof name, "/theta_s/front/front%04d.png", k);
      frames.push_back(cv::imread(data + name, cv::IMREAD_GRAYSCALE));
    }
    for (int k = static_cast<int>(frames.size()) - 2; k > 0; --k) frames.push_back(frames[k]);
    rows.push_back(run("640x640 Theta S fisheye (default)", cam, frames, n, TrackerConfig{}, repeats));
    TrackerConfig cfg;
    cfg.gain_compensation = false;
    rows.push_back(run("640x640 Theta S without gain_compensation", cam, frames, n, cfg, repeats));
    cfg = TrackerConfig{};
    cfg.anchor_refinement = false;
    rows.push_back(run("640x640 Theta S without anchor_refinement", cam, frames, n, cfg, repeats));
    cfg = TrackerConfig{};
    cfg.klt_iterations = 30;
    cfg.klt_epsilon_px = 0.01;
    rows.push_back(run("640x640 30 iterations, eps 0.01 px", cam, frames, n, cfg, repeats));
  }
  std::printf("tracker per-frame CPU time [ms], one core: per stage the smallest of %d medians over %d frames after the first\n\n", repeats, n - 1);
  print(rows);
  return 0;
}
