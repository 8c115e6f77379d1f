// Plots: the generated gnuplot script, a real PNG when gnuplot is installed,
// and a clear error when it is not.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace omnislam::eval
