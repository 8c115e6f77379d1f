// A restarted pose optimiser continuing its predecessor's trajectory
// (resume_state.hpp, OptimiserNode::resume): the state file (round trip,
// every kind of damage named, never a crash), when a saved state applies
// (session, age, the first frame's stamp) and what the node does with it
// (no frame posed twice, the new map anchored at the prediction, degraded
// while the anchor is uncertain, keyframe ids and map versions going on).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "tests/optimiser/synthetic_selected.hpp"

namespace omnislam::optimiser {
namespace {

using namespace testing;

std::string tmp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omnislam_test_resume_" + name)).string();
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

ResumeState example_state() {
  ResumeState s;
  s.written_unix_ns = 1'765'000'000'123'456'789;
  s.session = "ppid-42-1234";
  s.last_stamp_ns = kStart + 19 * kFramePeriod;
  s.last_frame_seq = 19;
  s.state = msg::TRACKING_METRIC;
  s.map_version = 9;
  s.next_keyframe_id = 7;
  s.T_world_rig = Eigen::Translation3d(1.5, -2.25, 0.125) * Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 0, 1));
  s.recent_covariance = 1e-6 * estimation::Matrix6d::Identity();
  s.recent_covariance(0, 1) = s.recent_covariance(1, 0) = 1.0 / 3.0 * 1e-7;
  s.recent = {{kStart + 18 * kFramePeriod, Eigen::Isometry3d(Eigen::Translation3d(1.4, -2.2, 0.125))},
               {s.last_stamp_ns, s.T_world_rig}};
  return s;
}

void expect_same(const ResumeState& a, const ResumeState& b) {
  EXPECT_EQ(a.written_unix_ns, b.written_unix_ns);
  EXPECT_EQ(a.session, b.session);
  EXPECT_EQ(a.last_stamp_ns, b.last_stamp_ns);
  EXPECT_EQ(a.last_frame_seq, b.last_frame_seq);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.map_version, b.map_version);
  EXPECT_EQ(a.next_keyframe_id, b.next_keyframe_id);
  EXPECT_TRUE(a.T_world_rig.isApprox(b.T_world_rig, 1e-12));
  EXPECT_EQ(a.recent_covariance, b.recent_covariance) << "17 significant digits: exact";
  ASSERT_EQ(a.recent.size(), b.recent.size());
  for (std::size_t i = 0; i < a.recent.size(); ++i) {
    EXPECT_EQ(a.recent[i].first, b.recent[i].first);
    EXPECT_TRUE(a.recent[i].second.isApprox(b.recent[i].second, 1e-12));
  }
}

TEST(ResumeStateFile, RoundTripAndAtomicWrite) {
  const std::string path = tmp_path("roundtrip.state");
  const ResumeState s = example_state();
  ASSERT_TRUE(write_resume_state(path, s).ok());
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp")) << "the temporary file is renamed";
  auto r = read_resume_state(path);
  ASSERT_TRUE(r.ok()) << r.message();
  expect_same(*r, s);
  ResumeState fewer = s;  // one tracking pose, or none
  fewer.recent.resize(1);
  ASSERT_TRUE(write_resume_state(path, fewer).ok());
  ASSERT_TRUE(read_resume_state(path).ok());
  EXPECT_EQ(read_resume_state(path)->recent.size(), 1u);
  fewer.recent.clear();
  ASSERT_TRUE(write_resume_state(path, fewer).ok());
  EXPECT_TRUE(read_resume_state(path)->recent.empty());
  // A folder that does not exist: an error naming the file, nothing thrown.
  auto w = write_resume_state("/nonexistent-folder/x.state", s);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.message().find("/nonexistent-folder/x.state"), std::string::npos) << w.message();
  std::filesystem::remove(path);
}

