#include "tools/launch/health_watch.hpp"

#include <sstream>

#include "common/core/time.hpp"
#include "common/msg/enum_names.hpp"
#include "common/transport/topics.hpp"

namespace omnislam::launch {

Result<std::unique_ptr<HealthWatch>> HealthWatch::create(transport::Participant& participant) {
  auto self = std::unique_ptr<HealthWatch>(new HealthWatch());
  HealthWatch* raw = self.get();
  transport::Subscriber<msg::Health>::Options o;
  o.on_message = [raw](msg::Health&& h) { raw->on_health(std::move(h)); };
  auto sub = transport::Subscriber<msg::Health>::create(participant, topics::kHealth, "health", std::move(o));
  if (!sub) return sub.error();
  self->sub_ = std::move(*sub);
  return self;
}

void HealthWatch::on_health(msg::Health&& h) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& seen = by_pid_[h.pid()];
  seen.health = std::move(h);
  seen.received_ns = steady_now_ns();
}

std::optional<msg::Health> HealthWatch::of_pid(long pid) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = by_pid_.find(pid);
  if (it == by_pid_.end()) return std::nullopt;
  return it->second.health;
}

std::string HealthWatch::table(const std::vector<ServiceStatus>& services) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::ostringstream os;
  std::size_t w = 7;
  for (const auto& s : services) w = std::max(w, s.name.size());
  for (const auto& s : services) {
    os << "  " << s.name << std::string(w - s.name.size(), ' ') << "  " << to_string(s.state);
    if (s.restarts) os << " (restarts " << s.restarts << ")";
    auto it = s.pid > 0 ? by_pid_.find(s.pid) : by_pid_.end();
    if (it == by_pid_.end()) {
      os << (s.pid > 0 ? "  health: none yet" : "") << "\n";
      continue;
    }
    const msg::Health& h = it->second.health;
    os << "  health: " << msg::name(h.state());
    int shown = 0;
    for (const auto& c : h.counters()) {
      if (shown++ == 6) {
        os << " ...";
        break;
      }
      os << " " << c.name().to_string() << "=" << c.value();
    }
    if (!h.last_error().to_string().empty()) os << "  last error: " << h.last_error().to_string();
    os << "\n";
  }
  return os.str();
}

std::vector<std::string> HealthWatch::silent(const std::vector<ServiceStatus>& services, double timeout_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::int64_t now = steady_now_ns();
  const auto limit = static_cast<std::int64_t>(timeout_s * 1e9);
  std::vector<std::string> out;
  for (const auto& s : services) {
    if (s.pid <= 0 || s.state != ServiceStatus::State::running) continue;
    auto first = first_seen_running_ns_.emplace(s.pid, now).first->second;
    auto it = by_pid_.find(s.pid);
    const std::int64_t last = it == by_pid_.end() ? first : it->second.received_ns;
    if (now - last > limit) out.push_back(s.name);
  }
  return out;
}

}  // namespace omnislam::launch
