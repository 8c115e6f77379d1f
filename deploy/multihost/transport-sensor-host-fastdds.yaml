# Transport of the "sensor" vehicle computer (198.18.0.1), fastdds backend (docs/deploy.md).
transport:
  backend: fastdds
  domain_id: 0
  fastdds_profiles_file: fastdds/sensor-host.xml
  fastdds_participant_profile: omnislam_sensor
  cyclonedds_config: cyclonedds/sensor-host.xml
  qos_profiles_file: ../qos_profiles.yaml