TEST(ResumeStateFile, DamagedFilesAreNamedNeverCrash) {
  const std::string path = tmp_path("damaged.state");
  ASSERT_TRUE(write_resume_state(path, example_state()).ok());
  const std::string good = read_text(path);
  auto error_of = [&](const std::string& text) {
    write_text(path, text);
    auto r = read_resume_state(path);
    EXPECT_FALSE(r.ok()) << "accepted:\n" << text;
    const std::string m = r.ok() ? "" : r.message();
    EXPECT_EQ(m.rfind(path + ":", 0), 0u) << "names the file: " << m;
    return m;
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  EXPECT_NE(error_of("").find("not a pose optimiser state file"), std::string::npos);
  EXPECT_NE(error_of("some other file\n").find("not a pose optimiser state file"), std::string::npos);
  EXPECT_NE(error_of(replaced("map_version 9", "map_version nine")).find("line 7: 'map_version': expected a number"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("map_version 9", "map_version 9 10")).find("unexpected '10'"), std::string::npos);
  EXPECT_NE(error_of(replaced("T_world_rig 1.5", "T_world_rig nan")).find("'T_world_rig'"), std::string::npos);
  EXPECT_NE(error_of(replaced("T_world_rig 1.5", "T_world_rig inf")).find("'T_world_rig'"), std::string::npos);
  const std::string bad_state = error_of(replaced("\nstate 1\n", "\nstate 99\n"));
  EXPECT_NE(bad_state.find("not a TrackingState"), std::string::npos) << bad_state;
  EXPECT_NE(error_of(replaced("recent 2", "recent 3")).find("at most 2"), std::string::npos);
  EXPECT_NE(error_of(replaced("next_keyframe_id 7", "next_keyframe_id 0")).find(">= 1"), std::string::npos);
  EXPECT_NE(error_of(replaced("session ppid-42-1234", "session")).find("'session'"), std::string::npos);
  EXPECT_NE(error_of(replaced("last_stamp_ns", "stamp_ns")).find("expected key 'last_stamp_ns', found 'stamp_ns'"),
            std::string::npos);
  {  // a quaternion that is not unit: not a rotation
    const auto at = good.find("T_world_rig ");
    std::istringstream l(good.substr(at + 12, good.find('\n', at) - at - 12));
    double x[7];
    for (double& e : x) l >> e;
    const std::string line = good.substr(at, good.find('\n', at) - at);
    const std::string bad = fmt::format("T_world_rig {} {} {} {} {} {} {}", x[0], x[1], x[2], 2 * x[3], x[4], x[5], x[6]);
    EXPECT_NE(error_of(replaced(line, bad)).find("quaternion norm"), std::string::npos);
  }
  // Cut anywhere (a full disk, a copy cut short): an error, never a crash;
  // cut within the last line's numbers it may still parse, but then fewer
  // values are missing only when the line ends at a number boundary.
  int accepted_cuts = 0;
  for (std::size_t n = 0; n + 1 < good.size(); ++n) {
    write_text(path, good.substr(0, n));
    auto r = read_resume_state(path);
    if (r.ok()) ++accepted_cuts;
    else EXPECT_EQ(r.message().rfind(path + ":", 0), 0u) << r.message();
  }
  std::printf("cuts of the %zu-byte file that still parse (within the last number): %d\n", good.size(), accepted_cuts);
  EXPECT_LE(accepted_cuts, 25) << "only cuts inside the last pose's last number can parse";
  // A missing file.
  std::filesystem::remove(path);
  auto r = read_resume_state(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find(path + ": cannot open the state file"), std::string::npos) << r.message();
}

TEST(ResumeStateFile, OnlyTheSameSessionsRecentStateIsContinued) {
  const ResumeState s = example_state();
  const TimeNs written = s.written_unix_ns;
  EXPECT_TRUE(check_resume_start(s, "ppid-42-1234", written + s_to_ns(0.6), 30.0).ok());
  auto other = check_resume_start(s, "ppid-43-999", written + s_to_ns(0.6), 30.0);
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.message().find("session 'ppid-42-1234'"), std::string::npos) << other.message();
  auto old = check_resume_start(s, "ppid-42-1234", written + s_to_ns(31.0), 30.0);
  ASSERT_FALSE(old.ok());
  EXPECT_NE(old.message().find("31.0 s ago"), std::string::npos) << old.message();
  EXPECT_FALSE(check_resume_start(s, "ppid-42-1234", written - s_to_ns(60.0), 30.0).ok()) << "from the future";
  const std::string me = parent_process_session();
  EXPECT_EQ(me.rfind("ppid-", 0), 0u) << me;
  EXPECT_EQ(me, parent_process_session()) << "stable within a process";
  EXPECT_EQ(me.find(' '), std::string::npos) << me;
}

/// The state node `a` leaves after its last frame, through a file (as main.cpp does).
ResumeState saved_state(const OptimiserNode& a) {
  auto s = a.resume_state();
  EXPECT_TRUE(s);
  const std::string path = tmp_path("node.state");
  EXPECT_TRUE(write_resume_state(path, *s).ok());
  auto r = read_resume_state(path);
  EXPECT_TRUE(r.ok()) << r.message();
  std::filesystem::remove(path);
  return *r;
}

