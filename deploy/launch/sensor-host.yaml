# The "sensor" vehicle computer of the two-host recipe (docs/deploy.md):
# sources and the per-camera work next to the cameras, so images never cross
# the vehicle network. Pair with compute-host.yaml on the other computer.
#
#   omnislam-launch deploy/launch/sensor-host.yaml --dataset DIR
vars:
  replay_args: --lockstep
launch:
  transport_config: ${launch_dir}/../multihost/transport-sensor-host-fastdds.yaml
  stop_grace_s: 10
services:
  - name: tracker_{camera}
    exec: omnislam-tracker
    args: [--camera, "{camera}"]
    per_camera: true
  - name: depth_registration
    exec: omnislam-depth-registration
    when: lidar
  - name: replayer
    exec: omnislam-sensor-replayer
    args: ["${dataset}", "${replay_args}", --ack-timeout, "20", --wait-timeout, "120"]
    ends_launch: true
    restart: never
    start_delay_s: 1
