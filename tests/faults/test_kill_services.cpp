// Faults (issue #18): kill -9 of each service of a live pipeline in turn
// (deploy/launch/realtime.yaml through omnislam-launch, the replayer at the
// capture rate). For every service the test measures and prints how long
// the launcher took to start it again, when the next pose arrived and how
// many frames had no pose; it asserts the restart, that poses resume, that
// no frame is posed twice (no pose stamp twice, also after the optimiser's
// kill: the restarted optimiser continues from its state file), that the
// trajectory stays continuous across the optimiser's restart (a bound on
// the position jump, and not TRACKING_METRIC before it is sure again), and
// (the recorder killed) that the file is readable up to the cut and keeps
// every message the recorder had reported as recorded before it was killed.
#include <dirent.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include <Eigen/Core>

#include "common/transport/typed.hpp"
#include "tests/integration/pipeline_fixture.hpp"
#include "tests/transport/loopback.hpp"

namespace omnislam::faults {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using integration::kDeploy;

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omnislam_faults_" + name)).string();
}

/// 24 s of ladybug5 x0.25 at 6 Hz with a 32-beam LiDAR (144 frames), rendered once.
const std::string& sequence() {
  static const std::string dir = [] {
    const std::string d = tmp("seq_ladybug5_6hz");
    if (std::filesystem::exists(std::filesystem::path(d) / "rig.yaml")) return d;
    std::filesystem::remove_all(d);
    Child sim({OMNISLAM_SIMULATE, "--preset", "ladybug5", "--scale", "0.25", "--duration", "24", "--camera-rate",
               "6", "--trajectory", "loop", "--seed", "11", "--lidar-beams", "32", "--out", d},
              {}, d + ".log");
    EXPECT_EQ(sim.wait(600s), 0) << sim.output();
    return d;
  }();
  return dir;
}

/// The services of the launch: the children of the launcher, by pid, with their argv.
std::map<pid_t, std::vector<std::string>> children_of(pid_t parent) {
  std::map<pid_t, std::vector<std::string>> out;
  DIR* d = opendir("/proc");
  if (!d) return out;
  while (dirent* e = readdir(d)) {
    const pid_t pid = static_cast<pid_t>(std::atol(e->d_name));
    if (pid <= 0) continue;
    std::ifstream stat("/proc/" + std::string(e->d_name) + "/stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    // pid (comm) state ppid ...: comm may hold spaces, read after the last ')'
    const auto close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 1));
    char state = 0;
    long ppid = 0;
    if (!(rest >> state >> ppid) || ppid != parent || state == 'Z') continue;
    std::ifstream cmd("/proc/" + std::string(e->d_name) + "/cmdline");
    std::vector<std::string> argv;
    for (std::string a; std::getline(cmd, a, '\0');) argv.push_back(a);
    if (!argv.empty()) out[pid] = argv;
  }
  closedir(d);
  return out;
}

/// A service as the launch runs it: its executable and, for the trackers, the camera.
struct Victim {
  std::string name;  ///< as the launch file names it
  std::string exec;  ///< executable name
  std::string camera;  ///< --camera value, or empty
  bool matches(const std::vector<std::string>& argv) const {
    if (std::filesystem::path(argv[0]).filename() != exec) return false;
    if (camera.empty()) return true;
    for (std::size_t i = 0; i + 1 < argv.size(); ++i)
      if (argv[i] == "--camera") return argv[i + 1] == camera;
    return false;
  }
};

pid_t find_pid(pid_t launcher, const Victim& v, pid_t other_than = 0) {
  for (const auto& [pid, argv] : children_of(launcher))
    if (pid != other_than && v.matches(argv)) return pid;
  return 0;
}

/// What the test sees on the bus during the run.
struct Bus {
  std::mutex m;
  std::vector<std::pair<Clock::time_point, msg::RigPose>> poses;        // in arrival order
  std::vector<std::pair<Clock::time_point, msg::Health>> health;
  std::size_t pose_count() {
    std::lock_guard<std::mutex> l(m);
    return poses.size();
  }
};

struct LiveRun {
  Bus bus;  // first: outlives the subscribers that fill it
  std::string recording;
  std::unique_ptr<transport::Participant> part;
  std::unique_ptr<transport::Subscriber<msg::Health>> health_sub;
  std::unique_ptr<transport::Subscriber<msg::RigPose>> pose_sub;
  std::unique_ptr<Child> launch;

