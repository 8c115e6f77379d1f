// omnislam-launch: starts a whole omnislam system from one launch file, each
// service as its own process, logs prefixed by service, Health watched,
// crashed services restarted with back-off, everything stopped cleanly on
// Ctrl-C. See docs/launch.md.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>

#include "common/core/cli.hpp"

#include "common/camera/rig_io.hpp"
#include "common/dataset/dataset.hpp"
#include "common/core/log.hpp"
#include "common/eval/trajectory_io.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/service.hpp"
#include "tools/launch/health_watch.hpp"
#include "tools/launch/launch_file.hpp"
#include "tools/launch/progress_watch.hpp"
#include "tools/launch/supervisor.hpp"
#include "tools/launch/usage_report.hpp"

using namespace omnislam;

int main(int argc, char** argv) {
  CLI::App app{"omnislam-launch: run every service of a launch file as its own process, "
               "watch their Health, restart crashed ones, stop all on Ctrl-C"};
  std::string launch_path;
  std::vector<std::string> sets;
  std::string rig_path, dataset;
  int cameras = -1;
  bool lidar = false, no_lidar = false;
  std::vector<std::string> bin_dirs;
  std::string log_dir;
  double status_every_s = 5.0;
  bool no_health = false, dry_run = false;
  double progress_every_s = 2.0;
  std::string ground_truth;
  std::string usage_json_path;
  bool no_usage = false;
  transport::TransportCli tcli;
  const auto launch_start = std::chrono::steady_clock::now();

  app.add_option("launch_file", launch_path, "launch YAML (e.g. deploy/launch/pipeline.yaml)")->required();
  app.add_option("--set", sets, "variable for ${name} in the launch file, as name=value (repeatable)");
  app.add_option("--rig", rig_path, "rig YAML: its cameras give per_camera services, its LiDAR enables 'when: lidar'");
  app.add_option("--dataset", dataset,
                 "dataset folder or MCAP: sets ${dataset}; its rig.yaml (else the calibration in the data) gives the cameras and the LiDAR when --rig is not given");
  app.add_option("--cameras", cameras, "number of cameras (overrides the rig)")->check(CLI::Range(0, 32));
  auto* lidar_flag = app.add_flag("--lidar", lidar, "the rig has a LiDAR (overrides the rig)");
  app.add_flag("--no-lidar", no_lidar, "the rig has no LiDAR (overrides the rig)")->excludes(lidar_flag);
  app.add_option("--bin-dir", bin_dirs, "folder searched for service executables before PATH (repeatable)");
  app.add_option("--log-dir", log_dir, "also write each service's output to <dir>/<service>.log");
  app.add_option("--status-every", status_every_s, "print the Health table every S seconds (0 = never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--progress-every", progress_every_s,
                 "print a progress line (frames done / total, rate, tracking state, pose error) every S seconds "
                 "while poses arrive on omnislam/rig/pose (0 = never)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--ground-truth", ground_truth,
                 "reference trajectory (TUM/EuRoC) for the pose error on the progress line; default: "
                 "<dataset>/groundtruth_tum.txt when it exists");
  app.add_option("--usage-json", usage_json_path,
                 "write CPU seconds and peak RSS per service (wait4 rusage + VmHWM) as JSON to this file at the end");
  app.add_flag("--no-usage", no_usage, "do not print the resource table (CPU s, peak RSS per service) at the end");
  app.add_flag("--no-health", no_health, "do not join DDS to watch Health (and print no progress)");
  app.add_flag("--dry-run", dry_run, "print the expanded services and exit");
  transport::add_transport_options(app, tcli);
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;
  init_logging("launch");

  launch::LaunchContext ctx;
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::cerr << "omnislam-launch: --set '" << s << "': expected name=value\n";
      return 2;
    }
    ctx.vars[s.substr(0, eq)] = s.substr(eq + 1);
  }
  if (!dataset.empty()) {
    ctx.vars["dataset"] = dataset;
    if (rig_path.empty() && std::filesystem::exists(std::filesystem::path(dataset) / "rig.yaml"))
      rig_path = (std::filesystem::path(dataset) / "rig.yaml").string();
  }
  if (rig_path.empty() && !dataset.empty()) {
    // No rig.yaml beside the data (an MCAP, a KITTI drive): the dataset's own calibration.
    auto reader = dataset::open_dataset(dataset);
    auto first = reader ? (*reader)->next() : Result<std::optional<dataset::Event>>(reader.error());
    if (!first || !*first || !std::holds_alternative<dataset::CalibrationEvent>(**first)) {
      std::cerr << "omnislam-launch: --dataset " << dataset << ": no calibration found ("
                << (first ? std::string("none at the start of the data") : first.message())
                << "); give --rig or --cameras\n";
      if (cameras < 0) return 2;
    } else {
      const Rig& rig = std::get<dataset::CalibrationEvent>(**first).rig;
      ctx.num_cameras = static_cast<int>(rig.cameras.size());
      ctx.has_lidar = rig.lidar.has_value();
    }
  }
  if (!rig_path.empty()) {
    auto rig = read_rig_yaml(rig_path);
    if (!rig) {
      std::cerr << "omnislam-launch: --rig: " << rig.message() << "\n";
      return 2;
    }
    ctx.num_cameras = static_cast<int>(rig->cameras.size());
    ctx.has_lidar = rig->lidar.has_value();
    ctx.vars.emplace("rig", rig_path);
  }
  if (cameras >= 0) ctx.num_cameras = cameras;
  if (lidar) ctx.has_lidar = true;
  if (no_lidar) ctx.has_lidar = false;

  auto plan = launch::read_launch_file(launch_path, ctx);
  if (!plan) {
    std::cerr << "omnislam-launch: " << plan.message() << "\n";
    return 2;
  }
  // The launcher's transport options apply to the whole system: --config
  // replaces the launch file's transport_config for every service, the other
  // options reach the services as the environment they read (OMNISLAM_*). A
  // launch file without transport_config runs on the default profile
  // (OMNISLAM_TRANSPORT_CONFIG, else deploy/transport-loopback-fastdds.yaml),
  // the one `omnislam` uses with no options.
  if (!tcli.config_file.empty()) plan->transport_config = std::filesystem::absolute(tcli.config_file).string();
  {
    const auto& o = tcli.overrides;
    if (o.backend) setenv("OMNISLAM_DDS", o.backend->c_str(), 1);
    if (o.domain_id) setenv("OMNISLAM_DOMAIN_ID", std::to_string(*o.domain_id).c_str(), 1);
    if (o.fastdds_profiles_file) setenv("OMNISLAM_FASTDDS_PROFILES", o.fastdds_profiles_file->c_str(), 1);
    if (o.cyclonedds_config) setenv("OMNISLAM_CYCLONEDDS_CONFIG", o.cyclonedds_config->c_str(), 1);
    if (o.qos_profiles_file) setenv("OMNISLAM_QOS_PROFILES", o.qos_profiles_file->c_str(), 1);
    // Secured: every service finds its own identity in the folder by its
    // participant name (--security-identity is the launcher's own only).
    if (o.security_dir)
      setenv("OMNISLAM_SECURITY_DIR", std::filesystem::absolute(*o.security_dir).string().c_str(), 1);
  }
  launch::SupervisorOptions sopt;
  sopt.bin_dirs = bin_dirs;
