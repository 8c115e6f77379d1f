// Test helper: renders a checkerboard seen by one of our camera models (ray
// per sub-pixel through Camera::unproject_fast, intersected with the board
// plane; 4x4 supersampling), so detection and calibration can be checked
// against known intrinsics and poses.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "common/calib/board.hpp"
#include "common/camera/camera.hpp"

namespace omnislam::test {

/// Grey 8-bit image: background 110, the board (cols+1) x (rows+1) squares
/// (black 30 / white 220) with a white margin of one square. Pixels whose
/// ray misses the board or is invalid stay background. Empty when the board
/// does not project fully into the image.
inline cv::Mat render_board(const Camera& cam, const calib::BoardSpec& board,
                            const Eigen::Isometry3d& T_cam_board) {
  const double s = board.square_m;
  const double x0 = -2 * s, x1 = (board.cols + 1) * s, y0 = -2 * s, y1 = (board.rows + 1) * s;
  // Bounding box from the projected outline of the board and its margin.
  double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
  for (int i = 0; i <= 100; ++i) {
    const double a = i / 100.0;
    const Eigen::Vector3d outline[4] = {{x0 + a * (x1 - x0), y0, 0}, {x0 + a * (x1 - x0), y1, 0},
                                        {x0, y0 + a * (y1 - y0), 0}, {x1, y0 + a * (y1 - y0), 0}};
    for (const auto& X : outline) {
      Eigen::Vector2d uv;
      if (!cam.project(T_cam_board * X, &uv)) return {};
      umin = std::min(umin, uv.x()), umax = std::max(umax, uv.x());
      vmin = std::min(vmin, uv.y()), vmax = std::max(vmax, uv.y());
    }
  }
  cv::Mat img(cam.height(), cam.width(), CV_8U, cv::Scalar(110));
  const Eigen::Isometry3d T_board_cam = T_cam_board.inverse();
  const int u0 = std::max(0, int(std::floor(umin)) - 2), u1 = std::min(cam.width() - 1, int(std::ceil(umax)) + 2);
  const int v0 = std::max(0, int(std::floor(vmin)) - 2), v1 = std::min(cam.height() - 1, int(std::ceil(vmax)) + 2);
  constexpr int kSub = 4;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      double sum = 0;
      for (int j = 0; j < kSub; ++j) {
        for (int i = 0; i < kSub; ++i) {
          const Eigen::Vector2d uv(u - 0.5 + (i + 0.5) / kSub, v - 0.5 + (j + 0.5) / kSub);
          Eigen::Vector3d b;
          double grey = 110;
          if (cam.unproject_fast(uv, &b)) {
            const Eigen::Vector3d o = T_board_cam.translation();
            const Eigen::Vector3d d = T_board_cam.linear() * b;
            const double t = -o.z() / d.z();
            if (std::abs(d.z()) > 1e-12 && t > 0) {
              const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
              if (x >= x0 && x <= x1 && y >= y0 && y <= y1) {
                grey = 220;
                if (x >= -s && x <= board.cols * s && y >= -s && y <= board.rows * s) {
                  const int cx = int(std::floor(x / s)), cy = int(std::floor(y / s));
                  if ((cx + cy) % 2 == 0) grey = 30;
                }
              }
            }
          }
          sum += grey;
        }
      }
      img.at<uchar>(v, u) = cv::saturate_cast<uchar>(sum / (kSub * kSub));
    }
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.6);
  return img;
}

/// A board pose: its centre at `distance_m` along the direction
/// (theta from +z, phi around z), its normal tilted by tilt_x/tilt_y rad
/// from the viewing ray, rolled by `roll` rad about its normal.
inline Eigen::Isometry3d board_pose(const calib::BoardSpec& board, double theta, double phi,
                                    double distance_m, double tilt_x, double tilt_y, double roll) {
  const Eigen::Vector3d dir(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                            std::cos(theta));
  // Rotation taking +z to dir.
  const Eigen::Quaterniond look = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir);
  const Eigen::Matrix3d R = look.toRotationMatrix() *
                            Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                            Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d centre_board((board.cols - 1) * board.square_m / 2,
                                     (board.rows - 1) * board.square_m / 2, 0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = distance_m * dir - R * centre_board;
  return T;
}

}  // namespace omnislam::test
