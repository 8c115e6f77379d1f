// fusion/budget: config, sphere grid and bearing index against brute force,
// apportioning, and the manager's policy (de-duplication checked pair by pair,
// quota bounds under random and adversarial input, any N, cameras added and
// lost, a camera that goes black and comes back, spread and preferences).
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "fusion/budget/budget_manager.hpp"
#include "tests/budget/synthetic.hpp"

namespace omnislam::budget {
namespace {

using testing::observe;
using testing::ring_rig;
using testing::scene;

constexpr double kHalfFov = 65 * M_PI / 180;  // 130 deg lenses: neighbours on a 5-ring overlap by ~58 deg

// ---------------------------------------------------------------- config
TEST(BudgetConfig, DefaultsAreValidAndYamlOverrides) {
  EXPECT_TRUE(BudgetConfig{}.validate().ok()) << BudgetConfig{}.validate().message();
  EXPECT_EQ(BudgetConfig{}.total_budget, 600);
  auto c = BudgetConfig::from_yaml("transport: {backend: fastdds}\nbudget: {total_budget: 300, min_quota: 5}\n", "b.yaml");
  ASSERT_TRUE(c) << c.message();
  EXPECT_EQ(c->total_budget, 300);
  EXPECT_EQ(c->min_quota, 5);
  auto none = BudgetConfig::from_yaml("other: 1\n", "b.yaml");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->total_budget, 600);
}

TEST(BudgetConfig, ErrorsNameTheKey) {
  auto unknown = BudgetConfig::from_yaml("budget: {total_budgt: 3}\n", "b.yaml");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.message().find("b.yaml: budget.total_budgt: unknown key"), std::string::npos) << unknown.message();
  auto type = BudgetConfig::from_yaml("budget: {min_quota: lots}\n", "b.yaml");
  ASSERT_FALSE(type);
  EXPECT_NE(type.message().find("budget.min_quota"), std::string::npos) << type.message();
  auto neg = BudgetConfig::from_yaml("budget: {total_budget: -1}\n", "b.yaml");
  ASSERT_FALSE(neg);
  EXPECT_NE(neg.message().find("b.yaml: budget.total_budget"), std::string::npos) << neg.message();
  BudgetConfig k;
  k.min_quota = 700;
  EXPECT_NE(k.validate().message().find("budget.min_quota"), std::string::npos);
  k = BudgetConfig{};
  k.share_smoothing = 0;
  EXPECT_NE(k.validate().message().find("budget.share_smoothing"), std::string::npos);
  k = BudgetConfig{};
  k.dedup_angle_rad = std::nan("");
  EXPECT_NE(k.validate().message().find("budget.dedup_angle_rad"), std::string::npos);
  EXPECT_FALSE(BudgetConfig::from_yaml_file("/nonexistent/b.yaml"));
  EXPECT_FALSE(BudgetConfig::from_yaml("budget: [1, 2]\n", "b.yaml"));
}

TEST(BudgetConfig, DocsListEveryKey) {
  std::ifstream in(std::string(OMNISLAM_DOCS_DIR) + "/budget.md");
  ASSERT_TRUE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  ASSERT_GT(BudgetConfig::keys().size(), 20u);
  for (const auto& k : BudgetConfig::keys())
    EXPECT_NE(doc.find("| `" + k + "` |"), std::string::npos) << "docs/budget.md lacks a row for " << k;
}

// ---------------------------------------------------------------- sphere
Eigen::Vector3f random_unit(std::mt19937_64& rng) {
  std::normal_distribution<float> g;
  Eigen::Vector3f v(g(rng), g(rng), g(rng));
  return v.normalized();
}

