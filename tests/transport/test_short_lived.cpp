// A service that lives a moment is still seen by a Health reader that
// started at the same moment (issue #18; CI once showed `omnislam status
// --follow` a whole 10-frame pipeline but the replayer, which lived 1.5 s).
//
// Each round starts a service process (omnislam-test-short-lived-service:
// participant + HealthReporter, as every service shell; it stops right after
// its first Health) and, at the same moment, a participant in this process
// with a Health reader (the subscription `omnislam status` makes). Once the
// service has exited, the reader must hold its last Health, SERVICE_STOPPING
// from that pid. Before the stopping reporter waited for its readers, a
// reliable, transient-local writer deleted before any reader matched it
// delivered nothing: the reader then had no Health from that pid at all.
// Both vendors, and across vendors; domains 215-218, one per case.
// And the stop is bounded: a Health reader the service discovers but can
// never match (another type on the topic) does not hang it (domain 219),
// and a reporter stopped explicitly stays stopping (domain 219).
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "common/core/subprocess.hpp"
#include "common/msg/enum_names.hpp"
#include "common/transport/health.hpp"
#include "common/transport/topics.hpp"
#include "common/transport/typed.hpp"
#include "tests/transport/loopback.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
using transport::Backend;

#ifndef OMNISLAM_SHORT_LIVED_SERVICE
#error "OMNISLAM_SHORT_LIVED_SERVICE must name the helper binary"
#endif

namespace {

constexpr int kRounds = 3;

struct Case {
  Backend service;
  Backend reader;
  int domain;
};

const char* vendor(Backend b) { return b == Backend::FastDds ? "fastdds" : "cyclone"; }

std::ostream& operator<<(std::ostream& o, const Case& c) {
  return o << vendor(c.service) << " service, " << vendor(c.reader) << " reader, domain " << c.domain;
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return std::string(vendor(info.param.service)) + "_service_" + vendor(info.param.reader) + "_reader";
}

class ShortLivedService : public ::testing::TestWithParam<Case> {};

TEST_P(ShortLivedService, AHealthReaderStartedWithItReceivesItsLastHealth) {
  const Case c = GetParam();
  for (int round = 0; round < kRounds; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const std::string name = std::string("short_lived_") + vendor(c.service) + "_" + std::to_string(round);
    // The service first, then the reader: they start within a few ms.
    const auto spawned = std::chrono::steady_clock::now();
    Child service({OMNISLAM_SHORT_LIVED_SERVICE, "--config",
                   std::string(OMNISLAM_DEPLOY_DIR) + "/transport-loopback-fastdds.yaml", "--dds",
                   vendor(c.service), "--domain", std::to_string(c.domain), "--service", name, "--lifetime-ms", "0"},
                  {}, ::testing::TempDir() + "omnislam_" + name + ".log");
    ASSERT_TRUE(service.started());
    auto part = transport::create_participant(fixtures::loopback_config(c.reader, c.domain));
    ASSERT_TRUE(part.ok()) << part.message();
    std::mutex mutex;
    std::vector<msg::Health> from_service;  // every Health of `name`
    double first_ms = -1;                   // its first arrival, after the spawn
    transport::Subscriber<msg::Health>::Options o;
    o.on_message = [&](msg::Health&& h) {
      std::lock_guard<std::mutex> lock(mutex);
      if (h.service().to_string() != name) return;
      if (from_service.empty())
        first_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - spawned).count();
      from_service.push_back(std::move(h));
    };
    auto sub = transport::Subscriber<msg::Health>::create(**part, topics::kHealth, "health", std::move(o));
    ASSERT_TRUE(sub.ok()) << sub.message();
    const int code = service.wait(30s);
    ASSERT_EQ(code, 0) << service.output();
    // The service waited for the acknowledgement: the sample is here or
    // being handed to the callback.
    auto last_is_stopping = [&] {
      std::lock_guard<std::mutex> lock(mutex);
      return !from_service.empty() && from_service.back().state() == msg::SERVICE_STOPPING;
    };
    transport::detail::wait_until(last_is_stopping, 2000ms);
    std::lock_guard<std::mutex> lock(mutex);
    std::ostringstream got;
    for (const auto& h : from_service) got << " " << msg::name(h.state()) << "(pid " << h.pid() << ")";
    if (from_service.empty()) {
      ADD_FAILURE() << "the reader received no Health of " << name << " (pid " << service.pid()
                    << ") at all; its output:\n" << service.output();
      continue;
    }
    EXPECT_EQ(from_service.back().state(), msg::SERVICE_STOPPING) << "received:" << got.str();
    EXPECT_EQ(from_service.back().pid(), service.pid()) << "received:" << got.str();
    std::cout << name << ": first Health " << first_ms << " ms after the spawn; " << service.output();  // stop_ms=...
  }
}

