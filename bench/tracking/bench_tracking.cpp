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
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/camera/rig_io.hpp"
#include "fusion/tracking/tracker.hpp"

using namespace omnislam;
using namespace omnislam::tracking;

namespace {

struct Row {
  std::string name;
  StageTimings t;  ///< per stage: the smallest of the per-repeat medians
  double total_p90 = 0;
  double features = 0, tracked = 0, detected = 0;
};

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
                                            &StageTimings::ransac_ms,  &StageTimings::detect_ms,
                                            &StageTimings::orb_ms,     &StageTimings::select_ms,
                                            &StageTimings::total_ms};

Row run(const std::string& name, const Camera& cam, const std::vector<cv::Mat>& frames, int n,
        TrackerConfig cfg, int repeats) {
  Row row{name, {}};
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
    for (int k = 0; k < n; ++k) {
      auto f = tr->process(frames[k % frames.size()], k);
      if (!f) {
        std::fprintf(stderr, "%s\n", f.message().c_str());
        std::exit(1);
      }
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

void print(const std::vector<Row>& rows) {
  std::printf("| case | live | tracked | new | pyramid | KLT | RANSAC | detect | ORB | select | total | total p90 |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    std::printf("| %s | %.0f | %.0f | %.0f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n",
                r.name.c_str(), r.features, r.tracked, r.detected, r.t.pyramid_ms, r.t.klt_ms,
                r.t.ransac_ms, r.t.detect_ms, r.t.orb_ms, r.t.select_ms, r.t.total_ms, r.total_p90);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int n = 60, repeats = 3;
  std::string data = OMNISLAM_SHARED_DATA_DIR;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) n = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--data")) data = argv[i + 1];
  }
  cv::setNumThreads(1);
  std::vector<Row> rows;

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
    for (int k = 0; k < 30; ++k) {
      const double a = 0.0035 * (k < 15 ? k : 30 - k);  // there and back
      const Eigen::Matrix3d R = Eigen::AngleAxisd(a, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix();
      const Eigen::Matrix3d H = K * R * K.inverse();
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
    cfg.klt_iterations = 30;
    cfg.klt_epsilon_px = 0.01;
    rows.push_back(run("640x640 30 iterations, eps 0.01 px", cam, frames, n, cfg, repeats));
  }
  std::printf("tracker per-frame CPU time [ms], one core: per stage the smallest of %d medians over %d frames after the first\n\n", repeats, n - 1);
  print(rows);
  return 0;
}