TEST(SphereGrid, BandsHaveEqualAreaAndCellsAreInRange) {
  const SphereGrid grid(16);
  EXPECT_NEAR(grid.num_cells(), 2.47 * 16 * 16, 0.1 * 2.47 * 16 * 16);
  std::mt19937_64 rng(3);
  std::vector<int> per_row(16, 0), per_cell(grid.num_cells(), 0);
  std::vector<int> row_of_cell(grid.num_cells());
  for (int r = 0, k = 0; r < 16; ++r)
    for (int c = 0; c < grid.columns(r); ++c) row_of_cell[k++] = r;
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    const int c = grid.cell(random_unit(rng));
    ASSERT_GE(c, 0);
    ASSERT_LT(c, grid.num_cells());
    ++per_cell[c];
    ++per_row[row_of_cell[c]];
  }
  // Archimedes: equal z bands have equal area.
  for (int r = 0; r < 16; ++r) EXPECT_NEAR(per_row[r], n / 16.0, 0.03 * n / 16.0) << "row " << r;
  // Within a row the columns are equal in longitude.
  for (int c = 0; c < grid.num_cells(); ++c) {
    const double expected = n / 16.0 / grid.columns(row_of_cell[c]);
    EXPECT_NEAR(per_cell[c], expected, 5 * std::sqrt(expected)) << "cell " << c;
  }
  // Poles and odd vectors do not crash and land in range.
  for (const Eigen::Vector3f& v : {Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(0, 0, -1), Eigen::Vector3f(-1, 0, 0),
                                   Eigen::Vector3f(-1, -1e-9f, 0), Eigen::Vector3f(0, 0, 1.5f)}) {
    EXPECT_GE(grid.cell(v), 0);
    EXPECT_LT(grid.cell(v), grid.num_cells());
  }
}

TEST(BearingIndex, VisitsEveryVectorWithinTheRadius) {
  for (double radius : {0.005, 0.03, 0.1, 0.4}) {
    std::mt19937_64 rng(11);
    BearingIndex index(radius);
    std::vector<Eigen::Vector3f> v;
    for (int i = 0; i < 3000; ++i) {
      // Clustered so that many pairs are close.
      Eigen::Vector3f b = random_unit(rng);
      if (i % 2 && !v.empty()) b = (v[i / 2] + 0.5f * static_cast<float>(radius) * random_unit(rng)).normalized();
      v.push_back(b);
      index.insert(b, i);
    }
    int close_pairs = 0;
    for (int q = 0; q < 300; ++q) {
      const Eigen::Vector3f b = q % 2 ? v[q] : random_unit(rng);
      std::set<int> seen;
      index.visit(b, [&](int i) { seen.insert(i); });
      for (int i = 0; i < static_cast<int>(v.size()); ++i)
        if (std::acos(std::clamp(static_cast<double>(b.dot(v[i])), -1.0, 1.0)) <= radius) {
          ++close_pairs;
          EXPECT_TRUE(seen.count(i)) << "radius " << radius << ": query " << q << " missed " << i;
        }
    }
    EXPECT_GT(close_pairs, 300) << radius;
    index.clear();
    int after = 0;
    index.visit(v[0], [&](int) { ++after; });
    EXPECT_EQ(after, 0);
  }
}

// ---------------------------------------------------------------- apportion
TEST(Apportion, SumsToTotalWithFloorsAndIsProportional) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 1 + static_cast<int>(u(rng) * 10);
    std::vector<double> w(n);
    for (auto& x : w) x = u(rng) < 0.2 ? 0 : u(rng);
    const std::uint32_t total = static_cast<std::uint32_t>(u(rng) * 1000);
    const std::uint32_t floor_each = static_cast<std::uint32_t>(u(rng) * 50);
    const auto a = apportion(total, w, floor_each);
    ASSERT_EQ(a.size(), static_cast<std::size_t>(n));
    std::uint64_t sum = 0;
    for (auto x : a) sum += x;
    EXPECT_EQ(sum, total);
    if (floor_each * static_cast<std::uint64_t>(n) <= total) {
      double ws = 0;
      for (double x : w) ws += x;
      for (int i = 0; i < n; ++i) {
        EXPECT_GE(a[i], floor_each);
        const double exact = floor_each + (ws > 0 ? (total - floor_each * n) * w[i] / ws : (total - floor_each * n) / double(n));
        EXPECT_LE(std::abs(a[i] - exact), 1.0) << trial;
      }
    }
  }
}

