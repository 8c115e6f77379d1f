// The whole evaluation on the shared KITTI 00 and TUM RGB-D trajectories,
// against (1) an independent, deliberately plain re-implementation written
// here from evo's definitions — its own file parsing, brute-force nearest
// stamp search, Eigen::umeyama, 4x4 matrix algebra, sort-based statistics —
// and (2) the figures evo itself published for the same files.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "common/eval/evaluate.hpp"
#include "common/eval/trajectory_io.hpp"
#include "tests/support/test_data.hpp"

namespace omnislam::eval {
namespace {

const std::string kDir = ::omnislam::test::test_data("trajectories/");

// ---------------------------------------------------------------- reference
struct RefTrajectory {
  std::vector<long long> stamps;  // microseconds (empty: no time)
  std::vector<Eigen::Matrix4d> poses;
};

RefTrajectory ref_read(const std::string& path, bool kitti, const std::string& times = "") {
  RefTrajectory t;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::vector<double> v;
    double x;
    while (s >> x) v.push_back(x);
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    if (kitti) {
      for (int k = 0; k < 12; ++k) T(k / 4, k % 4) = v.at(static_cast<std::size_t>(k));
    } else {
      t.stamps.push_back(std::llround(v.at(0) * 1e6));  // the files have <= 6 decimals
      T.block<3, 1>(0, 3) << v[1], v[2], v[3];
      T.block<3, 3>(0, 0) = Eigen::Quaterniond(v[7], v[4], v[5], v[6]).normalized().toRotationMatrix();
    }
    t.poses.push_back(T);
  }
  if (!times.empty()) {
    std::ifstream tin(times);
    double s;
    while (tin >> s) t.stamps.push_back(std::llround(s * 1e6));
  }
  return t;
}

Eigen::Matrix4d se3_inv(const Eigen::Matrix4d& T) {  // [Rᵀ, −Rᵀt], as evo's se3_inverse
  Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  I.block<3, 3>(0, 0) = T.block<3, 3>(0, 0).transpose();
  I.block<3, 1>(0, 3) = -T.block<3, 3>(0, 0).transpose() * T.block<3, 1>(0, 3);
  return I;
}

double angle_deg(const Eigen::Matrix3d& R) {  // sin from the skew part, cos from the trace
  const Eigen::Vector3d axis(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * axis.norm(), 0.5 * (R.trace() - 1.0)) * 180.0 / M_PI;
}

struct RefResult {
  std::size_t matched = 0;
  double scale = 1.0;
  std::vector<double> errors;
};

RefResult ref_evaluate(const RefTrajectory& ref, const RefTrajectory& est, const EvaluationConfig& c) {
  RefResult r;
  std::vector<Eigen::Matrix4d> Q, P;  // matched reference, estimate
  if (ref.stamps.empty() || est.stamps.empty()) {
    Q = ref.poses;
    P = est.poses;
  } else {  // evo's associate_trajectories: first argmin over the longer one,
            // in whole microseconds so that exact ties go to the earlier stamp
    const bool est_longer = est.stamps.size() > ref.stamps.size();
    const RefTrajectory& shorter = est_longer ? ref : est;
    const RefTrajectory& longer = est_longer ? est : ref;
    const long long offset = std::llround((est_longer ? 1 : -1) * c.association.t_offset_s * 1e6);
    const long long max_diff = std::llround(c.association.t_max_diff_s * 1e6);
    for (std::size_t i = 0; i < shorter.stamps.size(); ++i) {
      auto diff = [&](std::size_t j) { return std::llabs(longer.stamps[j] + offset - shorter.stamps[i]); };
      std::size_t best = 0;
      for (std::size_t j = 1; j < longer.stamps.size(); ++j)
        if (diff(j) < diff(best)) best = j;
      if (diff(best) > max_diff) continue;
      Q.push_back(est_longer ? shorter.poses[i] : longer.poses[best]);
      P.push_back(est_longer ? longer.poses[best] : shorter.poses[i]);
    }
  }
  r.matched = Q.size();
  if (c.align != AlignMode::none) {
    const long n = c.n_to_align > 0 ? c.n_to_align : static_cast<long>(Q.size());
    Eigen::Matrix3Xd src(3, n), dst(3, n);
    for (long k = 0; k < n; ++k) {
      src.col(k) = P[static_cast<std::size_t>(k)].block<3, 1>(0, 3);
      dst.col(k) = Q[static_cast<std::size_t>(k)].block<3, 1>(0, 3);
    }
    const Eigen::Matrix4d S = Eigen::umeyama(src, dst, c.align == AlignMode::sim3);
    r.scale = std::cbrt(S.block<3, 3>(0, 0).determinant());
    const Eigen::Matrix3d R = S.block<3, 3>(0, 0) / r.scale;
    for (auto& T : P) {
      T.block<3, 1>(0, 3) = S.block<3, 3>(0, 0) * T.block<3, 1>(0, 3) + S.block<3, 1>(0, 3);
      T.block<3, 3>(0, 0) = R * T.block<3, 3>(0, 0);
    }
  }
  const bool trans = c.relation == PoseRelation::translation;
  if (c.metric == Metric::ape) {
    for (std::size_t k = 0; k < Q.size(); ++k) {
      r.errors.push_back(trans ? (Q[k].block<3, 1>(0, 3) - P[k].block<3, 1>(0, 3)).norm()
                               : angle_deg(Q[k].block<3, 3>(0, 0).transpose() * P[k].block<3, 3>(0, 0)));
    }
    return r;
  }
  // RPE pairs, evo's filters on the chosen side.
  const auto& side = c.rpe.pairs_from_reference ? Q : P;
  auto pos = [&](std::size_t k) -> Eigen::Vector3d { return side[k].block<3, 1>(0, 3); };
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  const std::size_t n = side.size();
  if (c.rpe.delta_unit == DeltaUnit::frames) {
    const auto d = static_cast<std::size_t>(c.rpe.delta);
    for (std::size_t i = 0; i + d < n; i += c.rpe.all_pairs ? 1 : d) pairs.emplace_back(i, i + d);
  } else if (c.rpe.all_pairs) {
    std::vector<double> acc{0.0};
    for (std::size_t k = 1; k < n; ++k) acc.push_back(acc.back() + (pos(k) - pos(k - 1)).norm());
    for (std::size_t i = 0; i + 1 < n; ++i) {
      std::size_t best = i + 1;
      for (std::size_t j = i + 1; j < n; ++j)
        if (std::abs(acc[j] - acc[i] - c.rpe.delta) < std::abs(acc[best] - acc[i] - c.rpe.delta)) best = j;
      if (std::abs(acc[best] - acc[i] - c.rpe.delta) <= c.rpe.delta * c.rpe.rel_delta_tol) pairs.emplace_back(i, best);
    }
  } else {
    std::vector<std::size_t> ids;
    double path = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      path += (pos(k) - pos(k == 0 ? 0 : k - 1)).norm();
      if (path >= c.rpe.delta) {
        ids.push_back(k);
        path = 0.0;
      }
    }
    for (std::size_t m = 0; m + 1 < ids.size(); ++m) pairs.emplace_back(ids[m], ids[m + 1]);
  }
  for (const auto& [i, j] : pairs) {
    const Eigen::Matrix4d E = se3_inv(se3_inv(Q[i]) * Q[j]) * (se3_inv(P[i]) * P[j]);
    r.errors.push_back(trans ? E.block<3, 1>(0, 3).norm() : angle_deg(E.block<3, 3>(0, 0)));
  }
  return r;
}

