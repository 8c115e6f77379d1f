#include "common/calib/report.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace omnislam::calib {

std::string format_side_by_side(const std::vector<Column>& columns) {
  std::vector<std::string> rows;
  for (const Column& c : columns)
    for (const std::string& n : c.result->param_names)
      if (std::find(rows.begin(), rows.end(), n) == rows.end()) rows.push_back(n);
  constexpr int kW = 24;
  std::string out = fmt::format("{:<16}", "");
  for (const Column& c : columns) out += fmt::format("{:>{}}", c.label, kW);
  out += "\n";
  for (const std::string& n : rows) {
    out += fmt::format("{:<16}", n);
    for (const Column& c : columns) {
      const auto& names = c.result->param_names;
      const auto it = std::find(names.begin(), names.end(), n);
      if (it == names.end()) {
        out += fmt::format("{:>{}}", "-", kW);
        continue;
      }
      const size_t i = it - names.begin();
      const double v = c.result->params[i];
      std::string cell = fmt::format("{:.5g}", v);
      if (i < c.result->sigma.size() && c.result->sigma[i] > 0)
        cell += fmt::format(" +- {:.2g}", c.result->sigma[i]);
      out += fmt::format("{:>{}}", cell, kW);
    }
    out += "\n";
  }
  out += fmt::format("{:<16}", "RMS px");
  for (const Column& c : columns) out += fmt::format("{:>{}.4f}", c.result->overall_rms_px, kW);
  out += "\n" + fmt::format("{:<16}", "inlier views");
  for (const Column& c : columns)
    out += fmt::format("{:>{}}", fmt::format("{}/{}", c.result->inlier_views, c.result->views.size()), kW);
  out += "\n";
  if (columns.empty()) return out;
  out += "per-view RMS px (* = outlier view)\n";
  const auto& views = columns[0].result->views;
  for (size_t i = 0; i < views.size(); ++i) {
    out += fmt::format("  {:<14}", views[i].name.substr(0, 14));
    for (const Column& c : columns) {
      if (i >= c.result->views.size()) continue;
      const ViewResult& v = c.result->views[i];
      out += fmt::format("{:>{}}", fmt::format("{:.4f}{}", v.rms_px, v.outlier ? "*" : " "), kW);
    }
    out += "\n";
  }
  return out;
}

cv::Mat coverage_heat_map(const CalibrationInput& input, const CalibrationResult& result,
                          const cv::Mat& background, int cell_px, double* covered) {
  const int gw = (input.width + cell_px - 1) / cell_px, gh = (input.height + cell_px - 1) / cell_px;
  cv::Mat counts = cv::Mat::zeros(gh, gw, CV_32F);
  for (size_t i = 0; i < input.views.size() && i < result.views.size(); ++i) {
    if (result.views[i].outlier) continue;
    for (const auto& c : input.views[i].corners_px) {
      const int x = std::clamp(static_cast<int>(std::lround(c.x())) / cell_px, 0, gw - 1);
      const int y = std::clamp(static_cast<int>(std::lround(c.y())) / cell_px, 0, gh - 1);
      counts.at<float>(y, x) += 1.0f;
    }
  }
  cv::Mat near;
  cv::dilate(counts > 0, near, cv::Mat::ones(5, 5, CV_8U));
  if (covered) *covered = cv::countNonZero(near) / double(gw * gh);
  cv::Mat smooth;
  cv::GaussianBlur(counts, smooth, cv::Size(0, 0), 1.0);
  double mx = 0;
  cv::minMaxLoc(smooth, nullptr, &mx);
  cv::Mat norm8;
  smooth.convertTo(norm8, CV_8U, mx > 0 ? 255.0 / mx : 0.0);
  cv::Mat big;
  cv::resize(norm8, big, cv::Size(gw * cell_px, gh * cell_px), 0, 0, cv::INTER_LINEAR);
  big = big(cv::Rect(0, 0, input.width, input.height)).clone();
  cv::Mat colour;
  cv::applyColorMap(big, colour, cv::COLORMAP_JET);
  if (!background.empty() && background.size() == colour.size()) {
    cv::Mat bg;
    cv::cvtColor(background, bg, background.channels() == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
    cv::addWeighted(colour, 0.6, bg, 0.4, 0.0, colour);
  }
  for (size_t i = 0; i < input.views.size() && i < result.views.size(); ++i) {
    if (result.views[i].outlier) continue;
    for (const auto& c : input.views[i].corners_px)
      cv::circle(colour, cv::Point(std::lround(c.x()), std::lround(c.y())), 1,
                 cv::Scalar(255, 255, 255), cv::FILLED);
  }
  return colour;
}

Status write_png(const cv::Mat& image, const std::string& path) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    return fail(fmt::format("{}: cannot write PNG: {}", path, e.what()));
  }
  if (!ok) return fail(fmt::format("{}: cannot write PNG", path));
  return ok_status();
}

Rig rig_of(const std::vector<std::string>& camera_names,
           const std::vector<const CalibrationResult*>& results) {
  Rig rig;
  for (size_t i = 0; i < results.size(); ++i) {
    RigCamera c;
    c.name = i < camera_names.size() ? camera_names[i] : fmt::format("cam{}", i);
    c.camera = results[i]->camera;
    rig.cameras.push_back(c);
  }
  return rig;
}

}  // namespace omnislam::calib
