# Transport: Fast DDS over UDP with the vendors' standard discovery
# (multicast SPDP on the default interface): a stock DDS program with vendor
# defaults (CYCLONEDDS_URI / FASTRTPS_DEFAULT_PROFILES_FILE unset), ROS 2
# tools and ddsperf see the system. Needs multicast (docs/deploy.md).
#   omnislam-launch deploy/launch/pipeline.yaml --dataset DIR --config deploy/transport-network-fastdds.yaml
#   omnislam status --config deploy/transport-network-fastdds.yaml
transport:
  backend: fastdds
  domain_id: 0
  fastdds_profiles_file: fastdds/network.xml
  fastdds_participant_profile: omnislam_network
  cyclonedds_config: cyclonedds/network.xml
  qos_profiles_file: qos_profiles.yaml