struct RefStats {
  double rmse, mean, median, std, min, max, sse;
};

RefStats ref_stats(std::vector<double> e) {
  std::sort(e.begin(), e.end());
  const double n = static_cast<double>(e.size());
  RefStats s{};
  double sum = 0.0;
  for (double x : e) {
    sum += x;
    s.sse += x * x;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(s.sse / n);
  double var = 0.0;
  for (double x : e) var += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(var / n);
  s.min = e.front();
  s.max = e.back();
  const std::size_t m = e.size() / 2;
  s.median = e.size() % 2 ? e[m] : 0.5 * (e[m - 1] + e[m]);
  return s;
}

// -------------------------------------------------------------------- cases
struct Case {
  const char* name;
  const char* ref;
  const char* est;
  bool kitti;
  bool with_times;
  EvaluationConfig config;
};

EvaluationConfig make(Metric metric, PoseRelation relation, AlignMode align, double delta = 1,
                      DeltaUnit unit = DeltaUnit::frames, bool all_pairs = false, bool from_reference = false) {
  EvaluationConfig c;
  c.metric = metric;
  c.relation = relation;
  c.align = align;
  c.rpe.delta = delta;
  c.rpe.delta_unit = unit;
  c.rpe.all_pairs = all_pairs;
  c.rpe.pairs_from_reference = from_reference;
  return c;
}

constexpr auto kTrans = PoseRelation::translation;
constexpr auto kRot = PoseRelation::rotation_deg;
constexpr auto kApe = Metric::ape;
constexpr auto kRpe = Metric::rpe;

std::vector<Case> cases() {
  const char* gt = "KITTI_00_gt.txt";
  const char* orb = "KITTI_00_ORB.txt";
  const char* sptam = "KITTI_00_SPTAM.txt";
  const char* fr1_gt = "freiburg1_xyz-groundtruth.txt";
  const char* fr1 = "freiburg1_xyz-rgbdslam.txt";
  const char* fr2_gt = "fr2_desk_groundtruth.txt";
  const char* fr2 = "fr2_desk_ORB.txt";
  std::vector<Case> v = {
      {"kitti_orb_ape_se3", gt, orb, true, false, make(kApe, kTrans, AlignMode::se3)},
      {"kitti_orb_ape_rot_se3", gt, orb, true, false, make(kApe, kRot, AlignMode::se3)},
      {"kitti_orb_ape_sim3", gt, orb, true, false, make(kApe, kTrans, AlignMode::sim3)},
      {"kitti_orb_ape_none", gt, orb, true, false, make(kApe, kTrans, AlignMode::none)},
      {"kitti_orb_rpe_10m", gt, orb, true, false, make(kRpe, kTrans, AlignMode::none, 10, DeltaUnit::meters)},
      {"kitti_orb_rpe_rot_10m", gt, orb, true, false, make(kRpe, kRot, AlignMode::none, 10, DeltaUnit::meters)},
      {"kitti_orb_rpe_10m_all_ref", gt, orb, true, false,
       make(kRpe, kTrans, AlignMode::sim3, 10, DeltaUnit::meters, true, true)},
      {"kitti_orb_rpe_100f_all", gt, orb, true, false, make(kRpe, kTrans, AlignMode::se3, 100, DeltaUnit::frames, true)},
      {"kitti_sptam_ape_se3", gt, sptam, true, false, make(kApe, kTrans, AlignMode::se3)},
      {"kitti_sptam_ape_sim3", gt, sptam, true, false, make(kApe, kTrans, AlignMode::sim3)},
      {"kitti_sptam_rpe_10m", gt, sptam, true, false, make(kRpe, kTrans, AlignMode::none, 10, DeltaUnit::meters)},
      {"kitti_orb_times_ape_se3", gt, orb, true, true, make(kApe, kTrans, AlignMode::se3)},
      {"fr1_ape_se3", fr1_gt, fr1, false, false, make(kApe, kTrans, AlignMode::se3)},
      {"fr1_ape_rot_se3", fr1_gt, fr1, false, false, make(kApe, kRot, AlignMode::se3)},
      {"fr1_ape_sim3", fr1_gt, fr1, false, false, make(kApe, kTrans, AlignMode::sim3)},
      {"fr1_rpe_1f", fr1_gt, fr1, false, false, make(kRpe, kTrans, AlignMode::none)},
      {"fr1_rpe_rot_1f", fr1_gt, fr1, false, false, make(kRpe, kRot, AlignMode::none)},
      {"fr1_rpe_0p1m_all", fr1_gt, fr1, false, false, make(kRpe, kTrans, AlignMode::se3, 0.1, DeltaUnit::meters, true)},
      {"fr2_ape_se3", fr2_gt, fr2, false, false, make(kApe, kTrans, AlignMode::se3)},
      {"fr2_rpe_rot_10f", fr2_gt, fr2, false, false, make(kRpe, kRot, AlignMode::none, 10)},
  };
  Case offset{"fr1_ape_se3_offset", fr1_gt, fr1, false, false, make(kApe, kTrans, AlignMode::se3)};
  offset.config.association.t_offset_s = 0.013;
  offset.config.association.t_max_diff_s = 0.005;
  v.push_back(offset);
  Case first{"fr2_ape_sim3_first500", fr2_gt, fr2, false, false, make(kApe, kTrans, AlignMode::sim3)};
  first.config.n_to_align = 500;
  v.push_back(first);
  return v;
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class AgainstReference : public ::testing::TestWithParam<Case> {};

TEST_P(AgainstReference, SameMatchesScaleAndStatistics) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Case& c = GetParam();
  const std::string times = c.with_times ? kDir + "KITTI_00_gt_times.txt" : "";
  ReadOptions read;
  read.allow_duplicate_stamps = true;  // fr2_desk ground truth repeats one stamp
  const auto format = c.kitti ? TrajectoryFormat::kitti : TrajectoryFormat::tum;
  std::optional<std::string> kitti_times;
  if (c.with_times) kitti_times = times;
  auto ref = read_trajectory(kDir + c.ref, format, kitti_times, read);
  auto est = read_trajectory(kDir + c.est, format, kitti_times, read);
  ASSERT_TRUE(ref.ok()) << ref.message();
  ASSERT_TRUE(est.ok()) << est.message();
  auto ours = evaluate(*ref, *est, c.config);
  ASSERT_TRUE(ours.ok()) << ours.message();

  const RefResult expected =
      ref_evaluate(ref_read(kDir + c.ref, c.kitti, times), ref_read(kDir + c.est, c.kitti, times), c.config);
  ASSERT_FALSE(expected.errors.empty());
  EXPECT_EQ(ours->association.size(), expected.matched);
  EXPECT_EQ(ours->association.by_time, !c.kitti || c.with_times);
  EXPECT_NEAR(ours->alignment.scale, expected.scale, 1e-9 * expected.scale);
  ASSERT_EQ(ours->errors.size(), expected.errors.size());
  const RefStats s = ref_stats(expected.errors);
  // Rotation angles: KITTI writes rotations with 7 significant digits, so
  // they are orthonormal only to ~1e-7 and two exact formulas for the angle
  // (our quaternion one, the skew/trace one here) part by up to ~6e-7 deg.
  const double tol = c.config.relation == kRot ? 2e-6 : 0.0;  // degrees, absolute
  auto near = [&](double a, double b) { return std::abs(a - b) <= tol + 1e-9 * std::abs(b) + 1e-12; };
  EXPECT_PRED2(near, ours->stats.rmse, s.rmse);
  EXPECT_PRED2(near, ours->stats.mean, s.mean);
  EXPECT_PRED2(near, ours->stats.median, s.median);
  EXPECT_PRED2(near, ours->stats.std, s.std);
  EXPECT_PRED2(near, ours->stats.min, s.min);
  EXPECT_PRED2(near, ours->stats.max, s.max);
  // Σe² moves by up to Σ 2e·tol when every e moves by tol.
  EXPECT_NEAR(ours->stats.sse, s.sse, 2.0 * tol * s.mean * static_cast<double>(expected.errors.size()) + 1e-9 * s.sse);
  std::size_t differing = 0;
  double worst = 0.0;
  for (std::size_t k = 0; k < expected.errors.size(); ++k) {
    differing += !near(ours->errors[k], expected.errors[k]);
    worst = std::max(worst, std::abs(ours->errors[k] - expected.errors[k]));
  }
  EXPECT_EQ(differing, 0u) << "per-pose errors differ, by up to " << worst;
}

INSTANTIATE_TEST_SUITE_P(SharedTrajectories, AgainstReference, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return std::string(info.param.name); });

