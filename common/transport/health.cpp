#include "common/transport/health.hpp"

#include <unistd.h>

#include <algorithm>

#include "common/core/log.hpp"
#include "common/core/time.hpp"

namespace omnislam::transport {

Result<std::unique_ptr<HealthReporter>> HealthReporter::create(Participant& participant,
                                                               const std::string& service,
                                                               Options options) {
  if (service.empty()) return fail("health: empty service name");
  if (options.min_visible.count() < 0 || options.stop_linger.count() < 0)
    return fail("health: min_visible and stop_linger must not be negative");
  auto pub = Publisher<msg::Health>::create(participant, options.topic, "health");
  if (!pub) return pub.error();
  auto r = std::unique_ptr<HealthReporter>(
      new HealthReporter(participant, std::move(*pub), service, std::move(options)));
  r->thread_ = std::thread([p = r.get()] { p->run(); });
  return r;
}

HealthReporter::HealthReporter(Participant& participant, std::unique_ptr<Publisher<msg::Health>> pub,
                               std::string service, Options o)
    : participant_(participant), pub_(std::move(pub)), service_(std::move(service)), options_(std::move(o)) {
  char name[256] = {0};
  if (gethostname(name, sizeof(name) - 1) == 0) host_ = name;
}

HealthReporter::~HealthReporter() { stop(); }

void HealthReporter::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) return;  // stopped before (the service called stop(), then the destructor runs)
    stop_ = true;
    state_ = msg::SERVICE_STOPPING;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  (void)publish();
  deliver_last_health();
}

int HealthReporter::discovered_readers() {
  for (const auto& t : participant_.discovered_topics())
    if (t.topic == options_.topic) return t.readers;
  return 0;
}

void HealthReporter::deliver_last_health() {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + options_.stop_linger;
  const auto visible_until = created_ + options_.min_visible;
  // 1 and 2: discovery (polled; both vendors report it only through their
  // discovery callbacks / built-in topics, which the participant collects).
  while (Clock::now() < deadline) {
    if (Clock::now() >= visible_until && pub_->matched_readers() >= discovered_readers()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // 3: acknowledgements, in the time that is left (a zero wait still
  // returns at once when every matched reader has acknowledged).
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  (void)pub_->wait_for_acks(std::max(left, std::chrono::milliseconds(0)));
}

void HealthReporter::set_state(msg::ServiceState state) {
  bool changed;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) return;
    changed = state_ != state;
    state_ = state;
  }
  if (changed) (void)publish();
}

void HealthReporter::add(const std::string& counter, std::uint64_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  counters_[counter] += n;
}

void HealthReporter::set(const std::string& counter, std::uint64_t value) {
  std::lock_guard<std::mutex> lock(mutex_);
  counters_[counter] = value;
}

void HealthReporter::report_error(const std::string& message) {
  log().warn("{}", message);
  bool changed = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    last_error_ = message.substr(0, 511);
    last_error_ns_ = now_ns();
    if (state_ == msg::SERVICE_OK || state_ == msg::SERVICE_STARTING) {
      changed = state_ != msg::SERVICE_DEGRADED;
      state_ = msg::SERVICE_DEGRADED;
    }
  }
  if (changed) (void)publish();
}

msg::Health HealthReporter::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  msg::Health h;
  h.stamp_ns(now_ns());
  h.service(service_);
  h.host(host_);
  h.pid(static_cast<std::int32_t>(getpid()));
  h.state(state_);
  for (const auto& [name, value] : counters_) {
    if (h.counters().size() == 64) break;  // sequence<Counter, 64>
    msg::Counter c;
    c.name(name);
    c.value(value);
    h.counters().push_back(c);
  }
  h.last_error(last_error_);
  h.last_error_ns(last_error_ns_);
  return h;
}

Status HealthReporter::publish() { return pub_->publish(snapshot()); }

void HealthReporter::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    lock.unlock();
    (void)publish();
    lock.lock();
    cv_.wait_for(lock, options_.period, [this] { return stop_; });
  }
}

}  // namespace omnislam::transport
