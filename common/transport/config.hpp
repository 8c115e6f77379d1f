// Which DDS vendor, which domain, and where the vendor and QoS settings come
// from. Nothing about networks (interfaces, peers, shared memory) is in code:
// it is in the vendor files under deploy/ that this config names.
//
// Precedence, lowest first: built-in defaults < config file (section
// `transport:`) < environment < command line.
//   OMNISLAM_DDS               fastdds | cyclone
//   OMNISLAM_DOMAIN_ID         0..232
//   OMNISLAM_FASTDDS_PROFILES  Fast DDS XML profiles file
//   OMNISLAM_FASTDDS_PROFILE   participant profile name in it
//   OMNISLAM_CYCLONEDDS_CONFIG Cyclone DDS XML config file
//   OMNISLAM_QOS_PROFILES      QoS profiles YAML (deploy/qos_profiles.yaml)
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "common/core/result.hpp"

namespace omnislam::transport {

enum class Backend { FastDds, Cyclone };

Result<Backend> parse_backend(std::string_view name);
const char* to_string(Backend backend);

struct TransportConfig {
  Backend backend = Backend::FastDds;
  /// DDS domain (0..232): participants only see each other within one domain.
  int domain_id = 0;
  /// Fast DDS XML profiles file; "" = Fast DDS's own defaults (which also
  /// honour FASTRTPS_DEFAULT_PROFILES_FILE).
  std::string fastdds_profiles_file;
  /// Participant profile in that file; "" = the file's default profile.
  std::string fastdds_participant_profile;
  /// Cyclone DDS XML configuration file; "" = CYCLONEDDS_URI or Cyclone's defaults.
  std::string cyclonedds_config;
  /// QoS profiles YAML; "" = the built-in profiles (same values as deploy/qos_profiles.yaml).
  std::string qos_profiles_file;
  /// Participant name shown in discovery tools (the service name).
  std::string participant_name = "omnislam";

  Status validate() const;

  /// Reads the `transport:` section of a YAML file (missing section = defaults).
  /// Relative file names in it are resolved against the YAML file's folder.
  static Result<TransportConfig> from_yaml_file(const std::string& path);

  /// Applies the OMNISLAM_* environment variables above.
  Status apply_environment();
};

/// Command-line overrides; unset fields leave the config as it is.
struct TransportOverrides {
  std::optional<std::string> backend;
  std::optional<int> domain_id;
  std::optional<std::string> fastdds_profiles_file;
  std::optional<std::string> cyclonedds_config;
  std::optional<std::string> qos_profiles_file;

  Status apply_to(TransportConfig& config) const;
};

}  // namespace omnislam::transport
