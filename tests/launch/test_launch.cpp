// The launcher: launch-file expansion and errors, and the supervisor driving
// real child processes (/bin/sh scripts): prefixed logs, restarts with
// back-off, giving up, ends_launch (and its end_delay_s), stop with SIGTERM
// then SIGKILL, CPU seconds and peak RSS per child (wait4 + VmHWM).
#include <gtest/gtest.h>

#include <time.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "common/camera/default_cameras.hpp"
#include "common/camera/pinhole_radtan.hpp"
#include "common/camera/rig_io.hpp"
#include "common/core/subprocess.hpp"
#include "common/transport/service.hpp"
#include "tools/launch/health_watch.hpp"
#include "tools/launch/launch_file.hpp"
#include "tools/launch/progress_watch.hpp"
#include "common/dataset/contract_mcap.hpp"
#include "common/eval/trajectory_io.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/transport/topics.hpp"
#include "tools/launch/supervisor.hpp"
#include "tools/launch/usage_report.hpp"

using namespace omnislam;
using namespace omnislam::launch;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

// This test executable doubles as a child with a known cost: with
// OMNISLAM_TEST_BURN_CPU_MS set it touches OMNISLAM_TEST_ALLOC_MIB MiB, burns
// that much CPU time (its own clock, so a busy machine only makes it slower)
// and exits 0 before any test runs.
[[maybe_unused]] const bool burn_child = [] {
  const char* burn = std::getenv("OMNISLAM_TEST_BURN_CPU_MS");
  if (!burn) return false;
  const char* alloc = std::getenv("OMNISLAM_TEST_ALLOC_MIB");
  const std::size_t bytes = static_cast<std::size_t>(alloc ? std::atol(alloc) : 0) << 20;
  std::vector<char> block(bytes);
  for (std::size_t i = 0; i < block.size(); i += 4096) block[i] = static_cast<char>(i);
  const std::int64_t target_ns = std::atoll(burn) * 1000000LL;
  volatile std::uint64_t x = 0;
  while (true) {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    if (t.tv_sec * 1000000000LL + t.tv_nsec >= target_ns) break;
    for (int i = 0; i < 100000; ++i) x = x + static_cast<std::uint64_t>(i) * 2654435761u;
  }
  std::_Exit(block.empty() || block[4096 % block.size()] >= 0 ? 0 : 1);
}();

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("omnislam_test_launch_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

LaunchPlan plan_of(const std::string& yaml, LaunchContext ctx = {}) {
  auto p = parse_launch_yaml(yaml, "test.yaml", ctx);
  EXPECT_TRUE(p.ok()) << p.message();
  return p.ok() ? *p : LaunchPlan{};
}

struct RunResult {
  int code;
  std::string out;
  std::vector<ServiceStatus> status;
};

RunResult run_plan(const LaunchPlan& plan, std::function<void()> tick = {},
                   std::function<bool(const ServiceStatus&)> is_ready = {}) {
  transport::clear_stop_request();
  std::ostringstream out;
  SupervisorOptions o;
  o.out = &out;
  o.is_ready = std::move(is_ready);
  Supervisor s(plan, o);
  auto r = s.resolve();
  EXPECT_TRUE(r.ok()) << r.message();
  const int code = s.run(tick);
  return {code, out.str(), s.status()};
}

}  // namespace

TEST(LaunchFile, PerCameraServicesAreExpandedAndLidarOnlyServicesFollowTheRig) {
  const std::string yaml = R"(
vars: {record: "true", dataset: /default/ignored, tracker_config: "${launch_dir}/../tracker.yaml"}
launch:
  transport_config: ${launch_dir}/t.yaml
services:
  - name: replayer
    exec: omnislam-sensor-replayer
    args: [--dataset, "${dataset}", --config, "${tracker_config}"]
    ends_launch: true
    restart: never
  - name: tracker_{camera}
    exec: omnislam-tracker
    args: [--camera, "{camera}", --of, "${num_cameras}", --lidar, "${lidar}"]
    per_camera: true
  - name: depth
    exec: omnislam-depth-registration
    when: lidar
  - name: recorder
    exec: omnislam-record
    when: ${record}
)";
  LaunchContext ctx;
  ctx.num_cameras = 3;
  ctx.has_lidar = false;
  ctx.launch_dir = "/deploy";
  ctx.vars = {{"dataset", "/data/seq1"}, {"record", "false"}};  // --set wins over vars:
  LaunchPlan p = plan_of(yaml, ctx);
  ASSERT_EQ(p.services.size(), 4u);
  EXPECT_EQ(p.transport_config, "/deploy/t.yaml");
  // A variable's default may name the launch file's folder.
  EXPECT_EQ(p.services[0].args,
            (std::vector<std::string>{"--dataset", "/data/seq1", "--config", "/deploy/../tracker.yaml"}));
  EXPECT_TRUE(p.services[0].ends_launch);
  EXPECT_EQ(p.services[0].restart.mode, RestartPolicy::Mode::never);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(p.services[1 + c].name, "tracker_" + std::to_string(c));
    EXPECT_EQ(p.services[1 + c].args,
              (std::vector<std::string>{"--camera", std::to_string(c), "--of", "3", "--lidar", "false"}));
  }
  ctx.has_lidar = true;
  ctx.vars.erase("record");  // the default of vars: applies
  LaunchPlan q = plan_of(yaml, ctx);
  ASSERT_EQ(q.services.size(), 6u);
  EXPECT_EQ(q.services[1].args.back(), "true");
  EXPECT_EQ(q.services[4].name, "depth");
  EXPECT_EQ(q.services[5].name, "recorder");
}

