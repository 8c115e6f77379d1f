# The "sensor" vehicle computer of the two-host recipe (docs/deploy.md):
# sources and the per-camera work next to the cameras and the LiDAR, so
# images and scans never cross the vehicle network (features and depths do).
# Pair with compute-host.yaml on the other computer.
#
#   omnislam-launch deploy/launch/sensor-host.yaml --dataset DIR
vars:
  replay_args: --lockstep
  ack_timeout: "20"
launch:
  transport_config: ${launch_dir}/../multihost/transport-sensor-host-fastdds.yaml
  stop_grace_s: 10
services:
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
  - name: replayer
    exec: omnislam-sensor-replayer
    # lockstep acknowledgements come from the compute host's recorder
    args: ["${dataset}", "${replay_args}", --start-paused, --ack-timeout, "${ack_timeout}", --wait-timeout, "120"]
    ends_launch: true
    restart: never
    # --start-paused: the calibration goes out at once, frame 0 only when the
    # launcher resumes it, once every other service reports Health OK (it has
    # the calibration and its subscriptions): a pipeline still discovering
    # would lose frame 0 and the run would differ from the in-process one
    resume_when_ready: true
    start_delay_s: 1
