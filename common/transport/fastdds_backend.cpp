// Fast DDS backend: a TopicDataType that carries raw CDR bytes under the
// contract's type name, so the wire format is exactly what fastddsgen's own
// type support would produce, without a per-type registration.

#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/rtps/common/SerializedPayload.h>

#include "common/transport/backends.hpp"
#include "common/transport/security.hpp"

namespace omnislam::transport {
namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;

namespace {

/// The sample type Fast DDS sees: just bytes.
struct RawBuffer {
  std::vector<std::uint8_t> bytes;
};

class RawType : public dds::TopicDataType {
 public:
  explicit RawType(const std::string& type_name) {
    setName(type_name.c_str());
    m_typeSize = 64 * 1024;  // initial payload size; larger samples grow the payload
    m_isGetKeyDefined = false;
    auto_fill_type_object(false);       // no TypeObject: Cyclone 0.10 then receives nothing
    auto_fill_type_information(false);
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const auto& b = static_cast<RawBuffer*>(data)->bytes;
    if (b.size() < 4) return false;
    if (payload->max_size < b.size()) return false;  // sized by getSerializedSizeProvider
    std::memcpy(payload->data, b.data(), b.size());
    payload->length = static_cast<uint32_t>(b.size());
    payload->encapsulation = (b[1] & 1) ? CDR_LE : CDR_BE;
    return true;
  }
  bool deserialize(SerializedPayload_t* payload, void* data) override {
    auto& b = static_cast<RawBuffer*>(data)->bytes;
    b.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<RawBuffer*>(data)->bytes.size()); };
  }
  void* createData() override { return new RawBuffer(); }
  void deleteData(void* data) override { delete static_cast<RawBuffer*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

eprosima::fastrtps::Duration_t to_duration(double s) {
  const auto sec = static_cast<int32_t>(s);
  return eprosima::fastrtps::Duration_t(sec, static_cast<uint32_t>((s - sec) * 1e9));
}

template <class Q>
void apply_common(Q& q, const QosProfile& p) {
  q.reliability().kind = p.reliability == Reliability::Reliable ? dds::RELIABLE_RELIABILITY_QOS
                                                                : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.reliability().max_blocking_time = to_duration(p.max_blocking_time_s);
  q.durability().kind = p.durability == Durability::TransientLocal
                            ? dds::TRANSIENT_LOCAL_DURABILITY_QOS
                            : dds::VOLATILE_DURABILITY_QOS;
  q.history().kind = p.history == History::KeepAll ? dds::KEEP_ALL_HISTORY_QOS
                                                   : dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = p.depth;
  q.resource_limits().max_samples = p.max_samples;
  q.resource_limits().max_instances = 1;
  q.resource_limits().max_samples_per_instance = p.max_samples;
  q.resource_limits().allocated_samples = std::min(p.max_samples, 16);
  // Payloads of any size without preallocating the worst case.
  q.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  q.data_sharing().off();  // unbounded types cannot use data sharing; say so explicitly
}

class FastDdsParticipant;

class FastDdsWriter : public RawWriter {
 public:
  FastDdsWriter(FastDdsParticipant* owner, dds::Topic* topic, dds::DataWriter* writer,
                const std::string& name)
      : owner_(owner), topic_entity_(topic), writer_(writer) {
    topic_ = name;
  }
  ~FastDdsWriter() override;
  Status write(std::vector<std::uint8_t>&& cdr) override {
    if (cdr.size() < 4) return fail(topic_ + ": sample shorter than the CDR header");
    RawBuffer buffer{std::move(cdr)};
    if (!writer_->write(&buffer)) return fail(topic_ + ": Fast DDS write failed");
    return {};
  }
  int matched_readers() const override {
    dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }
  Status wait_for_acks(std::chrono::milliseconds timeout) override {
    auto rc = writer_->wait_for_acknowledgments(to_duration(timeout.count() * 1e-3));
    if (rc != ReturnCode_t::RETCODE_OK)
      return fail(topic_ + ": not all readers acknowledged within " +
                  std::to_string(timeout.count()) + " ms");
    return {};
  }

 private:
  FastDdsParticipant* owner_;
  dds::Topic* topic_entity_;
  dds::DataWriter* writer_;
};

class ReaderListener : public dds::DataReaderListener {
 public:
  explicit ReaderListener(RawCallback cb) : callback_(std::move(cb)) {}
  void on_data_available(dds::DataReader* reader) override {
    RawBuffer buffer;
    dds::SampleInfo info;
    while (reader->take_next_sample(&buffer, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      RawSample s;
      s.cdr = std::move(buffer.bytes);
      s.source_timestamp_ns = info.source_timestamp.to_ns();
      callback_(std::move(s));
      buffer.bytes.clear();
    }
  }

 private:
  RawCallback callback_;
};

class FastDdsReader : public RawReader {
 public:
  FastDdsReader(FastDdsParticipant* owner, dds::Topic* topic, std::unique_ptr<ReaderListener> l,
                const std::string& name)
      : owner_(owner), topic_entity_(topic), listener_(std::move(l)) {
    topic_ = name;
  }
  ~FastDdsReader() override;
  void set_reader(dds::DataReader* r) { reader_ = r; }
  int matched_writers() const override {
    dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }

 private:
  FastDdsParticipant* owner_;
  dds::Topic* topic_entity_;
  std::unique_ptr<ReaderListener> listener_;
  dds::DataReader* reader_ = nullptr;
};

/// Remote writers and readers by GUID, from Fast DDS's discovery callbacks.
class DiscoveryListener : public dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(dds::DomainParticipant* p,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    record(p, info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(),
           true, info.status == S::REMOVED_WRITER);
  }
  void on_subscriber_discovery(dds::DomainParticipant* p,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
    record(p, info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(),
           false, info.status == S::REMOVED_READER);
  }
  std::vector<DiscoveredTopic> topics() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::map<std::string, DiscoveredTopic> by_name;
    for (const auto& [guid, e] : endpoints_) {
      auto& t = by_name[e.topic];
      t.topic = e.topic;
      t.type_name = e.type_name;
      (e.writer ? t.writers : t.readers)++;
    }
    std::vector<DiscoveredTopic> out;
    for (auto& [name, t] : by_name) out.push_back(std::move(t));
    return out;
  }

 private:
  struct Endpoint {
    std::string topic, type_name;
    bool writer;
  };
  void record(dds::DomainParticipant* p, const eprosima::fastrtps::rtps::GUID_t& guid,
              std::string topic, std::string type_name, bool writer, bool removed) {
    if (p && guid.guidPrefix == p->guid().guidPrefix) return;  // our own endpoint
    std::ostringstream key;
    key << guid;
    std::lock_guard<std::mutex> lock(mutex_);
    if (removed) endpoints_.erase(key.str());
    else endpoints_[key.str()] = {std::move(topic), std::move(type_name), writer};
  }
  std::mutex mutex_;
  std::map<std::string, Endpoint> endpoints_;
};

class FastDdsParticipant : public Participant {
 public:
  static Result<std::unique_ptr<Participant>> create(const TransportConfig& cfg,
                                                     QosLibrary qos) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    dds::DomainParticipant* p = nullptr;
    if (!cfg.fastdds_profiles_file.empty()) {
      // Fast DDS keeps loaded profiles for the process: load each file once
      // (profile and transport names must be unique across files).
      static std::mutex files_mutex;
      static std::set<std::string> loaded;
      std::lock_guard<std::mutex> lock(files_mutex);
      const std::string key = std::filesystem::absolute(cfg.fastdds_profiles_file).lexically_normal();
      if (!loaded.count(key)) {
        if (factory->load_XML_profiles_file(cfg.fastdds_profiles_file) != ReturnCode_t::RETCODE_OK)
          return fail(cfg.fastdds_profiles_file + ": Fast DDS could not load this XML profiles file");
        loaded.insert(key);
      }
    }
    dds::DomainParticipantQos pqos;
    if (!cfg.fastdds_participant_profile.empty()) {
      if (factory->get_participant_qos_from_profile(cfg.fastdds_participant_profile, pqos) !=
          ReturnCode_t::RETCODE_OK)
        return fail("Fast DDS participant profile '" + cfg.fastdds_participant_profile +
                    "' not found (in " +
                    (cfg.fastdds_profiles_file.empty() ? std::string("default profiles")
                                                       : cfg.fastdds_profiles_file) + ")");
    } else {
      factory->get_default_participant_qos(pqos);
    }
    pqos.name(cfg.participant_name);
    std::string secured;  // "" = plain; else what the error message says about it
    if (!cfg.security_dir.empty()) {
      auto files = load_security_files(cfg.security_dir,
                                       cfg.security_identity.empty() ? cfg.participant_name : cfg.security_identity);
      if (!files) return files.error();
      auto& props = pqos.properties().properties();
      const std::string auth = "dds.sec.auth.builtin.PKI-DH.", access = "dds.sec.access.builtin.Access-Permissions.";
      props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
      props.emplace_back(auth + "identity_ca", file_uri(files->identity_ca));
      props.emplace_back(auth + "identity_certificate", file_uri(files->identity_certificate));
      props.emplace_back(auth + "private_key", file_uri(files->private_key));
      props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
      props.emplace_back(access + "permissions_ca", file_uri(files->permissions_ca));
      props.emplace_back(access + "governance", file_uri(files->governance));
      props.emplace_back(access + "permissions", file_uri(files->permissions));
      props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
      secured = " secured as '" + files->identity + "' from " + cfg.security_dir +
                " (Fast DDS refused its security files or the governance; its log above says why)";
    }
    auto discovery = std::make_unique<DiscoveryListener>();
    p = factory->create_participant(cfg.domain_id, pqos, discovery.get(), dds::StatusMask::none());
    if (!p) return fail("Fast DDS: cannot create a participant in domain " +
                        std::to_string(cfg.domain_id) + secured);
    auto part = std::unique_ptr<FastDdsParticipant>(new FastDdsParticipant(p, cfg.domain_id));
    part->discovery_ = std::move(discovery);
    part->qos_ = std::move(qos);
    part->publisher_ = p->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    part->subscriber_ = p->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    if (!part->publisher_ || !part->subscriber_)
      return fail("Fast DDS: cannot create publisher/subscriber");
    return std::unique_ptr<Participant>(std::move(part));
  }

