// omnislam-bench-transport: latency (p50/p99 round trip) and throughput of
// the omnislam transport for small and image-sized samples, per backend and
// network profile, printed beside Cyclone's own `ddsperf` run in the same
// invocation on the same loopback configuration (ratio ours / ddsperf).
//
// Our numbers include the whole typed path: fill an Image, CDR-encode,
// DDS write, receive, CDR-decode (and for ping-pong the echo does it again).
//
// DDS Security (docs/security.md): the profiles `<profile>-secure` and
// `<profile>-signed` run the same measurements secured with folders that
// tools/security-init makes at start (in --security-root): "secure" encrypts
// every payload (governance --sensors encrypt), "signed" only signs the
// image payloads (--sensors sign). Samples of at least 64 kB go on an image
// topic (omnislam/cam/9xx/image: the sensor rule), smaller ones on a state
// topic (omnislam/bench/...: encrypted payload + signed submessages, as
// poses), so each size is protected as the pipeline protects it. Their rows
// end with the ratio to the plain profile of the same run.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <cstdio>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <regex>
#include <sstream>
#include <thread>

#include <sys/prctl.h>

#include <CLI/CLI.hpp>

#include "common/core/cli.hpp"

#include "common/core/subprocess.hpp"
#include "common/core/time.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/typed.hpp"

using namespace omnislam;
using namespace std::chrono_literals;

