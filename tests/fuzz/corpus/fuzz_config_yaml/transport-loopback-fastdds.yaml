# Transport: Fast DDS over UDP loopback (tests, single host without shared memory).
transport:
  backend: fastdds
  domain_id: 0
  fastdds_profiles_file: fastdds/loopback-udp.xml
  fastdds_participant_profile: omnislam
  cyclonedds_config: cyclonedds/loopback.xml
  qos_profiles_file: qos_profiles.yaml