// --------------------------------------------------- evo's published figures
// evo's own result files for these exact files (evo repository,
// test/data/res_files/{orb,sptam}_{ape,rpe}.zip, stats.json): evo_ape kitti
// ... -a (SE(3)) and evo_rpe kitti ... -d 10 -u m (consecutive pairs, not
// aligned), translation part.
struct Published {
  const char* est;
  Metric metric;
  std::size_t count;
  double rmse, mean, median, std, min, max, sse;
};

void PrintTo(const Published& p, std::ostream* os) { *os << p.est << " " << to_string(p.metric); }

class EvoPublished : public ::testing::TestWithParam<Published> {};

TEST_P(EvoPublished, KittiFiguresAgreeToNineDigits) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Published& p = GetParam();
  auto ref = read_kitti(kDir + "KITTI_00_gt.txt");
  auto est = read_kitti(kDir + p.est);
  ASSERT_TRUE(ref.ok() && est.ok());
  EvaluationConfig c = p.metric == Metric::ape ? make(kApe, kTrans, AlignMode::se3)
                                               : make(kRpe, kTrans, AlignMode::none, 10, DeltaUnit::meters);
  auto r = evaluate(*ref, *est, c);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->stats.count, p.count);
  const double rel = 1e-9;
  EXPECT_NEAR(r->stats.rmse, p.rmse, rel * p.rmse);
  EXPECT_NEAR(r->stats.mean, p.mean, rel * p.mean);
  EXPECT_NEAR(r->stats.median, p.median, rel * p.median);
  EXPECT_NEAR(r->stats.std, p.std, rel * p.std);
  EXPECT_NEAR(r->stats.min, p.min, rel * p.min);
  EXPECT_NEAR(r->stats.max, p.max, rel * p.max);
  EXPECT_NEAR(r->stats.sse, p.sse, rel * p.sse);
}

