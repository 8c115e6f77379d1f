// Command-line options for the transport, the same in every executable:
//   --config FILE (default: OMNISLAM_TRANSPORT_CONFIG, else the default profile)  --dds fastdds|cyclone  --domain N
//   --fastdds-profiles FILE  --cyclonedds-config FILE  --qos-profiles FILE
//   --security-dir DIR  --security-identity NAME
// CLI11 is header-only; include this only in main() files.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "common/transport/config.hpp"

namespace omnislam::transport {

struct TransportCli {
  std::string config_file;
  TransportOverrides overrides;
};

inline void add_transport_options(CLI::App& app, TransportCli& cli) {
  auto* g = app.add_option_group("DDS transport");
  g->add_option("--config", cli.config_file,
                std::string("YAML file with a transport: section (env OMNISLAM_TRANSPORT_CONFIG; default: ") +
                    default_profile_file() + ", which the launch files use too)");
  g->add_option("--dds", cli.overrides.backend, "DDS backend: fastdds | cyclone (env OMNISLAM_DDS)");
  g->add_option("--domain", cli.overrides.domain_id, "DDS domain id 0..232 (env OMNISLAM_DOMAIN_ID)");
  g->add_option("--fastdds-profiles", cli.overrides.fastdds_profiles_file,
                "Fast DDS XML profiles file (env OMNISLAM_FASTDDS_PROFILES)");
  g->add_option("--cyclonedds-config", cli.overrides.cyclonedds_config,
                "Cyclone DDS XML config (env OMNISLAM_CYCLONEDDS_CONFIG)");
  g->add_option("--qos-profiles", cli.overrides.qos_profiles_file,
                "QoS profiles YAML (env OMNISLAM_QOS_PROFILES)");
  g->add_option("--security-dir", cli.overrides.security_dir,
                "DDS Security folder from tools/security-init: the participant runs secured or not at all "
                "(env OMNISLAM_SECURITY_DIR; docs/security.md)");
  g->add_option("--security-identity", cli.overrides.security_identity,
                "identity in the security folder (env OMNISLAM_SECURITY_IDENTITY; default: the participant name)");
}

/// Defaults < config file < environment < command line. The config file is
/// --config, else OMNISLAM_TRANSPORT_CONFIG, else the default profile.
inline Result<TransportConfig> resolve_transport(const TransportCli& cli) {
  std::string file = cli.config_file;
  if (file.empty()) {
    auto d = default_config_file();
    if (!d) return d.error();
    file = std::move(*d);
  }
  auto f = TransportConfig::from_yaml_file(file);
  if (!f) return f.error();
  TransportConfig cfg = std::move(*f);
  if (auto s = cfg.apply_environment(); !s) return s.error();
  if (auto s = cli.overrides.apply_to(cfg); !s) return s.error();
  return cfg;
}

}  // namespace omnislam::transport
