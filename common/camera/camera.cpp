#include "common/camera/camera.hpp"

#include <cmath>

#include <fmt/format.h>

#include "common/camera/unprojection_table.hpp"
#include "common/core/limits.hpp"

namespace omnislam {

Camera::Camera(CameraModel model, int width, int height, ValidArea area)
    : model_(std::move(model)),
      width_(width),
      height_(height),
      area_(area),
      cos_max_angle_(area.max_angle_rad >= M_PI ? -2.0 : std::cos(area.max_angle_rad)) {}

Status Camera::validate() const {
  if (width_ <= 0 || height_ <= 0) {
    return fail(fmt::format("image size must be > 0, got {}x{}", width_, height_));
  }
  if (width_ > limits::kMaxImageSide || height_ > limits::kMaxImageSide) {
    return fail(fmt::format("image size {}x{}: each side must be at most {} (limits::kMaxImageSide)", width_,
                            height_, limits::kMaxImageSide));
  }
  if (!(area_.max_angle_rad > 0.0 && area_.max_angle_rad <= M_PI)) {
    return fail(fmt::format("max angle from the axis must be in (0, 180] deg, got {} deg",
                            area_.max_angle_rad * 180.0 / M_PI));
  }
  if (!std::isfinite(area_.circle_cx) || !std::isfinite(area_.circle_cy) ||
      !std::isfinite(area_.circle_radius)) {
    return fail("valid circle values must be finite");
  }
  return ok_status();
}

bool Camera::in_image(const Eigen::Vector2d& uv) const {
  return uv[0] >= -0.5 && uv[1] >= -0.5 && uv[0] <= width_ - 0.5 && uv[1] <= height_ - 0.5;
}

bool Camera::in_valid_area(const Eigen::Vector2d& uv) const {
  if (!in_image(uv)) return false;
  if (!area_.has_circle()) return true;
  const double du = uv[0] - area_.circle_cx, dv = uv[1] - area_.circle_cy;
  return du * du + dv * dv <= area_.circle_radius * area_.circle_radius;
}

bool Camera::in_field_of_view(const Eigen::Vector3d& p_cam) const {
  return p_cam[2] >= cos_max_angle_ * p_cam.norm();
}

bool Camera::project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv,
                     Eigen::Matrix<double, 2, 3>* J_point, Eigen::MatrixXd* J_param) const {
  if (!in_field_of_view(p_cam)) return false;
  return model_.project(p_cam, uv, J_point, J_param) && in_valid_area(*uv);
}

bool Camera::unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing_cam,
                       Eigen::Matrix<double, 3, 2>* J_bearing_uv) const {
  if (!in_valid_area(uv)) return false;
  return model_.unproject(uv, bearing_cam, J_bearing_uv) && in_field_of_view(*bearing_cam);
}

bool Camera::unproject_fast(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing_cam) const {
  if (!table_) return unproject(uv, bearing_cam);
  if (!in_valid_area(uv)) return false;
  if (table_->lookup(uv, bearing_cam) && in_field_of_view(*bearing_cam)) return true;
  return unproject(uv, bearing_cam);
}

void Camera::build_unprojection_table(double step_px) {
  table_ = std::make_shared<const UnprojectionTable>(*this, step_px);
}

void Camera::prepare_fast_unprojection(double step_px) {
  if (model_.iterative_unprojection()) build_unprojection_table(step_px);
}

}  // namespace omnislam
