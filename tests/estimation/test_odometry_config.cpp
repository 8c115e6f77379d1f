// odometry_config: the optimiser: section of a YAML file -> OdometryOptions.
#include "fusion/estimation/odometry_config.hpp"

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

namespace omnislam::estimation {
namespace {

TEST(OdometryConfig, MissingSectionGivesDefaults) {
  auto r = odometry_options_from_yaml_text("tracker: {klt_window_px: 21}\n", "t.yaml");
  ASSERT_TRUE(r) << r.message();
  const OdometryOptions d;
  EXPECT_EQ(r->min_init_points, d.min_init_points);
  EXPECT_EQ(r->local_ba_keyframes, d.local_ba_keyframes);
  EXPECT_EQ(r->pose.centre_model, d.pose.centre_model);
  auto empty = odometry_options_from_yaml_text("", "t.yaml");
  ASSERT_TRUE(empty) << empty.message();
  auto null_section = odometry_options_from_yaml_text("optimiser:\n", "t.yaml");
  ASSERT_TRUE(null_section) << null_section.message();
}

TEST(OdometryConfig, ReadsEverySection) {
  const char* text = R"(
optimiser:
  min_init_points: 40
  keyframe_min_parallax_rad: 0.1
  fuse_lidar_ranges: false
  local_ba_keyframes: 7
  pose_optimizer:
    centre_model: single_centre
    loss: cauchy
    bearing_sigma_rad: 0.002
    max_iterations: 11
  ransac_pose:
    seed: 12345678901
    confidence: 0.99
  triangulation:
    min_parallax_rad: 0.03
  local_ba:
    loss: none
    max_iterations: 9
)";
  auto r = odometry_options_from_yaml_text(text, "t.yaml");
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->min_init_points, 40);
  EXPECT_DOUBLE_EQ(r->keyframe_min_parallax_rad, 0.1);
  EXPECT_FALSE(r->fuse_lidar_ranges);
  EXPECT_EQ(r->local_ba_keyframes, 7);
  EXPECT_EQ(r->pose.centre_model, CentreModel::single_centre);
  EXPECT_EQ(r->pose.loss, LossType::cauchy);
  EXPECT_DOUBLE_EQ(r->pose.bearing_sigma_rad, 0.002);
  EXPECT_EQ(r->pose.max_iterations, 11);
  EXPECT_EQ(r->ransac.seed, 12345678901ull);
  EXPECT_DOUBLE_EQ(r->ransac.confidence, 0.99);
  EXPECT_DOUBLE_EQ(r->triangulation.min_parallax_rad, 0.03);
  EXPECT_EQ(r->local_ba.loss, LossType::none);
  EXPECT_EQ(r->local_ba.max_iterations, 9);
  // Untouched keys keep their defaults.
  const OdometryOptions d;
  EXPECT_EQ(r->min_tracking_inliers, d.min_tracking_inliers);
  EXPECT_DOUBLE_EQ(r->ransac.inlier_threshold_rad, d.ransac.inlier_threshold_rad);

  // The same through a parsed node.
  auto n = odometry_options_from_yaml(YAML::Load(text));
  ASSERT_TRUE(n) << n.message();
  EXPECT_EQ(n->local_ba_keyframes, 7);
}

TEST(OdometryConfig, ErrorsNameTheKey) {
  auto expect_error = [](const std::string& text, const std::string& needle) {
    auto r = odometry_options_from_yaml_text(text, "t.yaml");
    ASSERT_FALSE(r) << text;
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
  };
  expect_error("optimiser: {min_init_point: 3}\n", "t.yaml: optimiser.min_init_point: unknown key");
  expect_error("optimiser: {pose_optimizer: {bearing_sigma: 1}}\n",
               "optimiser.pose_optimizer.bearing_sigma: unknown key");
  expect_error("optimiser: {local_ba: {loss: squared}}\n", "optimiser.local_ba.loss");
  expect_error("optimiser: {pose_optimizer: {centre_model: two}}\n", "optimiser.pose_optimizer.centre_model");
  expect_error("optimiser: {min_init_points: many}\n", "optimiser.min_init_points: expected a value");
  expect_error("optimiser: {min_init_points: [1, 2]}\n", "optimiser.min_init_points: expected a single value");
  expect_error("optimiser: {triangulation: 3}\n", "optimiser.triangulation: expected a map");
  expect_error("optimiser: 3\n", "optimiser: expected a map");
  // Values that parse but do not validate: validate()'s message names the key.
  expect_error("optimiser: {min_init_points: 2}\n", "t.yaml: odometry.min_init_points");
  expect_error("optimiser: {ransac_pose: {confidence: 1.5}}\n", "ransac_pose.confidence");
  expect_error("optimiser: {local_ba: {max_iterations: 0}}\n", "local_ba.max_iterations");
  expect_error("optimiser: [\n", "t.yaml: not valid YAML");
  EXPECT_FALSE(odometry_options_from_yaml_file("/nonexistent/optimiser.yaml"));
}

TEST(OdometryConfig, ReadsAFile) {
  const std::string path = ::testing::TempDir() + "/optimiser_config_test.yaml";
  {
    std::ofstream out(path);
    out << "optimiser:\n  cull_unseen_frames: 77\n  local_ba: {loss_scale_rad: 0.004}\n";
  }
  auto r = odometry_options_from_yaml_file(path);
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->cull_unseen_frames, 77);
  EXPECT_DOUBLE_EQ(r->local_ba.loss_scale_rad, 0.004);
}

// Every key has a row in docs/estimation.md, in the table of its section.
TEST(OdometryConfig, DocsListEveryKey) {
  std::ifstream in(std::string(OMNISLAM_DOCS_DIR) + "/estimation.md");
  ASSERT_TRUE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const auto keys = odometry_options_keys();
  ASSERT_GT(keys.size(), 40u);
  for (const std::string& k : keys) {
    const auto dot = k.find('.');
    const std::string leaf = dot == std::string::npos ? k : k.substr(dot + 1);
    EXPECT_NE(doc.find("| `" + leaf + "` |"), std::string::npos) << "docs/estimation.md lacks a row for " << k;
  }
}

}  // namespace
}  // namespace omnislam::estimation
