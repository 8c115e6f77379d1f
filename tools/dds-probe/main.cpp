// omnislam-dds-probe: publishes or checks deterministic samples of every
// contract type, in its own process, over either DDS backend. The
// multi-process interop tests run one as publisher and one as subscriber
// with different vendors.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <map>
#include <thread>


#include "common/core/cli.hpp"
#include "common/transport/cli_options.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/typed.hpp"
#include "tools/dds-probe/samples.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Options {
  std::string mode;
  transport::TransportCli transport;
  int count = 5;
  double timeout_s = 30;
  std::string prefix = "omnislam/interop/";
  std::vector<std::string> types;
  std::size_t scale = 64;
  std::size_t image_bytes = 200 * 1024;
};

// Reliable and transient-local: a reader that matches late still gets every
// sample (no race between discovery and the first write).
transport::QosProfile probe_qos(int count) {
  transport::QosProfile q;
  q.name = "probe";
  q.reliability = transport::Reliability::Reliable;
  q.durability = transport::Durability::TransientLocal;
  q.history = transport::History::KeepLast;
  q.depth = count;
  q.max_samples = count;
  return q;
}

template <class T>
std::string short_name() {
  return std::string(msg::type_name_v<T>).substr(15);  // after "omnislam::msg::"
}

template <class T>
std::size_t scale_for(const Options& o) {
  if constexpr (std::is_same_v<T, msg::Image>) return o.image_bytes;
  return o.scale;
}

bool wanted(const Options& o, const std::string& name) {
  if (o.types.empty()) return true;
  return std::find(o.types.begin(), o.types.end(), name) != o.types.end();
}

template <class T>
int publish_type(transport::Participant& p, const Options& o, std::vector<std::shared_ptr<void>>& keep) {
  if (!wanted(o, short_name<T>())) return 0;
  auto pub = transport::Publisher<T>::create(p, o.prefix + short_name<T>(), probe_qos(o.count));
  if (!pub) {
    std::fprintf(stderr, "%s\n", pub.message().c_str());
    return 1;
  }
  for (int k = 0; k < o.count; ++k) {
    if (auto s = (*pub)->publish(fixtures::make_sample<T>(k, scale_for<T>(o))); !s) {
      std::fprintf(stderr, "%s\n", s.message().c_str());
      return 1;
    }
  }
  keep.push_back(std::shared_ptr<transport::Publisher<T>>(std::move(*pub)));
  return 0;
}

struct Check {
  std::string name;
  std::function<int()> received;   // samples that matched
  std::function<int()> wrong;      // samples that did not
};

template <class T>
void subscribe_type(transport::Participant& p, const Options& o, std::vector<Check>& checks,
                    std::vector<std::shared_ptr<void>>& keep) {
  if (!wanted(o, short_name<T>())) return;
  auto ok = std::make_shared<std::atomic<int>>(0);
  auto bad = std::make_shared<std::atomic<int>>(0);
  typename transport::Subscriber<T>::Options so;
  const std::size_t scale = scale_for<T>(o);
  const std::string name = short_name<T>();
  so.on_message = [ok, bad, scale, name, count = o.count](T&& m) {
    const int k = ok->load() + bad->load();
    if (k < count && m == fixtures::make_sample<T>(k, scale)) {
      ++*ok;
    } else {
      ++*bad;
      std::fprintf(stderr, "%s: sample %d differs from the expected one\n", name.c_str(), k);
    }
  };
  auto sub = transport::Subscriber<T>::create(p, o.prefix + name, probe_qos(o.count), so);
  if (!sub) {
    std::fprintf(stderr, "%s\n", sub.message().c_str());
    ++*bad;
  }
  checks.push_back({name, [ok] { return ok->load(); }, [bad] { return bad->load(); }});
  if (sub) keep.push_back(std::shared_ptr<transport::Subscriber<T>>(std::move(*sub)));
  keep.push_back(ok);
  keep.push_back(bad);
}

template <class Tuple, std::size_t... I>
int publish_all(transport::Participant& p, const Options& o, std::vector<std::shared_ptr<void>>& keep,
                std::index_sequence<I...>) {
  return (publish_type<std::tuple_element_t<I, Tuple>>(p, o, keep) + ...);
}

template <class Tuple, std::size_t... I>
void subscribe_all(transport::Participant& p, const Options& o, std::vector<Check>& checks,
                   std::vector<std::shared_ptr<void>>& keep, std::index_sequence<I...>) {
  (subscribe_type<std::tuple_element_t<I, Tuple>>(p, o, checks, keep), ...);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"omnislam-dds-probe: publish or check deterministic samples of every contract type"};
  app.add_option("mode", o.mode, "publish | subscribe")->required()->check(CLI::IsMember({"publish", "subscribe"}));
  transport::add_transport_options(app, o.transport);
  app.add_option("--count", o.count, "samples per type");
  app.add_option("--timeout", o.timeout_s, "seconds to wait for readers / samples");
  app.add_option("--prefix", o.prefix, "topic name prefix (type name is appended)");
  app.add_option("--types", o.types, "only these types (e.g. RigPose Image); default all");
  app.add_option("--image-bytes", o.image_bytes, "pixel bytes per Image sample");
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);

  auto cfg = transport::resolve_transport(o.transport);
  if (!cfg) { std::fprintf(stderr, "%s\n", cfg.message().c_str()); return 2; }
  const char* dds = transport::to_string(cfg->backend);
  cfg->participant_name = "dds-probe-" + o.mode;
  auto participant = transport::create_participant(*cfg);
  if (!participant) { std::fprintf(stderr, "%s\n", participant.message().c_str()); return 2; }
  constexpr auto kAll = std::make_index_sequence<std::tuple_size_v<msg::TopicTypes>>{};
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<int>(o.timeout_s * 1000));
  std::vector<std::shared_ptr<void>> keep;

  if (o.mode == "publish") {
    if (publish_all<msg::TopicTypes>(**participant, o, keep, kAll) != 0) return 1;
    std::printf("published %d samples of each type over %s; waiting for the subscriber\n", o.count,
                dds);
    std::fflush(stdout);
    // Serve late joiners (transient local) until told to stop or timed out.
    while (!g_stop && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(50ms);
    std::printf("publisher: %s\n", g_stop ? "stopped" : "timed out");
    return g_stop ? 0 : 3;
  }

  std::vector<Check> checks;
  subscribe_all<msg::TopicTypes>(**participant, o, checks, keep, kAll);
  while (std::chrono::steady_clock::now() < deadline) {
    bool all = true;
    for (const auto& c : checks) all &= c.received() + c.wrong() >= o.count;
    if (all) break;
    std::this_thread::sleep_for(20ms);
  }
  int failures = 0;
  for (const auto& c : checks) {
    const bool ok = c.received() == o.count && c.wrong() == 0;
    std::printf("%-18s %d/%d%s\n", c.name.c_str(), c.received(), o.count, ok ? "" : "  FAILED");
    failures += ok ? 0 : 1;
  }
  std::printf("%s: %zu types, %d failed (subscriber over %s)\n", failures ? "FAIL" : "OK",
              checks.size(), failures, dds);
  return failures ? 1 : 0;
}
