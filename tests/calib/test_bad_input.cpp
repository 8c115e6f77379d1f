// Bad inputs give a clear error naming the input: no board found, images of
// different sizes, too few views, bad options.
#include <filesystem>
#include <fstream>
#include <iostream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "common/calib/calibrate.hpp"
#include "common/calib/image_folder.hpp"
#include "tests/calib/render_board.hpp"

namespace omnislam {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("omnislam_calib_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

calib::BoardSpec kBoard{8, 5, 0.04};

cv::Mat board_image(double theta) {
  auto model = make_camera_model("double-sphere", {155.9, 154.4, 320.3, 318.2, -0.1886, 0.6051});
  Camera cam(*model, 640, 640);
  return test::render_board(cam, kBoard, test::board_pose(kBoard, theta, 0.3, 0.25, 0.2, -0.1, 0));
}

TEST(CalibBadInput, NoBoardFoundNamesTheFolderAndEachImage) {
  const fs::path d = fresh_dir("noboard");
  for (int i = 0; i < 3; ++i)
    cv::imwrite((d / ("grey" + std::to_string(i) + ".png")).string(),
                cv::Mat(480, 640, CV_8U, cv::Scalar(100 + 20 * i)));
  auto r = calib::detect_folder(d.string(), kBoard, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find(d.string()), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("no board (8x5 inner corners, 0.04 m squares) found in any of the 3 images"),
            std::string::npos) << r.message();
  EXPECT_NE(r.message().find("grey1.png: no full 8x5 board found"), std::string::npos) << r.message();
}

TEST(CalibBadInput, ImagesOfDifferentSizes) {
  const fs::path d = fresh_dir("sizes");
  const cv::Mat a = board_image(0.2);
  ASSERT_FALSE(a.empty());
  cv::imwrite((d / "a.png").string(), a);
  cv::Mat b;
  cv::resize(a, b, cv::Size(320, 320));
  cv::imwrite((d / "b.png").string(), b);
  auto r = calib::detect_folder(d.string(), kBoard, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("b.png: image is 320x320, but a.png is 640x640"), std::string::npos)
      << r.message();
}

TEST(CalibBadInput, MissingFolderAndUnreadableImage) {
  auto r = calib::detect_folder("/nonexistent/calib", kBoard, {});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.message(), "/nonexistent/calib: not a folder");
  const fs::path d = fresh_dir("garbage");
  { std::ofstream((d / "x.png").string()) << "not a png"; }
  auto g = calib::detect_folder(d.string(), kBoard, {});
  ASSERT_FALSE(g);
  EXPECT_NE(g.message().find("x.png"), std::string::npos) << g.message();
}

TEST(CalibBadInput, TooFewViews) {
  const fs::path d = fresh_dir("few");
  cv::imwrite((d / "a.png").string(), board_image(0.2));
  cv::imwrite((d / "b.png").string(), board_image(0.6));
  auto views = calib::detect_folder(d.string(), kBoard, {});
  ASSERT_TRUE(views) << views.message();
  ASSERT_EQ(views->input.views.size(), 2u);
  calib::FitOptions opt;
  auto r = calib::calibrate(views->input, opt);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.message(), "too few views: the board was found in 2 images; at least 5 needed");
}

TEST(CalibBadInput, PartialAndBlurredBoardsAreRejectedWithAReason) {
  const cv::Mat img = board_image(0.2);
  ASSERT_TRUE(calib::detect_board(img, kBoard).found);
  // Cut at a corner column: the full board is no longer visible.
  cv::Mat cut = img.clone();
  const auto d = calib::detect_board(img, kBoard);
  const int x = static_cast<int>(d.corners_px[3].x());
  cut.colRange(x, cut.cols).setTo(cv::Scalar(110));
  const auto dc = calib::detect_board(cut, kBoard);
  EXPECT_FALSE(dc.found);
  EXPECT_EQ(dc.reason, "no full 8x5 board found");
  // Strong blur: found, but its edges are wide.
  cv::Mat blurred;
  cv::GaussianBlur(img, blurred, cv::Size(0, 0), 4.0);
  calib::DetectOptions o;
  const auto db = calib::detect_board(blurred, kBoard, o);
  std::cout << "[calib] sigma-4 blurred board: " << (db.reason.empty() ? "accepted" : db.reason) << "\n";
  if (db.reason.empty()) {
    ADD_FAILURE() << "a board blurred by sigma 4 px was accepted (edges " << db.edge_width_px << " px)";
  } else {
    EXPECT_TRUE(db.reason.rfind("blurred: edges", 0) == 0 || db.reason == "no full 8x5 board found")
        << db.reason;
  }
  // A board within the margin of the border is partial.
  o.border_margin_px = 1000;
  const auto dm = calib::detect_board(img, kBoard, o);
  EXPECT_FALSE(dm.found);
  EXPECT_EQ(dm.reason.rfind("partial board: a corner at", 0), 0u) << dm.reason;
}

TEST(CalibBadInput, BadOptionsNameTheField) {
  calib::FitOptions o;
  o.model = "fisheye9";
  EXPECT_EQ(o.validate().message().rfind("model: unknown camera model 'fisheye9'", 0), 0u);
  o = {};
  o.huber_px = 0;
  EXPECT_EQ(o.validate().message(), "huber_px must be > 0, got 0");
  calib::BoardSpec b{6, 6, 0.03};
  EXPECT_NE(b.validate().message().find("is square"), std::string::npos);
  b = {8, 5, -1};
  EXPECT_NE(b.validate().message().find("square size"), std::string::npos);
}

}  // namespace
}  // namespace omnislam
