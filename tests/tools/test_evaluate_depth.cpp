// omnislam-evaluate-depth against a hand-made case with known answers: a
// ground-truth range map written with OpenCV, a recording with features at
// known pixels and depths whose errors are set by construction.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/core/subprocess.hpp"
#include "common/dataset/contract_mcap.hpp"

using namespace omnislam;
namespace fs = std::filesystem;

TEST(EvaluateDepth, ScoresKnownErrorsSkipsEdgesAndCountsReasons) {
  const fs::path dir = fs::temp_directory_path() / ("omnislam_eval_depth_" + std::to_string(getpid()));
  fs::remove_all(dir);
  const std::int64_t t = 1'700'000'000'000'000'000;
  // Truth: 10 m everywhere, except a 20 m block (a depth edge at x = 50).
  cv::Mat mm(100, 100, CV_16UC1, cv::Scalar(10000));
  mm(cv::Rect(50, 0, 50, 100)).setTo(20000);
  fs::create_directories(dir / "seq/mav0/cam0/depth");
  ASSERT_TRUE(cv::imwrite((dir / "seq/mav0/cam0/depth" / (std::to_string(t) + ".png")).string(), mm));

  msg::FeatureSet f;
  f.trace().exposure_ns(t);
  f.camera_index(0);
  msg::DepthSet d;
  d.trace().exposure_ns(t);
  d.camera_index(0);
  struct Item {
    float u, v, range, sigma;
    msg::DepthStatus status;
  };
  const Item items[] = {
      {10.0f, 10.0f, 10.05f, 0.1f, msg::DEPTH_OK},   // +0.5 %, within 2 sigma
      {20.5f, 30.5f, 9.92f, 0.01f, msg::DEPTH_OK},   // -0.8 %, outside 2 sigma
      {70.0f, 40.0f, 22.0f, 0.5f, msg::DEPTH_OK},    // +10 % (on the 20 m block)
      {49.5f, 50.0f, 15.0f, 1.0f, msg::DEPTH_OK},    // straddles the edge: not scored
      {30.0f, 80.0f, 0.0f, 0.0f, msg::DEPTH_NO_RETURN},
  };
  std::uint64_t id = 1;
  for (const auto& it : items) {
    msg::Feature ft;
    ft.id(id);
    ft.u(it.u);
    ft.v(it.v);
    f.features().push_back(ft);
    msg::FeatureDepth fd;
    fd.feature_id(id++);
    fd.range_m(it.range);
    fd.sigma_m(it.sigma);
    fd.status(it.status);
    d.depths().push_back(fd);
  }
  {
    auto w = dataset::ContractMcapWriter::open((dir / "run.mcap").string());
    ASSERT_TRUE(w.ok()) << w.message();
    ASSERT_TRUE((*w)->write("omnislam/cam/0/features", f, t).ok());
    ASSERT_TRUE((*w)->write("omnislam/cam/0/depth", d, t + 1).ok());
    ASSERT_TRUE((*w)->close().ok());
  }
  Child tool({OMNISLAM_EVALUATE_DEPTH, "--recording", (dir / "run.mcap").string(), "--dataset",
              (dir / "seq").string(), "--json", (dir / "out.json").string()},
             {}, (dir / "out.txt").string());
  ASSERT_EQ(tool.wait(std::chrono::seconds(30)), 0) << tool.output();
  std::ifstream in(dir / "out.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["features"], 5);
  EXPECT_EQ(j["scored"], 3);
  EXPECT_NEAR(j["with_depth_fraction"].get<double>(), 4.0 / 5.0, 1e-9);
  EXPECT_NEAR(j["median_rel_error"].get<double>(), 0.008, 2e-4);  // of 0.5 %, 0.8 %, 10 %
  EXPECT_NEAR(j["within_1pct"].get<double>(), 2.0 / 3.0, 1e-3);
  EXPECT_EQ(j["status"]["NO_RETURN"], 1);
  EXPECT_NE(tool.output().find("not scored (edge / no truth): 1"), std::string::npos) << tool.output();
  EXPECT_NE(tool.output().find("|error| <= 2 sigma: 33.3 %"), std::string::npos) << tool.output();
  fs::remove_all(dir);
}
