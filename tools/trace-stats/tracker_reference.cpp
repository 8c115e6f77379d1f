// omnislam-tracker-reference: the tracker's per-frame cost beside a plain
// OpenCV reference on the same images (docs/bench-pipeline.md).
//
// For camera I of an EuRoC folder (what omnislam-simulate writes), the first
// N images are read as grey. Then, on one thread (cv::setNumThreads(1)),
// each timed with the thread's CPU clock (preemption on a shared machine is
// not counted):
//   ours       tracking::Tracker with the default TrackerConfig (what the
//              tracker service runs without a `tracker:` section): total_ms
//   reference  cv::buildOpticalFlowPyramid (same levels and window), FAST on
//              level 0 (same threshold, non-max suppression) keeping the
//              strongest K corners, and cv::calcOpticalFlowPyrLK of the
//              previous frame's K corners into this frame (same window,
//              levels, iterations and epsilon; one direction, no check),
//              K = the live features our tracker carried out of the
//              previous frame
// With --compare-config FILE a second Tracker (that config) processes the
// same images, frame by frame alternating with ours, and the ratio ours /
// compare of the medians is printed (the before/after of a tracker change in
// one invocation). Frame 0 (detection only) is left out of all. Prints per-frame medians and
// p90 [ms] and the ratio ours / reference of the medians.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include <CLI/CLI.hpp>

#include "common/core/memory.hpp"
#include "common/core/cli.hpp"
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/video/tracking.hpp>

#include "common/camera/rig_io.hpp"
#include "fusion/tracking/tracker.hpp"

using namespace omnislam;
namespace fs = std::filesystem;

namespace {

double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

double nearest_rank(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto r = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(r, 1, v.size()) - 1];
}

}  // namespace

