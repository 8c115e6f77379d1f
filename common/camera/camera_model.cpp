#include "common/camera/camera_model.hpp"

#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace omnislam {

std::string_view CameraModel::name() const {
  return visit([](const auto& m) { return std::string_view(std::decay_t<decltype(m)>::kName); });
}

std::vector<double> CameraModel::params_vector() const {
  return visit([](const auto& m) {
    return std::vector<double>(m.params().data(), m.params().data() + m.params().size());
  });
}

int CameraModel::num_params() const {
  return visit([](const auto& m) { return std::decay_t<decltype(m)>::kNumParams; });
}

bool CameraModel::iterative_unprojection() const {
  return visit([](const auto& m) { return std::decay_t<decltype(m)>::kIterativeUnprojection; });
}

bool CameraModel::project(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv,
                          Eigen::Matrix<double, 2, 3>* J_point, Eigen::MatrixXd* J_param) const {
  return visit([&](const auto& m) {
    using M = std::decay_t<decltype(m)>;
    if (!J_param) return m.project(p_cam, uv, J_point, nullptr);
    typename M::Mat2N J;
    const bool ok = m.project(p_cam, uv, J_point, &J);
    *J_param = J;
    return ok;
  });
}

bool CameraModel::unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing_cam,
                            Eigen::Matrix<double, 3, 2>* J_bearing_uv) const {
  return visit([&](const auto& m) { return m.unproject(uv, bearing_cam, J_bearing_uv); });
}

namespace {

/// One dispatch, then `call(model, in[i], &out[i])` in a loop; failed
/// elements get a zero output, never a NaN.
template <class In, class Out, class Call>
void batch(const CameraModel& model, const std::vector<In>& in, std::vector<Out>* out,
           std::vector<std::uint8_t>* valid, Call call) {
  out->resize(in.size());
  valid->resize(in.size());
  model.visit([&](const auto& m) {
    for (size_t i = 0; i < in.size(); ++i) {
      (*valid)[i] = call(m, in[i], &(*out)[i]);
      if (!(*valid)[i]) (*out)[i].setZero();
    }
  });
}

}  // namespace

void CameraModel::project(const std::vector<Eigen::Vector3d>& p_cam,
                          std::vector<Eigen::Vector2d>* uv,
                          std::vector<std::uint8_t>* valid) const {
  batch(*this, p_cam, uv, valid, [](const auto& m, const auto& p, auto* q) { return m.project(p, q); });
}

void CameraModel::unproject(const std::vector<Eigen::Vector2d>& uv,
                            std::vector<Eigen::Vector3d>* bearing_cam,
                            std::vector<std::uint8_t>* valid) const {
  batch(*this, uv, bearing_cam, valid,
        [](const auto& m, const auto& q, auto* b) { return m.unproject_bearing(q, b); });
}

namespace {

template <class Model>
Result<CameraModel> build_model(const std::vector<double>& params) {
  typename Model::VecN p = Model::VecN::Zero();
  const size_t n = params.size();
  const bool optional_k3 = std::string_view(Model::kName) == "pinhole-radtan" &&
                           n + 1 == static_cast<size_t>(Model::kNumParams);
  if (n != static_cast<size_t>(Model::kNumParams) && !optional_k3) {
    return fail(fmt::format("model '{}' expects {} parameters [{}], got {}", Model::kName,
                            Model::kNumParams, fmt::join(Model::kParamNames, ", "), n));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(params[i])) {
      return fail(fmt::format("model '{}': parameter {} ({}) is not finite ({})", Model::kName,
                              i, Model::kParamNames[i], params[i]));
    }
    p[static_cast<Eigen::Index>(i)] = params[i];
  }
  if (const char* why = Model::check_params(p)) {
    return fail(fmt::format("model '{}': {}", Model::kName, why));
  }
  return CameraModel(Model(p));
}

template <size_t I = 0>
Result<CameraModel> build_by_name(std::string_view name, const std::vector<double>& params) {
  if constexpr (I == std::variant_size_v<CameraModelVariant>) {
    return fail(fmt::format("unknown camera model '{}' (known: {})", name,
                            fmt::join(camera_model_names(), ", ")));
  } else {
    using Model = std::variant_alternative_t<I, CameraModelVariant>;
    if (name == Model::kName) return build_model<Model>(params);
    return build_by_name<I + 1>(name, params);
  }
}

template <size_t... I>
std::vector<std::string> names(std::index_sequence<I...>) {
  return {std::string(std::variant_alternative_t<I, CameraModelVariant>::kName)...};
}

}  // namespace

std::vector<std::string> camera_model_names() {
  return names(std::make_index_sequence<std::variant_size_v<CameraModelVariant>>());
}

Result<CameraModel> make_camera_model(std::string_view name, const std::vector<double>& params) {
  return build_by_name(name, params);
}

}  // namespace omnislam
