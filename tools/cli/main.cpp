// omnislam: the headless command-line client. Uses only DDS, works with
// either backend and against services running the other one.
//
//   omnislam topic list [--wait S]             topics seen on the network, with types and endpoint counts
//   omnislam topic echo TOPIC [--count N]      messages in readable form (images/scans summarised)
//   omnislam topic hz TOPIC [--window S]       message rate, interval jitter and bandwidth
//   omnislam status [--follow]                 every service's Health in a table
//   omnislam pose [--follow]                   rig poses, one line each
#include <algorithm>
#include <cmath>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include "common/core/cli.hpp"
#include <fmt/format.h>

#include "common/core/log.hpp"
#include "common/core/time.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topic_registry.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "common/msg/enum_names.hpp"
#include "tools/cli/describe.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

std::unique_ptr<transport::Participant> join(const transport::TransportCli& cli) {
  auto cfg = transport::resolve_transport(cli);
  if (!cfg) {
    std::cerr << "omnislam: " << cfg.message() << "\n";
    return nullptr;
  }
  auto p = transport::create_participant(*cfg);
  if (!p) {
    std::cerr << "omnislam: " << p.message() << "\n";
    return nullptr;
  }
  return std::move(*p);
}

/// Type and QoS for reading `topic`: the registry first, then discovery
/// (waiting up to `wait` for a writer to show up).
Result<topics::TopicInfo> resolve_topic(transport::Participant& p, const std::string& topic,
                                        std::chrono::milliseconds wait) {
  if (auto known = topics::find_topic(topic)) return *known;
  const auto end = std::chrono::steady_clock::now() + wait;
  do {
    for (const auto& t : p.discovered_topics())
      if (t.topic == topic) return topics::TopicInfo{topic, t.type_name, "sensor"};  // best effort matches any writer
    std::this_thread::sleep_for(50ms);
  } while (std::chrono::steady_clock::now() < end && !transport::stop_requested());
  return fail(topic + ": not an omnislam topic and no writer of it was discovered within " +
              std::to_string(wait.count()) + " ms");
}

/// A raw reader of `topic` with the type and QoS resolve_topic() finds.
Result<std::unique_ptr<transport::RawReader>> open_reader(transport::Participant& p, const std::string& topic,
                                                          std::string* type_name, transport::RawCallback on_sample) {
  auto info = resolve_topic(p, topic, 5000ms);
  if (!info) return info.error();
  auto qos = p.qos().get(info->qos_profile);
  if (!qos) return qos.error();
  if (type_name) *type_name = info->type_name;
  return p.create_reader(topic, info->type_name, *qos, std::move(on_sample));
}

struct RawQueue {
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<transport::RawSample> samples;
};

int topic_list(transport::Participant& p, double wait_s) {
  transport::sleep_unless_stopped(std::chrono::milliseconds(static_cast<int>(wait_s * 1000)));
  const auto found = p.discovered_topics();
  if (found.empty()) {
    std::cout << "no topics discovered in domain " << p.domain_id() << " within " << wait_s << " s\n";
    return 1;
  }
  std::size_t w = 5;
  for (const auto& t : found) w = std::max(w, t.topic.size());
  std::cout << fmt::format("{:<{}}  {:<34} {:>7} {:>7}\n", "topic", w, "type", "writers", "readers");
  for (const auto& t : found)
    std::cout << fmt::format("{:<{}}  {:<34} {:>7} {:>7}{}\n", t.topic, w, t.type_name, t.writers, t.readers,
                             topics::find_topic(t.topic) ? "" : "  (not an omnislam topic)");
  return 0;
}

int topic_echo(transport::Participant& p, const std::string& topic, int count, double timeout_s, bool full) {
  RawQueue q;
  std::string type_name;
  auto reader = open_reader(p, topic, &type_name, [&q](transport::RawSample&& s) {
    std::lock_guard<std::mutex> lock(q.mutex);
    if (q.samples.size() > 64) q.samples.pop_front();  // a slow terminal must not grow memory
    q.samples.push_back(std::move(s));
    q.cv.notify_one();
  });
  if (!reader) {
    std::cerr << "omnislam: " << reader.message() << "\n";
    return 1;
  }
  int printed = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  while (!transport::stop_requested() && (count <= 0 || printed < count)) {
    if (timeout_s > 0 && std::chrono::steady_clock::now() > end) break;
    std::unique_lock<std::mutex> lock(q.mutex);
    q.cv.wait_for(lock, 100ms, [&] { return !q.samples.empty(); });
    if (q.samples.empty()) continue;
    auto s = std::move(q.samples.front());
    q.samples.pop_front();
    lock.unlock();
    auto text = cli::describe_cdr(type_name, s.cdr, topic, full);
    std::cout << "--- " << topic << " (" << s.cdr.size() << " bytes)\n"
              << (text ? *text : "malformed: " + text.message() + "\n");
    std::cout.flush();
    ++printed;
  }
  if (printed == 0) {
    std::cerr << "omnislam: no message on " << topic << (timeout_s > 0 ? fmt::format(" within {} s", timeout_s) : "")
              << "\n";
    return 1;
  }
  return 0;
}