int main(int argc, char** argv) {
  memory::keep_freed_memory();  // before the first image-sized allocation (common/core/memory.hpp)
  CLI::App app{"omnislam-tracker-reference: our tracker's CPU time per frame vs a plain OpenCV pyramid + FAST + KLT "
               "on the same images (one thread, thread CPU clock)"};
  std::string dataset, json_path, config_path, compare_path;
  int camera = 0, frames = 20;
  app.add_option("dataset", dataset, "EuRoC folder with rig.yaml (omnislam-simulate output)")->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--camera", camera, "camera index")->capture_default_str();
  app.add_option("--frames", frames, "images to use (the first one only detects and is not counted)")
      ->check(CLI::Range(2, 100000))->capture_default_str();
  app.add_option("--json", json_path, "also write the figures as JSON to this file");
  app.add_option("--config", config_path,
                 "YAML whose tracker: section configures ours (and the reference's pyramid, window, iterations, "
                 "FAST threshold); default: the default TrackerConfig")
      ->check(CLI::ExistingFile);
  app.add_option("--compare-config", compare_path,
                 "YAML whose tracker: section configures a second Tracker run on the same images, alternating "
                 "frame by frame with ours; prints ours / compare (e.g. tracker: {flow_prior: false})")
      ->check(CLI::ExistingFile);
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;
  cv::setNumThreads(1);

  auto rig = read_rig_yaml((fs::path(dataset) / "rig.yaml").string());
  if (!rig) {
    std::cerr << "omnislam-tracker-reference: " << rig.message() << "\n";
    return 1;
  }
  if (camera < 0 || camera >= static_cast<int>(rig->cameras.size())) {
    std::cerr << "omnislam-tracker-reference: --camera " << camera << ": the rig has " << rig->cameras.size()
              << " cameras\n";
    return 1;
  }
  const fs::path cam_dir = fs::path(dataset) / "mav0" / ("cam" + std::to_string(camera));
  std::ifstream csv(cam_dir / "data.csv");
  if (!csv) {
    std::cerr << "omnislam-tracker-reference: cannot read " << (cam_dir / "data.csv") << "\n";
    return 1;
  }
  std::vector<cv::Mat> images;
  std::vector<std::int64_t> stamps;
  for (std::string line; std::getline(csv, line) && static_cast<int>(images.size()) < frames;) {
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos) continue;
    std::string file = line.substr(comma + 1);
    while (!file.empty() && (file.back() == '\r' || file.back() == ' ')) file.pop_back();
    cv::Mat g = cv::imread((cam_dir / "data" / file).string(), cv::IMREAD_GRAYSCALE);
    if (g.empty()) {
      std::cerr << "omnislam-tracker-reference: cannot read " << (cam_dir / "data" / file) << "\n";
      return 1;
    }
    images.push_back(g);
    stamps.push_back(std::stoll(line.substr(0, comma)));
  }
  if (images.size() < 2) {
    std::cerr << "omnislam-tracker-reference: fewer than 2 images in " << (cam_dir / "data.csv") << "\n";
    return 1;
  }

  tracking::TrackerConfig cfg;
  if (!config_path.empty()) {
    auto c = tracking::TrackerConfig::from_yaml_file(config_path);
    if (!c) {
      std::cerr << "omnislam-tracker-reference: " << c.message() << "\n";
      return 2;
    }
    cfg = *c;
  }
  auto tr = tracking::Tracker::create(rig->cameras[camera].camera, camera, cfg);
  if (!tr) {
    std::cerr << "omnislam-tracker-reference: " << tr.message() << "\n";
    return 1;
  }
  tr->set_timing_clock(tracking::TimingClock::ThreadCpu);
  std::optional<tracking::Tracker> cmp;
  if (!compare_path.empty()) {
    auto c = tracking::TrackerConfig::from_yaml_file(compare_path);
    if (!c) {
      std::cerr << "omnislam-tracker-reference: " << c.message() << "\n";
      return 2;
    }
    auto t = tracking::Tracker::create(rig->cameras[camera].camera, camera, *c);
    if (!t) {
      std::cerr << "omnislam-tracker-reference: " << t.message() << "\n";
      return 1;
    }
    cmp.emplace(std::move(*t));
    cmp->set_timing_clock(tracking::TimingClock::ThreadCpu);
  }
  std::vector<double> cmp_ms, cmp_klt_ms;
  double cmp_live = 0, ours_tracked = 0, cmp_tracked = 0;
  tracking::TrackerCounts ours_sum, cmp_sum;  // summed over the frames after the first
  auto add = [](tracking::TrackerCounts* s, const tracking::TrackerCounts& c) {
    s->tracked_in += c.tracked_in, s->lost_klt += c.lost_klt, s->lost_fb += c.lost_fb;
    s->lost_ransac += c.lost_ransac, s->lost_crowded += c.lost_crowded;
    s->tracked += c.tracked, s->detected += c.detected;
  };
  std::vector<double> ours_ms, ref_ms, klt_ours_ms, klt_ref_ms;
  std::vector<double> pyr_ms, ransac_ms, detect_ms, orb_ms, anchor_ms;  // ours per stage
  std::vector<double> first_ms;                              // ours, frames 0, 1, 2 (start-up)
  std::vector<int> live;  // live features carried into frame k (the reference tracks as many)
  for (std::size_t k = 0; k < images.size(); ++k) {
    Result<tracking::TrackerFrame> g = tracking::TrackerFrame{};
    if (cmp && k % 2 == 0) g = cmp->process(images[k], stamps[k]);
    auto f = tr->process(images[k], stamps[k]);
    if (cmp && k % 2 == 1) g = cmp->process(images[k], stamps[k]);
    if (!g) {
      std::cerr << "omnislam-tracker-reference: frame " << k << " (compare): " << g.message() << "\n";
      return 1;
    }
    if (cmp && k > 0) {
      cmp_ms.push_back(g->timings.total_ms);
      cmp_klt_ms.push_back(g->timings.klt_ms);
      cmp_live += g->num_candidates;
      cmp_tracked += g->counts.tracked;
      ours_tracked += f ? f->counts.tracked : 0;
      add(&cmp_sum, g->counts);
    }
    if (f && k > 0) add(&ours_sum, f->counts);
    if (!f) {
      std::cerr << "omnislam-tracker-reference: frame " << k << ": " << f.message() << "\n";
      return 1;
    }
    live.push_back(static_cast<int>(f->num_candidates));
    if (k < 3) first_ms.push_back(f->timings.total_ms);
    if (k == 0) continue;
    ours_ms.push_back(f->timings.total_ms);
    klt_ours_ms.push_back(f->timings.klt_ms);
    pyr_ms.push_back(f->timings.pyramid_ms);
    ransac_ms.push_back(f->timings.ransac_ms);
    detect_ms.push_back(f->timings.detect_ms);
    orb_ms.push_back(f->timings.orb_ms);
    anchor_ms.push_back(f->timings.anchor_ms);
  }

  const cv::Size win(cfg.klt_window_px, cfg.klt_window_px);
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, cfg.klt_iterations, cfg.klt_epsilon_px);
  std::vector<cv::Mat> prev_pyr;
  std::vector<cv::Point2f> prev_pts;
  std::size_t tracked_total = 0;
  for (std::size_t k = 0; k < images.size(); ++k) {
    const double t0 = thread_cpu_ms();
    std::vector<cv::Mat> pyr;
    cv::buildOpticalFlowPyramid(images[k], pyr, win, cfg.pyramid_levels);
    std::vector<cv::Point2f> next;
    std::vector<unsigned char> status;
    std::vector<float> err;
    double t_klt = 0;
    if (!prev_pts.empty()) {
      const double a = thread_cpu_ms();
      cv::calcOpticalFlowPyrLK(prev_pyr, pyr, prev_pts, next, status, err, win, cfg.pyramid_levels, term);
      t_klt = thread_cpu_ms() - a;
      tracked_total += static_cast<std::size_t>(std::count(status.begin(), status.end(), 1));
    }
    std::vector<cv::KeyPoint> kps;
    cv::FAST(images[k], kps, cfg.fast_threshold, cfg.fast_nonmax);
    const int K = std::max(1, live[k]);  // what our tracker carried from frame k into k + 1
    if (static_cast<int>(kps.size()) > K) {
      std::nth_element(kps.begin(), kps.begin() + K, kps.end(),
                       [](const cv::KeyPoint& a, const cv::KeyPoint& b) { return a.response > b.response; });
      kps.resize(static_cast<std::size_t>(K));
    }
    prev_pts.clear();
    for (const auto& kp : kps) prev_pts.push_back(kp.pt);
    prev_pyr = std::move(pyr);
    const double total = thread_cpu_ms() - t0;
    if (k == 0) continue;
    ref_ms.push_back(total);
    klt_ref_ms.push_back(t_klt);
  }

  const double ours = nearest_rank(ours_ms, 50), ref = nearest_rank(ref_ms, 50);
  const double ratio = ref > 0 ? ours / ref : 0;
  const double klt_ratio = nearest_rank(klt_ref_ms, 50) > 0 ? nearest_rank(klt_ours_ms, 50) / nearest_rank(klt_ref_ms, 50) : 0;
  double mean_live = 0;
  for (std::size_t k = 1; k < live.size(); ++k) mean_live += live[k];
  mean_live /= static_cast<double>(live.size() - 1);
  const int w = images[0].cols, h = images[0].rows;
  std::printf("tracker reference, camera %d (%dx%d), %zu frames after the first, one thread, thread CPU time [ms]\n",
              camera, w, h, ours_ms.size());
  std::printf("  %-46s %8s %8s\n", "", "p50", "p90");
  std::printf("  %-46s %8.2f %8.2f\n", config_path.empty() ? "ours (Tracker, default config) total" : "ours (Tracker, --config) total", ours, nearest_rank(ours_ms, 90));
  std::printf("  %-46s %8.2f %8.2f\n", "ours KLT (forward + backward)", nearest_rank(klt_ours_ms, 50),
              nearest_rank(klt_ours_ms, 90));
  std::printf("  %-46s %8.2f %8.2f\n", "ours pyramid (+ gain compensation)", nearest_rank(pyr_ms, 50),
              nearest_rank(pyr_ms, 90));
  std::printf("  %-46s %8.2f %8.2f\n", "ours RANSAC + crowding", nearest_rank(ransac_ms, 50),
              nearest_rank(ransac_ms, 90));
  std::printf("  %-46s %8.2f %8.2f\n", "ours detection", nearest_rank(detect_ms, 50), nearest_rank(detect_ms, 90));
  std::printf("  %-46s %8.2f %8.2f\n", "ours ORB", nearest_rank(orb_ms, 50), nearest_rank(orb_ms, 90));
  std::printf("  %-46s %8.2f %8.2f\n", "ours anchored refinement", nearest_rank(anchor_ms, 50),
              nearest_rank(anchor_ms, 90));
  std::printf("  %-46s %8.2f %8.2f\n", "reference (pyramid + FAST + KLT) total", ref, nearest_rank(ref_ms, 90));
  std::printf("  %-46s %8.2f %8.2f\n", "reference KLT (one direction)", nearest_rank(klt_ref_ms, 50),
              nearest_rank(klt_ref_ms, 90));
  std::printf("  ours start-up: frame 0 (detection only) %.2f ms, frame 1 %.2f ms, frame 2 %.2f ms\n",
              first_ms.size() > 0 ? first_ms[0] : 0.0, first_ms.size() > 1 ? first_ms[1] : 0.0,
              first_ms.size() > 2 ? first_ms[2] : 0.0);
  std::printf("  ratio ours/reference: total %.2fx, KLT %.2fx (%.0f live features per frame, reference kept %.0f tracks)\n",
              ratio, klt_ratio, mean_live, static_cast<double>(tracked_total) / static_cast<double>(ref_ms.size()));
  if (cmp) {
    const double n = static_cast<double>(cmp_ms.size());
    const double c = nearest_rank(cmp_ms, 50), ck = nearest_rank(cmp_klt_ms, 50);
    std::printf("  %-46s %8.2f %8.2f\n", "compare (Tracker, --compare-config) total", c, nearest_rank(cmp_ms, 90));
    std::printf("  %-46s %8.2f %8.2f\n", "compare KLT", ck, nearest_rank(cmp_klt_ms, 90));
    std::printf("  ratio ours/compare: total %.3fx, KLT %.3fx (live %.0f vs %.0f, tracked %.0f vs %.0f per frame)\n",
                c > 0 ? ours / c : 0.0, ck > 0 ? nearest_rank(klt_ours_ms, 50) / ck : 0.0, mean_live, cmp_live / n,
                ours_tracked / n, cmp_tracked / n);
  }
  {
    const double n = static_cast<double>(ours_ms.size());
    auto print_counts = [n](const char* name, const tracking::TrackerCounts& c) {
      std::printf("  %s per frame: in %.0f, lost KLT %.0f, lost fb %.0f, lost RANSAC %.0f, crowded %.0f, tracked %.0f, "
                  "new %.0f\n",
                  name, c.tracked_in / n, c.lost_klt / n, c.lost_fb / n, c.lost_ransac / n, c.lost_crowded / n,
                  c.tracked / n, c.detected / n);
    };
    print_counts("ours   ", ours_sum);
    if (cmp) print_counts("compare", cmp_sum);
  }
  if (!json_path.empty()) {
    nlohmann::json j = {{"camera", camera},
                        {"width", w},
                        {"height", h},
                        {"frames", ours_ms.size()},
                        {"mean_live_features", mean_live},
                        {"ours_total_p50_ms", ours},
                        {"ours_total_p90_ms", nearest_rank(ours_ms, 90)},
                        {"ours_klt_p50_ms", nearest_rank(klt_ours_ms, 50)},
                        {"reference_total_p50_ms", ref},
                        {"reference_total_p90_ms", nearest_rank(ref_ms, 90)},
                        {"reference_klt_p50_ms", nearest_rank(klt_ref_ms, 50)},
                        {"ratio_total", ratio},
                        {"ratio_klt", klt_ratio}};
    std::ofstream f(json_path);
    f << j.dump(2) << "\n";
    if (!f) {
      std::cerr << "omnislam-tracker-reference: cannot write " << json_path << "\n";
      return 1;
    }
  }
  return 0;
}
