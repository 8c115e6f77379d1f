// Both backends in one process, over UDP loopback: every type through every
// vendor pair (Fast DDS -> Fast DDS, Cyclone -> Cyclone, and across), large
// images, late joiners, a lossless burst, and malformed bytes on the wire.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "common/transport/cli_options.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/typed.hpp"
#include "tests/transport/loopback.hpp"
#include "tools/dds-probe/samples.hpp"

using namespace omnislam;
using namespace std::chrono_literals;
using transport::Backend;

namespace {

constexpr int kDomain = 41;  // away from the default domain 0

struct Participants {
  std::unique_ptr<transport::Participant> fast_a, fast_b, cyc_a, cyc_b;
};

Participants& participants() {
  static Participants p = [] {
    Participants x;
    auto make = [](Backend b) {
      auto r = transport::create_participant(fixtures::loopback_config(b, kDomain));
      if (!r) {
        ADD_FAILURE() << r.message();
        std::abort();
      }
      return std::move(*r);
    };
    x.fast_a = make(Backend::FastDds);
    x.fast_b = make(Backend::FastDds);
    x.cyc_a = make(Backend::Cyclone);
    x.cyc_b = make(Backend::Cyclone);
    return x;
  }();
  return p;
}

struct Pair {
  const char* name;
  Backend pub, sub;
};
const Pair kPairs[] = {{"fastdds_to_fastdds", Backend::FastDds, Backend::FastDds},
                       {"cyclone_to_cyclone", Backend::Cyclone, Backend::Cyclone},
                       {"fastdds_to_cyclone", Backend::FastDds, Backend::Cyclone},
                       {"cyclone_to_fastdds", Backend::Cyclone, Backend::FastDds}};

transport::Participant& pub_side(const Pair& p) {
  return p.pub == Backend::FastDds ? *participants().fast_a : *participants().cyc_a;
}
transport::Participant& sub_side(const Pair& p) {
  return p.sub == Backend::FastDds ? *participants().fast_b : *participants().cyc_b;
}

int topic_counter = 0;
std::string fresh_topic(const std::string& what) {
  return "omnislam/test/" + what + "/" + std::to_string(++topic_counter);
}

/// A volatile reader starts at the first writer heartbeat it can place. A
/// Cyclone reader places none until it has discovered the writer (up to ~1 s
/// after the Fast DDS writer matched it), and then syncs to the heartbeat
/// that comes with the first sample: a large, fragmented first sample is then
/// counted as written before the match and skipped (DDS volatile semantics,
/// not loss). So, as the lockstep replayer does, repeat a small sample until
/// one arrives; after that the stream is reliable.
template <class T, class Send>
void warm_up_with(Send send, transport::Subscriber<T>& sub) {
  const T probe = fixtures::make_sample<T>(999, 2);
  const auto end = std::chrono::steady_clock::now() + 15s;
  while (std::chrono::steady_clock::now() < end) {
    ASSERT_TRUE(send(probe).ok());
    if (auto got = sub.wait_take(100ms)) {
      ASSERT_TRUE(*got == probe);
      while (sub.wait_take(200ms)) {}  // drain repeated probes
      return;
    }
  }
  FAIL() << "no warm-up sample arrived in 15 s";
}

template <class T>
void warm_up(transport::Publisher<T>& pub, transport::Subscriber<T>& sub) {
  warm_up_with<T>([&](const T& m) { return pub.publish(m); }, sub);
}

/// Publishes samples 0..count-1 of T and checks that the subscriber receives
/// exactly them, in order.
template <class T>
void round_trip(const Pair& pair, int count, std::size_t scale, const std::string& qos = "state") {
  SCOPED_TRACE(std::string(pair.name) + " " + msg::type_name_v<T>);
  const std::string topic = fresh_topic(msg::TypeName<T>::value + 15);
  typename transport::Subscriber<T>::Options opts;
  opts.queue_capacity = static_cast<std::size_t>(count) + 4;
  auto sub = transport::Subscriber<T>::create(sub_side(pair), topic, qos, opts);
  ASSERT_TRUE(sub.ok()) << sub.message();
  auto pub = transport::Publisher<T>::create(pub_side(pair), topic, qos);
  ASSERT_TRUE(pub.ok()) << pub.message();
  ASSERT_TRUE((*pub)->wait_for_readers(1, 10s)) << "no reader matched";
  ASSERT_TRUE((*sub)->wait_for_writers(1, 10s)) << "no writer matched";
  warm_up<T>(**pub, **sub);
  for (int k = 0; k < count; ++k) {
    auto s = (*pub)->publish(fixtures::make_sample<T>(k, scale));
    ASSERT_TRUE(s.ok()) << s.message();
  }
  for (int k = 0; k < count; ++k) {
    auto got = (*sub)->wait_take(20s);
    ASSERT_TRUE(got.has_value()) << "sample " << k << " not received";
    const T expected = fixtures::make_sample<T>(k, scale);
    EXPECT_TRUE(*got == expected) << "sample " << k << " differs";
  }
  EXPECT_EQ((*sub)->counters().decode_errors, 0u) << (*sub)->last_error();
  EXPECT_EQ((*sub)->counters().dropped, 0u);
}

template <class Tuple, std::size_t... I>
void round_trip_all(const Pair& pair, std::index_sequence<I...>) {
  (round_trip<std::tuple_element_t<I, Tuple>>(pair, 3, 20), ...);
}

class TransportPairs : public ::testing::TestWithParam<Pair> {};

TEST_P(TransportPairs, EveryMessageTypeRoundTrips) {
  round_trip_all<msg::TopicTypes>(
      GetParam(), std::make_index_sequence<std::tuple_size_v<msg::TopicTypes>>{});
}

constexpr std::size_t kFullImage = 1616 * 1232 * 3;  // full-resolution rgb8, ~6 MB

TEST_P(TransportPairs, ReliableImagesFrom1KiBTo6MBPass) {
  round_trip<msg::Image>(GetParam(), 2, 1024);
  round_trip<msg::Image>(GetParam(), 2, 300 * 1024);  // fragmented over UDP
  round_trip<msg::Image>(GetParam(), 2, kFullImage);
}

TEST_P(TransportPairs, SensorProfileDeliversIntact6MBImages) {
  // Best effort: a slow reader may miss frames, but what arrives is exact.
  const Pair pair = GetParam();
  const std::string topic = fresh_topic("sensor_image");
  auto sub = transport::Subscriber<msg::Image>::create(sub_side(pair), topic, "sensor");
  ASSERT_TRUE(sub.ok()) << sub.message();
  auto pub = transport::Publisher<msg::Image>::create(pub_side(pair), topic, "sensor");
  ASSERT_TRUE(pub.ok()) << pub.message();
  ASSERT_TRUE((*pub)->wait_for_readers(1, 10s));
  ASSERT_TRUE((*sub)->wait_for_writers(1, 10s));
  std::this_thread::sleep_for(200ms);
  int received = 0;
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE((*pub)->publish(fixtures::make_sample<msg::Image>(k, kFullImage)).ok());
    while (auto got = (*sub)->wait_take(400ms)) {
      const auto seq = got->trace().frame_seq();
      ASSERT_LE(seq, static_cast<std::uint64_t>(k));
      EXPECT_TRUE(*got == fixtures::make_sample<msg::Image>(seq, kFullImage)) << "frame " << seq;
      ++received;
    }
  }
  EXPECT_GE(received, 3) << "most 6 MB frames sent 400 ms apart should arrive";
  EXPECT_EQ((*sub)->counters().decode_errors, 0u);
}

