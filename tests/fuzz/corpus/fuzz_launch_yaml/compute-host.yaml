# The "compute" vehicle computer of the two-host recipe (docs/deploy.md):
# what consumes features and depths: the budget manager, the pose optimiser
# and the recorder, which acknowledges each frame once its RigPose is
# written (that drives the sensor host's lockstep replay).
#
#   omnislam-launch deploy/launch/compute-host.yaml --rig rig.yaml --set recording=run.mcap
vars: {}
launch:
  transport_config: ${launch_dir}/../multihost/transport-compute-host-cyclone.yaml
  stop_grace_s: 10
services:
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
  - name: recorder
    exec: omnislam-record
    # every topic but the images and scans: pixels and points stay on the sensor host
    args: ["${recording}", --ack, --ack-after, pose, --cameras, "${num_cameras}",
           --exclude, "omnislam/cam/<i>/image", --exclude, omnislam/lidar/scan]
    restart: never
