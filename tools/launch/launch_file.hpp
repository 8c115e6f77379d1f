// Launch files: which services make up a running system, how each is
// started, and what happens when one exits. deploy/launch/*.yaml are
// examples; docs/launch.md documents every key.
//
//   vars:                               # defaults, overridden by --set name=value
//     ack_after: depth
//   launch:
//     transport_config: deploy/transport-loopback-fastdds.yaml   # --config for every service
//     stop_grace_s: 5
//   services:
//     - name: replayer
//       exec: omnislam-sensor-replayer
//       args: [--dataset, "${dataset}", --lockstep]
//       ends_launch: true               # its clean exit stops the whole system
//       restart: never
//     - name: tracker_{camera}
//       exec: omnislam-tracker
//       args: [--camera, "{camera}"]
//       per_camera: true                # one process per camera of the rig
//     - name: depth_registration
//       exec: omnislam-depth-registration
//       when: lidar                     # only when the rig has a LiDAR
//
// `${name}` is replaced by a variable (`--set name=value` or the built-ins
// `launch_dir`, `num_cameras`); an unknown variable is an error that names the
// service and the key. `{camera}` is the camera index in per_camera services.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/core/result.hpp"

namespace omnislam::launch {

struct RestartPolicy {
  enum class Mode { never, on_failure, always };
  Mode mode = Mode::on_failure;
  int max_restarts = 5;            ///< consecutive restarts before giving up
  double backoff_initial_s = 0.5;  ///< wait before the first restart [s]
  double backoff_max_s = 10.0;     ///< the wait doubles up to this [s]
  double stable_after_s = 10.0;    ///< a run this long resets the restart count [s]
};

struct ServiceSpec {
  std::string name;                 ///< unique; prefixes the service's log lines
  std::string exec;                 ///< executable: a path, or a name looked up in the bin dirs and PATH
  std::vector<std::string> args;    ///< after substitution
  std::map<std::string, std::string> env;  ///< extra environment (launch-wide env, then the service's)
  RestartPolicy restart;
  bool ends_launch = false;         ///< when it exits 0 the launch stops everything and exits 0
  double start_delay_s = 0.0;       ///< wait after launch start before starting it [s]
  /// With ends_launch: after its clean exit the others keep running this
  /// long before they are stopped [s] (a live replay's last frames are still
  /// on their way to the pose and the recorder when the replayer ends).
  double end_delay_s = 0.0;
  /// Start only once every other running service has reported Health state
  /// OK (its subscriptions are up: a lockstep replayer must not publish
  /// frame 0 into a pipeline that is still discovering), or after
  /// ready_timeout_s with a warning naming the services not ready.
  bool start_when_ready = false;
  /// Start at once, and send it SIGUSR1 once every other running service has
  /// reported Health state OK (or after ready_timeout_s, with a warning):
  /// for `omnislam-sensor-replayer --start-paused`, which publishes the
  /// calibration the others wait for, then holds frame 0 until resumed.
  bool resume_when_ready = false;
  double ready_timeout_s = 60.0;    ///< [s], > 0
  bool pass_transport = true;       ///< append `--config <launch.transport_config>` to args
};

struct LaunchPlan {
  std::string source;               ///< the launch file
  std::string transport_config;     ///< may be empty
  double stop_grace_s = 5.0;        ///< SIGTERM, then SIGKILL after this [s]
  double health_timeout_s = 10.0;   ///< warn when a running service sends no Health for this long [s]
  std::vector<ServiceSpec> services;
};

/// What the launch file is expanded against.
struct LaunchContext {
  std::map<std::string, std::string> vars;  ///< --set name=value
  int num_cameras = 0;                      ///< from the rig (or --cameras)
  bool has_lidar = false;
  std::string launch_dir;                   ///< folder of the launch file (built-in ${launch_dir})
};

Result<LaunchPlan> parse_launch_yaml(const std::string& text, const std::string& source,
                                     const LaunchContext& context);
Result<LaunchPlan> read_launch_file(const std::string& path, LaunchContext context);

/// Replaces ${var} (and {camera} when camera >= 0); `where` names the key in errors.
Result<std::string> substitute(const std::string& text, const LaunchContext& context, int camera,
                               const std::string& where);

}  // namespace omnislam::launch