TEST_P(TransportPairs, LateJoinerReceivesTheLastCalibration) {
  const Pair pair = GetParam();
  const std::string topic = fresh_topic("calibration");
  auto pub = transport::Publisher<msg::RigCalibration>::create(pub_side(pair), topic, "calibration");
  ASSERT_TRUE(pub.ok()) << pub.message();
  ASSERT_TRUE((*pub)->publish(fixtures::make_sample<msg::RigCalibration>(1, 6)).ok());
  ASSERT_TRUE((*pub)->publish(fixtures::make_sample<msg::RigCalibration>(2, 6)).ok());
  std::this_thread::sleep_for(200ms);
  // The subscriber appears after both samples were written: it gets the last one only.
  auto sub = transport::Subscriber<msg::RigCalibration>::create(sub_side(pair), topic, "calibration");
  ASSERT_TRUE(sub.ok()) << sub.message();
  auto got = (*sub)->wait_take(15s);
  ASSERT_TRUE(got.has_value()) << "late joiner received nothing";
  EXPECT_TRUE(*got == fixtures::make_sample<msg::RigCalibration>(2, 6));
  EXPECT_FALSE((*sub)->wait_take(300ms).has_value()) << "more than the last sample arrived";
}

TEST_P(TransportPairs, ReliableStreamLosesNothingInABurstOf10kSamples) {
  const Pair pair = GetParam();
  const std::string topic = fresh_topic("burst");
  constexpr int kCount = 10000;
  std::atomic<int> received{0};
  std::atomic<int> out_of_order{0};
  transport::Subscriber<msg::RigPose>::Options opts;
  opts.on_message = [&](msg::RigPose&& p) {
    if (static_cast<int>(p.trace().frame_seq()) != received.load()) ++out_of_order;
    ++received;
  };
  auto sub = transport::Subscriber<msg::RigPose>::create(sub_side(pair), topic, "stream", opts);
  ASSERT_TRUE(sub.ok()) << sub.message();
  auto pub = transport::Publisher<msg::RigPose>::create(pub_side(pair), topic, "stream");
  ASSERT_TRUE(pub.ok()) << pub.message();
  ASSERT_TRUE((*pub)->wait_for_readers(1, 10s));
  ASSERT_TRUE((*sub)->wait_for_writers(1, 10s));
  for (int k = 0; k < kCount; ++k) {
    auto s = (*pub)->publish(fixtures::make_sample<msg::RigPose>(k));
    ASSERT_TRUE(s.ok()) << "sample " << k << ": " << s.message();
  }
  EXPECT_TRUE((*pub)->wait_for_acks(30s).ok());
  const auto end = std::chrono::steady_clock::now() + 30s;
  while (received.load() < kCount && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(10ms);
  EXPECT_EQ(received.load(), kCount);
  EXPECT_EQ(out_of_order.load(), 0);
}

TEST_P(TransportPairs, MalformedBytesAreCountedAndTheStreamGoesOn) {
  const Pair pair = GetParam();
  const std::string topic = fresh_topic("malformed");
  auto sub = transport::Subscriber<msg::FeatureSet>::create(sub_side(pair), topic, "state");
  ASSERT_TRUE(sub.ok()) << sub.message();
  // A raw writer under the right type name, sending bytes that are not a FeatureSet.
  auto qos = pub_side(pair).qos().get("state");
  ASSERT_TRUE(qos.ok());
  auto raw = pub_side(pair).create_writer(topic, msg::type_name_v<msg::FeatureSet>, *qos);
  ASSERT_TRUE(raw.ok()) << raw.message();
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while ((*raw)->matched_readers() < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(5ms);
  ASSERT_GE((*raw)->matched_readers(), 1);
  warm_up_with<msg::FeatureSet>(
      [&](const msg::FeatureSet& m) -> Status {
        auto b = msg::encode(m);
        if (!b) return b.error();
        return (*raw)->write(std::move(*b));
      },
      **sub);
  auto good = msg::encode(fixtures::make_sample<msg::FeatureSet>(4, 10));
  ASSERT_TRUE(good.ok());
  std::vector<std::uint8_t> truncated(good->begin(), good->begin() + good->size() / 2);
  std::vector<std::uint8_t> garbage = {0x00, 0x01, 0x00, 0x00, 0xFF, 0xFF, 0xFF, 0x7F, 0x01};
  ASSERT_TRUE((*raw)->write(std::move(truncated)).ok());
  ASSERT_TRUE((*raw)->write(std::move(garbage)).ok());
  ASSERT_TRUE((*raw)->write(std::vector<std::uint8_t>(*good)).ok());
  auto got = (*sub)->wait_take(10s);
  ASSERT_TRUE(got.has_value()) << "the valid sample after the bad ones did not arrive";
  EXPECT_TRUE(*got == fixtures::make_sample<msg::FeatureSet>(4, 10));
  EXPECT_EQ((*sub)->counters().decode_errors, 2u);
  EXPECT_NE((*sub)->last_error().find(topic), std::string::npos) << (*sub)->last_error();
  EXPECT_NE((*sub)->last_error().find("malformed"), std::string::npos) << (*sub)->last_error();
}

INSTANTIATE_TEST_SUITE_P(AllPairs, TransportPairs, ::testing::ValuesIn(kPairs),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(TransportConfig, RejectsBadSettingsWithTheirNames) {
  transport::TransportConfig cfg = fixtures::loopback_config(Backend::FastDds);
  cfg.domain_id = 300;
  EXPECT_NE(cfg.validate().message().find("domain_id"), std::string::npos);
  cfg = fixtures::loopback_config(Backend::Cyclone);
  cfg.cyclonedds_config = "/nonexistent/cyclone.xml";
  auto p = transport::create_participant(cfg);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.message().find("/nonexistent/cyclone.xml"), std::string::npos);
  EXPECT_FALSE(transport::parse_backend("opendds").ok());
}

// No --config: OMNISLAM_TRANSPORT_CONFIG, else the default profile, the
// file deploy/launch/pipeline.yaml runs on (it names none), so a CLI with no
// options joins a system launched with none.
TEST(TransportConfig, WithoutConfigEveryExecutableReadsTheDefaultProfile) {
  const std::string deploy = OMNISLAM_DEPLOY_DIR;
  for (const char* v : {"OMNISLAM_TRANSPORT_CONFIG", "OMNISLAM_DDS", "OMNISLAM_DOMAIN_ID", "OMNISLAM_FASTDDS_PROFILES",
                        "OMNISLAM_FASTDDS_PROFILE", "OMNISLAM_CYCLONEDDS_CONFIG", "OMNISLAM_QOS_PROFILES"})
    unsetenv(v);
  EXPECT_EQ(std::string(transport::default_profile_file()), deploy + "/transport-loopback-fastdds.yaml");
  auto cfg = transport::resolve_transport({});
  ASSERT_TRUE(cfg.ok()) << cfg.message();
  EXPECT_EQ(cfg->backend, Backend::FastDds);
  EXPECT_EQ(cfg->fastdds_profiles_file, deploy + "/fastdds/loopback-udp.xml");
  EXPECT_EQ(cfg->fastdds_participant_profile, "omnislam");
  EXPECT_EQ(cfg->cyclonedds_config, deploy + "/cyclonedds/loopback.xml");

  setenv("OMNISLAM_TRANSPORT_CONFIG", (deploy + "/transport-network-cyclone.yaml").c_str(), 1);
  cfg = transport::resolve_transport({});
  ASSERT_TRUE(cfg.ok()) << cfg.message();
  EXPECT_EQ(cfg->backend, Backend::Cyclone);
  EXPECT_EQ(cfg->cyclonedds_config, deploy + "/cyclonedds/network.xml");
  EXPECT_EQ(cfg->fastdds_participant_profile, "omnislam_network");
  transport::TransportCli explicit_file;  // --config wins over the variable
  explicit_file.config_file = deploy + "/transport-loopback-cyclone.yaml";
  cfg = transport::resolve_transport(explicit_file);
  ASSERT_TRUE(cfg.ok()) << cfg.message();
  EXPECT_EQ(cfg->cyclonedds_config, deploy + "/cyclonedds/loopback.xml");

  setenv("OMNISLAM_TRANSPORT_CONFIG", "/nonexistent/t.yaml", 1);
  cfg = transport::resolve_transport({});
  ASSERT_FALSE(cfg.ok());
  EXPECT_NE(cfg.message().find("OMNISLAM_TRANSPORT_CONFIG"), std::string::npos) << cfg.message();
  EXPECT_NE(cfg.message().find("/nonexistent/t.yaml"), std::string::npos) << cfg.message();
  unsetenv("OMNISLAM_TRANSPORT_CONFIG");
}

// A participant profile name belongs to its file: another profiles file
// named without a profile means that file's default profile.
TEST(TransportConfig, AnotherFastDdsProfilesFileDropsTheProfileNameOfTheFirst) {
  const std::string deploy = OMNISLAM_DEPLOY_DIR;
  unsetenv("OMNISLAM_TRANSPORT_CONFIG");
  unsetenv("OMNISLAM_FASTDDS_PROFILES");
  unsetenv("OMNISLAM_FASTDDS_PROFILE");
  transport::TransportCli cli;
  cli.overrides.fastdds_profiles_file = deploy + "/fastdds/local-shm.xml";
  auto cfg = transport::resolve_transport(cli);
  ASSERT_TRUE(cfg.ok()) << cfg.message();
  EXPECT_EQ(cfg->fastdds_profiles_file, deploy + "/fastdds/local-shm.xml");
  EXPECT_EQ(cfg->fastdds_participant_profile, "");
  cli.overrides.fastdds_profiles_file = deploy + "/fastdds/loopback-udp.xml";  // the same file: its name stays
  cfg = transport::resolve_transport(cli);
  ASSERT_TRUE(cfg.ok()) << cfg.message();
  EXPECT_EQ(cfg->fastdds_participant_profile, "omnislam");
}

TEST(TransportConfig, UnknownQosProfileIsAnError) {
  auto& part = *participants().fast_a;
  auto pub = transport::Publisher<msg::RigPose>::create(part, "omnislam/test/qos", "turbo");
  ASSERT_FALSE(pub.ok());
  EXPECT_NE(pub.message().find("turbo"), std::string::npos) << pub.message();
}

}  // namespace

namespace {

TEST(TransportLocalPath, FastDdsSharedMemoryCarriesFullImagesReliably) {
  // deploy/fastdds/local-shm.xml: the one-machine profile (shared memory
  // between Fast DDS processes, UDP loopback for the rest).
  auto cfg = fixtures::loopback_config(Backend::FastDds, kDomain + 1);
  cfg.fastdds_profiles_file = std::string(OMNISLAM_DEPLOY_DIR) + "/fastdds/local-shm.xml";
  cfg.fastdds_participant_profile = "omnislam_local";
  auto a = transport::create_participant(cfg);
  auto b = transport::create_participant(cfg);
  ASSERT_TRUE(a.ok()) << a.message();
  ASSERT_TRUE(b.ok()) << b.message();
  const std::string topic = "omnislam/test/shm_image";
  transport::Subscriber<msg::Image>::Options opts;
  opts.queue_capacity = 8;
  auto sub = transport::Subscriber<msg::Image>::create(**b, topic, "state", opts);
  ASSERT_TRUE(sub.ok()) << sub.message();
  auto pub = transport::Publisher<msg::Image>::create(**a, topic, "state");
  ASSERT_TRUE(pub.ok()) << pub.message();
  ASSERT_TRUE((*pub)->wait_for_readers(1, 10s));
  warm_up(**pub, **sub);
  for (int k = 0; k < 3; ++k)
    ASSERT_TRUE((*pub)->publish(fixtures::make_sample<msg::Image>(k, kFullImage)).ok());
  for (int k = 0; k < 3; ++k) {
    auto got = (*sub)->wait_take(20s);
    ASSERT_TRUE(got.has_value()) << "image " << k << " not received";
    EXPECT_TRUE(*got == fixtures::make_sample<msg::Image>(k, kFullImage)) << "image " << k;
  }
}

}  // namespace

#include "common/transport/health.hpp"

namespace {

TEST(Health, ReporterPublishesStateCountersAndLastErrorAcrossVendors) {
  const std::string topic = "omnislam/test/health";
  auto sub = transport::Subscriber<msg::Health>::create(*participants().cyc_b, topic, "health");
  ASSERT_TRUE(sub.ok()) << sub.message();
  transport::HealthReporter::Options opts;
  opts.period = 50ms;
  opts.topic = topic;
  auto rep = transport::HealthReporter::create(*participants().fast_a, "tracker3", opts);
  ASSERT_TRUE(rep.ok()) << rep.message();
  (*rep)->set_state(msg::SERVICE_OK);
  (*rep)->add("frames_in", 5);
  (*rep)->add("frames_in");
  (*rep)->report_error("omnislam/cam/3/image: frame 7 is 640x480, calibration says 1616x1232");
  // Wait for a sample that shows all of it (periodic publishing).
  std::optional<msg::Health> last;
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < end) {
    auto h = (*sub)->wait_take(100ms);
    if (h && h->state() == msg::SERVICE_DEGRADED && !h->counters().empty()) {
      last = h;
      break;
    }
  }
  ASSERT_TRUE(last.has_value()) << "no DEGRADED health sample with counters arrived";
  EXPECT_EQ(last->service().to_string(), "tracker3");
  EXPECT_EQ(last->pid(), static_cast<std::int32_t>(getpid()));
  ASSERT_EQ(last->counters().size(), 1u);
  EXPECT_EQ(last->counters()[0].name().to_string(), "frames_in");
  EXPECT_EQ(last->counters()[0].value(), 6u);
  EXPECT_NE(last->last_error().to_string().find("calibration says 1616x1232"), std::string::npos);
  EXPECT_GT(last->last_error_ns(), 0);
  rep->reset();  // a stopping service says so
  bool stopping = false;
  while (auto h = (*sub)->wait_take(2s)) {
    if (h->state() == msg::SERVICE_STOPPING) { stopping = true; break; }
  }
  EXPECT_TRUE(stopping);
}

}  // namespace