int topic_hz(transport::Participant& p, const std::string& topic, double window_s, int reports) {
  std::mutex mutex;
  std::vector<std::int64_t> arrivals;
  std::uint64_t bytes = 0;
  auto reader = open_reader(p, topic, nullptr, [&](transport::RawSample&& s) {
    std::lock_guard<std::mutex> lock(mutex);
    arrivals.push_back(steady_now_ns());
    bytes += s.cdr.size();
  });
  if (!reader) {
    std::cerr << "omnislam: " << reader.message() << "\n";
    return 1;
  }
  int done = 0;
  bool any = false;
  while (!transport::stop_requested() && (reports <= 0 || done < reports)) {
    if (!transport::sleep_unless_stopped(std::chrono::milliseconds(static_cast<int>(window_s * 1000)))) break;
    std::vector<std::int64_t> t;
    std::uint64_t b = 0;
    {
      std::lock_guard<std::mutex> lock(mutex);
      t.swap(arrivals);
      std::swap(b, bytes);
    }
    ++done;
    if (t.size() < 2) {
      std::cout << fmt::format("{}: {} messages in {:.1f} s\n", topic, t.size(), window_s);
      std::cout.flush();
      any = any || !t.empty();
      continue;
    }
    any = true;
    double sum = 0, sum2 = 0, lo = 1e300, hi = 0;
    for (std::size_t i = 1; i < t.size(); ++i) {
      const double dt = (t[i] - t[i - 1]) * 1e-9;
      sum += dt;
      sum2 += dt * dt;
      lo = std::min(lo, dt);
      hi = std::max(hi, dt);
    }
    const double n = double(t.size() - 1), mean = sum / n;
    const double sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    std::cout << fmt::format("{}: {:.2f} Hz  interval mean {:.2f} ms  min {:.2f}  max {:.2f}  std {:.2f} ms  "
                             "{:.2f} MB/s  ({} messages)\n",
                             topic, 1.0 / mean, mean * 1e3, lo * 1e3, hi * 1e3, sd * 1e3, b / window_s / 1e6,
                             t.size());
    std::cout.flush();
  }
  return any ? 0 : 1;
}

struct HealthTable {
  std::mutex mutex;
  std::map<std::pair<std::string, long>, std::pair<msg::Health, std::int64_t>> rows;  // (service, pid) -> (health, received)
};

void print_status(HealthTable& table) {
  std::lock_guard<std::mutex> lock(table.mutex);
  if (table.rows.empty()) {
    std::cout << "no Health received\n";
    return;
  }
  std::cout << fmt::format("{:<24} {:<16} {:>8} {:<9} {:>6}  {}\n", "service", "host", "pid", "state", "age", "counters / last error");
  const std::int64_t now = steady_now_ns();
  for (const auto& [key, row] : table.rows) {
    const msg::Health& h = row.first;
    std::string counters;
    for (const auto& c : h.counters()) counters += fmt::format("{}={} ", c.name().to_string(), c.value());
    std::cout << fmt::format("{:<24} {:<16} {:>8} {:<9} {:>5.1f}s  {}\n", h.service().to_string(),
                             h.host().to_string(), h.pid(), msg::name(h.state()), (now - row.second) * 1e-9,
                             counters);
    if (!h.last_error().to_string().empty()) std::cout << fmt::format("{:<63}last error: {}\n", "", h.last_error().to_string());
  }
  std::cout.flush();
}