INSTANTIATE_TEST_SUITE_P(
    Evo, EvoPublished,
    ::testing::Values(
        Published{"KITTI_00_ORB.txt", Metric::ape, 4541, 1.3034497145650266, 1.1569971285389768, 1.065624769555848,
                  0.6002822693968323, 0.06931322021483087, 3.587949120678954, 7715.073440292808},
        Published{"KITTI_00_SPTAM.txt", Metric::ape, 4541, 3.738487907582613, 3.4909766330848684,
                  3.6425846417432637, 1.3376748418045645, 0.694787347406252, 7.7689774065713175, 63466.34122337722},
        Published{"KITTI_00_ORB.txt", Metric::rpe, 353, 0.22626134329310163, 0.16901737200653275,
                  0.13848432516645606, 0.1504238127053164, 0.025322719660754993, 1.2722090778658726,
                  18.07155100048597},
        Published{"KITTI_00_SPTAM.txt", Metric::rpe, 355, 0.27607109043606004, 0.22284797909537604,
                  0.1783338691210611, 0.16295405851853487, 0.01875232105572263, 1.2065944255781629,
                  27.05641267596711}),
    [](const auto& info) {
      return std::string(info.param.metric == Metric::ape ? "ape_se3_" : "rpe_10m_") +
             (info.param.est[9] == 'O' ? "orb" : "sptam");
    });

