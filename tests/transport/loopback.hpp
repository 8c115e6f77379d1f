// Transport configs for tests: UDP on loopback only (deploy/*loopback*),
// and the DDS domain a test runs on (test_domain).
#pragma once

#include <cstdlib>
#include <stdexcept>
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

/// The DDS domain of a test: `fallback` (its own, named in the test file's
/// header), or OMNISLAM_DOMAIN_ID + `index` when that variable is set (the
/// variable every service and CLI reads; a test needing n domains asks for
/// indexes 0..n-1), so a run beside other users keeps to domains of its own:
///   OMNISLAM_DOMAIN_ID=200 ctest --test-dir build -R DepthService
/// A value that is not a whole number with value + index in 0..232 throws
/// std::runtime_error naming the variable and the value (the test fails).
inline int test_domain(int fallback, int index = 0) {
  const auto base = transport::domain_id_from_environment();
  if (base && !*base) return fallback;
  if (!base || **base < 0 || **base + index > 232)
    throw std::runtime_error("OMNISLAM_DOMAIN_ID='" + std::string(std::getenv("OMNISLAM_DOMAIN_ID")) +
                             "': not a domain id for this test: a whole number from 0 to " +
                             std::to_string(232 - index) + " (the test uses that domain + " + std::to_string(index) +
                             ")");
  return **base + index;
}

}  // namespace omnislam::fixtures