TEST(LaunchFile, ErrorsNameTheServiceAndTheKey) {
  LaunchContext ctx;
  auto expect_error = [&](const std::string& yaml, std::vector<std::string> words) {
    auto p = parse_launch_yaml(yaml, "bad.yaml", ctx);
    ASSERT_FALSE(p.ok()) << yaml;
    for (const auto& w : words) EXPECT_NE(p.message().find(w), std::string::npos) << p.message();
  };
  expect_error("services:\n  - name: a\n    exec: x\n    args: [\"${nope}\"]\n",
               {"bad.yaml", "'a'", "args[0]", "${nope}", "--set nope="});
  expect_error("services:\n  - name: a\n    exec: x\n    restrat: never\n", {"'a'", "unknown key 'restrat'"});
  expect_error("services:\n  - name: a\n    exec: x\n    restart: sometimes\n", {"'a'", "restart", "sometimes"});
  expect_error("services:\n  - name: a\n    exec: x\n  - name: a\n    exec: y\n", {"duplicate service name 'a'"});
  expect_error("services:\n  - name: t_{camera}\n    exec: x\n    per_camera: true\n", {"no cameras", "--rig"});
  expect_error("services:\n  - name: a\n    exec: x\n    args: [\"{camera}\"]\n", {"only allowed in per_camera"});
  expect_error("services:\n  - name: a\n    exec: x\n    restart: {max_restarts: -1}\n", {"max_restarts"});
  expect_error("services: [\n", {"bad.yaml", "not valid YAML"});
  expect_error("launch: {stop_grace_s: 0}\nservices:\n  - {name: a, exec: x}\n", {"stop_grace_s", "> 0"});
  expect_error("services: []\n", {"non-empty"});
}

TEST(Supervisor, UnknownExecutableIsAnErrorNamingTheService) {
  LaunchPlan p = plan_of("services:\n  - {name: ghost, exec: omnislam-no-such-service}\n");
  Supervisor s(p, {});
  auto r = s.resolve();
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("ghost"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("omnislam-no-such-service"), std::string::npos) << r.message();
}

TEST(Supervisor, OutputLinesArePrefixedByServiceAndEnvironmentIsPassed) {
  LaunchPlan p = plan_of(R"(
env: {GREETING: hello}
services:
  - name: talker
    exec: /bin/sh
    args: [-c, "echo \"$GREETING from $WHO\"; echo to-stderr >&2; printf no-newline"]
    env: {WHO: talker}
    restart: never
)");
  RunResult r = run_plan(p);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("[talker] hello from talker\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[talker] to-stderr\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[talker] no-newline\n"), std::string::npos) << r.out;
}

TEST(Supervisor, CrashedServiceIsRestartedWithBackoffUntilItRuns) {
  const fs::path dir = temp_dir("restart");
  const std::string counter = (dir / "count").string();
  // Fails twice (exit 3), then succeeds.
  LaunchPlan p = plan_of("services:\n  - name: flaky\n    exec: /bin/sh\n    args: [-c, \"n=$(cat " + counter +
                         " 2>/dev/null || echo 0); echo $((n+1)) > " + counter +
                         "; echo run $n; [ $n -ge 2 ] && exit 0 || exit 3\"]\n"
                         "    restart: {mode: on-failure, max_restarts: 5, backoff_initial_s: 0.1, backoff_max_s: 0.2}\n");
  const auto t0 = std::chrono::steady_clock::now();
  RunResult r = run_plan(p);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.code, 0) << r.out;
  ASSERT_EQ(r.status.size(), 1u);
  EXPECT_EQ(r.status[0].restarts, 2);
  EXPECT_EQ(r.status[0].state, ServiceStatus::State::exited);
  EXPECT_NE(r.out.find("[flaky] run 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("restart 1/5 in 0.1 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("restart 2/5 in 0.2 s"), std::string::npos) << r.out;
  EXPECT_GE(s, 0.3);  // the back-off was waited (0.1 + 0.2 s), not skipped
  fs::remove_all(dir);
}