  ~FastDdsParticipant() override {
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  Backend backend() const override { return Backend::FastDds; }
  std::vector<DiscoveredTopic> discovered_topics() override { return discovery_->topics(); }
  int domain_id() const override { return domain_; }

  Result<std::unique_ptr<RawWriter>> create_writer(const std::string& topic,
                                                   const std::string& type_name,
                                                   const QosProfile& qos) override {
    if (auto s = qos.validate(); !s) return s.error();
    std::lock_guard<std::mutex> lock(mutex_);
    auto t = acquire_topic(topic, type_name);
    if (!t) return t.error();
    dds::DataWriterQos wqos = publisher_->get_default_datawriter_qos();
    apply_common(wqos, qos);
    wqos.publish_mode().kind = dds::SYNCHRONOUS_PUBLISH_MODE;
    // Fast DDS piggy-backs a HEARTBEAT announcing the sample on the fragments
    // of that sample; a Cyclone 0.10.2 reader then acknowledges the sample
    // while still reassembling it and drops it when complete (reliable 6 MB
    // images were lost Fast DDS -> Cyclone). Periodic heartbeats only.
    wqos.reliable_writer_qos().disable_heartbeat_piggyback = true;
    // With periodic heartbeats only, their period (Fast DDS default 3 s) is
    // how long a new transient-local reader waits for the history (a Cyclone
    // reader accepts nothing before the first heartbeat: `omnislam status`
    // saw no Health for 3 s) and how late a lost fragment is repaired.
    wqos.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 100'000'000);
    dds::DataWriter* w = publisher_->create_datawriter(*t, wqos);
    if (!w) {
      release_topic_locked(*t);
      return fail(topic + ": Fast DDS cannot create a writer with QoS '" + qos.name + "'");
    }
    return std::unique_ptr<RawWriter>(new FastDdsWriter(this, *t, w, topic));
  }

