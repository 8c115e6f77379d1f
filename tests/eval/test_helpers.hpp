// Small helpers shared by the eval tests: temporary files and synthetic
// trajectories.
#pragma once

#include <cmath>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "common/eval/trajectory.hpp"

namespace omnislam::eval::test {

/// `text` contains `part` (message shows both otherwise).
inline ::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

/// Writes `text` to a fresh file in the test temp folder; returns its path.
inline std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "omnislam_eval_" + name;
  std::ofstream(path) << text;
  return path;
}

/// A wavy 3D path with turning orientation, one pose every 0.1 s from t0.
inline Trajectory synthetic_trajectory(std::size_t n, TimeNs t0 = 1'000'000'000'000, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  Trajectory trajectory{"synthetic", true, {}};
  for (std::size_t k = 0; k < n; ++k) {
    const double s = 0.1 * static_cast<double>(k);
    StampedPose pose;
    pose.stamp = t0 + static_cast<TimeNs>(k) * 100'000'000;
    pose.T_world_body.translation() =
        Eigen::Vector3d(3.0 * std::cos(s), 2.0 * std::sin(1.3 * s), 0.5 * s) +
        Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    pose.T_world_body.linear() =
        (Eigen::AngleAxisd(0.4 * s, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.1 * std::sin(s), Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    trajectory.poses.push_back(pose);
  }
  return trajectory;
}

}  // namespace omnislam::eval::test
