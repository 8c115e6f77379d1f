// Common shape of every camera model (CRTP, no virtual calls).
//
// A model `M<Scalar>` derives from ModelBase<M<Scalar>, Scalar, N> and adds
//   static constexpr const char* kName;            // "pinhole-radtan", ...
//   static constexpr bool kIterativeUnprojection;  // true: use a look-up table
//   static constexpr std::array<const char*, N> kParamNames;
//   static M make_default();                       // a typical calibration
//   static const char* check_params(const VecN&);  // nullptr when usable
//   bool project(p_cam, &uv, J_point*, J_param*) const;
//   bool unproject_bearing(uv, &bearing_cam) const;
// and gets the parameter storage, `unproject` with its Jacobian and `cast`.
#pragma once

#include <array>

#include <Eigen/Core>

#include "common/camera/model_math.hpp"

namespace omnislam {

template <class Derived, class Scalar_, int N>
class ModelBase {
 public:
  using Scalar = Scalar_;
  static constexpr int kNumParams = N;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using VecN = Eigen::Matrix<Scalar, N, 1>;
  using Mat23 = Eigen::Matrix<Scalar, 2, 3>;
  using Mat2N = Eigen::Matrix<Scalar, 2, N>;
  using Mat32 = Eigen::Matrix<Scalar, 3, 2>;

  ModelBase() : params_(VecN::Zero()) {}
  explicit ModelBase(const VecN& params) : params_(params) {}

  const VecN& params() const { return params_; }
  VecN& params() { return params_; }

  /// Pixel -> unit bearing in the camera frame; false outside the model's
  /// valid image area. J_bearing_uv (3x2), when asked, is exact: derived
  /// from the projection Jacobian at the bearing.
  bool unproject(const Vec2& uv, Vec3* bearing_cam, Mat32* J_bearing_uv = nullptr) const {
    const Derived& self = static_cast<const Derived&>(*this);
    if (!self.unproject_bearing(uv, bearing_cam)) return false;
    if (J_bearing_uv) {
      Vec2 uv_check;
      Mat23 J_uv_p;
      if (!self.project(*bearing_cam, &uv_check, &J_uv_p, nullptr)) return false;
      *J_bearing_uv = camera_math::unprojection_jacobian<Scalar>(*bearing_cam, J_uv_p);
    }
    return true;
  }

  /// The same model over another scalar (e.g. ceres::Jet).
  template <class T>
  auto cast() const {
    using Other = typename Derived::template Rebind<T>;
    return Other(params_.template cast<T>());
  }

 protected:
  VecN params_;
};

}  // namespace omnislam

/// Declares the member types of ModelBase inside a model class.
#define OMNISLAM_CAMERA_MODEL_TYPES(ModelClass, N)        \
  using Base = ::omnislam::ModelBase<ModelClass<Scalar_>, Scalar_, N>; \
  using typename Base::Scalar;                              \
  using typename Base::Vec2;                                \
  using typename Base::Vec3;                                \
  using typename Base::VecN;                                \
  using typename Base::Mat23;                               \
  using typename Base::Mat2N;                               \
  using typename Base::Mat32;                               \
  template <class T>                                        \
  using Rebind = ModelClass<T>;                             \
  using Base::Base;                                         \
  using Base::params_
