# Live operation, what a vehicle runs: the same services as pipeline.yaml,
# but the source plays at the capture rate and nothing waits for anybody
# (docs/launch.md, docs/bench-pipeline.md):
#
#   replayer (real time, --speed) -> tracker_<i> -> depth_registration (with a LiDAR)
#            -> budget_manager (real-time waits) -> pose_optimiser -> recorder (no acks)
#
#   omnislam-launch deploy/launch/realtime.yaml --dataset DIR --set recording=live.mcap
#   omnislam-launch deploy/launch/realtime.yaml --dataset DIR --set recording=live.mcap --set speed=0.5
#   omnislam-launch deploy/launch/realtime.yaml --dataset DIR --set recording=live.mcap \
#       --set tracker_config=                      # the trackers' defaults (or --config's tracker:)
#
# Differences from the lockstep pipeline.yaml:
# - the trackers run deploy/tracker-realtime.yaml (0.35x the default
#   tracker's CPU at full size, no less accurate: docs/tracker.md "A tracker
#   for real time"): the full-size ladybug5 then keeps up live on 2 cores;
# - the replayer is not in lockstep: frames go out at `speed` times the
#   recorded rate with the "sensor" QoS (best effort, newest wins), and no
#   service acknowledges frames;
# - the budget manager and depth registration keep their real-time defaults
#   (a frame waits for its missing inputs 2 x the longest recent assembly
#   time, within [150 ms, 1 s] (docs/budget.md), no wait for the previous
#   frame's feedback; a FeatureSet waits at most 120 ms for its covering
#   scan);
# - admission at the input: when max_in_flight frames are published and not
#   yet posed, the replayer skips the next frame whole (frames_skipped,
#   Health warning), so a machine that cannot keep up loses whole frames at
#   the source, never half frames downstream, and the latency stays bounded;
# - the recorder records poses, feedback, features, depths, the budget's
#   selections and Health, but no images and no scans (a vehicle does not
#   store 6 MB frames; the features and depths carry the Trace stamps that
#   omnislam-trace-stats splits by stage).
# Measuring start: the replayer publishes the calibration at once and holds
# frame 0 until every other service reports Health OK (as in pipeline.yaml),
# so a run does not lose its first frames to discovery; after the last frame
# the others run `drain_s` more seconds so frames still in flight reach the
# pose and the recorder.
#
# Variables: dataset, recording, speed (real-time factor, default 1),
# drain_s (default 3), max_in_flight (default 2; 0 = never skip),
# tracker_config (a YAML whose tracker: section every tracker uses instead of
# the --config file's; default deploy/tracker-realtime.yaml beside this
# folder; "" = the --config file's tracker: section, else the defaults),
# live_view (true: also run the live view, omnislam-live-bridge), live_port,
# live_bind, live_ground_truth.
vars:
  speed: "1"
  live_view: "false"
  live_port: "8765"
  live_bind: 127.0.0.1
  live_ground_truth: ""
  drain_s: "3"
  max_in_flight: "2"
  tracker_config: ${launch_dir}/../tracker-realtime.yaml
launch:
  # no transport_config: the default profile, or the launcher's --config (as pipeline.yaml)
  stop_grace_s: 10
  health_timeout_s: 15
services:
  - name: recorder
    exec: omnislam-record
    args: ["${recording}", --cameras, "${num_cameras}",
           --exclude, "omnislam/cam/<i>/image", --exclude, omnislam/lidar/scan]
    restart: never
  - name: tracker_{camera}
    exec: omnislam-tracker
    args: [--camera, "{camera}", --tracker-config, "${tracker_config}"]
    per_camera: true
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: depth_registration
    exec: omnislam-depth-registration
    when: lidar
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: budget_manager
    exec: omnislam-budget-manager
    when: lidar
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: budget_manager
    exec: omnislam-budget-manager
    when: no_lidar   # also a rig with a LiDAR launched with --no-lidar: no DepthSets to wait for
    args: [--no-depth]
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: pose_optimiser
    exec: omnislam-pose-optimiser
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  # The live view (docs/live-view.md), with --set live_view=true: the web page
  # and Foxglove's WebSocket on live_port (0 = any free port, printed), this
  # host only unless --set live_bind=0.0.0.0; live_ground_truth: a reference
  # trajectory drawn beside the estimate. It reads no image unless a client
  # shows a camera, and never slows the pipeline.
  - name: live_bridge
    exec: omnislam-live-bridge
    when: "${live_view}"
    args: [--port, "${live_port}", --bind, "${live_bind}", --ground-truth, "${live_ground_truth}"]
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: replayer
    exec: omnislam-sensor-replayer
    # one reader per image topic (its tracker; the recorder does not take images)
    args: ["${dataset}", --speed, "${speed}", --max-in-flight, "${max_in_flight}", --start-paused,
           --wait-readers, "1", --wait-timeout, "60"]
    ends_launch: true
    end_delay_s: ${drain_s}
    restart: never
    resume_when_ready: true
    start_delay_s: 1