// Process A poses frames 0..19 and is killed; process B gets the budget
// manager's history (frames 10..19) and then, after an outage, frames 26..
TEST(OptimiserResume, ARestartedNodeContinuesTheTrajectoryWithoutPosingAFrameTwice) {
  const Sequence s = make_sequence({.frames = 45});
  RecordingSink ra;
  OptimiserNode a({}, ra.sink());
  ASSERT_TRUE(a.set_rig(s.rig).ok());
  EXPECT_FALSE(a.resume_state()) << "nothing posed yet";
  std::uint64_t last_kf = 0, last_version = 0;
  for (int k = 0; k < 20; ++k) {
    auto o = a.on_selected(s.frames[k]);
    ASSERT_TRUE(o);
    if (o->keyframe) last_kf = o->keyframe->keyframe_id();
    last_version = o->pose.map_version();
  }
  const ResumeState saved = saved_state(a);
  EXPECT_EQ(saved.last_stamp_ns, s.frames[19].trace().exposure_ns());
  EXPECT_EQ(saved.last_frame_seq, 19u);
  EXPECT_EQ(saved.map_version, last_version);
  EXPECT_EQ(saved.next_keyframe_id, last_kf + 1);
  EXPECT_EQ(saved.recent.size(), 2u);

  RecordingSink rb;
  OptimiserNode b({}, rb.sink());
  ASSERT_TRUE(b.set_rig(s.rig).ok());
  b.resume(saved);
  for (int k = 10; k < 20; ++k) EXPECT_FALSE(b.on_selected(s.frames[k])) << "frame " << k << " posed again";
  EXPECT_EQ(rb["frames_already_posed"], 10u);
  EXPECT_EQ(rb["resumed"], 1u);
  EXPECT_EQ(rb["duplicate_stamps"] + rb["out_of_order_stamps"], 0u) << "skipped silently, not warned per frame";
  ASSERT_EQ(rb.warnings.size(), 1u);
  EXPECT_NE(rb.warnings[0].find("continuing the trajectory of a previous process (last pose: frame 19"),
            std::string::npos)
      << rb.warnings[0];
  // After 0.7 s without poses: the first pose is the constant-velocity
  // prediction from frames 18 and 19, off by what the rig's yaw wobble did
  // in the outage, and it says so: every pose within 3 sigma of its
  // published covariance. (A new world frame would put frame 26 at the
  // identity, 6.4 m from the truth.)
  double max_t = 0;
  std::uint64_t kf = last_kf, version = last_version;
  bool full_snapshot_first = false;
  for (int k = 26; k < 45; ++k) {
    auto o = b.on_selected(s.frames[k]);
    ASSERT_TRUE(o) << "frame " << k;
    const double t = translation_error_m(pose_of(o->pose), s.T_world_rig[k]);
    max_t = std::max(max_t, t);
    const auto& c = o->pose.covariance();
    const double sigma_m = std::sqrt(std::max({c[0], c[7], c[14]}));
    const double sigma_rad = std::sqrt(std::max({c[21], c[28], c[35]}));
    EXPECT_LT(t, 3 * sigma_m) << "frame " << k << ": the trajectory goes on in the old world frame";
    EXPECT_LT(rotation_error_rad(pose_of(o->pose), s.T_world_rig[k]), 3 * sigma_rad) << "frame " << k;
    if (k == 26) {
      EXPECT_LT(t, 0.25) << "the first pose: the prediction";
    }
    // sigma = 1/2 reinit_accel_sigma_mps2 (1) 0.7^2 = 0.245 m > guard_min_jump_m (0.1): never METRIC.
    EXPECT_EQ(o->pose.state(), msg::TRACKING_DEGRADED) << "frame " << k;
    EXPECT_GE(o->pose.covariance()[0], 0.2 * 0.2) << "frame " << k << ": the anchor's uncertainty";
    EXPECT_GT(o->pose.map_version(), last_version) << "frame " << k;
    EXPECT_GE(o->pose.map_version(), version);
    version = o->pose.map_version();
    if (o->keyframe) {
      EXPECT_GT(o->keyframe->keyframe_id(), kf);
      kf = o->keyframe->keyframe_id();
    }
    if (k == 26) {
      ASSERT_TRUE(o->map_points);
      full_snapshot_first = o->map_points->full_snapshot();
      EXPECT_TRUE(o->state_changed);
      EXPECT_NE(o->note.find("METRIC -> DEGRADED"), std::string::npos) << o->note;
      EXPECT_NE(o->note.find("global pose uncertain"), std::string::npos) << o->note;
    }
  }
  EXPECT_TRUE(full_snapshot_first);
  std::printf("resumed after a 0.7 s outage: max position error %.4f m (the last pose %.4f m from the truth)\n", max_t,
              translation_error_m(b.resume_state()->T_world_rig, s.T_world_rig[44]));

  // B killed in turn: C continues B's state (its tracking poses are B's, fed while degraded).
  const ResumeState saved_b = saved_state(b);
  EXPECT_EQ(saved_b.last_frame_seq, 44u);
  EXPECT_EQ(saved_b.state, msg::TRACKING_DEGRADED);
  EXPECT_EQ(saved_b.recent.back().first, s.frames[44].trace().exposure_ns());
  EXPECT_GE(saved_b.recent_covariance(0, 0), 0.2 * 0.2) << "the anchor's uncertainty is carried on";
}

