# The "compute" vehicle computer of the two-host recipe (docs/deploy.md):
# what consumes features and depths. Today the recorder (acknowledging each
# frame once every camera's depth arrived, which drives the sensor host's
# lockstep replay); the budget manager and the pose optimiser join here.
#
#   omnislam-launch deploy/launch/compute-host.yaml --rig rig.yaml --set recording=run.mcap
vars:
  ack_after: depth
launch:
  transport_config: ${launch_dir}/../multihost/transport-compute-host-cyclone.yaml
  stop_grace_s: 10
services:
  - name: recorder
    exec: omnislam-record
    # every topic but the images: pixels stay on the sensor host
    args: ["${recording}", --ack, --ack-after, "${ack_after}", --cameras, "${num_cameras}",
           --exclude, "omnislam/cam/<i>/image"]
    restart: never
