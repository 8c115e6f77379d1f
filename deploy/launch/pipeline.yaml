# The whole pipeline on one machine, every service its own process over DDS
# (docs/launch.md, docs/topics.md):
#
#   replayer -> tracker_<i> -> depth_registration (with a LiDAR) -> budget_manager
#            -> pose_optimiser -> recorder
#
# The replayer runs the dataset in lockstep: frame k+1 is published only
# after the recorder has written frame k's RigPose (FrameAck), so a run is
# deterministic (the same poses as `omnislam-inprocess` on the same data,
# tests/integration) and as fast as the machine allows; the launch ends
# when the replayer has played the whole dataset.
#
#   omnislam-launch deploy/launch/pipeline.yaml --dataset DIR --set recording=run.mcap
#   omnislam-launch deploy/launch/pipeline.yaml --dataset DIR --set recording=run.mcap --no-lidar
#
# Variables: dataset (folder or MCAP; its rig.yaml gives the cameras and the
# LiDAR), recording (MCAP written by the recorder), ack_timeout (s a frame
# may wait for its pose before the replay goes on), live_view (true: also
# run the live view, omnislam-live-bridge), live_port, live_bind,
# live_ground_truth.
#
# Transport: no transport_config here, so every service and the launcher run
# on the default profile (docs/deploy.md: OMNISLAM_TRANSPORT_CONFIG, else
# deploy/transport-loopback-fastdds.yaml), the one `omnislam status` uses
# with no options. `--config FILE` on the launcher gives FILE to every
# service instead, e.g. deploy/transport-network-fastdds.yaml (vendors'
# standard discovery: ROS 2 tools, ddsperf, a stock Cyclone or Fast DDS
# program see the system); its tracker:, depth:, budget: and optimiser:
# sections (none in the deploy/ profiles: every algorithm default) configure
# the services.
vars:
  ack_timeout: "20"
  live_view: "false"
  live_port: "8765"
  live_bind: 127.0.0.1
  live_ground_truth: ""
launch:
  stop_grace_s: 10
  health_timeout_s: 15
services:
  - name: recorder
    exec: omnislam-record
    # every omnislam topic; acknowledges a frame once its RigPose is written
    args: ["${recording}", --ack, --ack-after, pose, --cameras, "${num_cameras}"]
    restart: never
  - name: tracker_{camera}
    exec: omnislam-tracker
    args: [--camera, "{camera}"]
    per_camera: true
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: depth_registration
    exec: omnislam-depth-registration
    when: lidar
    # lockstep: a frame's covering scan is on its way; wait for it rather than answer from an older one,
    # and for the previous frame's pose (motion compensation as in-process, whatever the delivery order)
    args: [--wait-for-scan-ms, "1000", --pose-wait-ms, "1000"]
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  # Lockstep: a frame waits (at most 0.1 s) for the previous frame's feedback,
  # and up to 5 s for every camera's features and depths (a loaded machine
  # can take longer than the real-time default of 0.15 s for a first frame;
  # an expired wait would change the result).
  - name: budget_manager
    exec: omnislam-budget-manager
    when: lidar
    args: [--feedback-wait-ms, "100", --frame-wait-ms, "5000"]
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: budget_manager
    exec: omnislam-budget-manager
    when: no_lidar   # also a rig with a LiDAR launched with --no-lidar: no DepthSets to wait for
    args: [--feedback-wait-ms, "100", --frame-wait-ms, "5000", --no-depth]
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
    # every image and scan topic has two readers here (its consumer + the
    # recorder): wait for both, or a volatile reader may miss frame 0
    args: ["${dataset}", --lockstep, --start-paused, --wait-readers, "2", --ack-timeout, "${ack_timeout}",
           --wait-timeout, "60"]
    ends_launch: true
    restart: never
    # --start-paused: the calibration goes out at once, frame 0 only when the
    # launcher resumes it, once every other service reports Health OK (it has
    # the calibration and its subscriptions): a pipeline still discovering
    # would lose frame 0 and the run would differ from the in-process one
    resume_when_ready: true
    start_delay_s: 1