  LiveRun(int domain, const std::string& tag) {
    auto p = transport::create_participant(fixtures::loopback_config(transport::Backend::FastDds, domain));
    EXPECT_TRUE(p.ok()) << p.message();
    if (!p.ok()) return;
    part = std::move(*p);
    typename transport::Subscriber<msg::Health>::Options ho;
    ho.on_message = [this](msg::Health&& h) {
      std::lock_guard<std::mutex> l(bus.m);
      bus.health.emplace_back(Clock::now(), std::move(h));
    };
    auto hs = transport::Subscriber<msg::Health>::create(*part, topics::kHealth, "health", ho);
    typename transport::Subscriber<msg::RigPose>::Options po;
    po.on_message = [this](msg::RigPose&& r) {
      std::lock_guard<std::mutex> l(bus.m);
      bus.poses.emplace_back(Clock::now(), std::move(r));
    };
    auto ps = transport::Subscriber<msg::RigPose>::create(*part, topics::kRigPose, "state", po);
    EXPECT_TRUE(hs.ok() && ps.ok());
    if (!hs.ok() || !ps.ok()) return;
    health_sub = std::move(*hs);
    pose_sub = std::move(*ps);
    recording = tmp(tag + ".mcap");
    std::filesystem::remove(recording);
    launch = std::make_unique<Child>(
        std::vector<std::string>{OMNISLAM_LAUNCH, kDeploy + "/launch/realtime.yaml", "--dataset", sequence(), "--set",
                                 "recording=" + recording, "--status-every", "0", "--log-dir", tmp(tag + "_logs")},
        std::vector<std::string>{"OMNISLAM_DDS=fastdds", "OMNISLAM_DOMAIN_ID=" + std::to_string(domain)},
        tmp(tag + ".log"));
  }
  bool wait_for_poses(std::size_t n, std::chrono::seconds timeout) {
    const auto end = Clock::now() + timeout;
    while (bus.pose_count() < n && Clock::now() < end) std::this_thread::sleep_for(5ms);
    return bus.pose_count() >= n;
  }
};

/// Every RigPose of a recording in file order; `error` gets the reader's first error, if any.
std::vector<msg::RigPose> recorded_pose_list(const std::string& path, std::string* error, std::uint64_t* messages) {
  std::vector<msg::RigPose> out;
  *messages = 0;
  auto r = mcap::Reader::open(path);
  if (!r.ok()) {
    *error = r.message();
    return out;
  }
  while (true) {
    auto m = (*r)->next();
    if (!m.ok()) {
      *error = m.message();
      break;
    }
    if (!*m) break;
    ++*messages;
    const auto& ch = (*r)->channels().at((*m)->channel_id);
    if (ch.topic != topics::kRigPose) continue;
    auto p = msg::decode<msg::RigPose>((*m)->data, ch.topic);
    if (p.ok()) out.push_back(std::move(*p));
    else *error = p.message();
  }
  return out;
}

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

/// The position jump across the optimiser's restart beyond the rig's true motion, at most [m]: about twice the
/// largest measured, 0.044 m in 5 runs (docs/robustness.md, "Faults"; main: 32-45 m, a new world frame).
constexpr double kMaxOptimiserRestartJumpM = 0.1;

struct Recovery {
  std::string service;
  std::uint64_t last_seq_before = 0;  ///< the newest frame posed when it was killed
  double restart_s = -1;  ///< kill -> the new process exists
  double pose_s = -1;     ///< kill -> the first pose of a newer frame
  double ready_s = -1;    ///< kill -> the first pose that arrived after the new process had started
  Clock::time_point killed_at;
  std::optional<msg::RigPose> before, after;  ///< the last pose on the bus before the kill, the first after the restart
};

/// Ground-truth positions by exposure stamp (the simulator's TUM file).
std::map<std::int64_t, Eigen::Vector3d> ground_truth(const std::string& tum) {
  std::map<std::int64_t, Eigen::Vector3d> out;
  std::ifstream in(tum);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream l(line);
    std::string t;
    Eigen::Vector3d p;
    if (!(l >> t >> p.x() >> p.y() >> p.z())) continue;
    const auto dot = t.find('.');
    std::string frac = dot == std::string::npos ? "" : t.substr(dot + 1);
    frac.resize(9, '0');
    out[std::stoll(t.substr(0, dot)) * 1000000000LL + std::stoll(frac)] = p;
  }
  return out;
}

