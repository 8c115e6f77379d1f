#include "common/transport/config.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <yaml-cpp/yaml.h>

#include "common/core/yaml_section.hpp"
namespace omnislam::transport {

Result<Backend> parse_backend(std::string_view name) {
  if (name == "fastdds" || name == "fast-dds" || name == "fastrtps") return Backend::FastDds;
  if (name == "cyclone" || name == "cyclonedds") return Backend::Cyclone;
  return fail("unknown DDS backend '" + std::string(name) + "' (use fastdds or cyclone)");
}

const char* to_string(Backend backend) {
  return backend == Backend::FastDds ? "fastdds" : "cyclone";
}

Status TransportConfig::validate() const {
  if (domain_id < 0 || domain_id > 232)
    return fail("transport.domain_id must be in 0..232, got " + std::to_string(domain_id));
  for (const auto* f : {&fastdds_profiles_file, &cyclonedds_config, &qos_profiles_file}) {
    if (!f->empty() && !std::filesystem::exists(*f))
      return fail("transport: file '" + *f + "' does not exist");
  }
  if (participant_name.empty()) return fail("transport.participant_name must not be empty");
  return {};
}

static Result<TransportConfig> read_transport_config(const std::string& path) {
  TransportConfig cfg;
  YAML::Node root;
  if (std::ifstream probe(path); !probe) {  // yaml-cpp says only "bad file: <path>"
    return fail(path + ": cannot open the config file: " +
                (std::filesystem::exists(path) ? "not readable" : "no such file"));
  }
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    return fail(path + ": " + e.what());
  }
  if (!root.IsMap() && !root.IsNull()) return fail(path + ": expected a YAML map (with a 'transport:' section)");
  const YAML::Node t = root["transport"];
  if (!t) return cfg;
  if (!t.IsMap()) return fail(path + ": 'transport' must be a map");
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  auto resolve = [&](const std::string& f) {
    if (f.empty() || std::filesystem::path(f).is_absolute()) return f;
    return (base / f).lexically_normal().string();
  };
  try {
    for (const auto& kv : t) {
      const std::string key = kv.first.as<std::string>();
      const std::string where = path + ": transport." + key;
      if (key == "backend") {
        auto b = parse_backend(kv.second.as<std::string>());
        if (!b) return b.error().context(where);
        cfg.backend = *b;
      } else if (key == "domain_id") {
        cfg.domain_id = kv.second.as<int>();
      } else if (key == "fastdds_profiles_file") {
        cfg.fastdds_profiles_file = resolve(kv.second.as<std::string>());
      } else if (key == "fastdds_participant_profile") {
        cfg.fastdds_participant_profile = kv.second.as<std::string>();
      } else if (key == "cyclonedds_config") {
        cfg.cyclonedds_config = resolve(kv.second.as<std::string>());
      } else if (key == "qos_profiles_file") {
        cfg.qos_profiles_file = resolve(kv.second.as<std::string>());
      } else if (key == "participant_name") {
        cfg.participant_name = kv.second.as<std::string>();
      } else if (key == "security_dir") {
        cfg.security_dir = resolve(kv.second.as<std::string>());
      } else if (key == "security_identity") {
        cfg.security_identity = kv.second.as<std::string>();
      } else {
        return fail(where + ": unknown key");
      }
    }
  } catch (const YAML::Exception& e) {
    return fail(path + ": transport: " + e.what());
  }
  if (auto s = cfg.validate(); !s) return s.error().context(path);
  return cfg;
}

Result<TransportConfig> TransportConfig::from_yaml_file(const std::string& path) {
  return yaml_section::guarded(path, [&] { return read_transport_config(path); });
}

namespace {
const char* env(const char* name) {
  const char* v = std::getenv(name);
  return (v && *v) ? v : nullptr;
}
}  // namespace

const char* default_profile_file() { return OMNISLAM_DEFAULT_TRANSPORT_CONFIG; }

Result<std::optional<int>> domain_id_from_environment() {
  const char* v = env("OMNISLAM_DOMAIN_ID");
  if (!v) return std::optional<int>{};
  char* end = nullptr;
  const long d = std::strtol(v, &end, 10);
  if (*end != '\0') return fail(std::string("OMNISLAM_DOMAIN_ID: '") + v + "' is not a number");
  return std::optional<int>{static_cast<int>(d)};
}

Result<std::string> default_config_file() {
  if (const char* v = env("OMNISLAM_TRANSPORT_CONFIG")) {
    if (!std::filesystem::exists(v))
      return fail(std::string("OMNISLAM_TRANSPORT_CONFIG: file '") + v + "' does not exist");
    return std::string(v);
  }
  const std::string builtin = default_profile_file();
  if (!std::filesystem::exists(builtin))
    return fail("the default transport profile '" + builtin +
                "' (built in from the source tree) does not exist; give --config FILE or set "
                "OMNISLAM_TRANSPORT_CONFIG");
  return builtin;
}

Status TransportConfig::apply_environment() {
  if (const char* v = env("OMNISLAM_DDS")) {
    auto b = parse_backend(v);
    if (!b) return b.error().context("OMNISLAM_DDS");
    backend = *b;
  }
  auto d = domain_id_from_environment();
  if (!d) return d.error();
  if (*d) domain_id = **d;
  // A participant profile name belongs to its file: another file without a
  // name means that file's default profile.
  if (const char* v = env("OMNISLAM_FASTDDS_PROFILES"); v && fastdds_profiles_file != v) {
    fastdds_profiles_file = v;
    fastdds_participant_profile.clear();
  }
  if (const char* v = env("OMNISLAM_FASTDDS_PROFILE")) fastdds_participant_profile = v;
  if (const char* v = env("OMNISLAM_CYCLONEDDS_CONFIG")) cyclonedds_config = v;
  if (const char* v = env("OMNISLAM_QOS_PROFILES")) qos_profiles_file = v;
  if (const char* v = env("OMNISLAM_SECURITY_DIR")) security_dir = v;
  if (const char* v = env("OMNISLAM_SECURITY_IDENTITY")) security_identity = v;
  return validate();
}

Status TransportOverrides::apply_to(TransportConfig& config) const {
  if (backend) {
    auto b = parse_backend(*backend);
    if (!b) return b.error().context("--dds");
    config.backend = *b;
  }
  if (domain_id) config.domain_id = *domain_id;
  if (fastdds_profiles_file && *fastdds_profiles_file != config.fastdds_profiles_file) {
    config.fastdds_profiles_file = *fastdds_profiles_file;
    config.fastdds_participant_profile.clear();  // that file's default profile
  }
  if (cyclonedds_config) config.cyclonedds_config = *cyclonedds_config;
  if (qos_profiles_file) config.qos_profiles_file = *qos_profiles_file;
  if (security_dir) config.security_dir = *security_dir;
  if (security_identity) config.security_identity = *security_identity;
  return config.validate();
}

}  // namespace omnislam::transport
