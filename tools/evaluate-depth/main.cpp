// omnislam-evaluate-depth: the LiDAR depth of recorded features against the
// simulator's ground-truth range maps (docs/evaluation.md).
//
//   omnislam-evaluate-depth --recording run.mcap --dataset sim_folder [--json out.json]
//
// Reads every FeatureSet and DepthSet of the recording (omnislam/cam/<i>/...),
// pairs them by camera and exposure, and compares each DEPTH_OK range with
// the ground-truth range along the ray at the feature's pixel, read from
// mav0/cam<i>/depth/<exposure_ns>.png (16-bit, millimetres, written by
// `omnislam-simulate --depth-maps`). Pixels whose 2x2 neighbourhood spans a
// depth edge (> 5 % apart) or has no ground truth are not scored (counted).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <regex>

#include <CLI/CLI.hpp>

#include "common/core/cli.hpp"
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/core/log.hpp"
#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/enum_names.hpp"
#include "common/msg/messages.hpp"

using namespace omnislam;
namespace fs = std::filesystem;

namespace {

struct Key {
  std::uint32_t camera;
  std::int64_t exposure_ns;
  auto operator<=>(const Key&) const = default;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

/// Ground-truth range [m] at a sub-pixel position, or NaN (no truth / depth edge).
double gt_range(const cv::Mat& mm, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= mm.cols || y0 + 1 >= mm.rows) return NAN;
  const double a = mm.at<std::uint16_t>(y0, x0), b = mm.at<std::uint16_t>(y0, x0 + 1);
  const double c = mm.at<std::uint16_t>(y0 + 1, x0), d = mm.at<std::uint16_t>(y0 + 1, x0 + 1);
  const double lo = std::min({a, b, c, d}), hi = std::max({a, b, c, d});
  if (lo <= 0 || hi > 1.05 * lo) return NAN;
  const double fx = u - x0, fy = v - y0;
  return ((1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d)) * 1e-3;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"omnislam-evaluate-depth: LiDAR feature depths of a recording against simulator ground truth"};
  std::string recording, dataset, json_out;
  app.add_option("--recording", recording, "MCAP recording with omnislam/cam/<i>/features and .../depth")->required();
  app.add_option("--dataset", dataset, "simulator folder written with --depth-maps")->required();
  app.add_option("--json", json_out, "also write the numbers as JSON");
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;
  init_logging("evaluate-depth");

  auto reader = mcap::Reader::open(recording);
  if (!reader) {
    std::cerr << "omnislam-evaluate-depth: " << reader.message() << "\n";
    return 2;
  }
  const std::regex features_re("omnislam/cam/([0-9]+)/features"), depth_re("omnislam/cam/([0-9]+)/depth");
  std::map<Key, msg::FeatureSet> features;
  std::vector<msg::DepthSet> depths;
  std::size_t bad = 0;
  while (true) {
    auto m = (*reader)->next();
    if (!m) {
      std::cerr << "omnislam-evaluate-depth: " << m.message() << "\n";
      return 2;
    }
    if (!*m) break;
    const auto& ch = (*reader)->channels().at((*m)->channel_id);
    std::smatch sm;
    if (std::regex_match(ch.topic, sm, features_re)) {
      auto fs_msg = msg::decode<msg::FeatureSet>((*m)->data, ch.topic);
      if (!fs_msg) { ++bad; continue; }
      features[{fs_msg->camera_index(), fs_msg->trace().exposure_ns()}] = std::move(*fs_msg);
    } else if (std::regex_match(ch.topic, sm, depth_re)) {
      auto d = msg::decode<msg::DepthSet>((*m)->data, ch.topic);
      if (!d) { ++bad; continue; }
      depths.push_back(std::move(*d));
    }
  }
  if (depths.empty()) {
    std::cerr << "omnislam-evaluate-depth: " << recording << ": no DepthSet recorded (" << features.size()
              << " FeatureSets)\n";
    return 1;
  }

  std::vector<double> rel_errors;
  std::map<std::string, std::size_t> by_status;
  std::size_t total = 0, unpaired = 0, not_scored = 0, missing_gt_maps = 0, sigma_within = 0;
  std::map<std::uint32_t, std::size_t> per_camera_features;
  std::map<Key, bool> frames;
  for (const auto& d : depths) {
    const Key key{d.camera_index(), d.trace().exposure_ns()};
    auto it = features.find(key);
    if (it == features.end() || it->second.features().size() != d.depths().size()) {
      ++unpaired;
      continue;
    }
    frames[key] = true;
    const fs::path gt_path = fs::path(dataset) / "mav0" / ("cam" + std::to_string(key.camera)) / "depth" /
                             (std::to_string(key.exposure_ns) + ".png");
    const cv::Mat mm = cv::imread(gt_path.string(), cv::IMREAD_UNCHANGED);
    if (mm.empty() || mm.type() != CV_16UC1) ++missing_gt_maps;
    per_camera_features[key.camera] += d.depths().size();
    for (std::size_t i = 0; i < d.depths().size(); ++i) {
      const auto& fd = d.depths()[i];
      const auto& f = it->second.features()[i];
      ++total;
      ++by_status[msg::name(fd.status())];
      if (fd.status() != msg::DEPTH_OK || mm.empty() || mm.type() != CV_16UC1) continue;
      const double gt = gt_range(mm, f.u(), f.v());
      if (!std::isfinite(gt)) {
        ++not_scored;
        continue;
      }
      rel_errors.push_back(std::abs(fd.range_m() - gt) / gt);
      sigma_within += std::abs(fd.range_m() - gt) <= 2.0 * fd.sigma_m();
    }
  }
  const std::size_t ok = by_status["OK"];
  const double median = quantile(rel_errors, 0.5), p90 = quantile(rel_errors, 0.9);
  const double within1 = rel_errors.empty() ? 0.0
                             : double(std::count_if(rel_errors.begin(), rel_errors.end(), [](double e) { return e <= 0.01; })) /
                                   rel_errors.size();
  std::cout << fmt::format("depth registration vs ground truth ({} camera frames, {} features, {} DepthSets unpaired)\n",
                           frames.size(), total, unpaired);
  for (const auto& [s, n] : by_status) std::cout << fmt::format("  {:<14} {:>7}  {:5.1f} %\n", s, n, 100.0 * n / total);
  std::cout << fmt::format("  with depth: {:.1f} %   scored: {}   not scored (edge / no truth): {}\n",
                           100.0 * ok / total, rel_errors.size(), not_scored);
  std::cout << fmt::format("  relative range error: median {:.3f} %   p90 {:.3f} %   within 1 %: {:.1f} %   "
                           "|error| <= 2 sigma: {:.1f} %\n",
                           100 * median, 100 * p90, 100 * within1,
                           rel_errors.empty() ? 0.0 : 100.0 * sigma_within / rel_errors.size());
  if (missing_gt_maps) std::cout << fmt::format("  warning: {} camera frames without a ground-truth range map\n", missing_gt_maps);
  if (bad) std::cout << fmt::format("  warning: {} messages did not decode\n", bad);
  if (!json_out.empty()) {
    nlohmann::json j = {{"camera_frames", frames.size()},   {"features", total},
                        {"with_depth_fraction", double(ok) / total}, {"scored", rel_errors.size()},
                        {"median_rel_error", median},       {"p90_rel_error", p90},
                        {"within_1pct", within1},           {"status", by_status}};
    std::ofstream(json_out) << j.dump(2) << "\n";
  }
  return rel_errors.empty() ? 1 : 0;
}
