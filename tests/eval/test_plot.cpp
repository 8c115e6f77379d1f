// Plots: the generated gnuplot script, a real PNG when gnuplot is installed,
// and a clear error when it is not; the PNG checked by its content (read
// back with OpenCV: the drawn trajectory fills the top view's plot area).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/eval/evaluate.hpp"
#include "common/eval/plot.hpp"
#include "test_helpers.hpp"

namespace omnislam::eval {
namespace {

Evaluation small_evaluation(Metric metric) {
  const Trajectory ref = test::synthetic_trajectory(100);
  Trajectory est = test::synthetic_trajectory(100, 1'000'000'000'000, 11);  // other noise
  EvaluationConfig config;
  config.metric = metric;
  config.align = AlignMode::se3;
  auto e = evaluate(ref, est, config);
  EXPECT_TRUE(e.ok()) << e.message();
  return *e;
}

TEST(Plot, ScriptNamesOutputAndData) {
  const Evaluation e = small_evaluation(Metric::ape);
  const std::string script = gnuplot_script(e, "/tmp/d", "/tmp/out.png", {});
  EXPECT_TRUE(test::contains(script, "set output '/tmp/out.png'"));
  EXPECT_TRUE(test::contains(script, "'/tmp/d/trajectories.dat'"));
  EXPECT_TRUE(test::contains(script, "'/tmp/d/errors.dat'"));
  EXPECT_TRUE(test::contains(script, "APE (m)"));
  // The synthetic path spans 6 m in x, 4 m in y, 5 m in z: the view drops y.
  EXPECT_EQ(top_view_axes(e), (std::pair<int, int>{0, 2}));
}

TEST(Plot, MissingGnuplotIsAClearError) {
  const Evaluation e = small_evaluation(Metric::ape);
  PlotOptions options;
  options.gnuplot = "omnislam-no-such-gnuplot";
  const Status s = write_plot(e, ::testing::TempDir() + "never.png", options);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(test::contains(s.message(), "not found on PATH"));
  EXPECT_TRUE(test::contains(s.message(), "gnuplot-nox"));
}

TEST(Plot, WritesPngWithGnuplot) {
  if (!find_program("gnuplot").ok()) GTEST_SKIP() << "gnuplot not installed";
  for (Metric metric : {Metric::ape, Metric::rpe}) {
    const std::string path = ::testing::TempDir() + "omnislam_eval_plot_" + to_string(metric) + ".png";
    std::remove(path.c_str());
    PlotOptions options;
    options.x_is_distance = metric == Metric::rpe;
    const Status s = write_plot(small_evaluation(metric), path, options);
    ASSERT_TRUE(s.ok()) << s.message();
    std::ifstream in(path, std::ios::binary);
    char magic[8] = {};
    in.read(magic, 8);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG") << path;
    EXPECT_GT(std::filesystem::file_size(path), 5000u);
  }
}

Trajectory planar(const std::string& name, std::size_t n, const std::function<Eigen::Vector3d(double)>& at) {
  Trajectory t{name, true, {}};
  for (std::size_t k = 0; k < n; ++k) {
    StampedPose p;
    p.stamp = 1'000'000'000 + static_cast<TimeNs>(k) * 100'000'000;
    p.T_world_body.translation() = at(static_cast<double>(k) / static_cast<double>(n - 1));
    t.poses.push_back(p);
  }
  return t;
}

/// Evaluation of `ref` against itself moved by a smooth error of up to 0.3 m.
Evaluation with_error(const Trajectory& ref) {
  Trajectory est = ref;
  for (std::size_t k = 0; k < est.poses.size(); ++k) {
    const double s = static_cast<double>(k);
    est.poses[k].T_world_body.translation() += Eigen::Vector3d(0.3 * std::sin(0.05 * s), 0.2 * std::cos(0.03 * s), 0);
  }
  EvaluationConfig config;  // no alignment: the estimate stays where it was drawn
  auto e = evaluate(ref, est, config);
  EXPECT_TRUE(e.ok()) << e.message();
  return *e;
}

struct Box {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  int width() const { return x1 - x0 + 1; }
  int height() const { return y1 - y0 + 1; }
};

/// The plot area of the top view (left half): the rows whose longest run of
/// black pixels is the longest (the frame's top and bottom edges).
Box plot_area(const cv::Mat& bgr) {
  const cv::Mat left = bgr(cv::Rect(0, 0, bgr.cols / 2, bgr.rows));
  std::vector<std::pair<int, int>> run(left.rows, {0, 0});  // (start, length) per row
  int longest = 0;
  for (int y = 0; y < left.rows; ++y) {
    int start = 0, len = 0;
    for (int x = 0; x < left.cols; ++x) {
      const cv::Vec3b p = left.at<cv::Vec3b>(y, x);
      if (p[0] < 40 && p[1] < 40 && p[2] < 40) {
        if (len++ == 0) start = x;
        if (len > run[y].second) run[y] = {start, len};
      } else {
        len = 0;
      }
    }
    longest = std::max(longest, run[y].second);
  }
  Box b;
  b.y0 = left.rows;
  for (int y = 0; y < left.rows; ++y) {
    if (run[y].second < longest * 0.95) continue;
    b.y0 = std::min(b.y0, y);
    b.y1 = std::max(b.y1, y);
    b.x0 = run[y].first;
    b.x1 = run[y].first + run[y].second - 1;
  }
  return b;
}

/// Bounding box of the largest connected set of coloured (palette) pixels in
/// `area`: the estimate's line (the key's sample and the colour box are
/// other components; the colour box is outside the area).
Box drawn_estimate(const cv::Mat& bgr, const Box& area) {
  cv::Mat mask(bgr.size(), CV_8U, cv::Scalar(0));
  for (int y = area.y0 + 1; y < area.y1; ++y)
    for (int x = area.x0 + 1; x < area.x1; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
      if (hi - lo > 80) mask.at<std::uint8_t>(y, x) = 255;
    }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8);
  int best = 0;
  for (int i = 1; i < n; ++i)
    if (best == 0 || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = i;
  Box b;
  if (best == 0) return b;
  b.x0 = stats.at<int>(best, cv::CC_STAT_LEFT);
  b.y0 = stats.at<int>(best, cv::CC_STAT_TOP);
  b.x1 = b.x0 + stats.at<int>(best, cv::CC_STAT_WIDTH) - 1;
  b.y1 = b.y0 + stats.at<int>(best, cv::CC_STAT_HEIGHT) - 1;
  return b;
}

cv::Mat draw(const Evaluation& e, const std::string& name) {
  const std::string path = ::testing::TempDir() + "omnislam_eval_plot_" + name + ".png";
  std::remove(path.c_str());
  const Status s = write_plot(e, path, {});
  EXPECT_TRUE(s.ok()) << s.message();
  return cv::imread(path, cv::IMREAD_COLOR);
}

TEST(Plot, TopViewRangesAreEqualCoverBothTrajectoriesAndTicksAre125) {
  EXPECT_DOUBLE_EQ(nice_step(60, 8), 10);
  EXPECT_DOUBLE_EQ(nice_step(7, 8), 1);
  EXPECT_DOUBLE_EQ(nice_step(0.37, 8), 0.05);
  EXPECT_DOUBLE_EQ(nice_step(130, 8), 20);
  // 60 m along x, +-1 m in y, 0.5 m in z: the x-y plane, one scale.
  const Evaluation e = with_error(planar("line", 300, [](double u) {
    return Eigen::Vector3d(60 * u, std::sin(6 * u), 0.5 * u);
  }));
  const TopView v = top_view(e);
  EXPECT_EQ(v.axis_x, 0);
  EXPECT_EQ(v.axis_y, 1);
  EXPECT_DOUBLE_EQ(v.x_range[1] - v.x_range[0], v.y_range[1] - v.y_range[0]);
  EXPECT_DOUBLE_EQ(v.step_m, 10);
  for (const auto* poses : {&e.pairs.T_world_ref, &e.pairs.T_world_est})
    for (const auto& T : *poses) {
      EXPECT_GE(T.translation().x(), v.x_range[0]);
      EXPECT_LE(T.translation().x(), v.x_range[1]);
      EXPECT_GE(T.translation().y(), v.y_range[0]);
      EXPECT_LE(T.translation().y(), v.y_range[1]);
    }
  const std::string script = gnuplot_script(e, "/d", "/o.png", {});
  EXPECT_TRUE(test::contains(script, "set xtics 10\n"));
  EXPECT_TRUE(test::contains(script, "using 4:5:3 with lines lw 2.5 lc palette"));  // estimate by error
}

TEST(Plot, DrawnTrajectoryFillsBothAxesOfTheTopView) {
  if (!find_program("gnuplot").ok()) GTEST_SKIP() << "gnuplot not installed";
  // A circle of 20 m radius in the x-y plane at z = 1.5 m (a vehicle, z up).
  const Evaluation e = with_error(planar("circle", 400, [](double u) {
    return Eigen::Vector3d(5 + 20 * std::cos(2 * M_PI * u), -3 + 20 * std::sin(2 * M_PI * u), 1.5);
  }));
  const cv::Mat png = draw(e, "circle");
  ASSERT_FALSE(png.empty());
  const Box area = plot_area(png);
  ASSERT_GT(area.width(), 300) << "plot area not found";
  // Equal scales: a square plot area for the square ranges.
  EXPECT_NEAR(static_cast<double>(area.height()) / area.width(), 1.0, 0.05);
  const Box drawn = drawn_estimate(png, area);
  ASSERT_GT(drawn.width(), 0) << "no coloured trajectory in the plot area";
  EXPECT_GT(static_cast<double>(drawn.width()) / area.width(), 0.85);
  EXPECT_GT(static_cast<double>(drawn.height()) / area.height(), 0.85);

  // A long thin path still gets a plot area of full height (no squeezed axis
  // with overprinted tick labels) and fills its long axis.
  const Evaluation line = with_error(planar("line", 300, [](double u) {
    return Eigen::Vector3d(60 * u, std::sin(6 * u), 0.5 * u);
  }));
  const cv::Mat png2 = draw(line, "line");
  ASSERT_FALSE(png2.empty());
  const Box area2 = plot_area(png2);
  EXPECT_GT(area2.height(), png2.rows / 2);
  EXPECT_NEAR(static_cast<double>(area2.height()) / area2.width(), 1.0, 0.05);
  const Box drawn2 = drawn_estimate(png2, area2);
  EXPECT_GT(static_cast<double>(drawn2.width()) / area2.width(), 0.85);
}

}  // namespace
}  // namespace omnislam::eval