// ---------------------------------------------------------------- manager
/// The de-duplication rule, computed here independently in double precision.
struct Obs {
  int camera;
  Eigen::Vector3d b_rig, p_rig;
  bool depth;
  double range;
};
std::vector<Obs> selected_obs(const Selection& s, const std::vector<CameraCandidates>& frame,
                              const std::vector<Eigen::Isometry3d>& T) {
  std::vector<Obs> o;
  for (const Pick& p : s.picks) {
    const Candidate& c = frame[p.camera].candidates[p.index];
    const Eigen::Vector3d b = T[p.camera].linear() * c.bearing_cam.cast<double>();
    o.push_back({p.camera, b, T[p.camera].translation() + b * c.range_m, c.depth_ok, c.range_m});
  }
  return o;
}
bool same_point(const Obs& a, const Obs& b, const BudgetConfig& k, double slack) {
  const double angle = std::acos(std::clamp(a.b_rig.dot(b.b_rig), -1.0, 1.0));
  if (a.depth && b.depth) {
    if (angle > std::max(k.dedup_parallax_rad, k.dedup_angle_rad)) return false;
    return (a.p_rig - b.p_rig).norm() < slack * std::max(k.dedup_distance_m, k.dedup_distance_rel * std::min(a.range, b.range));
  }
  return angle < slack * k.dedup_angle_rad;
}
int violations(const std::vector<Obs>& o, const BudgetConfig& k) {
  int bad = 0;
  for (std::size_t i = 0; i < o.size(); ++i)
    for (std::size_t j = i + 1; j < o.size(); ++j)
      if (o[i].camera != o[j].camera && same_point(o[i], o[j], k, 0.999)) ++bad;
  return bad;
}

std::vector<CameraCandidates> observe_all(const std::vector<testing::ScenePoint>& pts,
                                          const std::vector<Eigen::Isometry3d>& T, std::uint32_t age = 3) {
  std::vector<CameraCandidates> f;
  for (int c = 0; c < static_cast<int>(T.size()); ++c) f.push_back(observe(pts, T[c], c, kHalfFov, age));
  return f;
}

TEST(BudgetManager, MergedSetHasNoScenePointTwice) {
  for (int budget : {600, 150, 0}) {
    BudgetConfig k;
    k.total_budget = budget;
    const auto T = ring_rig(5);
    auto m = BudgetManager::create(k, T);
    ASSERT_TRUE(m) << m.message();
    const auto pts = scene(3000, 7);
    const auto frame = observe_all(pts, T);
    std::size_t candidates = 0;
    for (const auto& c : frame) candidates += c.candidates.size();
    ASSERT_GT(candidates, 4000u);  // overlaps: many points in two cameras
    const Selection s = m->select(frame);
    const auto obs = selected_obs(s, frame, T);
    EXPECT_EQ(violations(obs, k), 0) << "budget " << budget;
    EXPECT_GT(s.duplicates_removed, 0u) << budget;
    if (budget > 0) {
      EXPECT_EQ(s.picks.size(), static_cast<std::size_t>(budget));
    } else {
      // No limit: every candidate is either taken or the same point as a
      // taken one of another camera (nothing else is dropped).
      std::set<std::pair<int, int>> taken;
      for (const Pick& p : s.picks) taken.insert({p.camera, p.index});
      std::size_t dropped = 0;
      for (int c = 0; c < 5; ++c)
        for (int i = 0; i < static_cast<int>(frame[c].candidates.size()); ++i) {
          if (taken.count({c, i})) continue;
          ++dropped;
          Selection one;
          one.picks = {{c, i}};
          const Obs me = selected_obs(one, frame, T)[0];
          bool explained = false;
          for (const Obs& o : obs) explained |= o.camera != c && same_point(me, o, k, 1.001);
          if (!explained) {
            double best = 9, dist = 0;
            bool bd = false;
            for (const Obs& o : obs)
              if (o.camera != c) {
                const double a = std::acos(std::clamp(me.b_rig.dot(o.b_rig), -1.0, 1.0));
                if (a < best) { best = a; dist = (me.p_rig - o.p_rig).norm(); bd = o.depth; }
              }
            ADD_FAILURE() << "camera " << c << " candidate " << i << " dropped without a duplicate; nearest angle "
                          << best << " dist " << dist << " depth " << me.depth << "/" << bd << " range " << me.range;
          }
        }
      EXPECT_EQ(dropped, s.duplicates_removed);
      EXPECT_EQ(s.picks.size() + s.duplicates_removed, candidates);
    }
  }
}

