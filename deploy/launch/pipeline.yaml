# The whole pipeline on one machine, every service its own process over DDS
# (docs/launch.md). The replayer runs the dataset in lockstep: frame k+1 is
# published only after the recorder has written every camera's result of
# frame k (FrameAck), so a run is deterministic and as fast as the machine
# allows; the launch ends when the replayer has played the whole dataset.
#
#   omnislam-launch deploy/launch/pipeline.yaml --dataset DIR --set recording=run.mcap
#
# Variables: dataset (folder or MCAP; its rig.yaml gives the cameras and the
# LiDAR), recording (MCAP written by the recorder), ack_after (what completes
# a frame for the lockstep: image | features | depth; default below).
vars:
  ack_after: depth
launch:
  transport_config: ${launch_dir}/../transport-loopback-fastdds.yaml
  stop_grace_s: 10
  health_timeout_s: 15
services:
  - name: recorder
    exec: omnislam-record
    args: ["${recording}", --ack, --ack-after, "${ack_after}", --cameras, "${num_cameras}"]
    restart: never
  - name: tracker_{camera}
    exec: omnislam-tracker
    args: [--camera, "{camera}"]
    per_camera: true
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: depth_registration
    exec: omnislam-depth-registration
    when: lidar
    restart: {mode: on-failure, max_restarts: 3, backoff_initial_s: 0.5}
  - name: replayer
    exec: omnislam-sensor-replayer
    # every image and scan topic has two readers here (its consumer + the
    # recorder): wait for both, or a volatile reader may miss frame 0
    args: ["${dataset}", --lockstep, --wait-readers, "2", --ack-timeout, "20", --wait-timeout, "60"]
    ends_launch: true
    restart: never
    start_delay_s: 1
