// Helpers shared by the camera tests.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/camera/camera_model.hpp"
#include "common/camera/default_cameras.hpp"
#include "tests/support/test_data.hpp"

namespace omnislam::test {

using AllModels = ::testing::Types<PinholeRadtan<double>, KannalaBrandt<double>,
                                   Equisolid<double>, ExtendedUnified<double>,
                                   DoubleSphere<double>, Mei<double>>;

/// Image size used with each model's make_default() calibration.
template <class M>
Eigen::Vector2i default_size() {
  return default_image_size<M>();
}

inline double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// Roughly uniform unit vectors (Fibonacci sphere).
inline std::vector<Eigen::Vector3d> sphere_points(int n) {
  std::vector<Eigen::Vector3d> out;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(1.0 - z * z);
    out.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return out;
}

}  // namespace omnislam::test
