#include "common/transport/service.hpp"

#include <atomic>
#include <csignal>
#include <thread>

#include "common/core/log.hpp"
#include "common/msg/rig_calibration.hpp"

namespace omnislam::transport {

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_stop_signal(int) { g_stop = 1; }
}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking calls return with EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() { return g_stop != 0; }
void request_stop() { g_stop = 1; }
void clear_stop_request() { g_stop = 0; }

bool sleep_unless_stopped(std::chrono::milliseconds d) {
  const auto end = std::chrono::steady_clock::now() + d;
  while (!stop_requested()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= end) return true;
    std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
        end - now, std::chrono::milliseconds(20)));
  }
  return false;
}

RigFollower::RigFollower(HealthReporter* health, std::string topic)
    : health_(health), topic_(std::move(topic)) {}

RigFollower::~RigFollower() { sub_.reset(); }

Result<std::unique_ptr<RigFollower>> RigFollower::create(Participant& participant,
                                                         HealthReporter* health,
                                                         Options options) {
  auto self = std::unique_ptr<RigFollower>(new RigFollower(health, options.topic));
  RigFollower* raw = self.get();
  Subscriber<msg::RigCalibration>::Options sub_options;
  sub_options.on_message = [raw](msg::RigCalibration&& m) { raw->on_calibration(std::move(m)); };
  auto sub = Subscriber<msg::RigCalibration>::create(participant, options.topic,
                                                     options.qos_profile, std::move(sub_options));
  if (!sub) return sub.error();
  self->sub_ = std::move(*sub);
  return self;
}

void RigFollower::on_calibration(msg::RigCalibration&& m) {
  auto rig = msg::from_msg(m, topic_);
  if (!rig) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++rejected_;
    }
    const std::string problem = "ignored calibration: " + rig.error().message;
    if (health_) {
      health_->add("calibrations_rejected");
      health_->report_error(problem);
    } else {
      log().warn("{}", problem);
    }
    return;
  }
  auto snapshot = std::make_shared<RigSnapshot>();
  snapshot->msg = std::move(m);
  snapshot->rig = std::move(*rig);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    snapshot->version = latest_ ? latest_->version + 1 : 1;
    latest_ = std::move(snapshot);
  }
  if (health_) health_->add("calibrations_in");
  cv_.notify_all();
}

Result<std::shared_ptr<const RigSnapshot>> RigFollower::wait(std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  std::unique_lock<std::mutex> lock(mutex_);
  while (!latest_) {
    if (stop_requested()) return fail("stopped while waiting for the rig calibration on " + topic_);
    if (std::chrono::steady_clock::now() >= end)
      return fail("no valid rig calibration on " + topic_ + " within " +
                  std::to_string(timeout.count()) + " ms" +
                  (rejected_ ? " (" + std::to_string(rejected_) + " rejected as invalid)" : ""));
    cv_.wait_for(lock, std::chrono::milliseconds(50));
  }
  return latest_;
}

std::shared_ptr<const RigSnapshot> RigFollower::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

std::uint64_t RigFollower::rejected() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rejected_;
}

Result<ServiceShell> open_service(TransportConfig config, const std::string& name) {
  config.participant_name = name;
  auto participant = create_participant(config);
  if (!participant) return participant.error();
  auto health = HealthReporter::create(**participant, name);
  if (!health) return health.error();
  return ServiceShell{std::move(*participant), std::move(*health)};
}

NodeSink health_sink(HealthReporter& health) {
  NodeSink sink;
  sink.count = [&health](const std::string& c, std::uint64_t n) { health.add(c, n); };
  sink.gauge = [&health](const std::string& c, std::uint64_t v) { health.set(c, v); };
  sink.warn = [&health](const std::string& m) { health.report_error(m); };
  sink.info = [](const std::string& m) { log().info("{}", m); };
  return sink;
}

std::chrono::milliseconds calibration_wait_limit(double timeout_s) {
  if (timeout_s > 0) return std::chrono::milliseconds(static_cast<std::int64_t>(timeout_s * 1e3));
  return std::chrono::hours(24 * 365);
}

}  // namespace omnislam::transport