TEST(BudgetManager, DepthPairsAreComparedIn3D) {
  // One bearing from two cameras: a pole at 3 m in front of a wall at 20 m is
  // two scene points (both kept); the same 3 m point seen from both cameras
  // with parallax larger than the angle limit is one (one kept).
  BudgetConfig k;
  const std::vector<Eigen::Isometry3d> T = {testing::ring_camera(0.0, 0.1), testing::ring_camera(0.6, 0.1)};
  auto m = BudgetManager::create(k, T);
  ASSERT_TRUE(m);
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 0.3, 0.05).normalized();
  auto cand = [&](int c, const Eigen::Vector3d& p_rig, bool depth, std::uint64_t id) {
    const Eigen::Vector3d p_cam = T[c].inverse() * p_rig;
    Candidate x;
    x.id = id;
    x.bearing_cam = p_cam.normalized().cast<float>();
    x.depth_ok = depth;
    x.range_m = static_cast<float>(p_cam.norm());
    x.score = 50;
    x.age = 5;
    return x;
  };
  std::vector<CameraCandidates> f(2);
  for (auto& c : f) {
    c.present = true;
    c.num_live = 200;
  }
  const Eigen::Vector3d near = dir * 3.0, far = (T[1].translation() + (near - T[1].translation()).normalized() * 20.0);
  f[0].candidates.push_back(cand(0, near, true, 1));
  f[1].candidates.push_back(cand(1, far, true, (1ull << 56) | 1));   // same bearing from camera 1, 20 m
  f[1].candidates.push_back(cand(1, near, true, (1ull << 56) | 2));  // the 3 m point again
  // Padding so that both cameras count as textured.
  for (int i = 0; i < 40; ++i) {
    f[0].candidates.push_back(cand(0, Eigen::Vector3d(5, -3 + 0.1 * i, 2), false, 100 + i));
    f[1].candidates.push_back(cand(1, Eigen::Vector3d(2, 4, -1 + 0.05 * i), false, (1ull << 56) | (100 + i)));
  }
  const Selection s = m->select(f);
  std::set<std::uint64_t> ids;
  for (const Pick& p : s.picks) ids.insert(f[p.camera].candidates[p.index].id);
  EXPECT_TRUE(ids.count(1) + ids.count((1ull << 56) | 2) == 1u) << "the 3 m point twice or not at all";
  EXPECT_TRUE(ids.count((1ull << 56) | 1)) << "the wall behind the pole was dropped";
  const double parallax = std::acos(std::clamp(
      (T[0].linear() * f[0].candidates[0].bearing_cam.cast<double>()).dot(T[1].linear() * f[1].candidates[1].bearing_cam.cast<double>()),
      -1.0, 1.0));
  EXPECT_GT(parallax, k.dedup_angle_rad);  // the 3D test was needed
}

TEST(BudgetManager, QuotasStayWithinTheBudgetUnderRandomAndAdversarialInput) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 300; ++trial) {
    BudgetConfig k;
    const int n = 1 + static_cast<int>(u(rng) * 8);
    const double r = u(rng);
    k.total_budget = r < 0.1 ? 0 : (r < 0.3 ? static_cast<int>(u(rng) * 10) + 1 : static_cast<int>(u(rng) * 2000) + 1);
    k.min_quota = std::min(k.total_budget > 0 ? k.total_budget : 1000, static_cast<int>(u(rng) * 60));
    k.quota_headroom = 1 + 2 * u(rng);
    k.share_smoothing = 0.05 + 0.95 * u(rng);
    ASSERT_TRUE(k.validate().ok()) << k.validate().message();
    auto T = ring_rig(n);
    auto m = BudgetManager::create(k, T);
    ASSERT_TRUE(m) << m.message();
    const auto pts = scene(200 + static_cast<int>(u(rng) * 3000), trial);
    for (int frame_no = 0; frame_no < 6; ++frame_no) {
      std::vector<CameraCandidates> f;
      for (int c = 0; c < n; ++c) {
        const double mode = u(rng);
        CameraCandidates cc = observe(pts, T[c], c, kHalfFov, static_cast<std::uint32_t>(u(rng) * 50),
                                      static_cast<std::size_t>(u(rng) * 3000));
        if (mode < 0.1) cc = CameraCandidates{};                       // absent
        else if (mode < 0.2) { cc.candidates.clear(); cc.num_live = 0; }  // black
        else if (mode < 0.3) cc.num_live = 1u << 31;                  // absurd live count
        for (auto& x : cc.candidates)
          if (u(rng) < 0.05) x.score = -1e30f;  // absurd scores
        f.push_back(std::move(cc));
      }
      if (u(rng) < 0.5) {
        Feedback fb;
        for (int c = 0; c < n + 2; ++c)  // + unknown cameras
          fb.cameras.push_back({c, static_cast<std::uint32_t>(u(rng) * 300), static_cast<std::uint32_t>(u(rng) * 300)});
        m->add_feedback(fb);
      }
      const Selection s = m->select(f);
      ASSERT_EQ(s.cameras.size(), static_cast<std::size_t>(n));
      std::uint64_t qsum = 0, ssum = 0;
      double wsum = 0;
      for (int c = 0; c < n; ++c) {
        const auto& a = s.cameras[c];
        qsum += a.quota;
        ssum += a.selected;
        wsum += a.weight;
        EXPECT_GE(a.weight, 0.0f);
        EXPECT_LE(a.weight, 1.0f + 1e-6f);
        EXPECT_LE(a.selected, f[c].candidates.size());
        if (k.total_budget > 0) EXPECT_GE(a.quota, std::min<std::uint32_t>(k.min_quota, k.total_budget / n)) << trial;
        else EXPECT_EQ(a.quota, static_cast<std::uint32_t>(k.unlimited_quota));
      }
      EXPECT_NEAR(wsum, 1.0, 1e-4);
      EXPECT_EQ(ssum, s.picks.size());
      if (k.total_budget > 0) {
        EXPECT_LE(qsum, static_cast<std::uint64_t>(k.total_budget)) << "trial " << trial << " n " << n;
        EXPECT_LE(ssum, static_cast<std::uint64_t>(k.total_budget)) << trial;
      }
      std::set<std::pair<int, int>> unique;
      for (const Pick& p : s.picks) EXPECT_TRUE(unique.insert({p.camera, p.index}).second) << "picked twice";
    }
  }
}

