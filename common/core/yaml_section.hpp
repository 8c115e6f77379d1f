// A flat configuration section of a YAML file (`tracker:`, `budget:`, ...):
// one setter per key, unknown keys and non-scalar values are errors naming
// "<source>: <section>.<key>", then the config's own validate(). Include it
// only from .cpp files (it pulls in yaml-cpp).
#pragma once

#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "common/core/result.hpp"

namespace omnislam::yaml_section {

template <class Config>
using Setter = std::function<Status(Config&, const YAML::Node&)>;
template <class Config>
using Setters = std::map<std::string, Setter<Config>>;

/// Runs `parse` (a reader walking YAML nodes) and turns a yaml-cpp exception
/// it lets out (operator[] on a scalar, as<T>() of a map or of a key that is
/// not a scalar, ...: what the reader's own checks did not foresee) into an
/// error naming `source` and where yaml-cpp was; never an exception out of a
/// reader (fuzzing found several: docs/robustness.md "Fuzzing").
template <class F>
auto guarded(const std::string& source, F&& parse) -> decltype(parse()) {
  try {
    return parse();
  } catch (const YAML::Exception& e) {
    return fail(fmt::format("{}: unexpected YAML structure: {}", source, e.what()));
  }
}

/// Reads the scalar as T into `member` (static_cast to the field's type).
template <class T, class Config, class Field>
Setter<Config> field(Field Config::*member) {
  return [member](Config& c, const YAML::Node& n) -> Status {
    try {
      c.*member = static_cast<Field>(n.as<T>());
    } catch (const YAML::Exception&) {
      return fail("expected a value of the field's type");
    }
    return ok_status();
  };
}

/// The keys of a setter table (for "every key is documented" tests).
template <class Config>
std::vector<std::string> keys(const Setters<Config>& setters) {
  std::vector<std::string> k;
  for (const auto& [name, setter] : setters) k.push_back(name);
  return k;
}

/// Defaults, overridden by `section:` of the YAML `text` (missing section:
/// all defaults), then Config::validate().
template <class Config>
Result<Config> from_text_unguarded(const std::string& text, const std::string& source, const std::string& section,
                                   const Setters<Config>& setters) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return fail(fmt::format("{}: not valid YAML: {}", source, e.what()));
  }
  Config config;
  const YAML::Node t = root.IsMap() ? root[section] : YAML::Node();
  if (t) {
    if (!t.IsMap()) return fail(fmt::format("{}: {}: expected a map of settings", source, section));
    for (const auto& kv : t) {
      const std::string key = kv.first.as<std::string>();
      const auto it = setters.find(key);
      if (it == setters.end()) return fail(fmt::format("{}: {}.{}: unknown key", source, section, key));
      if (!kv.second.IsScalar()) return fail(fmt::format("{}: {}.{}: expected a single value", source, section, key));
      if (auto s = it->second(config, kv.second); !s)
        return fail(fmt::format("{}: {}.{}: {} (got '{}')", source, section, key, s.message(),
                                kv.second.as<std::string>()));
    }
  }
  if (auto s = config.validate(); !s) return s.error().context(source);
  return config;
}

template <class Config>
Result<Config> from_text(const std::string& text, const std::string& source, const std::string& section,
                         const Setters<Config>& setters) {
  return guarded(source, [&] { return from_text_unguarded<Config>(text, source, section, setters); });
}

/// The same from a file; "cannot open the <section> config file" when unreadable.
template <class Config>
Result<Config> from_file(const std::string& path, const std::string& section, const Setters<Config>& setters) {
  std::ifstream in(path);
  if (!in) return fail(fmt::format("{}: cannot open the {} config file", path, section));
  std::stringstream ss;
  ss << in.rdbuf();
  return from_text<Config>(ss.str(), path, section, setters);
}

}  // namespace omnislam::yaml_section