// The pipeline services, one after the other, each once it is running again
// and poses flow: tracker_0, depth_registration, budget_manager, pose_optimiser.
TEST(KillServices, EachPipelineServiceIsRestartedAndPosesResumeWithoutDuplicates) {
  ASSERT_FALSE(sequence().empty());
  LiveRun run(181, "kill_each");
  ASSERT_TRUE(run.launch && run.launch->started());
  const pid_t launcher = run.launch->pid();
  const std::vector<Victim> victims = {{"tracker_0", "omnislam-tracker", "0"},
                                       {"depth_registration", "omnislam-depth-registration", ""},
                                       {"budget_manager", "omnislam-budget-manager", ""},
                                       {"pose_optimiser", "omnislam-pose-optimiser", ""}};
  std::vector<Recovery> rec;
  // Tracking well established first (2 s of poses).
  ASSERT_TRUE(run.wait_for_poses(12, 120s)) << run.launch->output();
  for (const Victim& v : victims) {
    Recovery r;
    r.service = v.name;
    const pid_t old_pid = find_pid(launcher, v);
    ASSERT_GT(old_pid, 0) << "no process for " << v.name << "\n" << run.launch->output();
    std::size_t seen_before = 0;
    {
      std::lock_guard<std::mutex> l(run.bus.m);
      seen_before = run.bus.poses.size();
      if (seen_before) {
        r.last_seq_before = run.bus.poses.back().second.trace().frame_seq();
        r.before = run.bus.poses.back().second;
      }
    }
    const auto killed_at = Clock::now();
    r.killed_at = killed_at;
    ASSERT_EQ(::kill(old_pid, SIGKILL), 0);
    // The launcher starts it again (back-off 0.5 s in realtime.yaml).
    pid_t new_pid = 0;
    while (Clock::now() - killed_at < 15s && !(new_pid = find_pid(launcher, v, old_pid)))
      std::this_thread::sleep_for(2ms);
    const auto restarted_at = Clock::now();
    if (new_pid) r.restart_s = seconds(restarted_at - killed_at);
    // The first pose of a newer frame, and the first from the pipeline with the new process.
    while (new_pid && Clock::now() - killed_at < 20s && r.ready_s < 0) {
      {
        std::lock_guard<std::mutex> l(run.bus.m);
        for (std::size_t i = seen_before; i < run.bus.poses.size(); ++i) {
          const auto& [at, p] = run.bus.poses[i];
          if (p.trace().frame_seq() <= r.last_seq_before) continue;
          if (r.pose_s < 0) r.pose_s = seconds(at - killed_at);
          if (at > restarted_at) {
            r.ready_s = seconds(at - killed_at);
            r.after = p;
            break;
          }
        }
      }
      std::this_thread::sleep_for(5ms);
    }
    EXPECT_GT(new_pid, 0) << v.name << " not restarted within 15 s\n" << run.launch->output();
    EXPECT_GE(r.ready_s, 0) << "no pose within 20 s of killing " << v.name << "\n" << run.launch->output();
    // Let it settle (poses flowing again) before the next one.
    run.wait_for_poses(run.bus.pose_count() + 6, 30s);
    rec.push_back(r);
  }
  const int code = run.launch->wait(300s);
  const std::string out = run.launch->output();
  // Every service survived its kill: the launch ends as a clean one does.
  EXPECT_EQ(code, 0) << out;
  for (const Victim& v : victims)
    EXPECT_NE(out.find(v.name + " was killed by signal 9; restart 1/"), std::string::npos) << v.name << "\n" << out;

  std::string error;
  std::uint64_t messages = 0;
  const auto poses = recorded_pose_list(run.recording, &error, &messages);
  EXPECT_EQ(error, "") << run.recording;
  ASSERT_FALSE(poses.empty()) << out;
  // No pose stamp twice, in the recording or on the test's own reader. A
  // restarted pose optimiser gets the budget manager's transient-local
  // history (`state`, depth 10), frames its predecessor had posed; it must
  // skip them (its state file: docs/pose-optimiser.md, "Restart").
  std::uint64_t optimiser_kill = 0;
  for (const auto& r : rec)
    if (r.service == "pose_optimiser") optimiser_kill = r.last_seq_before;
  auto count_twice = [&](const std::vector<const msg::RigPose*>& list, const char* where) {
    std::map<std::int64_t, int> posed;
    for (const msg::RigPose* p : list) ++posed[p->trace().exposure_ns()];
    int twice = 0;
    for (const auto& [stamp_ns, n] : posed) {
      if (n < 2) continue;
      ++twice;
      ADD_FAILURE() << where << ": exposure " << stamp_ns << " ns posed " << n
                    << " times (the optimiser was killed at frame " << optimiser_kill << ")";
    }
    return twice;
  };
  std::vector<const msg::RigPose*> recorded, on_bus;
  for (const auto& p : poses) recorded.push_back(&p);
  {
    std::lock_guard<std::mutex> l(run.bus.m);
    for (const auto& [at, p] : run.bus.poses) on_bus.push_back(&p);
  }
  const int twice_recorded = count_twice(recorded, "recording");
  const int twice_on_bus = count_twice(on_bus, "test reader");
  std::printf("pose stamps posed twice: %d in the recording, %d on the test's reader (the optimiser was killed at "
              "frame %llu)\n",
              twice_recorded, twice_on_bus, static_cast<unsigned long long>(optimiser_kill));
  // Per kill, from the recording: frames without a pose until the next kill
  // (or the end), and how far the position jumped across the kill beyond what
  // the rig moved (a restarted optimiser that starts a new world frame jumps).
  const auto gt = ground_truth(sequence() + "/groundtruth_tum.txt");
  std::map<std::uint64_t, const msg::RigPose*> by_seq;
  for (const auto& p : poses) by_seq[p.trace().frame_seq()] = &p;
  auto position = [](const msg::RigPose& p) {
    return Eigen::Vector3d(p.T_world_rig().translation().x(), p.T_world_rig().translation().y(),
                           p.T_world_rig().translation().z());
  };
  auto truth = [&](const msg::RigPose& p) {
    auto it = gt.lower_bound(p.trace().exposure_ns() - 1000000);
    return it == gt.end() ? Eigen::Vector3d(NAN, NAN, NAN) : it->second;
  };
  for (std::size_t k = 0; k < rec.size(); ++k) {
    const std::uint64_t from = rec[k].last_seq_before;
    const std::uint64_t to = k + 1 < rec.size() ? rec[k + 1].last_seq_before : 24 * 6 - 1;
    int lost = 0;
    for (std::uint64_t f = from + 1; f <= to; ++f) lost += by_seq.count(f) == 0;
    double jump = NAN;
    if (rec[k].before && rec[k].after) {  // positions on the bus: the last before the kill, the first after
      const double moved = (position(*rec[k].after) - position(*rec[k].before)).norm();
      const double truly = (truth(*rec[k].after) - truth(*rec[k].before)).norm();
      jump = std::abs(moved - truly);
    }
    std::printf("kill -9 %-20s at frame %3llu: restarted after %.3f s; next pose after %.3f s, first with it running "
                "after %.3f s; %d of frames %llu..%llu without a pose; position jump across the kill %.3f m\n",
                rec[k].service.c_str(), static_cast<unsigned long long>(from), rec[k].restart_s, rec[k].pose_s,
                rec[k].ready_s, lost, static_cast<unsigned long long>(from + 1), static_cast<unsigned long long>(to),
                jump);
    if (rec[k].service == "pose_optimiser") {
      // The restarted optimiser continues the trajectory: its first pose is
      // anchored at the constant-velocity prediction from its predecessor's
      // last two published poses (a new world frame: 32-45 m).
      ASSERT_TRUE(rec[k].after);
      // A prediction over the outage: METRIC only when its uncertainty is
      // within the noise gate (guard_min_jump_m, 0.1 m by default), e.g. when
      // the history held frames newer than the last pose (an outage of one frame).
      const double sigma_m = std::sqrt(std::max({rec[k].after->covariance()[0], rec[k].after->covariance()[7],
                                                 rec[k].after->covariance()[14]}));
      if (rec[k].after->state() == msg::TRACKING_METRIC) {
        EXPECT_LT(sigma_m, 0.1) << "a METRIC pose the optimiser is not sure of";
      }
      // The jump: within kMaxOptimiserRestartJumpM, or, for a pose published
      // as not tracking (LOST, DEGRADED), within the 3 sigma its covariance
      // claims. (CI 2026-12-18: the new process came up only 3.3 s after the
      // kill, past the history's 10 frames; its first pose, frame k+11, was
      // LOST, the prediction over 1.8 s, 0.39 m off, sigma 12 km: the state
      // and covariance said what was known.)
      const bool claimed = rec[k].after->state() == msg::TRACKING_METRIC ||
                           rec[k].after->state() == msg::TRACKING_RELOCALISED;
      EXPECT_LT(jump, claimed ? kMaxOptimiserRestartJumpM : std::max(kMaxOptimiserRestartJumpM, 3.0 * sigma_m))
          << "the restarted optimiser's first pose jumps beyond what its state and covariance say";
      std::printf("first pose after the optimiser's restart: frame %llu, state %d, position sigma %.3f m\n",
                  static_cast<unsigned long long>(rec[k].after->trace().frame_seq()),
                  static_cast<int>(rec[k].after->state()), sigma_m);
    }
    RecordProperty(rec[k].service + "_restart_ms", static_cast<int>(rec[k].restart_s * 1000));
    RecordProperty(rec[k].service + "_frames_lost", lost);
  }
  std::fflush(stdout);
  // Poses resumed: the last frames are posed again, by a tracking optimiser.
  const auto& last = poses.back();
  std::printf("recording: %zu poses of %zu frames, last frame %llu in state %d\n", poses.size(),
              static_cast<std::size_t>(24 * 6), static_cast<unsigned long long>(last.trace().frame_seq()),
              static_cast<int>(last.state()));
  EXPECT_GE(last.trace().frame_seq(), 24 * 6 - 6u);
  EXPECT_TRUE(last.state() == msg::TRACKING_METRIC || last.state() == msg::TRACKING_DEGRADED)
      << "state " << static_cast<int>(last.state());
}