int status(transport::Participant& p, double wait_s, bool follow) {
  HealthTable table;
  transport::Subscriber<msg::Health>::Options o;
  o.on_message = [&](msg::Health&& h) {
    std::lock_guard<std::mutex> lock(table.mutex);
    table.rows[{h.service().to_string(), h.pid()}] = {std::move(h), steady_now_ns()};
  };
  auto sub = transport::Subscriber<msg::Health>::create(p, topics::kHealth, "health", std::move(o));
  if (!sub) {
    std::cerr << "omnislam: " << sub.message() << "\n";
    return 1;
  }
  transport::sleep_unless_stopped(std::chrono::milliseconds(static_cast<int>(wait_s * 1000)));
  print_status(table);
  while (follow && transport::sleep_unless_stopped(1000ms)) {
    std::cout << "\n";
    print_status(table);
  }
  std::lock_guard<std::mutex> lock(table.mutex);
  return table.rows.empty() ? 1 : 0;
}

int pose(transport::Participant& p, const std::string& topic, bool follow, int count, double timeout_s) {
  auto sub = transport::Subscriber<msg::RigPose>::create(p, topic, "state", {256, {}});
  if (!sub) {
    std::cerr << "omnislam: " << sub.message() << "\n";
    return 1;
  }
  const int want = follow ? count : std::max(count, 1);
  int printed = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  while (!transport::stop_requested() && (want <= 0 || printed < want)) {
    if (timeout_s > 0 && std::chrono::steady_clock::now() > end) break;
    if (auto m = (*sub)->wait_take(100ms)) {
      std::cout << cli::pose_line(*m) << "\n";
      std::cout.flush();
      ++printed;
    }
  }
  if (printed == 0) std::cerr << "omnislam: no pose on " << topic << "\n";
  return printed > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"omnislam: headless DDS client for a running omnislam system (either DDS backend)"};
  app.require_subcommand(1);
  app.fallthrough();
  transport::TransportCli tcli;
  transport::add_transport_options(app, tcli);

  auto* topic = app.add_subcommand("topic", "list, echo or measure topics");
  topic->require_subcommand(1);
  double list_wait = 2.0;
  auto* list = topic->add_subcommand("list", "topics discovered on the network, with types and endpoint counts");
  list->add_option("--wait", list_wait, "discovery time before listing [s]")->check(cli::at_least(0));

  std::string echo_topic;
  int echo_count = 0;
  double echo_timeout = 0;
  bool echo_full = false;
  auto* echo = topic->add_subcommand("echo", "print messages of a topic in readable form");
  echo->add_option("topic", echo_topic, "topic name, e.g. omnislam/rig/pose")->required();
  echo->add_option("--count,-n", echo_count, "stop after N messages (0 = until Ctrl-C)");
  echo->add_option("--timeout", echo_timeout, "stop after S seconds (0 = no limit)")->check(cli::at_least(0));
  echo->add_flag("--full", echo_full, "print every element of lists (features, points, ...)");

  std::string hz_topic;
  double hz_window = 2.0;
  int hz_reports = 0;
  auto* hz = topic->add_subcommand("hz", "message rate, interval statistics and bandwidth of a topic");
  hz->add_option("topic", hz_topic, "topic name")->required();
  hz->add_option("--window", hz_window, "report period [s]")->check(cli::above(0));
  hz->add_option("--reports", hz_reports, "stop after N reports (0 = until Ctrl-C)");

  double status_wait = 2.0;
  bool status_follow = false;
  auto* st = app.add_subcommand("status", "every service's Health in a table");
  st->add_option("--wait", status_wait, "listen this long before the first table [s]")->check(cli::at_least(0));
  st->add_flag("--follow,-f", status_follow, "refresh every second until Ctrl-C");

  std::string pose_topic = topics::kRigPose;
  bool pose_follow = false;
  int pose_count = 0;
  double pose_timeout = 0;
  auto* ps = app.add_subcommand("pose", "rig poses, one line each");
  ps->add_option("--topic", pose_topic, "pose topic");
  ps->add_flag("--follow,-f", pose_follow, "keep printing until Ctrl-C (or --count)");
  ps->add_option("--count,-n", pose_count, "stop after N poses");
  ps->add_option("--timeout", pose_timeout, "stop after S seconds (0 = no limit)")->check(cli::at_least(0));

  if (auto rc = cli::parse(app, argc, argv)) return *rc;
  init_logging("omnislam");
  transport::install_stop_handlers();
  auto p = join(tcli);
  if (!p) return 2;
  if (list->parsed()) return topic_list(*p, list_wait);
  if (echo->parsed()) return topic_echo(*p, echo_topic, echo_count, echo_timeout, echo_full);
  if (hz->parsed()) return topic_hz(*p, hz_topic, hz_window, hz_reports);
  if (st->parsed()) return status(*p, status_wait, status_follow);
  if (ps->parsed()) return pose(*p, pose_topic, pose_follow, pose_count, pose_timeout);
  return 2;
}
