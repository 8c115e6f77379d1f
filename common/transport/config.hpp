// Which DDS vendor, which domain, and where the vendor and QoS settings come
// from. Nothing about networks (interfaces, peers, shared memory) is in code:
// it is in the vendor files under deploy/ that this config names.
//
// Precedence, lowest first: built-in defaults < config file (section
// `transport:`) < environment < command line. The config file is --config,
// else OMNISLAM_TRANSPORT_CONFIG, else the default profile (below), so every
// executable started without options joins the same system.
//   OMNISLAM_TRANSPORT_CONFIG  transport YAML used when --config is not given
//   OMNISLAM_DDS               fastdds | cyclone
//   OMNISLAM_DOMAIN_ID         0..232
//   OMNISLAM_FASTDDS_PROFILES  Fast DDS XML profiles file
//   OMNISLAM_FASTDDS_PROFILE   participant profile name in it
//   OMNISLAM_CYCLONEDDS_CONFIG Cyclone DDS XML config file
//   OMNISLAM_QOS_PROFILES      QoS profiles YAML (deploy/qos_profiles.yaml)
//   OMNISLAM_SECURITY_DIR      DDS Security folder (tools/security-init); set = secured
//   OMNISLAM_SECURITY_IDENTITY identity in it (default: the participant name)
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
  /// Naming another profiles file (environment, command line) without a
  /// profile name resets it to "" (that file's default profile).
  std::string fastdds_participant_profile;
  /// Cyclone DDS XML configuration file; "" = CYCLONEDDS_URI or Cyclone's defaults.
  std::string cyclonedds_config;
  /// QoS profiles YAML; "" = the built-in profiles (same values as deploy/qos_profiles.yaml).
  std::string qos_profiles_file;
  /// Participant name shown in discovery tools (the service name).
  std::string participant_name = "omnislam";
  /// DDS Security folder made by tools/security-init (docs/security.md);
  /// "" = an unsecured participant. When set, the participant is created
  /// with authentication, access control and crypto, or not at all.
  std::string security_dir;
  /// The identity (sub-folder of security_dir) this participant uses;
  /// "" = participant_name (what every service sets to its own name).
  std::string security_identity;

  Status validate() const;

  /// Reads the `transport:` section of a YAML file (missing section = defaults).
  /// Relative file names in it are resolved against the YAML file's folder.
  static Result<TransportConfig> from_yaml_file(const std::string& path);

  /// Applies the OMNISLAM_* environment variables above.
  Status apply_environment();
};

/// The default profile: the transport YAML every executable reads when it is
/// given no --config and OMNISLAM_TRANSPORT_CONFIG is unset. Built in as
/// <source tree>/deploy/transport-loopback-fastdds.yaml (UDP on 127.0.0.1,
/// unicast discovery): what deploy/launch/pipeline.yaml and realtime.yaml run
/// with, so `omnislam status` with no options sees a system they launched.
const char* default_profile_file();

/// The transport YAML to read when the command line names none:
/// OMNISLAM_TRANSPORT_CONFIG when set, else default_profile_file().
/// An error names the missing file and where its name came from.
Result<std::string> default_config_file();

/// OMNISLAM_DOMAIN_ID as a number (nullopt when unset or empty); an error
/// names the variable and its value. The one reader of it
/// (TransportConfig::apply_environment, the tests' fixtures::test_domain).
Result<std::optional<int>> domain_id_from_environment();

/// Command-line overrides; unset fields leave the config as it is.
struct TransportOverrides {
  std::optional<std::string> backend;
  std::optional<int> domain_id;
  std::optional<std::string> fastdds_profiles_file;
  std::optional<std::string> cyclonedds_config;
  std::optional<std::string> qos_profiles_file;
  std::optional<std::string> security_dir;
  std::optional<std::string> security_identity;

  Status apply_to(TransportConfig& config) const;
};

}  // namespace omnislam::transport
