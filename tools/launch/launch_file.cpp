#include "tools/launch/launch_file.hpp"

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "common/core/yaml_section.hpp"
namespace omnislam::launch {

namespace {

std::string where_of(const YAML::Node& n, const std::string& key) {
  const auto m = n.Mark();
  return key + (m.line >= 0 ? " (line " + std::to_string(m.line + 1) + ")" : "");
}

Result<bool> truthy(const std::string& value, const std::string& where) {
  if (value == "true" || value == "1" || value == "yes" || value == "on") return true;
  if (value == "false" || value == "0" || value == "no" || value == "off" || value.empty()) return false;
  return fail(where + ": expected true/false, got '" + value + "'");
}

template <class T>
Result<T> scalar(const YAML::Node& n, const std::string& where) {
  if (!n.IsScalar()) return fail(where + ": expected a single value");
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    return fail(where + ": cannot read '" + n.Scalar() + "' as " +
                (std::is_same_v<T, std::string> ? "text" : std::is_same_v<T, bool> ? "true/false"
                                                                                   : "a number"));
  }
}

Status check_keys(const YAML::Node& map, const std::set<std::string>& allowed, const std::string& where) {
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      return fail(where + ": unknown key '" + key + "' (known: " + list + ")");
    }
  }
  return {};
}

Result<RestartPolicy> parse_restart(const YAML::Node& n, const std::string& where) {
  RestartPolicy p;
  auto mode_of = [&](const std::string& s) -> Status {
    if (s == "never") p.mode = RestartPolicy::Mode::never;
    else if (s == "on-failure" || s == "on_failure") p.mode = RestartPolicy::Mode::on_failure;
    else if (s == "always") p.mode = RestartPolicy::Mode::always;
    else return fail(where + ": restart mode must be never, on-failure or always, got '" + s + "'");
    return {};
  };
  if (n.IsScalar()) {
    if (auto s = mode_of(n.Scalar()); !s) return s.error();
    return p;
  }
  if (!n.IsMap()) return fail(where + ": expected a mode or a map");
  if (auto s = check_keys(n, {"mode", "max_restarts", "backoff_initial_s", "backoff_max_s", "stable_after_s"}, where); !s)
    return s.error();
  if (n["mode"]) {
    auto m = scalar<std::string>(n["mode"], where + ".mode");
    if (!m) return m.error();
    if (auto s = mode_of(*m); !s) return s.error();
  }
  auto num = [&](const char* key, auto* out) -> Status {
    if (!n[key]) return {};
    auto v = scalar<std::decay_t<decltype(*out)>>(n[key], where + "." + key);
    if (!v) return v.error();
    *out = *v;
    return {};
  };
  if (auto s = num("max_restarts", &p.max_restarts); !s) return s.error();
  if (auto s = num("backoff_initial_s", &p.backoff_initial_s); !s) return s.error();
  if (auto s = num("backoff_max_s", &p.backoff_max_s); !s) return s.error();
  if (auto s = num("stable_after_s", &p.stable_after_s); !s) return s.error();
  if (p.max_restarts < 0) return fail(where + ".max_restarts: must be >= 0");
  if (!(p.backoff_initial_s >= 0) || !(p.backoff_max_s >= p.backoff_initial_s))
    return fail(where + ": need 0 <= backoff_initial_s <= backoff_max_s");
  if (!(p.stable_after_s >= 0)) return fail(where + ".stable_after_s: must be >= 0");
  return p;
}

}  // namespace

Result<std::string> substitute(const std::string& text, const LaunchContext& context, int camera,
                               const std::string& where) {
  std::string out;
  for (std::size_t i = 0; i < text.size();) {
    if (text.compare(i, 2, "${") == 0) {
      const auto end = text.find('}', i + 2);
      if (end == std::string::npos) return fail(where + ": unterminated '${' in '" + text + "'");
      const std::string name = text.substr(i + 2, end - i - 2);
      if (name == "launch_dir") {
        out += context.launch_dir;
      } else if (name == "num_cameras") {
        out += std::to_string(context.num_cameras);
      } else if (name == "lidar") {
        out += context.has_lidar ? "true" : "false";
      } else if (auto it = context.vars.find(name); it != context.vars.end()) {
        // A variable's value may name the launch file's folder (a default file
        // beside it); other variables are not expanded inside values.
        const std::string& v = it->second;
        for (std::size_t j = 0; j < v.size();) {
          if (v.compare(j, 13, "${launch_dir}") == 0) {
            out += context.launch_dir;
            j += 13;
          } else {
            out += v[j++];
          }
        }
      } else {
        return fail(where + ": unknown variable '${" + name + "}' (set it with --set " + name + "=VALUE)");
      }
      i = end + 1;
    } else if (text.compare(i, 8, "{camera}") == 0) {
      if (camera < 0) return fail(where + ": '{camera}' is only allowed in per_camera services");
      out += std::to_string(camera);
      i += 8;
    } else {
      out += text[i++];
    }
  }
  return out;
}