  Result<std::unique_ptr<RawReader>> create_reader(const std::string& topic,
                                                   const std::string& type_name,
                                                   const QosProfile& qos,
                                                   RawCallback on_sample) override {
    if (auto s = qos.validate(); !s) return s.error();
    std::lock_guard<std::mutex> lock(mutex_);
    auto t = acquire_topic(topic, type_name);
    if (!t) return t.error();
    dds::DataReaderQos rqos = subscriber_->get_default_datareader_qos();
    apply_common(rqos, qos);
    auto listener = std::make_unique<ReaderListener>(std::move(on_sample));
    auto* raw_listener = listener.get();
    auto reader = std::unique_ptr<FastDdsReader>(
        new FastDdsReader(this, *t, std::move(listener), topic));
    dds::DataReader* r = subscriber_->create_datareader(*t, rqos, raw_listener);
    if (!r) {
      release_topic_locked(*t);
      return fail(topic + ": Fast DDS cannot create a reader with QoS '" + qos.name + "'");
    }
    reader->set_reader(r);
    return std::unique_ptr<RawReader>(std::move(reader));
  }

  void delete_writer(dds::Topic* topic, dds::DataWriter* w) {
    std::lock_guard<std::mutex> lock(mutex_);
    publisher_->delete_datawriter(w);
    release_topic_locked(topic);
  }
  void delete_reader(dds::Topic* topic, dds::DataReader* r) {
    std::lock_guard<std::mutex> lock(mutex_);
    // Deleting the reader stops listener callbacks before the listener dies.
    r->set_listener(nullptr);
    subscriber_->delete_datareader(r);
    release_topic_locked(topic);
  }

