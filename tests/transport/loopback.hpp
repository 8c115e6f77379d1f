// Transport configs for tests: UDP on loopback only (deploy/*loopback*).
#pragma once

#include <string>

#include "common/transport/config.hpp"

#ifndef OMNISLAM_DEPLOY_DIR
#error "OMNISLAM_DEPLOY_DIR must point at deploy/"
#endif

namespace omnislam::fixtures {

inline transport::TransportConfig loopback_config(transport::Backend backend, int domain = 0) {
  transport::TransportConfig cfg;
  cfg.backend = backend;
  cfg.domain_id = domain;
  cfg.fastdds_profiles_file = std::string(OMNISLAM_DEPLOY_DIR) + "/fastdds/loopback-udp.xml";
  cfg.fastdds_participant_profile = "omnislam";
  cfg.cyclonedds_config = std::string(OMNISLAM_DEPLOY_DIR) + "/cyclonedds/loopback.xml";
  cfg.qos_profiles_file = std::string(OMNISLAM_DEPLOY_DIR) + "/qos_profiles.yaml";
  return cfg;
}

}  // namespace omnislam::fixtures
