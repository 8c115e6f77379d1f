// Typical cameras for tests, benchmarks and examples: each model's
// make_default() calibration with an image size that fits it.
#pragma once

#include <string_view>

#include "common/camera/camera.hpp"

namespace omnislam {

template <class Model>
Eigen::Vector2i default_image_size() {
  const std::string_view n = Model::kName;
  if (n == "pinhole-radtan") return {752, 480};   // EuRoC-like
  if (n == "kannala-brandt") return {1024, 1024};  // T265-like
  return {640, 640};                               // Ricoh Theta S lens
}

template <class Model>
Camera make_default_camera() {
  const Eigen::Vector2i s = default_image_size<Model>();
  return Camera(Model::make_default(), s[0], s[1]);
}

}  // namespace omnislam