namespace {

struct Options {
  std::string role = "main";
  std::string profile = "fastdds-udp";  // for child roles
  std::vector<std::string> profiles = {"fastdds-udp", "fastdds-shm", "cyclone-udp"};
  std::vector<std::size_t> sizes = {1024, 1616 * 1232 * 3};
  double seconds = 3.0;
  int domain = 77;
  std::size_t size = 1024;
  std::string deploy = OMNISLAM_DEPLOY_DIR;
  bool ddsperf = true;
  /// Folder with the "secure" and "signed" security folders (made by main).
  std::string security_root = (std::filesystem::temp_directory_path() / "omnislam_bench_security").string();
};

/// "fastdds-udp-secure" -> {"fastdds-udp", "secure"}; a plain profile -> {profile, ""}.
std::pair<std::string, std::string> split_security(const std::string& profile) {
  for (const char* suffix : {"-secure", "-signed"}) {
    const std::string sfx = suffix;
    if (profile.size() > sfx.size() && profile.compare(profile.size() - sfx.size(), sfx.size(), sfx) == 0)
      return {profile.substr(0, profile.size() - sfx.size()), sfx.substr(1)};
  }
  return {profile, ""};
}

/// The bench topic `role` (ping, pong, stream) for samples of `bytes`: an image topic for
/// image-sized samples on a secured profile (the governance's sensor rule), else omnislam/bench/<role>.
std::string bench_topic(const std::string& profile, const std::string& role, std::size_t bytes) {
  if (split_security(profile).second.empty() || bytes < 65536) return "omnislam/bench/" + role;
  const int index = role == "ping" ? 900 : role == "pong" ? 901 : 902;
  return "omnislam/cam/" + std::to_string(index) + "/image";
}

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

Result<transport::TransportConfig> config_for(const Options& o, const std::string& secured_profile) {
  const auto [profile, security] = split_security(secured_profile);
  transport::TransportConfig c;
  if (!security.empty()) {
    c.security_dir = o.security_root + "/" + security;
    c.participant_name = "bench";
  }
  c.domain_id = o.domain;
  c.qos_profiles_file = o.deploy + "/qos_profiles.yaml";
  c.cyclonedds_config = o.deploy + "/cyclonedds/loopback.xml";
  c.fastdds_participant_profile = "omnislam";
  if (profile == "fastdds-udp") {
    c.backend = transport::Backend::FastDds;
    c.fastdds_profiles_file = o.deploy + "/fastdds/loopback-udp.xml";
  } else if (profile == "fastdds-shm") {
    c.backend = transport::Backend::FastDds;
    c.fastdds_profiles_file = o.deploy + "/fastdds/local-shm.xml";
    c.fastdds_participant_profile = "omnislam_local";
  } else if (profile == "cyclone-udp") {
    c.backend = transport::Backend::Cyclone;
  } else {
    return fail("unknown profile '" + secured_profile +
                "' (fastdds-udp, fastdds-shm, cyclone-udp, each also with -secure or -signed)");
  }
  return c;
}

msg::Image make_image(std::size_t bytes) {
  msg::Image m;
  m.encoding("mono8");
  m.width(static_cast<std::uint32_t>(std::min<std::size_t>(bytes, 1616)));
  m.height(static_cast<std::uint32_t>(std::max<std::size_t>(1, bytes / m.width())));
  m.step(m.width());
  m.data().assign(bytes, 0x5a);
  return m;
}

/// Lossless stream for the throughput test (as ddsperf's reliable keep-all):
/// history bounded to ~256 MB of samples; a full history holds the writer back.
transport::QosProfile lossless_for(std::size_t bytes) {
  transport::QosProfile q;
  q.name = "bench_lossless";
  q.history = transport::History::KeepAll;
  q.max_samples = static_cast<int>(std::clamp<std::size_t>((256u << 20) / std::max<std::size_t>(bytes, 1), 8, 20000));
  q.max_blocking_time_s = 1.0;
  return q;
}

transport::QosProfile reliable_depth(int depth) {
  transport::QosProfile q;
  q.name = "bench";
  q.depth = depth;
  q.max_samples = depth;
  q.max_blocking_time_s = 5;
  return q;
}

// --- child roles -------------------------------------------------------------
int run_pong(const Options& o) {
  auto cfg = config_for(o, o.profile);
  if (!cfg) return 2;
  auto p = transport::create_participant(*cfg);
  if (!p) { std::fprintf(stderr, "%s\n", p.message().c_str()); return 2; }
  auto pub = transport::Publisher<msg::Image>::create(**p, bench_topic(o.profile, "pong", o.size), reliable_depth(4));
  if (!pub) { std::fprintf(stderr, "%s\n", pub.message().c_str()); return 2; }
  transport::Publisher<msg::Image>* out = pub->get();
  transport::Subscriber<msg::Image>::Options so;
  so.on_message = [out](msg::Image&& m) { (void)out->publish(m); };
  auto sub = transport::Subscriber<msg::Image>::create(**p, bench_topic(o.profile, "ping", o.size), reliable_depth(4), so);
  if (!sub) { std::fprintf(stderr, "%s\n", sub.message().c_str()); return 2; }
  while (!g_stop) std::this_thread::sleep_for(20ms);
  return 0;
}

int run_sink(const Options& o) {
  auto cfg = config_for(o, o.profile);
  if (!cfg) return 2;
  auto p = transport::create_participant(*cfg);
  if (!p) { std::fprintf(stderr, "%s\n", p.message().c_str()); return 2; }
  std::atomic<std::uint64_t> bytes{0}, count{0};
  std::atomic<std::int64_t> first_ns{0}, last_ns{0};
  transport::Subscriber<msg::Image>::Options so;
  so.on_message = [&](msg::Image&& m) {
    const auto now = steady_now_ns();
    if (count.fetch_add(1) == 0) first_ns = now;
    last_ns = now;
    bytes += m.data().size();
  };
  auto sub = transport::Subscriber<msg::Image>::create(**p, bench_topic(o.profile, "stream", o.size), lossless_for(o.size), so);
  if (!sub) return 2;
  while (!g_stop) std::this_thread::sleep_for(20ms);
  const double secs = (last_ns - first_ns) * 1e-9;
  // Rate over all but the first sample (its arrival starts the clock).
  std::printf("SINK %llu %llu %.9f\n", static_cast<unsigned long long>(count.load()),
              static_cast<unsigned long long>(bytes.load()), secs);
  return 0;
}

// --- measurements --------------------------------------------------------------
struct Latency {
  double p50_us = 0, p99_us = 0;
  std::size_t samples = 0;
};

std::vector<std::string> child_args(const char* self, const Options& o, const std::string& role,
                                    const std::string& profile) {
  return {self, "--role", role, "--profile", profile, "--domain", std::to_string(o.domain),
          "--deploy", o.deploy, "--security-root", o.security_root};
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))];
}

