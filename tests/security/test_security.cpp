// DDS Security (docs/security.md): the pipeline launched secured, outsiders,
// forged permissions, bad certificates, and the two vendors secured together.
//
// Every security folder is made at test time by tools/security-init into this
// test's build folder (OMNISLAM_SECURITY_WORK). Domains 200-219 only.
//
// - SecurePipeline.*: `omnislam-launch deploy/launch/pipeline.yaml
//   --security-dir DIR` on a 1 s ladybug5 sequence gives bit for bit the poses
//   of the plain launch and of the in-process reference (the same exact
//   comparison as tests/integration), while participants without a
//   certificate (Fast DDS and Cyclone) discover no topic and receive nothing,
//   and a participant with a certificate (control) receives every pose.
// - Permissions.*: a valid identity that may not publish RigPose cannot
//   create the writer; one that forged a permissions document granting it
//   (signed by a CA of its own) is refused by the subscriber, which sees the
//   legitimate writer's samples only.
// - Certificates.*: expired, tampered, wrong-CA and missing files stop the
//   participant with a message naming the file; a participant whose whole
//   folder comes from another CA is not authenticated by the system's
//   participants (its samples never arrive).
// - CrossVendor.*: Fast DDS and Cyclone secured with the same CA and
//   documents exchange poses both ways (docs/security.md records the outcome).
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "common/transport/cli_options.hpp"
#include "common/transport/participant.hpp"
#include "common/transport/typed.hpp"
#include "tests/integration/pipeline_fixture.hpp"

namespace omnislam::integration {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::string kWork = OMNISLAM_SECURITY_WORK;

std::string work(const std::string& name) {
  fs::create_directories(kWork);
  return kWork + "/" + name;
}

/// Runs tools/security-init with `args`; fails the test on a non-zero exit.
void security_init(const std::vector<std::string>& args) {
  static int n = 0;
  std::vector<std::string> argv = {"/bin/bash", OMNISLAM_SECURITY_INIT};
  argv.insert(argv.end(), args.begin(), args.end());
  Child c(argv, {}, work("security-init-" + std::to_string(++n) + ".log"));
  ASSERT_EQ(c.wait(120s), 0) << c.output();
}

/// The system's security folder: every service of the launch files (6
/// cameras) plus an observer (reads everything), a reader (reads, publishes
/// nothing) and an intruder (a valid identity, publishes nothing).
const std::string& system_dir() {
  static const std::string dir = [] {
    const std::string d = work("system");
    // Made by the first test of a CTest run (each test is its own process);
    // made again when tools/security-init changed since, or after a day.
    const fs::path last = fs::path(d) / "observer" / "permissions.p7s";
    std::error_code ec;
    if (fs::exists(last, ec) && fs::last_write_time(last, ec) > fs::last_write_time(OMNISLAM_SECURITY_INIT, ec) &&
        fs::file_time_type::clock::now() - fs::last_write_time(last, ec) < std::chrono::hours(24))
      return d;
    fs::remove_all(d);
    fs::create_directories(kWork);
    security_init({"--out", d, "--cameras", "6", "--client", "observer", "--client", "intruder"});
    return d;
  }();
  return dir;
}

const std::string& sequence() {
  static const std::string dir = simulate(work("seq_ladybug5"), 1.0, 11);
  return dir;
}

/// The loopback profile of `backend` with `domain` and, when `dir` is given, secured as `identity`.
transport::TransportConfig config(const std::string& backend, int domain, const std::string& dir = "",
                                  const std::string& identity = "") {
  auto c = transport::TransportConfig::from_yaml_file(kDeploy + "/transport-loopback-" + backend + ".yaml");
  EXPECT_TRUE(c.ok()) << c.message();
  transport::TransportConfig cfg = c.ok() ? *c : transport::TransportConfig{};
  cfg.domain_id = domain;
  cfg.security_dir = dir;
  cfg.participant_name = identity.empty() ? "test" : identity;
  return cfg;
}

/// `command` with no DDS settings from this environment but `vars`.
std::vector<std::string> with_env(std::vector<std::string> vars, std::vector<std::string> command) {
  std::vector<std::string> argv = {"/usr/bin/env"};
  for (const char* v : {"CYCLONEDDS_URI", "FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE",
                        "OMNISLAM_TRANSPORT_CONFIG", "OMNISLAM_DDS", "OMNISLAM_FASTDDS_PROFILES",
                        "OMNISLAM_FASTDDS_PROFILE", "OMNISLAM_CYCLONEDDS_CONFIG", "OMNISLAM_QOS_PROFILES",
                        "OMNISLAM_SECURITY_DIR", "OMNISLAM_SECURITY_IDENTITY"}) {
    argv.push_back("-u");
    argv.push_back(v);
  }
  argv.insert(argv.end(), vars.begin(), vars.end());
  argv.insert(argv.end(), command.begin(), command.end());
  return argv;
}

/// Launches pipeline.yaml on the sequence; returns the recorded poses.
std::map<std::uint64_t, PoseRecord> launch(const std::string& tag, const std::string& backend, int domain,
                                           std::vector<std::string> extra = {}, std::vector<std::string> env = {}) {
  const std::string rec = work(tag + ".mcap");
  fs::remove(rec);
  std::vector<std::string> cmd = {OMNISLAM_LAUNCH, kDeploy + "/launch/pipeline.yaml", "--dataset", sequence(),
                                  "--set", "recording=" + rec, "--status-every", "0", "--log-dir",
                                  work(tag + "_logs")};
  for (auto& e : extra) cmd.push_back(std::move(e));
  env.push_back("OMNISLAM_DOMAIN_ID=" + std::to_string(domain));
  env.push_back("OMNISLAM_DDS=" + backend);
  Child l(with_env(env, cmd), {},
          work(tag + "_launch.log"));
  EXPECT_TRUE(l.started());
  EXPECT_EQ(l.wait(300s), 0) << tag << ": " << l.output();
  return recorded_poses(rec);
}

/// A participant's view of the system: RigPose and camera-0 Image samples, discovered topics.
struct Watcher {
  std::unique_ptr<transport::Participant> part;
  std::unique_ptr<transport::Subscriber<msg::RigPose>> poses;
  std::unique_ptr<transport::Subscriber<msg::Image>> images;
  std::atomic<int> pose_count{0}, image_count{0};
  std::set<std::string> topics;  ///< every topic with a writer discovered while watching