static Result<LaunchPlan> parse_launch_yaml_unguarded(const std::string& text, const std::string& source,
                                     const LaunchContext& context_in) {
  LaunchContext context = context_in;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return fail(source + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) return fail(source + ": expected a map with 'launch' and 'services'");
  if (auto s = check_keys(root, {"launch", "vars", "services", "env"}, source); !s) return s.error();
  // Defaults of variables; --set (already in the context) wins.
  if (const YAML::Node v = root["vars"]) {
    if (!v.IsMap()) return fail(source + ": vars: expected a map name: default");
    for (const auto& kv : v) {
      const std::string k = kv.first.as<std::string>();
      auto val = scalar<std::string>(kv.second, source + ": vars." + k);
      if (!val) return val.error();
      context.vars.emplace(k, *val);
    }
  }

  LaunchPlan plan;
  plan.source = source;
  std::map<std::string, std::string> launch_env;
  if (const YAML::Node l = root["launch"]) {
    const std::string w = source + ": " + where_of(l, "launch");
    if (!l.IsMap()) return fail(w + ": expected a map");
    if (auto s = check_keys(l, {"transport_config", "stop_grace_s", "health_timeout_s"}, w); !s) return s.error();
    if (l["transport_config"]) {
      auto v = scalar<std::string>(l["transport_config"], w + ".transport_config");
      if (!v) return v.error();
      auto sub = substitute(*v, context, -1, w + ".transport_config");
      if (!sub) return sub.error();
      plan.transport_config = *sub;
    }
    for (auto [key, out] : {std::pair{"stop_grace_s", &plan.stop_grace_s},
                            std::pair{"health_timeout_s", &plan.health_timeout_s}}) {
      if (!l[key]) continue;
      auto v = scalar<double>(l[key], w + "." + key);
      if (!v) return v.error();
      if (!(*v > 0)) return fail(w + "." + key + ": must be > 0");
      *out = *v;
    }
  }
  auto read_env = [&](const YAML::Node& e, const std::string& w, int camera,
                      std::map<std::string, std::string>* out) -> Status {
    if (!e.IsMap()) return fail(w + ": expected a map NAME: value");
    for (const auto& kv : e) {
      const std::string k = kv.first.as<std::string>();
      auto v = scalar<std::string>(kv.second, w + "." + k);
      if (!v) return v.error();
      auto sub = substitute(*v, context, camera, w + "." + k);
      if (!sub) return sub.error();
      (*out)[k] = *sub;
    }
    return {};
  };
  if (const YAML::Node e = root["env"]) {
    if (auto s = read_env(e, source + ": env", -1, &launch_env); !s) return s.error();
  }

  const YAML::Node services = root["services"];
  if (!services || !services.IsSequence() || services.size() == 0)
    return fail(source + ": 'services' must be a non-empty list");
  std::set<std::string> names;
  for (std::size_t i = 0; i < services.size(); ++i) {
    const YAML::Node s = services[i];
    std::string w = source + ": " + where_of(s, "services[" + std::to_string(i) + "]");
    if (!s.IsMap()) return fail(w + ": expected a map");
    if (!s["name"] || !s["exec"]) return fail(w + ": 'name' and 'exec' are required");
    auto name = scalar<std::string>(s["name"], w + ".name");
    if (!name) return name.error();
    w += " ('" + *name + "')";
    if (auto st = check_keys(s, {"name", "exec", "args", "env", "restart", "ends_launch", "start_delay_s",
                                 "end_delay_s", "start_when_ready", "resume_when_ready", "ready_timeout_s", "per_camera", "when", "pass_transport"}, w);
        !st)
      return st.error();

    bool per_camera = false;
    if (s["per_camera"]) {
      auto v = scalar<bool>(s["per_camera"], w + ".per_camera");
      if (!v) return v.error();
      per_camera = *v;
    }
    if (s["when"]) {
      auto v = scalar<std::string>(s["when"], w + ".when");
      if (!v) return v.error();
      bool run = true;
      if (*v == "lidar") run = context.has_lidar;
      else if (*v == "no_lidar") run = !context.has_lidar;
      else if (*v == "always") run = true;
      else {
        auto sub = substitute(*v, context, -1, w + ".when");
        if (!sub) return sub.error();
        auto b = truthy(*sub, w + ".when");
        if (!b) return b.error();
        run = *b;
      }
      if (!run) continue;
    }
    ServiceSpec base;
    auto exec = scalar<std::string>(s["exec"], w + ".exec");
    if (!exec) return exec.error();
    if (s["restart"]) {
      auto r = parse_restart(s["restart"], w + ".restart");
      if (!r) return r.error();
      base.restart = *r;
    }
    for (auto [key, out] : {std::pair{"ends_launch", &base.ends_launch},
                            std::pair{"pass_transport", &base.pass_transport},
                            std::pair{"start_when_ready", &base.start_when_ready},
                            std::pair{"resume_when_ready", &base.resume_when_ready}}) {
      if (!s[key]) continue;
      auto v = scalar<bool>(s[key], w + "." + key);
      if (!v) return v.error();
      *out = *v;
    }
    if (s["start_delay_s"]) {
      auto v = scalar<double>(s["start_delay_s"], w + ".start_delay_s");
      if (!v) return v.error();
      if (!(*v >= 0)) return fail(w + ".start_delay_s: must be >= 0");
      base.start_delay_s = *v;
    }
    if (s["end_delay_s"]) {  // a number or "${var}"
      auto text = scalar<std::string>(s["end_delay_s"], w + ".end_delay_s");
      if (!text) return text.error();
      auto sub = substitute(*text, context, -1, w + ".end_delay_s");
      if (!sub) return sub.error();
      std::size_t used = 0;
      double v = -1;
      try {
        v = std::stod(*sub, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != sub->size()) return fail(w + ".end_delay_s: cannot read '" + *sub + "' as a number");
      if (!(v >= 0)) return fail(w + ".end_delay_s: must be >= 0");
      base.end_delay_s = v;
    }
    if (s["ready_timeout_s"]) {
      auto v = scalar<double>(s["ready_timeout_s"], w + ".ready_timeout_s");
      if (!v) return v.error();
      if (!(*v > 0)) return fail(w + ".ready_timeout_s: must be > 0");
      base.ready_timeout_s = *v;
    }
    const YAML::Node args = s["args"];
    if (args && !args.IsSequence()) return fail(w + ".args: expected a list");

    const int copies = per_camera ? context.num_cameras : 1;
    if (per_camera && copies <= 0)
      return fail(w + ": per_camera service but the rig has no cameras (give --rig or --cameras)");
    for (int c = 0; c < copies; ++c) {
      const int camera = per_camera ? c : -1;
      ServiceSpec spec = base;
      auto n = substitute(*name, context, camera, w + ".name");
      if (!n) return n.error();
      spec.name = *n;
      auto e = substitute(*exec, context, camera, w + ".exec");
      if (!e) return e.error();
      spec.exec = *e;
      if (args) {
        for (std::size_t a = 0; a < args.size(); ++a) {
          const std::string aw = w + ".args[" + std::to_string(a) + "]";
          auto v = scalar<std::string>(args[a], aw);
          if (!v) return v.error();
          auto sub = substitute(*v, context, camera, aw);
          if (!sub) return sub.error();
          spec.args.push_back(*sub);
        }
      }
      spec.env = launch_env;
      if (s["env"]) {
        if (auto st = read_env(s["env"], w + ".env", camera, &spec.env); !st) return st.error();
      }
      if (spec.name.empty()) return fail(w + ".name: must not be empty");
      if (!names.insert(spec.name).second) return fail(w + ": duplicate service name '" + spec.name + "'");
      plan.services.push_back(std::move(spec));
    }
  }
  if (plan.services.empty()) return fail(source + ": no service left to run after 'when' conditions");
  return plan;
}

Result<LaunchPlan> parse_launch_yaml(const std::string& text, const std::string& source,
                                     const LaunchContext& context) {
  return yaml_section::guarded(source, [&] { return parse_launch_yaml_unguarded(text, source, context); });
}

Result<LaunchPlan> read_launch_file(const std::string& path, LaunchContext context) {
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot open the launch file");
  std::stringstream ss;
  ss << in.rdbuf();
  if (context.launch_dir.empty())
    context.launch_dir = std::filesystem::absolute(std::filesystem::path(path)).parent_path().string();
  return parse_launch_yaml(ss.str(), path, context);
}

}  // namespace omnislam::launch