Result<Latency> ping(const char* self, const Options& o, const std::string& profile, std::size_t size) {
  auto pong_args = child_args(self, o, "pong", profile);
  pong_args.insert(pong_args.end(), {"--size", std::to_string(size)});
  Child pong(pong_args, {}, "/tmp/omnislam_bench_pong.log");
  auto cfg = config_for(o, profile);
  if (!cfg) return cfg.error();
  auto p = transport::create_participant(*cfg);
  if (!p) return p.error();
  // As ddsperf does: the reply callback takes the time and sends the next
  // ping itself, so no thread wake-up sits inside the measured round trip.
  std::mutex mutex;
  msg::Image img = make_image(size);
  std::uint64_t seq = 0;
  std::int64_t t0 = 0, last_progress = 0;
  bool running = true;
  std::vector<double> rtt_us;
  transport::Publisher<msg::Image>* out = nullptr;
  auto send_next_locked = [&] {
    img.image_seq(++seq);
    t0 = steady_now_ns();
    (void)out->publish(img);
  };
  transport::Subscriber<msg::Image>::Options so;
  so.on_message = [&](msg::Image&& m) {
    const auto t1 = steady_now_ns();
    std::lock_guard<std::mutex> lock(mutex);
    if (m.image_seq() != seq) return;
    if (seq > 10) rtt_us.push_back((t1 - t0) * 1e-3);  // skip warm-up
    last_progress = t1;
    if (running) send_next_locked();
  };
  auto sub = transport::Subscriber<msg::Image>::create(**p, bench_topic(profile, "pong", size), reliable_depth(4), so);
  auto pub = transport::Publisher<msg::Image>::create(**p, bench_topic(profile, "ping", size), reliable_depth(4));
  if (!sub || !pub) return fail("cannot create bench endpoints: " + (sub ? pub.message() : sub.message()));
  if (!(*pub)->wait_for_readers(1, 15s) || !(*sub)->wait_for_writers(1, 15s))
    return fail(profile + ": pong did not appear");
  out = pub->get();
  int restarts = 0;
  {
    std::lock_guard<std::mutex> lock(mutex);
    last_progress = steady_now_ns();
    send_next_locked();
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
  while (std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(50ms);
    std::lock_guard<std::mutex> lock(mutex);
    if (steady_now_ns() - last_progress > 2'000'000'000ll) {  // a ping or pong was lost
      ++restarts;
      last_progress = steady_now_ns();
      send_next_locked();
    }
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    running = false;
  }
  sub->reset();  // no callbacks after this point
  pong.terminate();
  pong.wait(5s);
  Latency l;
  l.p50_us = percentile(rtt_us, 0.5);
  l.p99_us = percentile(rtt_us, 0.99);
  l.samples = rtt_us.size();
  if (rtt_us.empty()) return fail(profile + ": no round trip completed (" + std::to_string(restarts) + " restarts)");
  return l;
}

Result<double> throughput_MBps(const char* self, const Options& o, const std::string& profile, std::size_t size) {
  auto sink_args = child_args(self, o, "sink", profile);
  sink_args.insert(sink_args.end(), {"--size", std::to_string(size)});
  Child sink(sink_args, {}, "/tmp/omnislam_bench_sink.log");
  auto cfg = config_for(o, profile);
  if (!cfg) return cfg.error();
  auto p = transport::create_participant(*cfg);
  if (!p) return p.error();
  auto pub = transport::Publisher<msg::Image>::create(**p, bench_topic(profile, "stream", size), lossless_for(size));
  if (!pub) return pub.error();
  if (!(*pub)->wait_for_readers(1, 15s)) return fail(profile + ": sink did not appear");
  std::this_thread::sleep_for(300ms);
  msg::Image img = make_image(size);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
  std::uint64_t sent = 0, refused = 0;
  while (std::chrono::steady_clock::now() < end) {
    img.image_seq(sent + 1);
    if (auto s = (*pub)->publish(img); s.ok()) {
      ++sent;
    } else {
      // Full history: Fast DDS 2.9 refuses at once instead of blocking for
      // max_blocking_time; back off and write the same sample again.
      ++refused;
      std::this_thread::sleep_for(100us);
    }
  }
  (void)(*pub)->wait_for_acks(10s);
  sink.terminate();
  sink.wait(10s);
  std::istringstream in(sink.output());
  unsigned long long count = 0, bytes = 0;
  double secs = 0;
  std::string line;
  while (std::getline(in, line)) {
    if (std::sscanf(line.c_str(), "SINK %llu %llu %lf", &count, &bytes, &secs) == 3) break;
  }
  if (count < 2 || secs <= 0) return fail(profile + ": sink received " + std::to_string(count) + " samples");
  std::fprintf(stderr, "  [%s %zu B] sent %llu (%llu writes refused on a full history), received %llu in %.3f s\n",
               profile.c_str(), size, static_cast<unsigned long long>(sent),
               static_cast<unsigned long long>(refused), count, secs);
  return (bytes - bytes / count) / secs / 1e6;
}

// --- ddsperf ---------------------------------------------------------------------
std::string ddsperf_env(const Options& o) {
  return "CYCLONEDDS_URI=file://" + std::filesystem::absolute(o.deploy + "/cyclonedds/loopback.xml").string();
}

/// Runs a ddsperf server role (pong / sub) and a client role (ping / pub) on
/// their own domain and returns the regex captures of every line of
/// `reader`'s output (the client for ping, the server for sub) matching `re`.
std::vector<std::vector<std::string>> ddsperf_pair(const Options& o, int domain_offset,
                                                   const std::string& server,
                                                   const std::vector<std::string>& client,
                                                   bool read_server, const std::regex& re) {
  const std::string d = std::to_string(static_cast<int>(o.seconds + 1.5));
  const std::string dom = std::to_string(o.domain + domain_offset);
  Child srv({"/usr/bin/ddsperf", "-D", d, "-i", dom, server}, {ddsperf_env(o)},
            "/tmp/omnislam_ddsperf_" + server + ".log");
  std::this_thread::sleep_for(300ms);
  std::vector<std::string> args = {"/usr/bin/ddsperf", "-D", d, "-i", dom};
  args.insert(args.end(), client.begin(), client.end());
  Child cli(args, {ddsperf_env(o)}, "/tmp/omnislam_ddsperf_" + client[0] + ".log");
  cli.wait(std::chrono::seconds(static_cast<int>(o.seconds) + 20));
  srv.wait(5s);
  std::istringstream in(read_server ? srv.output() : cli.output());
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, re)) rows.emplace_back(m.begin() + 1, m.end());
  }
  return rows;
}