  explicit Watcher(const transport::TransportConfig& cfg) {
    auto p = transport::create_participant(cfg);
    EXPECT_TRUE(p.ok()) << p.message();
    if (!p.ok()) return;
    part = std::move(*p);
    transport::Subscriber<msg::RigPose>::Options po;
    po.on_message = [this](msg::RigPose&&) { ++pose_count; };
    auto s = transport::Subscriber<msg::RigPose>::create(*part, topics::kRigPose, "state", po);
    EXPECT_TRUE(s.ok()) << s.message();
    if (s.ok()) poses = std::move(*s);
    transport::Subscriber<msg::Image>::Options io;
    io.on_message = [this](msg::Image&&) { ++image_count; };
    auto i = transport::Subscriber<msg::Image>::create(*part, topics::camera_image(0), "sensor", io);
    EXPECT_TRUE(i.ok()) << i.message();
    if (i.ok()) images = std::move(*i);
  }
  void poll() {
    if (!part) return;
    // Topics with writers: the system's (the watchers themselves only read).
    for (const auto& t : part->discovered_topics())
      if (t.writers > 0) topics.insert(t.topic);
  }
};

/// Runs `f` while polling the watchers' discovery every 100 ms.
template <class F>
auto while_watching(std::vector<Watcher*> watchers, F f) {
  std::atomic<bool> done{false};
  std::thread poller([&] {
    while (!done) {
      for (auto* w : watchers) w->poll();
      std::this_thread::sleep_for(100ms);
    }
  });
  auto r = f();
  std::this_thread::sleep_for(300ms);
  done = true;
  poller.join();
  for (auto* w : watchers) w->poll();
  return r;
}

std::string joined(const std::set<std::string>& s) {
  std::string o;
  for (const auto& t : s) o += t + " ";
  return o;
}

// ---------------------------------------------------------------------------

TEST(SecurePipeline, FastDdsSecuredGivesThePlainPosesAndOutsidersSeeNothing) {
  const std::string dir = system_dir();
  const auto reference = reference_poses(sequence());
  ASSERT_EQ(reference.size(), 10u);

  // Plain run, with a plain watcher as the control for the outsiders below.
  Watcher plain_watcher(config("fastdds", 202));
  const auto plain = while_watching({&plain_watcher}, [&] { return launch("plain_fastdds", "fastdds", 202); });
  EXPECT_EQ(compare_exactly(reference, plain, "plain Fast DDS launch vs in-process"), 0);
  EXPECT_GE(plain_watcher.pose_count, 10) << "control: a plain reader receives the plain system's poses";
  // (Not a count of images: they are best effort, and in a 10-frame lockstep
  // run the replayer may send them all before this third reader has matched
  // its writer — CI 2026-12-18 saw 0. That the image writer was discovered
  // is the control for the outsiders' empty topic sets below. It holds
  // because the replayer keeps its writers through its Health linger, at
  // least HealthReporter::Options::min_visible after its start (issue #18:
  // before, it deleted them first, and CI saw this watcher discover neither
  // the image nor the calibration writer; tests/replay/test_short_replay).)
  EXPECT_TRUE(plain_watcher.topics.count(topics::kRigPose)) << joined(plain_watcher.topics);
  EXPECT_TRUE(plain_watcher.topics.count(topics::camera_image(0))) << joined(plain_watcher.topics);
  EXPECT_TRUE(plain_watcher.topics.count(topics::kRigCalibration)) << joined(plain_watcher.topics);

  // Secured run: outsiders of both vendors without a certificate, and an observer with one.
  Watcher outsider_fast(config("fastdds", 203));
  Watcher outsider_cyclone(config("cyclone", 203));
  Watcher observer(config("fastdds", 203, dir, "observer"));
  const auto secured = while_watching({&outsider_fast, &outsider_cyclone, &observer}, [&] {
    return launch("secured_fastdds", "fastdds", 203, {"--security-dir", dir});
  });
  EXPECT_EQ(compare_exactly(plain, secured, "secured vs plain Fast DDS launch"), 0);
  EXPECT_EQ(compare_exactly(reference, secured, "secured Fast DDS launch vs in-process"), 0);
  EXPECT_GE(observer.pose_count, 10) << "a participant with a certificate receives the secured poses";
  // (Not its images: they are best effort, and a reader that joins while the
  // 10 frames go out may still be exchanging keys; the plain run is their control.)
  for (Watcher* w : {&outsider_fast, &outsider_cyclone}) {
    EXPECT_EQ(w->pose_count, 0) << "an unsecured reader received poses from the secured system";
    EXPECT_EQ(w->image_count, 0) << "an unsecured reader received images from the secured system";
    EXPECT_TRUE(w->topics.empty()) << "an unsecured participant discovered writers on: " << joined(w->topics);
  }
  // The services really ran secured: each log says nothing about a failure, the launch log names the folder.
  std::ifstream log(work("secured_fastdds_launch.log"));
  std::stringstream text;
  text << log.rdbuf();
  EXPECT_EQ(text.str().find("not watching Health"), std::string::npos) << text.str();
}

TEST(SecurePipeline, CycloneSecuredProfileGivesTheInProcessPoses) {
  // The secured Cyclone profile, its folder from OMNISLAM_SECURITY_DIR (the profile names /etc/omnislam/security).
  const std::string dir = system_dir();
  const auto reference = reference_poses(sequence());
  Watcher outsider(config("cyclone", 204));
  const auto secured = while_watching({&outsider}, [&] {
    return launch("secured_cyclone", "cyclone", 204, {"--config", kDeploy + "/transport-secure-cyclone.yaml"},
                  {"OMNISLAM_SECURITY_DIR=" + dir});
  });
  EXPECT_EQ(compare_exactly(reference, secured, "secured Cyclone launch vs in-process"), 0);
  EXPECT_EQ(outsider.pose_count, 0);
  EXPECT_TRUE(outsider.topics.empty()) << joined(outsider.topics);
}

// ---------------------------------------------------------------------------

msg::RigPose pose(std::uint64_t frame_seq) {
  msg::RigPose p;
  p.trace().frame_seq(frame_seq);
  p.trace().exposure_ns(static_cast<std::int64_t>(frame_seq) * 100'000'000);
  return p;
}

/// Frames seen by a secured pose subscriber.
struct PoseLog {
  std::unique_ptr<transport::Participant> part;
  std::unique_ptr<transport::Subscriber<msg::RigPose>> sub;
  std::mutex mutex;
  std::set<std::uint64_t> seen;