 private:
  FastDdsParticipant(dds::DomainParticipant* p, int domain) : participant_(p), domain_(domain) {}

  Result<dds::Topic*> acquire_topic(const std::string& topic, const std::string& type_name) {
    auto it = topics_.find(topic);
    if (it != topics_.end()) {
      if (it->second.type_name != type_name)
        return fail(topic + ": already used with type " + it->second.type_name + ", not " +
                    type_name);
      ++it->second.refs;
      return it->second.topic;
    }
    if (!types_.count(type_name)) {
      dds::TypeSupport ts(new RawType(type_name));
      if (ts.register_type(participant_) != ReturnCode_t::RETCODE_OK)
        return fail(type_name + ": Fast DDS cannot register the type");
      types_.insert(type_name);
    }
    dds::Topic* t = participant_->create_topic(topic, type_name, dds::TOPIC_QOS_DEFAULT);
    if (!t) return fail(topic + ": Fast DDS cannot create the topic");
    topics_[topic] = {t, type_name, 1};
    return t;
  }
  void release_topic_locked(dds::Topic* t) {
    for (auto it = topics_.begin(); it != topics_.end(); ++it) {
      if (it->second.topic == t && --it->second.refs == 0) {
        participant_->delete_topic(t);
        topics_.erase(it);
        return;
      }
    }
  }

  struct TopicEntry {
    dds::Topic* topic;
    std::string type_name;
    int refs;
  };
  std::unique_ptr<DiscoveryListener> discovery_;  // outlives participant_ (deleted first)
  dds::DomainParticipant* participant_;
  int domain_;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, TopicEntry> topics_;
  std::set<std::string> types_;
};

FastDdsWriter::~FastDdsWriter() { owner_->delete_writer(topic_entity_, writer_); }
FastDdsReader::~FastDdsReader() {
  if (reader_) owner_->delete_reader(topic_entity_, reader_);
}

}  // namespace

Result<std::unique_ptr<Participant>> create_fastdds_participant(const TransportConfig& cfg,
                                                                QosLibrary qos) {
  return FastDdsParticipant::create(cfg, std::move(qos));
}

}  // namespace omnislam::transport