Result<Latency> ddsperf_ping(const Options& o, std::size_t size) {
  // "... size 1024 mean 12.1us min 10.5us 50% 11.5us 90% 12.6us 99% 22.1us max ... cnt N"
  const std::regex re(R"(size \d+ mean [\d.]+us min [\d.]+us 50% ([\d.]+)us 90% [\d.]+us 99% ([\d.]+)us)");
  const auto rows = ddsperf_pair(o, 1, "pong", {"ping", "size", std::to_string(size)}, false, re);
  if (rows.empty()) return fail("ddsperf ping printed no latency line (is cyclonedds-tools installed?)");
  std::vector<double> p50, p99;
  for (const auto& r : rows) {
    p50.push_back(std::stod(r[0]));
    p99.push_back(std::stod(r[1]));
  }
  Latency l;
  l.p50_us = percentile(p50, 0.5);
  l.p99_us = percentile(p99, 0.5);
  l.samples = p50.size();
  return l;
}

Result<double> ddsperf_throughput_MBps(const Options& o, std::size_t size) {
  // "... size 5976576 total 1055 lost 0 delta 427 lost 0 rate 0.43 kS/s 21491.70 Mb/s (...)"
  const std::regex re(R"(size \d+ total \d+ lost \d+ delta \d+ lost \d+ rate [\d.]+ kS/s ([\d.]+) Mb/s)");
  const auto rows = ddsperf_pair(o, 2, "sub", {"pub", "size", std::to_string(size)}, true, re);
  std::vector<double> rates;
  for (const auto& r : rows) rates.push_back(std::stod(r[0]));
  if (rates.size() > 1) rates.erase(rates.begin());  // first interval is partial
  if (rates.empty()) return fail("ddsperf sub printed no rate line");
  return percentile(rates, 0.5) / 8.0;  // Mb/s -> MB/s
}