TEST(BudgetManager, WorksForOneTwoAndSixCameras) {
  for (int n : {1, 2, 6}) {
    BudgetConfig k;
    const auto T = ring_rig(n);
    auto m = BudgetManager::create(k, T);
    ASSERT_TRUE(m) << m.message();
    const auto pts = scene(2500, 100 + n);
    const auto f = observe_all(pts, T);
    std::size_t candidates = 0;
    for (const auto& c : f) candidates += c.candidates.size();
    const Selection s = m->select(f);
    EXPECT_EQ(s.picks.size(), std::min<std::size_t>(600, candidates - s.duplicates_removed)) << n;
    EXPECT_EQ(violations(selected_obs(s, f, T), k), 0) << n;
    std::uint32_t q = 0;
    for (const auto& a : s.cameras) {
      q += a.quota;
      EXPECT_GT(a.selected, 0u) << n;
    }
    EXPECT_LE(q, 600u);
    if (n == 1) {
      EXPECT_EQ(s.duplicates_removed, 0u);
    }
  }
  // An empty rig or one with too many cameras is an error, not a crash.
  EXPECT_FALSE(BudgetManager::create(BudgetConfig{}, {}));
  EXPECT_FALSE(BudgetManager::create(BudgetConfig{}, ring_rig(kMaxCameras + 1)));
}

TEST(BudgetManager, CamerasAddedAndLostAtRunTime) {
  BudgetConfig k;
  auto m = BudgetManager::create(k, ring_rig(5));
  ASSERT_TRUE(m);
  const auto pts = scene(3000, 17);
  for (int i = 0; i < 3; ++i) (void)m->select(observe_all(pts, ring_rig(5)));
  const auto before = m->shares();
  ASSERT_TRUE(m->set_cameras(ring_rig(3)).ok());
  EXPECT_EQ(m->num_cameras(), 3);
  double sum = 0;
  for (double s : m->shares()) sum += s;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  // Kept cameras keep their relative shares.
  EXPECT_NEAR(m->shares()[0] / m->shares()[1], before[0] / before[1], 1e-9);
  for (const auto& T : {ring_rig(3), ring_rig(6), ring_rig(1)}) {
    ASSERT_TRUE(m->set_cameras(T).ok());
    for (int i = 0; i < 3; ++i) {
      const Selection s = m->select(observe_all(pts, T));
      ASSERT_EQ(s.cameras.size(), T.size());
      std::uint32_t q = 0;
      for (const auto& a : s.cameras) q += a.quota;
      EXPECT_LE(q, 600u);
      EXPECT_EQ(violations(selected_obs(s, observe_all(pts, T), T), k), 0);
    }
  }
  // A frame with fewer entries than cameras (a camera lost before the rig says so).
  ASSERT_TRUE(m->set_cameras(ring_rig(4)).ok());
  auto f = observe_all(pts, ring_rig(4));
  f.resize(2);
  const Selection s = m->select(f);
  ASSERT_EQ(s.cameras.size(), 4u);
  EXPECT_EQ(s.cameras[3].selected, 0u);
  EXPECT_FALSE(m->set_cameras({}).ok());
}