// evo doc/performance.md: `evo_ape tum fr2_desk_groundtruth.txt fr2_desk_ORB.txt
// --align`, printed with 6 decimals.
TEST(EvoPublished, Fr2DeskApeSe3) {
  OMNISLAM_NEEDS_TEST_DATA();
  ReadOptions read;
  read.allow_duplicate_stamps = true;
  auto ref = read_tum(kDir + "fr2_desk_groundtruth.txt", read);
  auto est = read_tum(kDir + "fr2_desk_ORB.txt", read);
  ASSERT_TRUE(ref.ok() && est.ok());
  auto r = evaluate(*ref, *est, make(kApe, kTrans, AlignMode::se3));
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_NEAR(r->stats.rmse, 0.008119, 6e-7);
  EXPECT_NEAR(r->stats.mean, 0.007492, 6e-7);
  EXPECT_NEAR(r->stats.median, 0.007415, 6e-7);
  EXPECT_NEAR(r->stats.std, 0.003129, 6e-7);
  EXPECT_NEAR(r->stats.min, 0.000350, 6e-7);
  EXPECT_NEAR(r->stats.max, 0.024300, 6e-7);
  EXPECT_NEAR(r->stats.sse, 0.143305, 5e-6);
}

}  // namespace
}  // namespace omnislam::eval
