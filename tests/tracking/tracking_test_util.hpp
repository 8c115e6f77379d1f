// Helpers of the tracking tests: shared real data, cameras, exact warps.
#pragma once

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <gtest/gtest.h>

#include "common/camera/rig_io.hpp"
#include "fusion/tracking/tracker.hpp"
#include "tests/support/test_data.hpp"

namespace omnislam::tracking::test {

using ::omnislam::test::test_data;

inline cv::Mat read_gray(const std::string& rel) {
  cv::Mat m = cv::imread(test_data(rel), cv::IMREAD_GRAYSCALE);
  EXPECT_FALSE(m.empty()) << "cannot read " << test_data(rel);
  return m;
}

/// The Theta S front lens (CamOdoCal Mei calibration) with a valid circle
/// around the principal point of `radius` px (the image's bright disc is
/// ~310 px; see theta_s/front/*.png).
inline Camera theta_front(double radius = 300) {
  auto c = read_camodocal_yaml(test_data("theta_s/calibration/camodocal_mei_front.yaml"));
  EXPECT_TRUE(c) << c.message();
  if (!c) return Camera();
  const auto p = c->camera.model().params_vector();  // fx fy cx cy xi ...
  ValidArea area;
  area.circle_cx = p[2];
  area.circle_cy = p[3];
  area.circle_radius = radius;
  return Camera(c->camera.model(), c->camera.width(), c->camera.height(), area);
}

struct NuscenesCam {
  std::string image;
  Camera camera;
};

/// One nuScenes camera: the undistorted image and its pinhole K (frame.json).
inline NuscenesCam nuscenes(const std::string& name) {
  std::ifstream in(test_data("nuscenes_frame/frame.json"));
  EXPECT_TRUE(in.good());
  const auto j = nlohmann::json::parse(in);
  const auto& cam = j["cameras"][name];
  const auto& K = cam["cam2img"];
  const std::vector<double> params = {K[0][0], K[1][1], K[0][2], K[1][2], 0, 0, 0, 0};
  auto model = make_camera_model("pinhole-radtan", params);
  EXPECT_TRUE(model) << model.message();
  const std::string img = "nuscenes_frame/" + cam["img_path"].get<std::string>();
  const cv::Mat m = cv::imread(test_data(img), cv::IMREAD_GRAYSCALE);
  return {img, Camera(*model, m.cols, m.rows)};
}

/// The image the camera would see after turning by R_new_old (p_new = R p_old):
/// new(x) = old(pi(R^T pi^-1(x))), bilinear. Pixels without a source are 0.
inline cv::Mat rotate_view(const cv::Mat& old_img, const Camera& camera, const Eigen::Matrix3d& R_new_old) {
  cv::Mat map_x(old_img.size(), CV_32FC1, cv::Scalar(-1)), map_y(old_img.size(), CV_32FC1, cv::Scalar(-1));
  for (int y = 0; y < old_img.rows; ++y)
    for (int x = 0; x < old_img.cols; ++x) {
      Eigen::Vector3d b;
      Eigen::Vector2d uv;
      if (!camera.model().unproject(Eigen::Vector2d(x, y), &b)) continue;
      if (!camera.model().project(R_new_old.transpose() * b, &uv)) continue;
      map_x.at<float>(y, x) = static_cast<float>(uv.x());
      map_y.at<float>(y, x) = static_cast<float>(uv.y());
    }
  cv::Mat out;
  cv::remap(old_img, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

/// Where a pixel of the old view lands in the rotated view (false when it leaves the model).
inline bool rotated_pixel(const Camera& camera, const Eigen::Matrix3d& R_new_old, double u, double v,
                          Eigen::Vector2d* uv_new) {
  Eigen::Vector3d b;
  if (!camera.model().unproject(Eigen::Vector2d(u, v), &b)) return false;
  return camera.model().project(R_new_old * b, uv_new);
}

}  // namespace omnislam::tracking::test