TEST(BudgetManager, BlackCameraFallsToMinQuotaAndRecovers) {
  // Trackers obey the quota of the previous frame; camera 2 gives no features
  // for frames 10..20 (black images), then tracks afresh.
  BudgetConfig k;
  const auto T = ring_rig(5);
  auto m = BudgetManager::create(k, T);
  ASSERT_TRUE(m);
  const auto pts = scene(4000, 23);
  std::vector<std::uint32_t> quota(5, 400);
  std::vector<std::uint32_t> q2, sel2;
  for (int f = 0; f < 40; ++f) {
    std::vector<CameraCandidates> frame;
    for (int c = 0; c < 5; ++c) {
      if (c == 2 && f >= 10 && f <= 20) {
        CameraCandidates black;
        black.present = true;
        frame.push_back(black);
        continue;
      }
      const int start = (c == 2 && f > 20) ? 21 : 0;
      frame.push_back(observe(pts, T[c], c, kHalfFov, static_cast<std::uint32_t>(std::min(f - start, 30)), quota[c]));
    }
    const Selection s = m->select(frame);
    for (int c = 0; c < 5; ++c) quota[c] = s.cameras[c].quota;
    q2.push_back(quota[2]);
    sel2.push_back(s.cameras[2].selected);
  }
  std::string trace;
  for (int f = 0; f < 40; ++f) trace += std::to_string(q2[f]) + (f == 39 ? "" : " ");
  std::cout << "camera 2 quota per frame (black 10..20): " << trace << "\n";
  double normal = 0;
  for (int f = 5; f < 10; ++f) normal += q2[f] / 5.0;
  EXPECT_GT(normal, 2.0 * k.min_quota);
  for (int f = 12; f <= 20; ++f) EXPECT_EQ(q2[f], static_cast<std::uint32_t>(k.min_quota)) << "frame " << f;
  for (int f = 10; f <= 20; ++f) EXPECT_EQ(sel2[f], 0u);
  int back = -1;
  for (int f = 21; f < 40 && back < 0; ++f)
    if (q2[f] >= 0.5 * normal) back = f;
  EXPECT_GE(back, 21);
  EXPECT_LE(back, 25) << "quota of the recovered camera: " << q2[21] << " " << q2[22] << " " << q2[23] << " " << q2[24];
  // No oscillation once recovered: the quota changes little from frame to frame.
  for (int f = 32; f < 40; ++f) EXPECT_LE(std::abs(double(q2[f]) - double(q2[f - 1])), 0.1 * normal) << f;
}

TEST(BudgetManager, LowInlierRatioCutsTheShare) {
  BudgetConfig k;
  const auto T = ring_rig(4);
  auto m = BudgetManager::create(k, T);
  ASSERT_TRUE(m);
  const auto pts = scene(3000, 29);
  const auto f = observe_all(pts, T);
  for (int i = 0; i < 8; ++i) {
    Feedback fb;
    fb.cameras = {{0, 90, 10}, {1, 90, 10}, {2, 90, 10}, {3, i < 4 ? 40u : 2u, i < 4 ? 60u : 98u}};
    m->add_feedback(fb);
    (void)m->select(f);
  }
  const auto s = m->shares();
  EXPECT_LT(s[3], 0.02) << "a camera with ~2 % inliers keeps its share";
  EXPECT_NEAR(s[0], s[1], 0.1);
  EXPECT_GT(s[0], 0.25);
}

TEST(BudgetManager, InlierRatiosFromIdsWhenNoResiduals) {
  auto m = BudgetManager::create(BudgetConfig{}, ring_rig(3));
  ASSERT_TRUE(m);
  Feedback fb;
  for (std::uint64_t i = 0; i < 10; ++i) {
    fb.inlier_ids.push_back((0ull << 56) | i);                      // camera 0: 10 / 10
    (i < 3 ? fb.inlier_ids : fb.outlier_ids).push_back((1ull << 56) | i);  // camera 1: 3 / 10
    fb.outlier_ids.push_back((7ull << 56) | i);                     // no such camera
  }
  m->add_feedback(fb);
  const auto r = m->inlier_ratios();
  EXPECT_DOUBLE_EQ(r[0], 1.0);
  EXPECT_DOUBLE_EQ(r[1], 0.3);
  EXPECT_DOUBLE_EQ(r[2], 1.0);  // no feedback: the prior
  // With residuals, those count (smoothed: 0.5 x 0.3 + 0.5 x 0.8).
  Feedback fr;
  fr.cameras = {{1, 8, 2}};
  fr.inlier_ids = {(1ull << 56) | 1};
  m->add_feedback(fr);
  EXPECT_NEAR(m->inlier_ratios()[1], 0.55, 1e-12);
}