TEST(ShortLivedServiceStop, AHealthReaderThatNeverMatchesDoesNotHangTheStop) {
  const int domain = 219;
  for (const Backend b : {Backend::FastDds, Backend::Cyclone}) {
    SCOPED_TRACE(vendor(b));
    auto part = transport::create_participant(fixtures::loopback_config(b, domain));
    ASSERT_TRUE(part.ok()) << part.message();
    auto qos = (*part)->qos().get("health");
    ASSERT_TRUE(qos.ok()) << qos.message();
    // Same topic, another type: discovered by the service's participant, never matched.
    auto stranger = (*part)->create_reader(topics::kHealth, "omnislam::test::NotHealth", *qos, [](transport::RawSample&&) {});
    ASSERT_TRUE(stranger.ok()) << stranger.message();
    const std::string name = std::string("short_lived_stranger_") + vendor(b);
    Child service({OMNISLAM_SHORT_LIVED_SERVICE, "--config",
                   std::string(OMNISLAM_DEPLOY_DIR) + "/transport-loopback-fastdds.yaml", "--dds", vendor(b),
                   "--domain", std::to_string(domain), "--service", name, "--lifetime-ms", "0"},
                  {}, ::testing::TempDir() + "omnislam_" + name + ".log");
    ASSERT_TRUE(service.started()) << service.error();
    // Not vacuous: the two participants did discover each other (the
    // service's Health writer is known here).
    bool writer_seen = false;
    transport::detail::wait_until([&] {
      for (const auto& t : (*part)->discovered_topics())
        if (t.topic == topics::kHealth && t.writers > 0) writer_seen = true;
      return writer_seen;
    }, 10000ms);
    // Bounded by HealthReporter::Options::stop_linger (4 s); 30 s means a hang.
    const int code = service.wait(30s);
    EXPECT_EQ(code, 0) << "the service did not stop (-1: still running after 30 s):\n" << service.output();
    EXPECT_TRUE(writer_seen) << "the service and this participant never discovered each other";
    std::cout << name << ": " << service.output();  // stop_ms=...
  }
}

// stop() before the service deletes its data writers (the sensor replayer,
// issue #18): the reporter stays SERVICE_STOPPING whatever the service still
// reports, and the destructor after it does not stop again. Domain 219.
TEST(HealthReporterStop, AStoppedReporterStaysStopping) {
  auto part = transport::create_participant(fixtures::loopback_config(Backend::FastDds, 219));
  ASSERT_TRUE(part.ok()) << part.message();
  transport::HealthReporter::Options o;
  o.min_visible = 0ms;  // nobody to wait for: the stop returns after the ack wait
  auto h = transport::HealthReporter::create(**part, "stop_twice", o);
  ASSERT_TRUE(h.ok()) << h.message();
  (*h)->set_state(msg::SERVICE_OK);
  EXPECT_EQ((*h)->snapshot().state(), msg::SERVICE_OK);  // control: set_state works before the stop
  (*h)->stop();
  EXPECT_EQ((*h)->snapshot().state(), msg::SERVICE_STOPPING);
  (*h)->set_state(msg::SERVICE_OK);  // e.g. a callback of a still-existing writer's service
  (*h)->report_error("late problem");
  EXPECT_EQ((*h)->snapshot().state(), msg::SERVICE_STOPPING);
  (*h)->stop();
  EXPECT_EQ((*h)->snapshot().state(), msg::SERVICE_STOPPING);
  h->reset();  // the destructor after stop(): no second stop, no crash
}

INSTANTIATE_TEST_SUITE_P(Vendors, ShortLivedService,
                         ::testing::Values(Case{Backend::FastDds, Backend::FastDds, 215},
                                           Case{Backend::Cyclone, Backend::Cyclone, 216},
                                           Case{Backend::FastDds, Backend::Cyclone, 217},
                                           Case{Backend::Cyclone, Backend::FastDds, 218}),
                         case_name);

}  // namespace
