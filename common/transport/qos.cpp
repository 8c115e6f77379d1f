#include "common/transport/qos.hpp"

#include <cmath>

#include <yaml-cpp/yaml.h>

#include "common/core/yaml_section.hpp"

namespace omnislam::transport {

Status QosProfile::validate() const {
  const std::string where = "QoS profile '" + name + "'";
  if (name.empty()) return fail("QoS profile: empty name");
  if (history == History::KeepLast && depth < 1)
    return fail(where + ": depth must be >= 1, got " + std::to_string(depth));
  if (max_samples < 1)
    return fail(where + ": max_samples must be >= 1, got " + std::to_string(max_samples));
  if (history == History::KeepLast && depth > max_samples)
    return fail(where + ": depth " + std::to_string(depth) + " exceeds max_samples " +
                std::to_string(max_samples));
  if (!(max_blocking_time_s > 0) || !std::isfinite(max_blocking_time_s))
    return fail(where + ": max_blocking_time_s must be a finite number > 0");
  return {};
}

QosLibrary QosLibrary::builtin() {
  QosLibrary lib;
  lib.set({"sensor", Reliability::BestEffort, Durability::Volatile, History::KeepLast, 2});
  lib.set({"state", Reliability::Reliable, Durability::TransientLocal, History::KeepLast, 10});
  lib.set({"calibration", Reliability::Reliable, Durability::TransientLocal, History::KeepLast, 1});
  lib.set({"stream", Reliability::Reliable, Durability::Volatile, History::KeepAll, 1, 100000, 5.0});
  lib.set({"health", Reliability::Reliable, Durability::TransientLocal, History::KeepLast, 1});
  return lib;
}

namespace {
template <class E>
Result<E> parse_enum(const YAML::Node& node, const std::string& where,
                     const std::map<std::string, E>& names) {
  const std::string s = node.as<std::string>();
  auto it = names.find(s);
  if (it == names.end()) {
    std::string allowed;
    for (const auto& [k, v] : names) allowed += (allowed.empty() ? "" : ", ") + k;
    return fail(where + ": '" + s + "' is not one of " + allowed);
  }
  return it->second;
}
}  // namespace

static Result<QosLibrary> read_qos_profiles(const std::string& path) {
  QosLibrary lib = QosLibrary::builtin();
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    return fail(path + ": cannot read QoS profiles: " + e.what());
  }
  if (!root.IsMap()) return fail(path + ": missing map 'profiles' (the file is not a YAML map)");
  const YAML::Node profiles = root["profiles"];
  if (!profiles || !profiles.IsMap()) return fail(path + ": missing map 'profiles'");
  static const std::map<std::string, Reliability> kRel{{"best_effort", Reliability::BestEffort},
                                                       {"reliable", Reliability::Reliable}};
  static const std::map<std::string, Durability> kDur{
      {"volatile", Durability::Volatile}, {"transient_local", Durability::TransientLocal}};
  static const std::map<std::string, History> kHist{{"keep_last", History::KeepLast},
                                                    {"keep_all", History::KeepAll}};
  for (const auto& kv : profiles) {
    QosProfile p;
    p.name = kv.first.as<std::string>();
    if (auto existing = lib.get(p.name)) p = *existing;
    const std::string where = path + ": profiles." + p.name;
    const YAML::Node& n = kv.second;
    if (!n.IsMap()) return fail(where + ": expected a map");
    try {
      for (const auto& field : n) {
        const std::string key = field.first.as<std::string>();
        const std::string fwhere = where + "." + key;
        if (key == "reliability") {
          auto v = parse_enum(field.second, fwhere, kRel);
          if (!v) return v.error();
          p.reliability = *v;
        } else if (key == "durability") {
          auto v = parse_enum(field.second, fwhere, kDur);
          if (!v) return v.error();
          p.durability = *v;
        } else if (key == "history") {
          auto v = parse_enum(field.second, fwhere, kHist);
          if (!v) return v.error();
          p.history = *v;
        } else if (key == "depth") {
          p.depth = field.second.as<int>();
        } else if (key == "max_samples") {
          p.max_samples = field.second.as<int>();
        } else if (key == "max_blocking_time_s") {
          p.max_blocking_time_s = field.second.as<double>();
        } else {
          return fail(fwhere + ": unknown key (known: reliability, durability, history, depth, "
                               "max_samples, max_blocking_time_s)");
        }
      }
    } catch (const YAML::Exception& e) {
      return fail(where + ": " + e.what());
    }
    if (auto s = p.validate(); !s) return fail(path + ": " + s.message());
    lib.set(p);
  }
  return lib;
}

Result<QosLibrary> QosLibrary::from_yaml_file(const std::string& path) {
  return yaml_section::guarded(path, [&] { return read_qos_profiles(path); });
}

Result<QosProfile> QosLibrary::get(const std::string& name) const {
  auto it = profiles_.find(name);
  if (it == profiles_.end()) {
    std::string known;
    for (const auto& [k, v] : profiles_) known += (known.empty() ? "" : ", ") + k;
    return fail("unknown QoS profile '" + name + "' (known: " + known + ")");
  }
  return it->second;
}

}  // namespace omnislam::transport
