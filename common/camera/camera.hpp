// A camera = a model + image size + the part of the image that is valid.
//
// The valid area is what a downstream module may trust: inside the image
// ([-0.5, w - 0.5] x [-0.5, h - 0.5], pixel centres at integers, OpenCV
// convention), inside an optional valid circle (fisheye images have a black
// border) and within a maximum angle from the optical axis (the calibrated
// field of view). project/unproject report false outside it, never a NaN.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "common/camera/camera_model.hpp"
#include "common/core/result.hpp"

namespace omnislam {

class UnprojectionTable;

struct ValidArea {
  /// Largest angle between a ray and the +z axis, in radians (half the
  /// field of view). M_PI means "no limit beyond the model's own".
  double max_angle_rad = M_PI;
  /// Optional valid circle in pixels; radius <= 0 means none.
  double circle_cx = 0.0;
  double circle_cy = 0.0;
  double circle_radius = 0.0;

  bool has_circle() const { return circle_radius > 0.0; }
};

class Camera {
 public:
  /// Grid spacing of the unprojection table in pixels. At 1 px the table is
  /// within 0.01 px of the exact inverse for every model we test (see
  /// tests/camera/test_unprojection_table.cpp and docs/camera-models.md).
  static constexpr double kDefaultTableStepPx = 1.0;

  Camera() = default;
  Camera(CameraModel model, int width, int height, ValidArea area = {});

  /// Checks size and valid area (the model is valid by construction).
  Status validate() const;

  const CameraModel& model() const { return model_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const ValidArea& valid_area() const { return area_; }

  bool in_image(const Eigen::Vector2d& uv) const;
  /// In the image and in the valid circle (not the angle test).
  bool in_valid_area(const Eigen::Vector2d& uv) const;
  /// Angle of a direction from +z is within max_angle_rad.
  bool in_field_of_view(const Eigen::Vector3d& p_cam) const;

  /// Model projection plus the valid-area checks.
  bool project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J_point = nullptr,
               Eigen::MatrixXd* J_param = nullptr) const;
  /// Exact unprojection plus the valid-area checks.
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing_cam,
                 Eigen::Matrix<double, 3, 2>* J_bearing_uv = nullptr) const;
  /// Through the look-up table when one is built (bilinear interpolation of
  /// bearings; exact fallback next to the border of the valid area), else
  /// exact.
  bool unproject_fast(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing_cam) const;

  /// Builds the table for this camera (any model), once, at start.
  void build_unprojection_table(double step_px = kDefaultTableStepPx);
  /// Builds the table only when the model's unprojection is iterative.
  void prepare_fast_unprojection(double step_px = kDefaultTableStepPx);
  const UnprojectionTable* table() const { return table_.get(); }

 private:
  CameraModel model_;
  int width_ = 0;
  int height_ = 0;
  ValidArea area_;
  double cos_max_angle_ = -1.0;
  std::shared_ptr<const UnprojectionTable> table_;
};

}  // namespace omnislam
