// Readers: good input in every format, and every kind of bad input must give
// an error that names the file and the line.
#include <cmath>

#include <gtest/gtest.h>

#include "common/eval/trajectory_io.hpp"
#include "test_helpers.hpp"

namespace omnislam::eval {
namespace {

using test::write_temp;
using test::contains;

TEST(TrajectoryIo, ReadsTumWithCommentsAndExactStamps) {
  const auto path = write_temp("good.tum",
                               "# timestamp tx ty tz qx qy qz qw\n"
                               "\n"
                               "1305031102.160407 1 2 3 0 0 0 1\n"
                               "1305031102.194330 1.5 2 3 0 0 0.7071067811865476 0.7071067811865476\r\n");
  auto t = read_tum(path);
  ASSERT_TRUE(t.ok()) << t.message();
  ASSERT_EQ(t->size(), 2u);
  EXPECT_TRUE(t->has_stamps);
  EXPECT_EQ(t->poses[0].stamp, 1305031102160407000);
  EXPECT_EQ(t->poses[1].stamp, 1305031102194330000);
  EXPECT_TRUE(t->poses[0].T_world_body.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  // qz = qw = 1/√2: 90° about z, so x maps to y.
  const Eigen::Vector3d x_rotated = t->poses[1].T_world_body.linear() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((x_rotated - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
}

TEST(TrajectoryIo, ReadsEurocWithQuaternionWFirstAndNanoseconds) {
  const auto path = write_temp(
      "good.csv",
      "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
      "v_RS_R_x [m s^-1], v_RS_R_y, v_RS_R_z, b_w_RS_S_x, b_w_RS_S_y, b_w_RS_S_z, b_a_RS_S_x, b_a_RS_S_y, b_a_RS_S_z\n"
      "1403636579758555392,4.688319,-1.786938,0.783338,0.7071067811865476,0,0,0.7071067811865476,"
      "-0.027876,0.033207,0.800006,-0.002229,0.020700,0.076126,-0.012492,0.547666,0.069073\n"
      "1403636579763555584,4.688177,-1.786770,0.787350,1,0,0,0,0,0,0,0,0,0,0,0,0\n");
  auto t = read_euroc(path);
  ASSERT_TRUE(t.ok()) << t.message();
  ASSERT_EQ(t->size(), 2u);
  EXPECT_EQ(t->poses[0].stamp, 1403636579758555392);
  EXPECT_EQ(t->poses[1].stamp, 1403636579763555584);
  const Eigen::Vector3d x_rotated = t->poses[0].T_world_body.linear() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((x_rotated - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_TRUE(t->poses[1].T_world_body.linear().isIdentity(1e-12));
  auto format = detect_format(path);
  ASSERT_TRUE(format.ok());
  EXPECT_EQ(*format, TrajectoryFormat::euroc);
}

TEST(TrajectoryIo, ReadsKittiWithAndWithoutTimes) {
  const auto poses = write_temp("good.kitti",
                                "1 0 0 0 0 1 0 0 0 0 1 0\n"
                                "0 -1 0 1 1 0 0 2 0 0 1 3\n");
  auto no_times = read_kitti(poses);
  ASSERT_TRUE(no_times.ok()) << no_times.message();
  EXPECT_FALSE(no_times->has_stamps);
  EXPECT_TRUE(no_times->poses[1].T_world_body.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_NEAR(no_times->poses[1].T_world_body.linear()(1, 0), 1.0, 1e-12);

  const auto times = write_temp("good.times", "0.000000e+00\n1.037359e-01\n");
  auto with_times = read_kitti(poses, times);
  ASSERT_TRUE(with_times.ok()) << with_times.message();
  EXPECT_TRUE(with_times->has_stamps);
  EXPECT_EQ(with_times->poses[1].stamp, 103735900);

  const auto short_times = write_temp("short.times", "0.0\n");
  auto mismatch = read_kitti(poses, short_times);
  ASSERT_FALSE(mismatch.ok());
  EXPECT_TRUE(contains(mismatch.message(), "1 times for 2 poses"));

  auto format = detect_format(poses);
  ASSERT_TRUE(format.ok());
  EXPECT_EQ(*format, TrajectoryFormat::kitti);
}

struct BadInput {
  const char* name;
  const char* text;
  const char* expected;  // substring of the message, after the file name
};

class TumBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(TumBadInput, FailsWithFileAndLine) {
  const auto& bad = GetParam();
  const auto path = write_temp(std::string("bad_") + bad.name + ".tum", bad.text);
  auto t = read_tum(path);
  ASSERT_FALSE(t.ok()) << "no error for " << bad.name;
  EXPECT_TRUE(contains(t.message(), path)) << t.message();
  EXPECT_TRUE(contains(t.message(), bad.expected)) << t.message();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, TumBadInput,
    ::testing::Values(
        BadInput{"empty", "", "no poses"},
        BadInput{"only_comments", "# nothing\n\n", "no poses"},
        BadInput{"columns", "1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n", ":2: expected 8 numbers"},
        BadInput{"trailing_column", "1.0 0 0 0 0 0 0 1 5\n", ":1: expected 8 numbers"},
        BadInput{"nan", "1.0 0 0 0 0 0 0 1\n2.0 0 nan 0 0 0 0 1\n", ":2: column 3: 'nan' is not a finite"},
        BadInput{"inf", "1.0 0 0 inf 0 0 0 1\n", ":1: column 4: 'inf' is not a finite"},
        BadInput{"text", "1.0 0 0 zero 0 0 0 1\n", ":1: column 4: 'zero' is not a number"},
        BadInput{"unsorted", "1.0 0 0 0 0 0 0 1\n3.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 1\n",
                 ":3: time stamp 2.000000 s is before the previous one"},
        BadInput{"duplicate", "# c\n1.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n",
                 ":3: time stamp 1.000000 s is a duplicate of the previous one"},
        BadInput{"quaternion", "1.0 0 0 0 0 0 0 2\n", ":1: quaternion norm is 2"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(TrajectoryIo, KittiBadInput) {
  const auto columns = write_temp("bad_columns.kitti", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n");
  auto a = read_kitti(columns);
  ASSERT_FALSE(a.ok());
  EXPECT_TRUE(contains(a.message(), columns + ":2: expected 12 numbers"));

  const auto not_rotation = write_temp("bad_rotation.kitti", "2 0 0 0 0 1 0 0 0 0 1 0\n");
  auto b = read_kitti(not_rotation);
  ASSERT_FALSE(b.ok());
  EXPECT_TRUE(contains(b.message(), not_rotation + ":1: the 3x3 part is not a rotation"));

  const auto poses = write_temp("two.kitti", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n");
  const auto unsorted = write_temp("unsorted.times", "0.2\n0.1\n");
  auto c = read_kitti(poses, unsorted);
  ASSERT_FALSE(c.ok());
  EXPECT_TRUE(contains(c.message(), unsorted + ":2: time stamp"));

  auto empty = read_kitti(write_temp("empty.kitti", ""));
  ASSERT_FALSE(empty.ok());
  EXPECT_TRUE(contains(empty.message(), "no poses"));
}

TEST(TrajectoryIo, EurocBadInput) {
  const auto path = write_temp("bad_short.csv", "1403636579758555392,1,2,3,1,0,0\n");
  auto t = read_euroc(path);
  ASSERT_FALSE(t.ok());
  EXPECT_TRUE(contains(t.message(), path + ":1: expected at least 8 numbers"));
}

TEST(TrajectoryIo, MissingFileAndFormats) {
  auto missing = read_tum("/nonexistent/traj.txt");
  ASSERT_FALSE(missing.ok());
  EXPECT_TRUE(contains(missing.message(), "/nonexistent/traj.txt: cannot open"));

  auto unknown = parse_format("bag");
  ASSERT_FALSE(unknown.ok());
  EXPECT_TRUE(contains(unknown.message(), "'bag'"));

  // Without omnislam::eval_mcap installed (this test does not link it) MCAP is a clear error.
  auto mcap_format = detect_format("run.mcap");
  ASSERT_TRUE(mcap_format.ok());
  EXPECT_EQ(*mcap_format, TrajectoryFormat::mcap);
  auto mcap = read_trajectory("run.mcap", TrajectoryFormat::mcap);
  ASSERT_FALSE(mcap.ok());
  EXPECT_TRUE(contains(mcap.message(), "cannot read MCAP recordings"));

  const auto tum = write_temp("detect.txt", "# c\n1.0 0 0 0 0 0 0 1\n");
  auto format = detect_format(tum);
  ASSERT_TRUE(format.ok());
  EXPECT_EQ(*format, TrajectoryFormat::tum);
  const auto odd = write_temp("detect_odd.txt", "1 2 3\n");
  EXPECT_FALSE(detect_format(odd).ok());
}

}  // namespace
}  // namespace omnislam::eval
