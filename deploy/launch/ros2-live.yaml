# Live on a vehicle with ROS 2 drivers (docs/ros2.md "Recipe: live on a
# vehicle"): camera and LiDAR drivers publish ROS 2 topics; omnislam-ros2-input
# turns them into our sensor topics, the real-time pipeline of realtime.yaml
# (without its replayer) estimates, and omnislam-ros2-bridge publishes
# /odom, /tf (map -> odom -> base_link) and /omnislam/map for ROS 2 tools.
#
#   omnislam-launch deploy/launch/ros2-live.yaml --rig rig.yaml \
#       --set ros2_images=/cam_front/image_raw,/cam_back/image_raw/compressed \
#       --set ros2_cloud=/ouster/points --config deploy/transport-network-fastdds.yaml
#
# Variables: ros2_images (comma-separated ROS 2 image topics, camera 0, 1, ...
# of the rig; a name ending in /compressed is a CompressedImage), ros2_cloud
# (the LiDAR's PointCloud2 topic; "" = none: launch with --no-lidar then),
# base_frame (tf frame of the rig, default base_link), tracker_config (as
# realtime.yaml), record (true: also record to ${recording}), recording.
# Runs until Ctrl-C (no service ends the launch).
vars:
  ros2_images: ""
  ros2_cloud: ""
  base_frame: base_link
  tracker_config: ${launch_dir}/../tracker-realtime.yaml
  record: "false"
  recording: ros2-live.mcap
launch:
  stop_grace_s: 10
  health_timeout_s: 15
services:
  - name: ros2_input
    exec: omnislam-ros2-input
    args: [--rig, "${rig}", --image, "${ros2_images}", --cloud, "${ros2_cloud}"]
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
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
    when: no_lidar
    args: [--no-depth]
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: pose_optimiser
    exec: omnislam-pose-optimiser
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: ros2_bridge
    exec: omnislam-ros2-bridge
    args: [--base-frame, "${base_frame}"]
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: recorder
    exec: omnislam-record
    when: "${record}"
    args: ["${recording}", --cameras, "${num_cameras}",
           --exclude, "omnislam/cam/<i>/image", --exclude, omnislam/lidar/scan]
    restart: never