// The recorder killed: restart: never (a new run would truncate the file);
// the file must be readable up to the cut and hold every message the
// recorder had counted as recorded (its Health `messages`) before the kill.
TEST(KillServices, AKilledRecorderLeavesEveryMessageItHadRecorded) {
  ASSERT_FALSE(sequence().empty());
  LiveRun run(182, "kill_recorder");
  ASSERT_TRUE(run.launch && run.launch->started());
  const pid_t launcher = run.launch->pid();
  const Victim recorder{"recorder", "omnislam-record", ""};
  ASSERT_TRUE(run.wait_for_poses(30, 120s)) << run.launch->output();
  const pid_t pid = find_pid(launcher, recorder);
  ASSERT_GT(pid, 0) << run.launch->output();
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  const auto killed_at = Clock::now();
  std::uint64_t reported = 0;  // the recorder's last count before the kill
  std::size_t poses_seen = 0;
  std::set<std::uint64_t> received_early;  // poses the test had 0.5 s before the kill: the recorder too
  {
    std::lock_guard<std::mutex> l(run.bus.m);
    for (const auto& [at, h] : run.bus.health)
      if (at < killed_at && h.pid() == pid)
        for (const auto& c : h.counters())
          if (c.name().to_string() == "messages") reported = static_cast<std::uint64_t>(c.value());
    poses_seen = run.bus.poses.size();
    for (const auto& [at, p] : run.bus.poses)
      if (at < killed_at - 500ms) received_early.insert(p.trace().frame_seq());
  }
  const int code = run.launch->wait(300s);
  const std::string out = run.launch->output();
  EXPECT_NE(out.find("recorder was killed by signal 9 (not restarted)"), std::string::npos) << out;
  EXPECT_EQ(code, 1) << "a service failed and was not restarted: the launch says so\n" << out;
  std::string error;
  std::uint64_t messages = 0;
  const auto poses = recorded_pose_list(run.recording, &error, &messages);
  std::printf("recorder killed after %zu poses on the bus: its last Health counted %llu messages, the file holds "
              "%llu (%zu poses)%s%s\n",
              poses_seen, static_cast<unsigned long long>(reported), static_cast<unsigned long long>(messages),
              poses.size(), error.empty() ? "" : "; reader: ", error.c_str());
  ASSERT_GT(reported, 0u) << "no Health with a message count from the recorder\n" << out;
  EXPECT_GE(messages, reported) << "messages recorded before the kill are missing from " << run.recording;
  std::set<std::uint64_t> in_file;
  for (const auto& p : poses) in_file.insert(p.trace().frame_seq());
  int missing = 0;
  for (std::uint64_t f : received_early)
    if (!in_file.count(f) && ++missing <= 5) ADD_FAILURE() << "frame " << f << "'s pose (on the bus 0.5 s before the kill) is not in the file";
  std::printf("poses on the bus until 0.5 s before the kill: %zu, missing from the file: %d\n", received_early.size(),
              missing);
  EXPECT_FALSE(received_early.empty());
}

}  // namespace
}  // namespace omnislam::faults