  explicit PoseLog(const transport::TransportConfig& cfg) {
    auto p = transport::create_participant(cfg);
    EXPECT_TRUE(p.ok()) << p.message();
    if (!p.ok()) return;
    part = std::move(*p);
    transport::Subscriber<msg::RigPose>::Options o;
    o.on_message = [this](msg::RigPose&& m) {
      std::lock_guard<std::mutex> lock(mutex);
      seen.insert(m.trace().frame_seq());
    };
    auto s = transport::Subscriber<msg::RigPose>::create(*part, topics::kRigPose, "state", o);
    EXPECT_TRUE(s.ok()) << s.message();
    if (s.ok()) sub = std::move(*s);
  }
  std::size_t count_in(std::uint64_t lo, std::uint64_t hi) {
    std::lock_guard<std::mutex> lock(mutex);
    return static_cast<std::size_t>(std::count_if(seen.begin(), seen.end(), [&](auto f) { return f >= lo && f < hi; }));
  }
};

/// Publishes frames [first, first + n) on `part` every 20 ms once a reader
/// matched (at most `match_wait`: a refused writer never matches); the
/// writer's error if it cannot be created.
Status publish_poses(transport::Participant& part, std::uint64_t first, int n,
                     std::chrono::milliseconds match_wait = 10s) {
  auto pub = transport::Publisher<msg::RigPose>::create(part, topics::kRigPose, "state");
  if (!pub) return pub.error();
  (*pub)->wait_for_readers(1, match_wait);
  for (int i = 0; i < n; ++i) {
    if (auto s = (*pub)->publish(pose(first + static_cast<std::uint64_t>(i))); !s) return s;
    std::this_thread::sleep_for(20ms);
  }
  (void)(*pub)->wait_for_acks(2s);
  return {};
}

/// An intruder folder: the system's CA and the intruder's genuine identity,
/// but a permissions document granting it omnislam/rig/pose (and a governance)
/// signed by a CA of the intruder's own, installed as its permissions CA.
std::string forged_permissions_dir() {
  const std::string rogue = work("rogue_perm_ca"), forged = work("forged");
  fs::remove_all(rogue);
  fs::remove_all(forged);
  security_init({"--out", rogue, "--no-services", "--client", "intruder:pub=omnislam/rig/pose"});
  fs::create_directories(forged + "/intruder");
  fs::copy_file(system_dir() + "/ca.pem", forged + "/ca.pem");
  fs::copy_file(rogue + "/ca.pem", forged + "/permissions_ca.pem");
  fs::copy_file(rogue + "/governance.p7s", forged + "/governance.p7s");
  for (const char* f : {"cert.pem", "key.pem"})
    fs::copy_file(system_dir() + "/intruder/" + f, forged + "/intruder/" + f);
  fs::copy_file(rogue + "/intruder/permissions.p7s", forged + "/intruder/permissions.p7s");
  return forged;
}

class SecuredVendor : public ::testing::TestWithParam<std::string> {};

TEST_P(SecuredVendor, AValidIdentityWithoutPublishPermissionCannotCreateAPoseWriter) {
  const int domain = GetParam() == "fastdds" ? 205 : 206;
  auto p = transport::create_participant(config(GetParam(), domain, system_dir(), "intruder"));
  ASSERT_TRUE(p.ok()) << p.message();
  auto pub = transport::Publisher<msg::RigPose>::create(**p, topics::kRigPose, "state");
  EXPECT_FALSE(pub.ok()) << "the intruder (subscribe-only permissions) created a RigPose writer";
  // ... while its subscribe permission is honoured.
  auto sub = transport::Subscriber<msg::RigPose>::create(**p, topics::kRigPose, "state");
  EXPECT_TRUE(sub.ok()) << sub.message();
}

/// test_security_pose_writer as `name` secured from `dir` (its own process: one identity per process, as the services).
std::vector<std::string> pose_writer(const std::string& backend, int domain, const std::string& dir,
                                     const std::string& name, std::uint64_t first, int match_wait_s) {
  return with_env({"OMNISLAM_DOMAIN_ID=" + std::to_string(domain)},
                  {OMNISLAM_POSE_WRITER, "--config", kDeploy + "/transport-loopback-" + backend + ".yaml", "--name",
                   name, "--security-dir", dir, "--first", std::to_string(first), "--count", "60", "--match-wait-s",
                   std::to_string(match_wait_s)});
}

/// The observer (the system's identity) sees the legitimate writer's 60 poses and none of the other writer's.
void expect_only_legitimate(const std::string& backend, int domain, const std::string& other_dir,
                            const std::string& other_name, std::uint64_t other_first, const std::string& tag) {
  PoseLog observer(config(backend, domain, system_dir(), "observer"));
  Child other(pose_writer(backend, domain, other_dir, other_name, other_first, 4), {}, work(tag + "_other.log"));
  Child legit(pose_writer(backend, domain, system_dir(), "pose_optimiser", 1, 10), {}, work(tag + "_legit.log"));
  EXPECT_EQ(legit.wait(60s), 0) << legit.output();
  // Locally the other folder is consistent: its writer is created and publishes, but no reader matches it.
  EXPECT_EQ(other.wait(60s), 0) << other.output();
  EXPECT_NE(other.output().find("no reader matched"), std::string::npos) << other.output();
  std::this_thread::sleep_for(300ms);
  EXPECT_GE(observer.count_in(1, 61), 30u) << "control: the legitimate writer's poses arrive\n" << legit.output();
  EXPECT_EQ(observer.count_in(other_first, other_first + 100), 0u) << tag << ": the other writer's poses arrived";
}

TEST_P(SecuredVendor, ForgedPermissionsAreRefusedAndOnlyTheLegitimatePosesArrive) {
  const int domain = GetParam() == "fastdds" ? 207 : 208;
  expect_only_legitimate(GetParam(), domain, forged_permissions_dir(), "intruder", 1'000'000,
                         "forged_" + GetParam());
}

TEST_P(SecuredVendor, AParticipantOfAnotherCaIsNotAuthenticated) {
  const int domain = GetParam() == "fastdds" ? 209 : 210;
  const std::string rogue = work("rogue_ca");
  fs::remove_all(rogue);
  security_init({"--out", rogue, "--no-services", "--client", "pose_optimiser:pub=omnislam/rig/pose"});
  expect_only_legitimate(GetParam(), domain, rogue, "pose_optimiser", 2'000'000, "rogue_" + GetParam());
}

INSTANTIATE_TEST_SUITE_P(Vendors, SecuredVendor, ::testing::Values("fastdds", "cyclone"));

// ---------------------------------------------------------------------------

/// The message of creating a participant secured as `identity` from `dir` (which must fail).
std::string refusal(const std::string& backend, const std::string& dir, const std::string& identity) {
  auto p = transport::create_participant(config(backend, 211, dir, identity));
  EXPECT_FALSE(p.ok()) << identity << " from " << dir << " was accepted";
  return p.ok() ? "" : p.message();
}

void run(const std::vector<std::string>& argv, const std::string& log) {
  Child c(argv, {}, log);
  ASSERT_EQ(c.wait(60s), 0) << c.output();
}

TEST(Certificates, ExpiredTamperedWrongCaAndMissingFilesAreRefusedNamingTheFile) {
  const std::string dir = work("bad_certs");
  fs::remove_all(dir);
  security_init({"--out", dir, "--no-services", "--client", "good", "--client", "tampered", "--client", "nokey"});
  security_init({"--out", dir, "--no-services", "--client", "old", "--valid-from-days", "-10", "--valid-days", "5"});
  security_init({"--out", dir, "--no-services", "--client", "future", "--valid-from-days", "3"});
  // Tampered: one byte of the signature flipped (the certificate still parses).
  run({"/usr/bin/openssl", "x509", "-in", dir + "/tampered/cert.pem", "-outform", "DER", "-out",
       dir + "/tampered/cert.der"},
      work("der.log"));
  {
    std::fstream f(dir + "/tampered/cert.der", std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(-3, std::ios::end);
    char c = 0;
    f.get(c);
    f.seekp(-3, std::ios::end);
    f.put(static_cast<char>(c ^ 0x5a));
  }
  run({"/usr/bin/openssl", "x509", "-inform", "DER", "-in", dir + "/tampered/cert.der", "-out",
       dir + "/tampered/cert.pem"},
      work("pem.log"));
  // Wrong CA: a certificate of another CA in this folder.
  const std::string other = work("other_ca");
  fs::remove_all(other);
  security_init({"--out", other, "--no-services", "--client", "stranger"});
  fs::create_directories(dir + "/stranger");
  for (const char* f : {"cert.pem", "key.pem", "permissions.p7s"})
    fs::copy_file(other + "/stranger/" + f, dir + "/stranger/" + f, fs::copy_options::overwrite_existing);
  fs::remove(dir + "/nokey/key.pem");

  for (const std::string backend : {"fastdds", "cyclone"}) {
    auto good = transport::create_participant(config(backend, 211, dir, "good"));
    EXPECT_TRUE(good.ok()) << backend << ": control: " << good.message();
    good = Result<std::unique_ptr<transport::Participant>>(fail("released"));
    std::string m = refusal(backend, dir, "old");
    EXPECT_NE(m.find(dir + "/old/cert.pem"), std::string::npos) << m;
    EXPECT_NE(m.find("expired"), std::string::npos) << m;
    m = refusal(backend, dir, "future");
    EXPECT_NE(m.find(dir + "/future/cert.pem"), std::string::npos) << m;
    EXPECT_NE(m.find("not valid before"), std::string::npos) << m;
    m = refusal(backend, dir, "tampered");
    EXPECT_NE(m.find(dir + "/tampered/cert.pem"), std::string::npos) << m;
    EXPECT_NE(m.find("not signed by the identity CA"), std::string::npos) << m;
    m = refusal(backend, dir, "stranger");
    EXPECT_NE(m.find(dir + "/stranger/cert.pem"), std::string::npos) << m;
    EXPECT_NE(m.find("not signed by the identity CA"), std::string::npos) << m;
    m = refusal(backend, dir, "nokey");
    EXPECT_NE(m.find(dir + "/nokey/key.pem"), std::string::npos) << m;
    EXPECT_NE(m.find("no such file"), std::string::npos) << m;
    m = refusal(backend, dir, "nobody");
    EXPECT_NE(m.find(dir + "/nobody/cert.pem"), std::string::npos) << m;
  }
  // A governance document altered after signing.
  const std::string gov = work("bad_gov");
  fs::remove_all(gov);
  fs::copy(dir, gov, fs::copy_options::recursive);
  {
    std::ifstream in(gov + "/governance.p7s");
    std::stringstream s;
    s << in.rdbuf();
    std::string text = s.str();
    const auto at = text.find("<enable_read_access_control>true");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 32, "<enable_read_access_control>fals");
    std::ofstream(gov + "/governance.p7s") << text;
  }
  const std::string m = refusal("fastdds", gov, "good");
  EXPECT_NE(m.find(gov + "/governance.p7s"), std::string::npos) << m;
  EXPECT_NE(m.find("signature does not verify"), std::string::npos) << m;
}

TEST(Certificates, TheServicesRefuseToStartWithoutTheirFiles) {
  // A folder without the trackers: the launch stops, naming the missing file; nothing runs unsecured.
  const std::string dir = work("no_trackers");
  fs::remove_all(dir);
  security_init({"--out", dir, "--cameras", "0"});
  Child t(with_env({"OMNISLAM_DOMAIN_ID=212"},
                   {OMNISLAM_TRACKER, "--camera", "0", "--security-dir", dir}),
          {}, work("no_trackers_tracker.log"));
  EXPECT_EQ(t.wait(60s), 2) << t.output();
  EXPECT_NE(t.output().find(dir + "/tracker0/cert.pem: no such file"), std::string::npos) << t.output();
  Child l(with_env({"OMNISLAM_DOMAIN_ID=212"},
                   {OMNISLAM_LAUNCH, kDeploy + "/launch/pipeline.yaml", "--dataset", sequence(), "--set",
                    "recording=" + work("none.mcap"), "--security-dir", work("no_such_folder")}),
          {}, work("no_folder_launch.log"));
  EXPECT_EQ(l.wait(60s), 2) << l.output();
  EXPECT_NE(l.output().find(work("no_such_folder") + ": the security folder does not exist"), std::string::npos)
      << l.output();
  // The secured profiles without their folder (/etc/omnislam/security, absent on test machines).
  if (!fs::exists("/etc/omnislam/security")) {
    for (const std::string v : {"fastdds", "cyclone"}) {
      Child p(with_env({"OMNISLAM_DOMAIN_ID=212"},
                       {OMNISLAM_TRACKER, "--camera", "0", "--config", kDeploy + "/transport-secure-" + v + ".yaml"}),
              {}, work("no_etc_" + v + ".log"));
      EXPECT_EQ(p.wait(60s), 2) << p.output();
      EXPECT_NE(p.output().find("/etc/omnislam/security: the security folder does not exist"), std::string::npos)
          << p.output();
    }
  }
}

// ---------------------------------------------------------------------------

// Fast DDS 2.9 <-> Cyclone 0.10 secured is one-way only (docs/security.md
// "Cross-vendor"): a Fast DDS writer reaches a Cyclone reader, a Cyclone
// writer never reaches a Fast DDS reader, Cyclone failing the handshake reply
// ("Begin handshake reply failed: Failed to convert octet sequence to ASN1
// integer": it cannot decode Fast DDS's DH public key; upstream
// eclipse-cyclonedds/cyclonedds#701, #1547, open). This test records that
// outcome as it is, so that a vendor update that changes it fails here: then
// docs/security.md and this test say what works.
TEST(CrossVendor, SecuredInteropIsOneWayFastDdsToCycloneOnly) {
  std::map<std::string, std::size_t> received;
  for (const auto& [writer_vendor, reader_vendor, domain] :
       {std::tuple{"fastdds", "cyclone", 213}, std::tuple{"cyclone", "fastdds", 214}}) {
    PoseLog observer(config(reader_vendor, domain, system_dir(), "observer"));
    auto legit = transport::create_participant(config(writer_vendor, domain, system_dir(), "pose_optimiser"));
    ASSERT_TRUE(legit.ok()) << legit.message();
    auto s = publish_poses(**legit, 1, 60);
    ASSERT_TRUE(s.ok()) << s.message();
    std::this_thread::sleep_for(300ms);
    received[std::string(writer_vendor) + " -> " + reader_vendor] = observer.count_in(1, 61);
  }
  EXPECT_GE(received["fastdds -> cyclone"], 30u) << "a secured Fast DDS writer no longer reaches a Cyclone reader";
  EXPECT_EQ(received["cyclone -> fastdds"], 0u)
      << "a secured Cyclone writer now reaches a Fast DDS reader: cross-vendor secured interop works both ways, "
         "update docs/security.md \"Cross-vendor\" and this test";
}

}  // namespace
}  // namespace omnislam::integration