TEST(Supervisor, GivesUpAfterMaxRestartsAndReportsFailure) {
  LaunchPlan p = plan_of(
      "services:\n  - name: broken\n    exec: /bin/sh\n    args: [-c, \"exit 7\"]\n"
      "    restart: {max_restarts: 2, backoff_initial_s: 0.01}\n");
  RunResult r = run_plan(p);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.status[0].state, ServiceStatus::State::failed);
  EXPECT_EQ(r.status[0].restarts, 2);
  EXPECT_EQ(r.status[0].last_exit, 7);
  EXPECT_NE(r.out.find("gave up after 2 restarts"), std::string::npos) << r.out;
}

TEST(Supervisor, EndsLaunchServiceStopsTheOthersAndAnIgnoringOneIsKilled) {
  LaunchPlan p = plan_of(R"(
launch: {stop_grace_s: 0.5}
services:
  - {name: worker, exec: /bin/sleep, args: ["30"]}
  - {name: stubborn, exec: /bin/sh, args: [-c, "trap '' TERM; echo ready; while true; do sleep 0.05; done"]}
  - {name: replay, exec: /bin/sh, args: [-c, "sleep 0.5; echo replay done"], ends_launch: true, restart: never}
)");
  const auto t0 = std::chrono::steady_clock::now();
  RunResult r = run_plan(p);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_LT(s, 10.0) << r.out;  // not the 30 s of the sleeper
  EXPECT_NE(r.out.find("[  replay] replay done"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("worker was killed by signal 15"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stubborn did not stop within"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stubborn was killed by signal 9"), std::string::npos) << r.out;
  for (const auto& st : r.status) EXPECT_EQ(st.pid, -1) << st.name;
}

// A start_when_ready service waits until every other running service is
// ready (here: the predicate says so once the worker has been asked about 5
// times), or until ready_timeout_s, then starts with a warning.
TEST(Supervisor, StartWhenReadyWaitsForTheOthersOrItsTimeout) {
  LaunchPlan p = plan_of(R"(
services:
  - {name: worker, exec: /bin/sleep, args: ["30"]}
  - {name: replay, exec: /bin/sh, args: [-c, "echo replay runs"], ends_launch: true, restart: never,
     start_when_ready: true}
)");
  int asked = 0;
  RunResult r = run_plan(p, {}, [&](const ServiceStatus& s) {
    EXPECT_EQ(s.name, "worker");
    return ++asked >= 5;
  });
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_GE(asked, 5);
  const auto ready_at = r.out.find("replay: every other service is ready");
  const auto runs_at = r.out.find("replay runs");
  ASSERT_NE(ready_at, std::string::npos) << r.out;
  ASSERT_NE(runs_at, std::string::npos) << r.out;
  EXPECT_LT(ready_at, runs_at) << r.out;

  LaunchPlan q = plan_of(R"(
services:
  - {name: mute, exec: /bin/sleep, args: ["30"]}
  - {name: replay, exec: /bin/sh, args: [-c, "echo replay runs"], ends_launch: true, restart: never,
     start_when_ready: true, ready_timeout_s: 0.3}
)");
  RunResult t = run_plan(q, {}, [](const ServiceStatus&) { return false; });
  EXPECT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("warning: starting replay after 0.3 s although not ready: mute"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("replay runs"), std::string::npos) << t.out;
}

// resume_when_ready: the service runs at once (a paused replayer publishing
// the calibration the others wait for) and gets SIGUSR1 once they are ready.
TEST(Supervisor, ResumeWhenReadySignalsTheServiceOnceTheOthersAreReady) {
  LaunchPlan p = plan_of(R"(
services:
  - {name: worker, exec: /bin/sleep, args: ["30"]}
  - {name: replay, exec: /bin/sh, ends_launch: true, restart: never, resume_when_ready: true,
     args: [-c, "trap 'echo resumed; exit 0' USR1; echo paused; while true; do sleep 0.02; done"]}
)");
  int asked = 0;
  RunResult r = run_plan(p, {}, [&](const ServiceStatus& s) {
    EXPECT_EQ(s.name, "worker");
    return ++asked >= 5;
  });
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_GE(asked, 5);
  const auto paused_at = r.out.find("[replay] paused");
  const auto ready_at = r.out.find("replay: every other service is ready: resuming it (SIGUSR1)");
  const auto resumed_at = r.out.find("[replay] resumed");
  ASSERT_NE(paused_at, std::string::npos) << r.out;
  ASSERT_NE(ready_at, std::string::npos) << r.out;
  ASSERT_NE(resumed_at, std::string::npos) << r.out;
  EXPECT_LT(ready_at, resumed_at) << r.out;
}

TEST(Supervisor, StopRequestTerminatesEverythingWithCode130AndNoRestart) {
  LaunchPlan p = plan_of(
      "services:\n  - {name: a, exec: /bin/sleep, args: [\"30\"], restart: always}\n"
      "  - {name: b, exec: /bin/sleep, args: [\"30\"], start_delay_s: 60}\n");
  int ticks = 0;
  RunResult r = run_plan(p, [&] {
    if (++ticks == 3) transport::request_stop();
  });
  EXPECT_EQ(r.code, 130) << r.out;
  EXPECT_EQ(r.status[0].restarts, 0) << r.out;
  EXPECT_EQ(r.status[1].pid, -1);  // the delayed one never started
  EXPECT_EQ(r.out.find("started b"), std::string::npos) << r.out;
  transport::clear_stop_request();
}

TEST(LaunchTool, SigtermToTheLauncherStopsItsServicesCleanly) {
  const fs::path dir = temp_dir("tool");
  const fs::path file = dir / "launch.yaml";
  std::ofstream(file) << "services:\n"
                         "  - name: sleeper_{camera}\n    exec: /bin/sleep\n    args: [\"30\"]\n    per_camera: true\n";
  Child launcher({OMNISLAM_LAUNCH_EXE, file.string(), "--cameras", "2", "--no-health", "--log-dir",
                  (dir / "logs").string()},
                 {}, (dir / "out.txt").string());
  ASSERT_TRUE(launcher.started());
  EXPECT_TRUE(wait_for_output(launcher, "started sleeper_1", 10s)) << launcher.output();
  launcher.terminate();
  EXPECT_EQ(launcher.wait(20s), 130) << launcher.output();
  const std::string out = launcher.output();
  EXPECT_NE(out.find("sleeper_0 was killed by signal 15"), std::string::npos) << out;
  EXPECT_NE(out.find("sleeper_1 was killed by signal 15"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir / "logs" / "sleeper_0.log"));
  fs::remove_all(dir);
}

TEST(LaunchTool, TheRigOfTheDatasetDecidesCamerasAndLidarServices) {
  const fs::path dir = temp_dir("rig");
  fs::create_directories(dir / "seq");
  Rig rig;  // two cameras and a LiDAR, written by common/camera/rig_io
  for (int i = 0; i < 2; ++i) {
    RigCamera c;
    c.name = "cam" + std::to_string(i);
    c.camera = make_default_camera<PinholeRadtan<double>>();
    rig.cameras.push_back(c);
  }
  rig.lidar = RigLidar{"lidar0", Eigen::Isometry3d::Identity()};
  ASSERT_TRUE(write_rig_yaml(rig, (dir / "seq" / "rig.yaml").string()).ok());
  std::ofstream(dir / "l.yaml") << "services:\n  - name: t_{camera}\n    exec: /bin/true\n    per_camera: true\n"
                                   "  - {name: depth, exec: /bin/true, when: lidar}\n";
  auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> argv = {OMNISLAM_LAUNCH_EXE, (dir / "l.yaml").string(), "--dataset",
                                     (dir / "seq").string(), "--dry-run"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    Child c(argv, {}, (dir / "out.txt").string());
    EXPECT_EQ(c.wait(20s), 0) << c.output();
    return c.output();
  };
  const std::string with_rig = run({});
  EXPECT_NE(with_rig.find("t_1: /bin/true"), std::string::npos) << with_rig;
  EXPECT_EQ(with_rig.find("t_2:"), std::string::npos) << with_rig;
  EXPECT_NE(with_rig.find("depth: /bin/true"), std::string::npos) << with_rig;  // the rig has a LiDAR
  EXPECT_EQ(run({"--no-lidar"}).find("depth:"), std::string::npos);
  EXPECT_NE(run({"--cameras", "3"}).find("t_2:"), std::string::npos);

  // An MCAP has no rig.yaml beside it: the calibration at the start of the data decides.
  rig.cameras.pop_back();
  rig.lidar.reset();
  {
    auto w = dataset::ContractMcapWriter::open((dir / "run.mcap").string());
    ASSERT_TRUE(w.ok()) << w.message();
    ASSERT_TRUE((*w)->write(topics::kRigCalibration, msg::to_msg(rig, "one_cam", 1), 1).ok());
    ASSERT_TRUE((*w)->close().ok());
  }
  Child c({OMNISLAM_LAUNCH_EXE, (dir / "l.yaml").string(), "--dataset", (dir / "run.mcap").string(), "--dry-run"}, {},
          (dir / "mcap.txt").string());
  EXPECT_EQ(c.wait(20s), 0) << c.output();
  EXPECT_NE(c.output().find("t_0: /bin/true"), std::string::npos) << c.output();
  EXPECT_EQ(c.output().find("t_1:"), std::string::npos) << c.output();
  EXPECT_EQ(c.output().find("depth:"), std::string::npos) << c.output();  // no LiDAR in that calibration
  fs::remove_all(dir);
}

TEST(LaunchTool, DryRunPrintsTheExpandedCommandsAndBadFilesFailWithTheirName) {
  const fs::path dir = temp_dir("dry");
  std::ofstream(dir / "ok.yaml") << "launch: {transport_config: cfg.yaml}\n"
                                    "services:\n  - name: t_{camera}\n    exec: /bin/true\n    args: [\"{camera}\"]\n    per_camera: true\n";
  std::ofstream(dir / "bad.yaml") << "services:\n  - {name: t, exec: /bin/true, bogus: 1}\n";
  Child dry({OMNISLAM_LAUNCH_EXE, (dir / "ok.yaml").string(), "--cameras", "2", "--dry-run"}, {},
            (dir / "dry.txt").string());
  EXPECT_EQ(dry.wait(20s), 0);
  EXPECT_EQ(dry.output(), "t_0: /bin/true 0 --config cfg.yaml\nt_1: /bin/true 1 --config cfg.yaml\n");
  Child bad({OMNISLAM_LAUNCH_EXE, (dir / "bad.yaml").string(), "--dry-run"}, {}, (dir / "bad.txt").string());
  EXPECT_EQ(bad.wait(20s), 2);
  EXPECT_NE(bad.output().find("bad.yaml"), std::string::npos) << bad.output();
  EXPECT_NE(bad.output().find("bogus"), std::string::npos) << bad.output();
  fs::remove_all(dir);
}

TEST(LaunchTool, TheDeployLaunchFilesRunTheLiveViewOnlyWhenAsked) {
  const fs::path dir = temp_dir("live");
  for (const char* file : {"pipeline.yaml", "realtime.yaml"}) {
    auto dry = [&](std::vector<std::string> extra) {
      std::vector<std::string> argv = {OMNISLAM_LAUNCH_EXE, std::string(OMNISLAM_DEPLOY_DIR) + "/launch/" + file,
                                       "--cameras", "2", "--no-lidar", "--set", "dataset=d", "--set", "recording=r",
                                       "--dry-run"};
      argv.insert(argv.end(), extra.begin(), extra.end());
      Child c(argv, {}, (dir / "out.txt").string());
      EXPECT_EQ(c.wait(20s), 0) << file << ": " << c.output();
      return c.output();
    };
    const std::string plain = dry({});
    EXPECT_NE(plain.find("replayer: omnislam-sensor-replayer"), std::string::npos) << file << ": " << plain;
    EXPECT_EQ(plain.find("live_bridge"), std::string::npos) << file << ": " << plain;
    const std::string live = dry({"--set", "live_view=true"});
    EXPECT_NE(live.find("live_bridge: omnislam-live-bridge --port 8765 --bind 127.0.0.1 --ground-truth \n"),
              std::string::npos)
        << file << ": " << live;  // an empty --ground-truth: none
    const std::string other = dry({"--set", "live_view=true", "--set", "live_port=0", "--set", "live_bind=0.0.0.0",
                                   "--set", "live_ground_truth=/data/gt.txt"});
    EXPECT_NE(other.find("live_bridge: omnislam-live-bridge --port 0 --bind 0.0.0.0 --ground-truth /data/gt.txt\n"),
              std::string::npos)
        << file << ": " << other;
    Child bad({OMNISLAM_LAUNCH_EXE, std::string(OMNISLAM_DEPLOY_DIR) + "/launch/" + file, "--cameras", "2",
               "--set", "dataset=d", "--set", "recording=r", "--set", "live_view=maybe", "--dry-run"},
              {}, (dir / "bad.txt").string());
    EXPECT_EQ(bad.wait(20s), 2) << bad.output();
    EXPECT_NE(bad.output().find("maybe"), std::string::npos) << bad.output();
  }
  fs::remove_all(dir);
}

// The launcher's transport options are the whole system's: --config
// replaces the launch file's transport_config for every service, --dds and
// --domain reach them as OMNISLAM_DDS / OMNISLAM_DOMAIN_ID; a launch file
// without transport_config passes no --config (the default profile).
TEST(LaunchTool, TransportOptionsOfTheLauncherReachEveryService) {
  const fs::path dir = temp_dir("transport");
  std::ofstream(dir / "named.yaml") << "launch: {transport_config: cfg.yaml}\n"
                                       "services:\n  - {name: t, exec: /bin/true}\n";
  Child dry({OMNISLAM_LAUNCH_EXE, (dir / "named.yaml").string(), "--dry-run", "--config", (dir / "other.yaml").string()},
            {}, (dir / "dry.txt").string());
  EXPECT_EQ(dry.wait(20s), 0);
  EXPECT_EQ(dry.output(), "t: /bin/true --config " + (dir / "other.yaml").string() + "\n");
  // $1 is what follows "--config" when the launcher passes one.
  std::ofstream(dir / "plain.yaml")
      << "services:\n  - name: e\n    exec: /bin/sh\n"
         "    args: [-c, 'echo \"dds=$OMNISLAM_DDS domain=$OMNISLAM_DOMAIN_ID config=$1.\"']\n"
         "    ends_launch: true\n    restart: never\n";
  Child bare({OMNISLAM_LAUNCH_EXE, (dir / "plain.yaml").string(), "--no-health", "--no-usage"},
             {}, (dir / "bare.txt").string());
  EXPECT_EQ(bare.wait(20s), 0) << bare.output();
  EXPECT_NE(bare.output().find(" config=."), std::string::npos) << bare.output();
  Child set({OMNISLAM_LAUNCH_EXE, (dir / "plain.yaml").string(), "--no-health", "--no-usage", "--dds", "cyclone",
             "--domain", "157", "--config", (dir / "other.yaml").string()},
            {}, (dir / "set.txt").string());
  EXPECT_EQ(set.wait(20s), 0) << set.output();
  EXPECT_NE(set.output().find("dds=cyclone domain=157 config=" + (dir / "other.yaml").string() + "."), std::string::npos)
      << set.output();
  fs::remove_all(dir);
}

TEST(HealthWatch, MatchesHealthToLaunchedServicesByPidAndFlagsSilentOnes) {
  const std::string deploy = OMNISLAM_DEPLOY_DIR;
  auto make = [&](transport::Backend b) {
    transport::TransportConfig c;
    c.backend = b;
    c.domain_id = 43;
    c.fastdds_profiles_file = deploy + "/fastdds/loopback-udp.xml";
    c.fastdds_participant_profile = "omnislam";
    c.cyclonedds_config = deploy + "/cyclonedds/loopback.xml";
    c.qos_profiles_file = deploy + "/qos_profiles.yaml";
    auto p = transport::create_participant(c);
    EXPECT_TRUE(p.ok()) << p.message();
    return std::move(*p);
  };
  auto reporter_side = make(transport::Backend::FastDds);
  auto watch_side = make(transport::Backend::Cyclone);
  auto watch = HealthWatch::create(*watch_side);
  ASSERT_TRUE(watch.ok()) << watch.message();
  auto reporter = transport::HealthReporter::create(*reporter_side, "tracker0");
  ASSERT_TRUE(reporter.ok()) << reporter.message();
  (*reporter)->set_state(msg::SERVICE_OK);
  (*reporter)->set("frames_in", 42);
  (*reporter)->report_error("cam/0/image: wrong size");

  ServiceStatus me;
  me.name = "tracker_0";
  me.pid = getpid();  // the reporter lives in this process
  me.state = ServiceStatus::State::running;
  ServiceStatus other = me;
  other.name = "mute";
  other.pid = 999999;
  const auto end = std::chrono::steady_clock::now() + 15s;
  while (!(*watch)->of_pid(getpid()) && std::chrono::steady_clock::now() < end) {
    (void)(*reporter)->publish();
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE((*watch)->of_pid(getpid()).has_value());
  const std::string table = (*watch)->table({me, other});
  EXPECT_NE(table.find("tracker_0"), std::string::npos) << table;
  EXPECT_NE(table.find("frames_in=42"), std::string::npos) << table;
  EXPECT_NE(table.find("wrong size"), std::string::npos) << table;
  EXPECT_NE(table.find("mute"), std::string::npos) << table;
  EXPECT_NE(table.find("health: none yet"), std::string::npos) << table;
  (void)(*watch)->silent({me, other}, 0.2);  // first sight starts the clock
  std::this_thread::sleep_for(400ms);
  (void)(*reporter)->publish();
  std::this_thread::sleep_for(100ms);
  const auto silent = (*watch)->silent({me, other}, 0.3);
  ASSERT_EQ(silent.size(), 1u);
  EXPECT_EQ(silent[0], "mute");
}

// The progress line counts the poses against the dataset's frames and shows
// the start-aligned error against a reference: the estimate here lives in a
// world frame rotated and shifted from the reference's and drifts 0.25 m
// per frame along x, so the error after frame k is 0.25 k (closed form).
TEST(ProgressWatch, CountsPosesAgainstTheTotalAndShowsTheStartAlignedError) {
  const std::string deploy = OMNISLAM_DEPLOY_DIR;
  transport::TransportConfig c;
  c.backend = transport::Backend::FastDds;
  c.domain_id = 130;
  c.fastdds_profiles_file = deploy + "/fastdds/loopback-udp.xml";
  c.fastdds_participant_profile = "omnislam";
  c.cyclonedds_config = deploy + "/cyclonedds/loopback.xml";
  c.qos_profiles_file = deploy + "/qos_profiles.yaml";
  auto part = transport::create_participant(c);
  ASSERT_TRUE(part.ok()) << part.message();

  // A dataset folder with 10 frames and its ground truth.
  const auto dir = std::filesystem::path(::testing::TempDir()) / "omnislam_progress";
  std::filesystem::create_directories(dir / "mav0" / "cam0");
  {
    std::ofstream csv(dir / "mav0" / "cam0" / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int k = 0; k < 10; ++k) csv << 1000000000LL * (k + 1) << "," << k << ".png\n";
  }
  const Eigen::Isometry3d T_ref_est = Eigen::Translation3d(5, -2, 1) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ());
  {
    std::ofstream gt(dir / "groundtruth_tum.txt");
    for (int k = 0; k < 10; ++k) gt << (k + 1) << ".0 " << 5 + k << " -2 1 0 0 " << std::sin(0.35) << " " << std::cos(0.35) << "\n";
  }
  EXPECT_EQ(ProgressWatch::count_frames(dir.string()), 10u);
  const std::string gt_path = ProgressWatch::default_ground_truth(dir.string());
  ASSERT_FALSE(gt_path.empty());
  auto f = eval::detect_format(gt_path);
  ASSERT_TRUE(f.ok());
  auto gt = eval::read_trajectory(gt_path, *f);
  ASSERT_TRUE(gt.ok()) << gt.message();
  auto watch = ProgressWatch::create(**part, 10, std::move(*gt));
  ASSERT_TRUE(watch.ok()) << watch.message();
  EXPECT_TRUE((*watch)->line().empty());

  auto pub = transport::Publisher<msg::RigPose>::create(**part, topics::kRigPose, "state");
  ASSERT_TRUE(pub.ok());
  ASSERT_TRUE((*pub)->wait_for_readers(1, 10s));
  for (int k = 0; k < 4; ++k) {
    // Reference at frame k: (5 + k, -2, 1), yaw 0.7. Estimate: the reference
    // mapped into the estimate's world, plus 0.25 k m of drift along the reference's x.
    Eigen::Isometry3d T_ref = Eigen::Translation3d(5 + k, -2, 1) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ());
    T_ref.translation().x() += 0.25 * k;
    const Eigen::Isometry3d T_est = T_ref_est.inverse() * T_ref;
    msg::RigPose p;
    p.trace().exposure_ns(1000000000LL * (k + 1));
    p.trace().frame_seq(k);
    p.T_world_rig(msg::to_msg(T_est));
    p.state(msg::TRACKING_METRIC);
    p.num_inliers(300);
    ASSERT_TRUE((*pub)->publish(p));
  }
  const auto end = std::chrono::steady_clock::now() + 10s;
  while ((*watch)->poses() < 4 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
  const std::string line = (*watch)->line();
  EXPECT_NE(line.find("4/10 frames (40 %)"), std::string::npos) << line;
  EXPECT_NE(line.find("pose error 0.750 m"), std::string::npos) << line;
  EXPECT_NE(line.find("METRIC"), std::string::npos) << line;
}

TEST(SupervisorUsage, CpuSecondsAndPeakRssOfEachChildAreReported) {
  // The launcher (this process) holds a large peak of its own: a child must
  // not inherit it in its report (ru_maxrss after a vfork'd exec, see ServiceUsage).
  std::vector<char> own(160u << 20);
  for (std::size_t i = 0; i < own.size(); i += 4096) own[i] = 1;
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  LaunchPlan p = plan_of("services:\n"
                         "  - name: burner\n    exec: " + self + "\n    restart: never\n"
                         "    env: {OMNISLAM_TEST_BURN_CPU_MS: \"800\", OMNISLAM_TEST_ALLOC_MIB: \"96\"}\n"
                         "  - name: idle\n    exec: /bin/sh\n    args: [-c, \"sleep 0.6\"]\n    restart: never\n");
  const RunResult r = run_plan(p);
  EXPECT_EQ(r.code, 0) << r.out;
  ASSERT_EQ(r.status.size(), 2u);
  const ServiceUsage& burner = r.status[0].usage;
  EXPECT_EQ(burner.runs, 1);
  EXPECT_EQ(burner.ended_runs, 1);
  EXPECT_GT(burner.cpu_s(), 0.7) << r.out;  // 0.8 s burnt, plus start-up
  EXPECT_LT(burner.cpu_s(), 5.0) << r.out;
  EXPECT_GT(burner.user_cpu_s, 0.3);
  EXPECT_GE(burner.peak_rss_kib, 96 * 1024) << r.out;
  EXPECT_LT(burner.peak_rss_kib, 150 * 1024) << "the launcher's own 160 MiB peak leaked into the child's";
  EXPECT_GT(burner.wall_s, 0.0);
  const ServiceUsage& idle = r.status[1].usage;
  EXPECT_EQ(idle.ended_runs, 1);
  EXPECT_GE(idle.cpu_s(), 0.0);
  EXPECT_LT(idle.cpu_s(), 0.5);
  EXPECT_GT(idle.peak_rss_kib, 0);
  EXPECT_LT(idle.peak_rss_kib, 64 * 1024);

  LauncherUsage launcher = self_usage();
  launcher.wall_s = 1;
  const std::string table = usage_table(r.status, launcher);
  EXPECT_NE(table.find("burner"), std::string::npos) << table;
  EXPECT_NE(table.find("services total"), std::string::npos) << table;
  EXPECT_NE(table.find("peak_rss_mib"), std::string::npos) << table;
  const auto j = usage_json(r.status, launcher);
  ASSERT_EQ(j.at("services").size(), 2u);
  EXPECT_EQ(j.at("services")[0].at("name"), "burner");
  EXPECT_NEAR(j.at("services")[0].at("cpu_s").get<double>(), burner.cpu_s(), 1e-9);
  EXPECT_NEAR(j.at("total").at("cpu_s").get<double>(), burner.cpu_s() + idle.cpu_s(), 1e-9);
  EXPECT_GE(j.at("launcher").at("peak_rss_mib").get<double>(), 160.0);
}

TEST(SupervisorUsage, RestartedRunsAreSummed) {
  const fs::path dir = temp_dir("usage_restarts");
  const std::string counter = (dir / "n").string();
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  // Burns 200 ms per run; the first two runs fail, the third succeeds.
  LaunchPlan p = plan_of("services:\n  - name: flaky\n    exec: /bin/sh\n    args: [-c, \"n=$(cat " + counter +
                         " 2>/dev/null || echo 0); echo $((n+1)) > " + counter + "; " + self +
                         "; [ $n -ge 2 ]\"]\n"
                         "    env: {OMNISLAM_TEST_BURN_CPU_MS: \"200\"}\n"
                         "    restart: {mode: on-failure, max_restarts: 5, backoff_initial_s: 0.05}\n");
  const RunResult r = run_plan(p);
  EXPECT_EQ(r.code, 0) << r.out;
  const ServiceUsage& u = r.status[0].usage;
  EXPECT_EQ(u.runs, 3) << r.out;
  EXPECT_EQ(u.ended_runs, 3);
  EXPECT_GT(u.cpu_s(), 0.5) << "3 runs x 0.2 s, each child's waited-for children included";
  EXPECT_LT(u.cpu_s(), 6.0);
  fs::remove_all(dir);
}

TEST(LaunchTool, UsageJsonIsWrittenAtTheEnd) {
  const fs::path dir = temp_dir("usage_json");
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::ofstream(dir / "l.yaml") << "services:\n  - name: burner\n    exec: " << self
                                << "\n    restart: never\n    ends_launch: true\n"
                                   "    env: {OMNISLAM_TEST_BURN_CPU_MS: \"300\"}\n";
  Child c({OMNISLAM_LAUNCH_EXE, (dir / "l.yaml").string(), "--no-health", "--usage-json", (dir / "u.json").string()},
          {}, (dir / "out.txt").string());
  ASSERT_EQ(c.wait(30s), 0) << c.output();
  EXPECT_NE(c.output().find("resource usage"), std::string::npos) << c.output();
  std::ifstream f(dir / "u.json");
  const auto j = nlohmann::json::parse(f);
  ASSERT_EQ(j.at("services").size(), 1u);
  EXPECT_EQ(j.at("services")[0].at("name"), "burner");
  EXPECT_GT(j.at("services")[0].at("cpu_s").get<double>(), 0.25);
  EXPECT_EQ(j.at("exit_code").get<int>(), 0);
  fs::remove_all(dir);
}

TEST(Supervisor, EndDelayLetsTheOthersDrainBeforeTheStop) {
  LaunchPlan p = plan_of(R"(
services:
  - {name: source, exec: /bin/sh, args: [-c, "exit 0"], ends_launch: true, restart: never, end_delay_s: 1.5}
  - {name: sink, exec: /bin/sh, args: [-c, "sleep 0.3; echo drained; exec sleep 30"]}
)");
  ASSERT_EQ(p.services[0].end_delay_s, 1.5);
  const RunResult r = run_plan(p);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("stopping every service in 1.5 s (end_delay_s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[  sink] drained"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sink was killed by signal 15"), std::string::npos) << r.out;
  auto bad = parse_launch_yaml("services:\n  - {name: a, exec: /bin/true, end_delay_s: -1}\n", "t.yaml", {});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("end_delay_s: must be >= 0"), std::string::npos) << bad.message();
  LaunchContext ctx;
  ctx.vars["drain"] = "2.5";
  auto var = parse_launch_yaml("services:\n  - {name: a, exec: /bin/true, end_delay_s: \"${drain}\"}\n", "t.yaml", ctx);
  ASSERT_TRUE(var.ok()) << var.message();
  EXPECT_EQ(var->services[0].end_delay_s, 2.5);
}