#ifdef OMNISLAM_BIN_DIR
  sopt.bin_dirs.push_back(OMNISLAM_BIN_DIR);
#endif
  sopt.log_dir = log_dir;
  launch::HealthWatch* watch_ptr = nullptr;  // set once Health is watched (below)
  sopt.is_ready = [&watch_ptr](const launch::ServiceStatus& s) {
    if (!watch_ptr) return true;  // not watching Health: nothing to wait for
    auto h = watch_ptr->of_pid(s.pid);
    return h && h->state() == msg::SERVICE_OK;
  };
  launch::Supervisor supervisor(*plan, sopt);
  if (auto s = supervisor.resolve(); !s) {
    std::cerr << "omnislam-launch: " << s.message() << "\n";
    return 2;
  }
  if (dry_run) {
    for (const auto& s : plan->services) {
      std::cout << s.name << ": " << s.exec;
      for (const auto& a : s.args) std::cout << " " << a;
      if (s.pass_transport && !plan->transport_config.empty()) std::cout << " --config " << plan->transport_config;
      std::cout << "\n";
    }
    return 0;
  }

  transport::install_stop_handlers();
  std::unique_ptr<transport::Participant> participant;
  std::unique_ptr<launch::HealthWatch> watch;
  if (!no_health) {
    tcli.config_file = plan->transport_config;  // "" = the default profile
    auto cfg = transport::resolve_transport(tcli);
    if (cfg) cfg->participant_name = "launcher";  // its identity in a security folder
    auto part = cfg ? transport::create_participant(*cfg) : Result<std::unique_ptr<transport::Participant>>(cfg.error());
    const bool secured = tcli.overrides.security_dir || std::getenv("OMNISLAM_SECURITY_DIR") ||
                         (cfg && !cfg->security_dir.empty());
    if (!part && secured) {
      // A secured system: no unsecured fallback, and a launcher that cannot
      // join would not see the services it waits for.
      std::cerr << "omnislam-launch: " << part.message() << "\n";
      return 2;
    }
    if (!part) {
      supervisor.say("not watching Health: " + part.message());
    } else {
      participant = std::move(*part);
      auto w = launch::HealthWatch::create(*participant);
      if (!w) supervisor.say("not watching Health: " + w.message());
      else watch = std::move(*w);
    }
  }
  watch_ptr = watch.get();
  std::unique_ptr<launch::ProgressWatch> progress;
  if (participant && progress_every_s > 0) {
    if (ground_truth.empty() && !dataset.empty()) ground_truth = launch::ProgressWatch::default_ground_truth(dataset);
    std::optional<eval::Trajectory> gt;
    if (!ground_truth.empty()) {
      auto t = eval::read_trajectory(ground_truth);
      if (!t) supervisor.say("no pose error on the progress line: " + t.message());
      else gt = std::move(*t);
    }
    const std::uint64_t total = dataset.empty() ? 0 : launch::ProgressWatch::count_frames(dataset);
    auto p = launch::ProgressWatch::create(*participant, total, std::move(gt));
    if (!p) supervisor.say("no progress line: " + p.message());
    else progress = std::move(*p);
  }
  auto last_progress = std::chrono::steady_clock::now();
  supervisor.say("launching " + std::to_string(plan->services.size()) + " services from " + launch_path);
  auto last_table = std::chrono::steady_clock::now();
  std::set<std::string> warned_silent;
  const int code = supervisor.run([&] {
    if (progress && std::chrono::steady_clock::now() - last_progress >= std::chrono::duration<double>(progress_every_s)) {
      last_progress = std::chrono::steady_clock::now();
      if (auto l = progress->line(); !l.empty()) supervisor.say(l);
    }
    if (!watch) return;
    const auto services = supervisor.status();
    for (const auto& name : watch->silent(services, plan->health_timeout_s)) {
      if (warned_silent.insert(name).second)
        supervisor.say("warning: no Health from " + name + " for " + std::to_string(plan->health_timeout_s) + " s");
    }
    if (status_every_s > 0 &&
        std::chrono::steady_clock::now() - last_table >= std::chrono::duration<double>(status_every_s)) {
      supervisor.say("status\n" + watch->table(services));
      last_table = std::chrono::steady_clock::now();
    }
  });
  if (progress)
    if (auto l = progress->line(); !l.empty()) supervisor.say(l);
  if (watch) supervisor.say("final status\n" + watch->table(supervisor.status()));
  launch::LauncherUsage self = launch::self_usage();
  self.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - launch_start).count();
  if (!no_usage) supervisor.say("resource usage (CPU from wait4 of each run, peak RSS)\n" +
                                launch::usage_table(supervisor.status(), self));
  if (!usage_json_path.empty()) {
    std::ofstream f(usage_json_path);
    nlohmann::json j = launch::usage_json(supervisor.status(), self);
    j["launch_file"] = launch_path;
    j["exit_code"] = code;
    f << j.dump(2) << "\n";
    if (!f) supervisor.say("warning: cannot write " + usage_json_path);
  }
  supervisor.say("done, exit code " + std::to_string(code));
  return code;
}
