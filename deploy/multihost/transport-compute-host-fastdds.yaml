# Transport of the "compute" vehicle computer (198.18.0.2), fastdds backend (docs/deploy.md).
transport:
  backend: fastdds
  domain_id: 0
  fastdds_profiles_file: fastdds/compute-host.xml
  fastdds_participant_profile: omnislam_compute
  cyclonedds_config: cyclonedds/compute-host.xml
  qos_profiles_file: ../qos_profiles.yaml
