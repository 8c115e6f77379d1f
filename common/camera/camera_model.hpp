// One run-time type over every camera model: a std::variant, dispatched with
// std::visit (a jump table, no virtual call). For hot loops, `visit` once and
// call the concrete model's inline project/unproject inside the lambda, or
// use the batch functions below, which do exactly that.
//
// Model names and parameter orders (see docs/camera-models.md):
//   "pinhole-radtan"  fx fy cx cy k1 k2 p1 p2 k3        (8 values accepted: k3 = 0)
//   "kannala-brandt"  fx fy cx cy k1 k2 k3 k4
//   "equisolid"       f cx cy k1 k2 k3 p1 p2 b1 b2
//   "eucm"            fx fy cx cy alpha beta
//   "double-sphere"   fx fy cx cy xi alpha
//   "mei"             fx fy cx cy xi k1 k2 p1 p2
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "common/camera/double_sphere.hpp"
#include "common/camera/equisolid.hpp"
#include "common/camera/eucm.hpp"
#include "common/camera/kannala_brandt.hpp"
#include "common/camera/mei.hpp"
#include "common/camera/pinhole_radtan.hpp"
#include "common/core/result.hpp"

namespace omnislam {

using CameraModelVariant =
    std::variant<PinholeRadtan<double>, KannalaBrandt<double>, Equisolid<double>,
                 ExtendedUnified<double>, DoubleSphere<double>, Mei<double>>;

class CameraModel {
 public:
  CameraModel() : model_(PinholeRadtan<double>::make_default()) {}
  template <class Model>
  CameraModel(Model model) : model_(std::move(model)) {}  // NOLINT(implicit)

  /// The model's kName ("pinhole-radtan", "kannala-brandt", ...).
  std::string_view name() const;
  /// Parameters in the model's documented order (what the DDS layer ships).
  std::vector<double> params_vector() const;
  int num_params() const;
  /// True when unprojection is iterative (Newton), i.e. a table pays off.
  bool iterative_unprojection() const;

  /// p_cam -> pixel. J_point 2x3; J_param resized to 2 x num_params().
  bool project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J_point = nullptr,
               Eigen::MatrixXd* J_param = nullptr) const;
  /// pixel -> unit bearing; J_bearing_uv 3x2.
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing_cam,
                 Eigen::Matrix<double, 3, 2>* J_bearing_uv = nullptr) const;

  /// Batch versions: one dispatch, then a tight loop. `valid[i]` is 1 when
  /// element i succeeded (its output is then meaningful), else 0 and the
  /// output is zero (never NaN).
  void project(const std::vector<Eigen::Vector3d>& p_cam, std::vector<Eigen::Vector2d>* uv,
               std::vector<std::uint8_t>* valid) const;
  void unproject(const std::vector<Eigen::Vector2d>& uv,
                 std::vector<Eigen::Vector3d>* bearing_cam,
                 std::vector<std::uint8_t>* valid) const;

  template <class F>
  decltype(auto) visit(F&& f) const {
    return std::visit(std::forward<F>(f), model_);
  }
  const CameraModelVariant& variant() const { return model_; }

 private:
  CameraModelVariant model_;
};

/// The names make_camera_model accepts, in variant order.
std::vector<std::string> camera_model_names();

/// Builds a model from its name and parameter list; rejects an unknown name,
/// a wrong count, non-finite values and unusable values (e.g. f <= 0).
Result<CameraModel> make_camera_model(std::string_view name, const std::vector<double>& params);

}  // namespace omnislam
