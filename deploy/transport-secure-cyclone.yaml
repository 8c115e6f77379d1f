# Transport: Cyclone DDS over UDP loopback, secured with DDS Security (docs/security.md):
# authentication (PKI-DH), access control (signed governance + permissions),
# encryption (AES-GCM-GMAC) as the governance says. Every participant loads
# its own identity from security_dir/<participant name>/ (tools/security-init
# makes the folder); a missing or invalid file stops it, naming the file: it
# never runs unsecured. OMNISLAM_SECURITY_DIR or --security-dir replace the
# folder, OMNISLAM_SECURITY_IDENTITY / --security-identity the identity.
#
#   sudo tools/security-init --out /etc/omnislam/security --cameras 6 --client cli
#   omnislam-launch deploy/launch/pipeline.yaml --dataset DIR --config deploy/transport-secure-cyclone.yaml
#   omnislam pose -f --config deploy/transport-secure-cyclone.yaml --security-identity cli
transport:
  backend: cyclone
  domain_id: 0
  fastdds_profiles_file: fastdds/loopback-udp.xml
  fastdds_participant_profile: omnislam
  cyclonedds_config: cyclonedds/loopback.xml
  qos_profiles_file: qos_profiles.yaml
  security_dir: /etc/omnislam/security