// Frames 0..19 at a short outage: one frame period, the anchor's
// uncertainty (5 mm) within the noise gates: tracking METRIC at once.
TEST(OptimiserResume, AfterAShortOutageTheResumedPosesAreMetric) {
  const Sequence s = make_sequence({.frames = 30});
  RecordingSink ra, rb;
  OptimiserNode a({}, ra.sink());
  ASSERT_TRUE(a.set_rig(s.rig).ok());
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(a.on_selected(s.frames[k]));
  OptimiserNode b({}, rb.sink());
  ASSERT_TRUE(b.set_rig(s.rig).ok());
  b.resume(saved_state(a));
  for (int k = 20; k < 30; ++k) {
    auto o = b.on_selected(s.frames[k]);
    ASSERT_TRUE(o);
    EXPECT_EQ(o->pose.state(), msg::TRACKING_METRIC) << "frame " << k;
    EXPECT_LT(translation_error_m(pose_of(o->pose), s.T_world_rig[k]), 0.03) << "frame " << k;
  }
}

// A deliberately fresh start (another run's data, stamps far from the
// saved ones): the saved state is not continued, the node runs exactly as
// a node that never had one.
TEST(OptimiserResume, AStateOfAnotherRunIsNotContinued) {
  const Sequence s = make_sequence({.frames = 25});
  RecordingSink ra;
  OptimiserNode a({}, ra.sink());
  ASSERT_TRUE(a.set_rig(s.rig).ok());
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(a.on_selected(s.frames[k]));
  ResumeState stale = saved_state(a);
  for (const TimeNs shift : {s_to_ns(-60.0), s_to_ns(10.5)}) {  // the run's start is long before / after
    ResumeState st = stale;
    st.last_stamp_ns += shift;
    for (auto& [stamp_ns, T] : st.recent) stamp_ns += shift;
    RecordingSink rb, rf;
    OptimiserNode b({}, rb.sink()), fresh({}, rf.sink());
    ASSERT_TRUE(b.set_rig(s.rig).ok());
    ASSERT_TRUE(fresh.set_rig(s.rig).ok());
    b.resume(st);
    for (int k = 0; k < 25; ++k) {
      auto ob = b.on_selected(s.frames[k]);
      auto of = fresh.on_selected(s.frames[k]);
      ASSERT_TRUE(ob && of) << "frame " << k;
      EXPECT_EQ(ob->pose.T_world_rig(), of->pose.T_world_rig()) << "frame " << k;
      EXPECT_EQ(ob->pose.state(), of->pose.state()) << "frame " << k;
      EXPECT_EQ(ob->pose.map_version(), of->pose.map_version()) << "frame " << k;
    }
    EXPECT_EQ(rb["resume_rejected"], 1u);
    EXPECT_EQ(rb["resumed"], 0u);
    EXPECT_EQ(rb["frames_already_posed"], 0u);
    ASSERT_FALSE(rb.warnings.empty());
    EXPECT_NE(rb.warnings[0].find("not continued: the first frame 0"), std::string::npos) << rb.warnings[0];
    EXPECT_NE(rb.warnings[0].find("more than resume_max_gap_s"), std::string::npos) << rb.warnings[0];
  }
  OptimiserNode::Options o;
  o.resume_max_gap_s = 0;
  EXPECT_NE(o.validate().message().find("optimiser.resume_max_gap_s"), std::string::npos);
}

}  // namespace
}  // namespace omnislam::optimiser