TEST(BudgetManager, SpreadsOverTheSphereAndPrefersDepthAgeAndInliers) {
  BudgetConfig k;
  k.total_budget = 100;
  k.sphere_rows = 6;
  const std::vector<Eigen::Isometry3d> T = {testing::ring_camera(0)};
  auto m = BudgetManager::create(k, T);
  ASSERT_TRUE(m);
  const auto pts = scene(6000, 31, 0.3);
  CameraCandidates cc = observe(pts, T[0], 0, kHalfFov, 0);
  // Half of the features get a big FAST score and are crowded in one corner.
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<float> u(0, 1);
  for (std::size_t i = 0; i < cc.candidates.size(); ++i) {
    auto& c = cc.candidates[i];
    c.age = static_cast<std::uint32_t>(u(rng) * 20);
    if (i % 2 == 0) {
      c.bearing_cam = Eigen::Vector3f(0.3f + 0.02f * u(rng), 0.3f + 0.02f * u(rng), 1).normalized();
      c.score = 1000;
    }
  }
  Feedback fb;
  std::set<std::uint64_t> outliers;
  for (std::size_t i = 1; i < cc.candidates.size(); i += 7) {
    fb.outlier_ids.push_back(cc.candidates[i].id);
    outliers.insert(cc.candidates[i].id);
  }
  m->add_feedback(fb);
  const Selection s = m->select({cc});
  ASSERT_EQ(s.picks.size(), 100u);
  const SphereGrid grid(k.sphere_rows);
  std::set<int> cells_all, cells_sel;
  for (const auto& c : cc.candidates) cells_all.insert(grid.cell(T[0].linear().cast<float>() * c.bearing_cam));
  int depth_sel = 0, depth_all = 0, out_sel = 0, crowded = 0;
  double age_sel = 0, age_all = 0;
  for (const auto& c : cc.candidates) {
    depth_all += c.depth_ok;
    age_all += c.age;
  }
  for (const Pick& p : s.picks) {
    const auto& c = cc.candidates[p.index];
    cells_sel.insert(grid.cell(T[0].linear().cast<float>() * c.bearing_cam));
    depth_sel += c.depth_ok;
    age_sel += c.age;
    out_sel += outliers.count(c.id);
    crowded += c.score == 1000;
  }
  // Round one: every occupied cell once (fewer cells than the budget here).
  ASSERT_LT(cells_all.size(), 100u);
  EXPECT_EQ(cells_sel.size(), cells_all.size());
  EXPECT_LT(crowded, 30) << "the crowded corner took the budget";
  EXPECT_GT(double(depth_sel) / 100, 1.3 * double(depth_all) / cc.candidates.size());
  EXPECT_GT(age_sel / 100, 1.1 * age_all / cc.candidates.size());
  EXPECT_LT(out_sel, 100 / 7 / 2);
}

TEST(BudgetManager, SameCallsGiveTheSameResult) {
  BudgetConfig k;
  const auto T = ring_rig(5);
  auto a = BudgetManager::create(k, T), b = BudgetManager::create(k, T);
  ASSERT_TRUE(a && b);
  for (int f = 0; f < 5; ++f) {
    const auto frame = observe_all(scene(3000, 40 + f), T, f);
    Feedback fb;
    fb.cameras = {{0, 10, 1}, {3, 5, 5}};
    fb.inlier_ids = {frame[0].candidates[0].id};
    a->add_feedback(fb);
    b->add_feedback(fb);
    const Selection x = a->select(frame), y = b->select(frame);
    EXPECT_EQ(x.picks, y.picks);
    for (int c = 0; c < 5; ++c) {
      EXPECT_EQ(x.cameras[c].quota, y.cameras[c].quota);
      EXPECT_EQ(x.cameras[c].weight, y.cameras[c].weight);
    }
  }
}

}  // namespace
}  // namespace omnislam::budget
