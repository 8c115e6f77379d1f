transport:
  backend: cyclone
  domain_id: 7
  qos_profiles_file: qos.yaml