std::string human(std::size_t bytes) {
  char b[32];
  if (bytes >= 1000000) std::snprintf(b, sizeof b, "%.1f MB", bytes / 1e6);
  else std::snprintf(b, sizeof b, "%zu B", bytes);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"omnislam-bench-transport: transport latency and throughput, beside ddsperf"};
  app.add_option("--role", o.role, "internal: main | pong | sink");
  app.add_option("--profile", o.profile, "internal: network profile of a child role");
  app.add_option("--size", o.size, "internal: payload size of a sink child role");
  app.add_option("--profiles", o.profiles,
                 "profiles to measure: fastdds-udp fastdds-shm cyclone-udp; <profile>-secure (DDS Security, every "
                 "payload encrypted) and <profile>-signed (image payloads signed only), e.g. fastdds-udp "
                 "fastdds-udp-secure fastdds-udp-signed: secured rows print their ratio to the plain one");
  app.add_option("--sizes", o.sizes, "payload sizes in bytes");
  app.add_option("--seconds", o.seconds, "duration of each measurement");
  app.add_option("--domain", o.domain, "DDS domain (ddsperf uses the next two)");
  app.add_option("--deploy", o.deploy, "deploy/ folder with the loopback profiles");
  app.add_flag("!--no-ddsperf", o.ddsperf, "skip the ddsperf reference runs");
  app.add_option("--security-root", o.security_root,
                 "where tools/security-init makes the secure/ and signed/ folders of the secured profiles")
      ->capture_default_str();
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;
  // Only the child roles stop on a signal flag; the main role keeps the
  // default handlers so that Ctrl-C or `timeout` end it (and its children).
  if (o.role == "pong" || o.role == "sink") {
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // end with the benchmark, however it ends
  }
  if (o.role == "pong") return run_pong(o);
  if (o.role == "sink") return run_sink(o);

  bool any_secured = false;
  for (const auto& p : o.profiles) any_secured = any_secured || !split_security(p).second.empty();
  if (any_secured) {
    std::filesystem::create_directories(o.security_root);
    for (const auto& [kind, sensors] : {std::pair{"secure", "encrypt"}, std::pair{"signed", "sign"}}) {
      const std::string dir = o.security_root + "/" + kind;
      std::filesystem::remove_all(dir);
      Child init({"/bin/bash", OMNISLAM_SECURITY_INIT, "--out", dir, "--no-services", "--client",
                  "bench:pub=*:sub=*", "--sensors", sensors, "--state", "encrypt"},
                 {}, dir + ".log");
      if (init.wait(60s) != 0) {
        std::fprintf(stderr, "omnislam-bench-transport: tools/security-init failed:\n%s\n", init.output().c_str());
        return 2;
      }
    }
  }
  std::printf("omnislam transport benchmark (%g s per point, loopback, two processes)\n", o.seconds);
  // The secured/plain column only when a secured profile runs: the plain table keeps the five
  // columns omnislam-bench-report parses.
  const int w = any_secured ? 19 : 12;
  std::printf("%-*s %-8s | %-10s %-10s | %-12s | %-28s | %s%s\n", w, "profile", "size", "rtt p50 us",
              "rtt p99 us", "MB/s", "ddsperf p50/p99 us, MB/s",
              any_secured ? "ratio ours/ddsperf p50, MB/s  | " : "ratio ours/ddsperf p50, MB/s",
              any_secured ? "secured/plain p50, p99, MB/s" : "");
  std::map<std::pair<std::string, std::size_t>, std::pair<Latency, double>> measured;  // plain rows, for the ratios
  std::map<std::size_t, std::pair<Result<Latency>, Result<double>>> reference;
  if (o.ddsperf) {
    for (auto size : o.sizes) reference.emplace(size, std::make_pair(ddsperf_ping(o, size), ddsperf_throughput_MBps(o, size)));
  }
  for (const auto& profile : o.profiles) {
    for (auto size : o.sizes) {
      auto lat = ping(argv[0], o, profile, size);
      auto thr = throughput_MBps(argv[0], o, profile, size);
      char ref[64] = "-", ratio[64] = "-";
      auto it = reference.find(size);
      if (it != reference.end() && it->second.first.ok() && it->second.second.ok()) {
        std::snprintf(ref, sizeof ref, "%.1f/%.1f, %.0f", it->second.first->p50_us,
                      it->second.first->p99_us, *it->second.second);
        if (lat.ok() && thr.ok())
          std::snprintf(ratio, sizeof ratio, "%.2fx, %.2fx", lat->p50_us / it->second.first->p50_us,
                        *thr / *it->second.second);
      } else if (it != reference.end()) {
        std::snprintf(ref, sizeof ref, "ddsperf failed");
      }
      char vs_plain[64] = "-";
      const auto [base, security] = split_security(profile);
      if (security.empty() && lat.ok() && thr.ok()) measured[{profile, size}] = {*lat, *thr};
      if (auto b = measured.find({base, size}); !security.empty() && b != measured.end() && lat.ok() && thr.ok())
        std::snprintf(vs_plain, sizeof vs_plain, "%.2fx, %.2fx, %.2fx", lat->p50_us / b->second.first.p50_us,
                      lat->p99_us / b->second.first.p99_us, *thr / b->second.second);
      std::printf("%-*s %-8s | %-10.1f %-10.1f | %-12.0f | %-28s | ", w, profile.c_str(), human(size).c_str(),
                  lat.ok() ? lat->p50_us : -1.0, lat.ok() ? lat->p99_us : -1.0, thr.ok() ? *thr : -1.0, ref);
      if (any_secured) std::printf("%-29s | %s\n", ratio, vs_plain);
      else std::printf("%s\n", ratio);
      if (!lat.ok()) std::printf("  latency: %s\n", lat.message().c_str());
      if (!thr.ok()) std::printf("  throughput: %s\n", thr.message().c_str());
      std::fflush(stdout);
    }
  }
  std::printf("rtt = round trip (ping -> pong -> ping) as ddsperf reports it; MB/s = payload bytes "
              "received per second, reliable.\n");
  if (any_secured)
    std::printf("secured/plain: the secured row against its plain profile in this run (rtt ratio > 1 = slower, "
                "MB/s ratio < 1 = less throughput); -secure encrypts every payload, -signed signs image payloads "
                "(>= 64 kB samples here) and encrypts the rest.\n");
  return 0;
}
